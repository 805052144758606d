//! The `drkl` command: the runtime of DRKL (ARCHITECTURE §1, driving pipeline).
//!
//! `drkl reason | prompt | facts | closure | import | batch | schema`. Each subcommand is one
//! module of [`commands`] registered in [`commands::REGISTRY`]; [`pipeline`] is the per-scene
//! path (adapter → reasoner → evidence) they share.

pub mod commands;
pub mod error;
pub mod output;
pub mod pipeline;

use std::ffi::OsString;

pub use error::{CliError, CliResult};
pub use pipeline::{Pipeline, EVIDENCE_PROVENANCE};

/// The whole command line, built from the registry.
pub fn cli() -> clap::Command {
    let mut cmd = clap::Command::new("drkl")
        .about("DRKL runtime: scenes → facts → closure → risk evidence → prompts")
        .version(env!("CARGO_PKG_VERSION"))
        .subcommand_required(true)
        .arg_required_else_help(true);
    for s in commands::REGISTRY {
        // `augment_args` sets the Args type's doc comment as the about text; the registry's wins.
        cmd = cmd.subcommand((s.args)(clap::Command::new(s.name)).about(s.about));
    }
    cmd
}

/// The stack of the threads that run a command (`main.rs`, `batch`'s workers): drklc's, a
/// margin only (no stage recurses deeper than the parser's nesting bound; see there).
pub const STACK: usize = drklc::cli::STACK;

/// Runs `drkl` with these arguments; returns the exit status (0 ok, 1 bad input or failure,
/// 2 usage error).
pub fn main_with<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let matches = match cli().try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let Some((name, sub)) = matches.subcommand() else {
        return 2;
    };
    let Some(s) = commands::REGISTRY.iter().find(|s| s.name == name) else {
        return 2;
    };
    // This run's own input registry: a process that runs several commands, one after another or
    // at once (the in-process tests do), never refuses a file another command read.
    let _inputs = output::Registry::new().enter();
    match (s.run)(sub) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            1
        }
    }
}
