//! `drklc build [PATH] [--out DIR]`: check the rule base, write the OWL/SWRL backend's
//! `drkg.ofn`, `drkg.owl` and `drkg.nt` into DIR, and refresh the project's `descriptions/`.

use super::common::{print_diagnostics, usage_error, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK};
use drkl_swrl::describe::{write_descriptions, DEFAULT_DIR};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
    /// Folder for drkg.ofn, drkg.owl and drkg.nt (created if missing).
    #[arg(long, default_value = "target/drkg")]
    pub out: PathBuf,
}

pub fn run(args: Args) -> ExitCode {
    let project = match args.project.open() {
        Ok(p) => p,
        Err(code) => return code,
    };
    let out = match crate::check(&project) {
        Ok(o) => o,
        Err(e) => return usage_error(&e.message),
    };
    if let Err(code) = print_diagnostics(&out, args.project.message_format) {
        return code;
    }
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        say!("error: not building: the rule base has errors (see `drklc check`)");
        return ExitCode::from(EXIT_ERRORS);
    };
    let vocab = &out.vocabulary;

    let compiled = match drkl_swrl::compile(vocab, rb) {
        Ok(c) => c,
        Err(e) => return usage_error(&format!("cannot express {e} in SWRL")),
    };
    let emitted = match drkl_swrl::render_all(&compiled) {
        Ok(e) => e,
        Err(e) => return usage_error(&e.to_string()),
    };
    if let Err(e) = drkl_swrl::write_dir(&args.out, &emitted) {
        return usage_error(&e.to_string());
    }
    let descriptions = out
        .descriptions()
        .expect("a clean check has a rule base, which has descriptions");
    let dir = project
        .descriptions
        .clone()
        .unwrap_or_else(|| project.root.join(DEFAULT_DIR));
    if let Err(e) = write_descriptions(&dir, &descriptions.files) {
        return usage_error(&format!("cannot write {}: {e}", dir.display()));
    }
    say!(
        "wrote {} (drkg.ofn, drkg.owl, drkg.nt: {} SWRL rules) and {} ({} rule descriptions)",
        args.out.display(),
        compiled.rules.len(),
        dir.display(),
        descriptions.rules
    );
    ExitCode::from(EXIT_OK)
}
