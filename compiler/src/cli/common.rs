//! What several subcommands share: opening the project, printing diagnostics.

use super::EXIT_USAGE;
use crate::diagnostics::render;
use crate::project::Project;
use crate::CheckOutput;
use codespan_reporting::term::termcolor::{ColorChoice, StandardStream};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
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
        let path = self.path.clone().unwrap_or_else(|| PathBuf::from("."));
        Project::load(&path).map_err(|e| usage_error(&e.message))
    }

    /// Opens the project and checks it; `Err` is the exit status of a usage or I/O problem.
    pub fn check(&self) -> Result<CheckOutput, ExitCode> {
        let project = self.open()?;
        crate::check(&project).map_err(|e| usage_error(&e.message))
    }
}

pub fn usage_error(message: &str) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(EXIT_USAGE)
}

/// Prints every diagnostic in the chosen format.
pub fn print_diagnostics(out: &CheckOutput, format: MessageFormat) {
    match format {
        MessageFormat::Json => {
            let mut stdout = std::io::stdout().lock();
            // A closed stdout (e.g. `| head`) is not worth a panic.
            let _ = stdout.write_all(out.render_json().as_bytes());
        }
        MessageFormat::Human => {
            let choice = if std::io::stderr().is_terminal() {
                ColorChoice::Auto
            } else {
                ColorChoice::Never
            };
            let mut stderr = StandardStream::stderr(choice);
            let _ = render::emit_text(&mut stderr, &out.sources, &out.diagnostics);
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
