//! `drkl schema`: the JSON Schema of the scene format.

use crate::error::CliResult;
use crate::output::emit;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Args)]
pub struct SchemaArgs {
    /// Write the schema here instead of stdout (atomically).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "schema",
    "The JSON Schema of the scene format",
    SchemaArgs,
    run
);

pub fn run(a: SchemaArgs) -> CliResult {
    emit(a.output.as_deref(), &drkl_scene::json_schema())
}
