//! `drklc explain CODE`

use super::{EXIT_OK, EXIT_USAGE};
use crate::diagnostics::{explain, Code};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// A diagnostic code such as E0301 (omit to list every code).
    pub code: Option<String>,
}

pub fn run(args: Args) -> ExitCode {
    match args.code {
        None => {
            for c in Code::ALL {
                println!("{}  {}", c.as_str(), c.title());
            }
            ExitCode::from(EXIT_OK)
        }
        Some(text) => match Code::parse(&text) {
            Some(c) => {
                print!("{}", explain::render(c));
                ExitCode::from(EXIT_OK)
            }
            None => {
                eprintln!(
                    "error: `{text}` is not a DRKL diagnostic code; `drklc explain` lists them"
                );
                ExitCode::from(EXIT_USAGE)
            }
        },
    }
}
