//! `drkl facts SCENE -o facts.nt`: the initial facts F_s as N-Triples in the ontology's IRIs.

use super::common::{out_path, warn_all, SceneArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Args)]
pub struct FactsArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Write the N-Triples here instead of stdout (atomically).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "facts",
    "The initial facts of a scene as N-Triples",
    FactsArgs,
    run
);

pub fn run(a: FactsArgs) -> CliResult {
    let p = a.scene.pipeline()?;
    let scene = a.scene.read_for(&a.output)?;
    let (_, ir, warnings) = p.facts(&scene, &a.scene.file())?;
    warn_all(&warnings);
    let text = drkl_swrl::facts::facts_to_ntriples(p.vocabulary()?, p.rule_base(), &scene.id, &ir)
        .map_err(|e| CliError::msg(format!("{}: {}", a.scene.file(), e.0)))?;
    emit(out_path(&a.output), &text)
}
