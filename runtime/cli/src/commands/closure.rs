//! `drkl closure SCENE --format json`: every assertion of the native closure about named
//! individuals, one JSON object per line (the form the Pellet conformance compares).

use super::common::{out_path, warn_all, SceneArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use drkl_ir::closure::ProvenanceLevel;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// JSON lines: {"kind","predicate","subject","object"}.
    Json,
    /// One `pred(a, b)` per line, sorted.
    Text,
}

#[derive(Debug, Clone, clap::Args)]
pub struct ClosureArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output format: JSON lines (the Pellet conformance form) or one fact per line.
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
    /// Write the closure here instead of stdout (atomically).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "closure",
    "Every assertion of a scene's closure",
    ClosureArgs,
    run
);

pub fn run(a: ClosureArgs) -> CliResult {
    let p = a.scene.pipeline()?;
    let scene = a.scene.read_for(&a.output)?;
    let (_, ir, warnings) = p.facts(&scene, &a.scene.file())?;
    warn_all(&warnings);
    let closure = p.closure(&ir, ProvenanceLevel::Off)?;
    let rb = p.rule_base();
    for i in closure.inconsistencies() {
        eprintln!(
            "warning: {}: inconsistent closure: {}",
            a.scene.file(),
            closure.inconsistency_text(rb, i)
        );
    }
    let text = match a.format {
        Format::Json => {
            let facts: Vec<drkl_ir::Fact> = closure.facts().map(|f| closure.fact(rb, f)).collect();
            drkl_swrl::facts::closure_to_jsonl(p.vocabulary()?, rb, &scene.id, &facts)
                .map_err(|e| CliError::msg(format!("{}: {}", a.scene.file(), e.0)))?
        }
        Format::Text => {
            // Just the facts: `fact_texts` adds each fact's rules, an empty list without
            // provenance (which this path does not keep).
            let mut lines: Vec<String> =
                closure.facts().map(|f| closure.fact_text(rb, f)).collect();
            lines.sort();
            lines.push(String::new());
            lines.join("\n")
        }
    };
    emit(out_path(&a.output), &text)
}
