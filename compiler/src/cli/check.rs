//! `drklc check [PATH] [--message-format json]`

use super::common::{counts, print_diagnostics, MessageFormat, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK};
use crate::source::FileKind;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
}

pub fn run(args: Args) -> ExitCode {
    let project = match args.project.open() {
        Ok(p) => p,
        Err(code) => return code,
    };
    let mut out = match crate::check(&project) {
        Ok(o) => o,
        Err(e) => return super::common::usage_error(&e.message),
    };
    let stale = crate::check_descriptions(&project, &out);
    out.diagnostics.extend(stale);
    if let Err(code) = print_diagnostics(&out, args.project.message_format) {
        return code;
    }
    if args.project.message_format == MessageFormat::Human {
        let rule_files = out
            .sources
            .iter()
            .filter(|(_, f)| f.kind == FileKind::Rules)
            .count();
        let (e, w) = (out.error_count(), out.warning_count());
        if e > 0 {
            say!("error: could not check the rule base: {}", counts(e, w));
        } else {
            let rules = out.hir.rules.len();
            let tests = out.hir.tests.len();
            say!(
                "checked {rule_files} file{}: {rules} rule{}, {tests} test{}; {}",
                if rule_files == 1 { "" } else { "s" },
                if rules == 1 { "" } else { "s" },
                if tests == 1 { "" } else { "s" },
                counts(e, w)
            );
        }
    }
    ExitCode::from(if out.has_errors() {
        EXIT_ERRORS
    } else {
        EXIT_OK
    })
}
