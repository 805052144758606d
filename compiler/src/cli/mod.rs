//! The `drklc` command line. One module per subcommand, each with `Args` (clap) and
//! `run(Args) -> ExitCode`; register a new one with one line in `subcommands!` below
//! (plus its `mod` line).

use clap::Parser;
use std::process::ExitCode;

pub mod build;
pub mod check;
pub mod common;
pub mod explain;
pub mod fmt;
pub mod graph;
pub mod stats;
pub mod test;

macro_rules! subcommands {
    ($($(#[$doc:meta])* $variant:ident => $module:ident,)*) => {
        #[derive(Debug, clap::Subcommand)]
        pub enum Command {
            $($(#[$doc])* $variant($module::Args),)*
        }

        impl Command {
            pub fn run(self) -> ExitCode {
                match self {
                    $(Command::$variant(args) => $module::run(args),)*
                }
            }
        }
    };
}

subcommands! {
    /// Build the OWL/SWRL files (drkg.ofn, .owl, .nt) and refresh descriptions/.
    Build => build,
    /// Check a rule base: parse, resolve and type-check every file.
    Check => check,
    /// Explain a diagnostic code (e.g. `drklc explain E0301`), or list every code.
    Explain => explain,
    /// Rule-base statistics (the paper's Table IV) from the compiled SWRL rules.
    Stats => stats,
    /// Format rule files canonically, keeping comments (`--check`: only report).
    Fmt => fmt,
    /// Draw the rule dependency graph with its strata (DOT; SVG with Graphviz).
    Graph => graph,
    /// Run the rule base's tests through the reference interpreter.
    Test => test,
}

/// The DRKL compiler.
#[derive(Debug, Parser)]
#[command(
    name = "drklc",
    version,
    about = "The DRKL (Driving-Risk Knowledge Language) compiler"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Exit statuses: 0 clean, 1 errors in the sources, 2 usage or I/O problems.
pub const EXIT_OK: u8 = 0;
pub const EXIT_ERRORS: u8 = 1;
pub const EXIT_USAGE: u8 = 2;

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    cli.command.run()
}
