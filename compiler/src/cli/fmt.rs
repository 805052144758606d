//! `drklc fmt [--check] [PATH]`

use super::common::{open_project, usage_error, write_stdout};
use super::{EXIT_ERRORS, EXIT_OK};
use crate::diagnostics::render;
use crate::source::{FileKind, SourceMap};
use std::io::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A drkl.toml, a folder with one, or a rule folder or file (default: the current folder).
    pub path: Option<PathBuf>,
    /// Change nothing; list the files that are not formatted and exit 1 if there are any.
    #[arg(long)]
    pub check: bool,
}

pub fn run(args: Args) -> ExitCode {
    let path = args.path.clone().unwrap_or_else(|| PathBuf::from("."));
    let project = match open_project(&path) {
        Ok(p) => p,
        Err(code) => return code,
    };
    let inputs = match project.read() {
        Ok(i) => i,
        Err(e) => return usage_error(&e.message),
    };
    let mut unformatted = 0;
    let mut broken = 0;
    for (file, text) in &inputs.rules {
        match crate::fmt::format_source(text) {
            Ok(formatted) if formatted == *text => {}
            Ok(formatted) => {
                unformatted += 1;
                if args.check {
                    if let Err(code) = write_stdout(&format!("{file}\n")) {
                        return code;
                    }
                } else if let Err(e) = std::fs::write(file, formatted) {
                    return usage_error(&format!("cannot write `{file}`: {e}"));
                }
            }
            Err(diags) => {
                broken += 1;
                let mut sources = SourceMap::new();
                let id = sources.add(file.clone(), text.clone(), FileKind::Rules);
                let diags: Vec<_> = diags
                    .into_iter()
                    .map(|mut d| {
                        if let Some(p) = &mut d.primary {
                            p.file = id;
                        }
                        d
                    })
                    .collect();
                // Nowhere is left to report a failure to write stderr.
                let _ = write!(std::io::stderr(), "{}", render::to_text(&sources, &diags));
            }
        }
    }
    if broken > 0 {
        say!("error: {broken} file(s) with syntax errors were not formatted");
    }
    if args.check && unformatted > 0 {
        say!("{unformatted} file(s) need formatting; run `drklc fmt`");
    }
    let failed = broken > 0 || (args.check && unformatted > 0);
    ExitCode::from(if failed { EXIT_ERRORS } else { EXIT_OK })
}
