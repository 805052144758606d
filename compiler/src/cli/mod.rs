//! The `drklc` command line. One module per subcommand, each with `Args` (clap) and
//! `run(Args) -> ExitCode`; register a new one with one line in `subcommands!` below
//! (plus its `mod` line).

use clap::Parser;
use std::io::Write as _;
use std::process::ExitCode;

/// `eprintln!` that cannot panic (`eprintln!` does when stderr is a full disk): there is
/// nowhere left to report that, so the message is dropped and the exit status still tells.
/// Defined before the modules so that they can use it.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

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
    /// Rule-base statistics (the paper's Table IV), counting the rules as written.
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

/// The stack of the threads that run a command, here and in `drkl`. No stage needs it big any
/// more: they recurse only on expressions, which the parser bounds (`syntax::parser::MAX_NESTING`,
/// safe on 2 MiB), and follow `let` chains and join a rule's atoms on explicit stacks
/// (`tests/nesting.rs` runs a rule of 5000 atoms on 1 MiB). It stays a margin for what a command
/// links in, and costs only the pages a command touches.
pub const STACK: usize = 64 << 20;

pub fn main() -> ExitCode {
    fn run() -> ExitCode {
        match Cli::try_parse() {
            Ok(cli) => cli.command.run(),
            Err(e) => clap_exit(&e),
        }
    }
    match std::thread::Builder::new()
        .name("drklc".into())
        .stack_size(STACK)
        .spawn(run)
    {
        // A panic has printed its message already; 101 is the status Rust gives it.
        Ok(handle) => handle.join().unwrap_or(ExitCode::from(101)),
        // No room for the big stack (a tight `ulimit -v`): run on this one.
        Err(_) => run(),
    }
}

/// `--help`, `--version` and usage errors, as clap prints them, except that `--help` into a
/// full disk is an I/O problem (clap would exit 0) and a closed pipe is quiet.
fn clap_exit(e: &clap::Error) -> ExitCode {
    let printed = e.print().and_then(|()| std::io::stdout().flush());
    match printed {
        Err(err) if !e.use_stderr() && err.kind() != std::io::ErrorKind::BrokenPipe => {
            common::usage_error(&format!("<stdout>: cannot write: {err}"))
        }
        _ => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(EXIT_USAGE)),
    }
}
