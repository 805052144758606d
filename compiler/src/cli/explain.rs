//! `drklc explain CODE`

use super::common::write_stdout;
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
            let list: String = Code::ALL
                .iter()
                .map(|c| format!("{}  {}\n", c.as_str(), c.title()))
                .collect();
            printed(&list)
        }
        Some(text) => match Code::parse(&text) {
            Some(c) => printed(&explain::render(c)),
            None => {
                say!("error: `{text}` is not a DRKL diagnostic code; `drklc explain` lists them");
                ExitCode::from(EXIT_USAGE)
            }
        },
    }
}

fn printed(text: &str) -> ExitCode {
    match write_stdout(text) {
        Ok(()) => ExitCode::from(EXIT_OK),
        Err(code) => code,
    }
}
