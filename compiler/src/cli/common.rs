//! What several subcommands share: opening the project, printing diagnostics.

use super::EXIT_USAGE;
use crate::diagnostics::render;
use crate::project::Project;
use crate::CheckOutput;
use codespan_reporting::term::termcolor::{ColorChoice, StandardStream};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum MessageFormat {
    /// rustc-style text on stderr.
    #[default]
    Human,
    /// One JSON object per diagnostic on stdout.
    Json,
}

/// Options for every subcommand that checks a project.
#[derive(Debug, Clone, clap::Args)]
pub struct ProjectArgs {
    /// A drkl.toml, a folder with one, or a rule folder or file (default: the current folder).
    pub path: Option<PathBuf>,
    /// How to print diagnostics.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
}

impl ProjectArgs {
    pub fn open(&self) -> Result<Project, ExitCode> {
        open_project(self.path.as_deref().unwrap_or(Path::new(".")))
    }

    /// Opens the project and checks it; `Err` is the exit status of a usage or I/O problem.
    pub fn check(&self) -> Result<CheckOutput, ExitCode> {
        let project = self.open()?;
        crate::check(&project).map_err(|e| usage_error(&e.message))
    }
}

/// Opens the project at `path` for a command that reads its rules. A path with no rule file in
/// it (the wrong folder, a JSON scene) is a usage error, not a clean rule base of 0 files. The
/// check is the command line's: the language server opens a project whose first rule file is
/// still unsaved.
pub fn open_project(path: &Path) -> Result<Project, ExitCode> {
    let project = Project::load(path).map_err(|e| usage_error(&e.message))?;
    project.rule_files_checked(path).map_err(|e| {
        usage_error(&format!(
            "{e}; pass a .drkl file, a folder of them or a drkl.toml"
        ))
    })?;
    Ok(project)
}

pub fn usage_error(message: &str) -> ExitCode {
    say!("error: {message}");
    ExitCode::from(EXIT_USAGE)
}

/// Writes `text` to stdout, flushed, so that a failure shows here rather than being lost at
/// exit; every subcommand's stdout goes through this. `Err` is the status to exit with at
/// once: a full disk or other write failure (`> /dev/full`) is an I/O problem, status 2. A
/// closed pipe (`drklc graph | head -1`) is not an error: the reader has what it wanted, so the
/// rest of the output is dropped quietly and the command ends with the status it would have
/// had anyway (0 for `graph`; C tools die of SIGPIPE there, which Rust programs ignore).
pub fn write_stdout(text: &str) -> Result<(), ExitCode> {
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(usage_error(&format!("<stdout>: cannot write: {e}"))),
    }
}

/// Prints every diagnostic in the chosen format (JSON on stdout, text on stderr); `Err` as for
/// [`write_stdout`].
pub fn print_diagnostics(out: &CheckOutput, format: MessageFormat) -> Result<(), ExitCode> {
    match format {
        MessageFormat::Json => write_stdout(&out.render_json()),
        MessageFormat::Human => {
            let choice = if std::io::stderr().is_terminal() {
                ColorChoice::Auto
            } else {
                ColorChoice::Never
            };
            let mut stderr = StandardStream::stderr(choice);
            // Nowhere is left to report a failure to write stderr.
            let _ = render::emit_text(&mut stderr, &out.sources, &out.diagnostics);
            Ok(())
        }
    }
}

/// `3 errors, 1 warning`
pub fn counts(errors: usize, warnings: usize) -> String {
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, 0) => "no problems".to_string(),
        (e, 0) => plural(e, "error"),
        (0, w) => plural(w, "warning"),
        (e, w) => format!("{}, {}", plural(e, "error"), plural(w, "warning")),
    }
}
