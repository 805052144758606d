//! The subcommands. Each is one module exposing `SUBCOMMAND`; adding one is a module plus one
//! line in [`REGISTRY`].

pub mod batch;
pub mod closure;
pub mod common;
pub mod conformance;
pub mod decide;
pub mod eval;
pub mod eval_retrieval;
pub mod facts;
pub mod import;
pub mod plan;
pub mod planning_chain;
pub mod prompt;
pub mod reason;
pub mod schema;
pub mod statistics;
pub mod train_planner;

use crate::error::CliResult;

/// A registered subcommand: its name, its arguments (a clap `Args` type's `augment_args`) and
/// the function that runs it from parsed matches.
pub struct Subcommand {
    pub name: &'static str,
    pub about: &'static str,
    pub args: fn(clap::Command) -> clap::Command,
    pub run: fn(&clap::ArgMatches) -> CliResult,
}

/// Every subcommand of `drkl`, in help order.
pub const REGISTRY: &[Subcommand] = &[
    reason::SUBCOMMAND,
    prompt::SUBCOMMAND,
    decide::SUBCOMMAND,
    plan::SUBCOMMAND,
    train_planner::SUBCOMMAND,
    eval::SUBCOMMAND,
    facts::SUBCOMMAND,
    closure::SUBCOMMAND,
    conformance::SUBCOMMAND,
    import::SUBCOMMAND,
    batch::SUBCOMMAND,
    schema::SUBCOMMAND,
    statistics::SUBCOMMAND,
];

/// Builds a [`Subcommand`] from a clap `Args` type and a function over it.
#[macro_export]
macro_rules! subcommand {
    ($name:literal, $about:literal, $args:ty, $run:path) => {
        $crate::commands::Subcommand {
            name: $name,
            about: $about,
            args: <$args as clap::Args>::augment_args,
            run: |m| {
                let a = <$args as clap::FromArgMatches>::from_arg_matches(m)
                    .map_err(|e| $crate::error::CliError::msg(e.to_string()))?;
                $run(a)
            },
        }
    };
}
