//! `drkl eval planning DIR [--format text|json|csv]`: NPS, its five terms and ADE per condition
//! on the held-out split, with the constant-velocity and IDM baselines.

use std::path::PathBuf;

use super::common::AdapterArgs;
use super::planning_chain::{all_conditions, load_planner, ChainArgs, ChainSource};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use crate::pipeline::Pipeline;
use drkl_planner::command::eval::{evaluate, held_out, render, Format};

#[derive(Debug, Clone, clap::Args)]
pub struct EvalArgs {
    #[command(subcommand)]
    pub what: EvalKind,
}

#[derive(Debug, Clone, clap::Subcommand)]
pub enum EvalKind {
    /// Planning: NPS (NC, DA, EP, CF, HL) and ADE per risk-information condition.
    Planning(EvalPlanningArgs),
    /// Retrieval: rule recall and applicability of the retrieval baselines (the paper's Table I).
    Retrieval(super::eval_retrieval::EvalRetrievalArgs),
}

#[derive(Debug, Clone, clap::Args)]
pub struct EvalPlanningArgs {
    /// A directory of scene files (*.json) with logged ego futures; its test split is scored.
    pub dir: PathBuf,
    /// Output format: a table for people (the caption and skipped scenes included), or JSON / CSV
    /// rows (the caption then goes to stderr).
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Score every scene, not only the test split (15 % by scene id).
    #[arg(long)]
    pub all: bool,
    /// Planner weights; default models/planner.safetensors (the committed checkpoint).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Run this rule base through the reference interpreter instead of the generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub chain: ChainArgs,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "eval",
    "Evaluate a stage of the pipeline (planning: NPS and ADE; retrieval: Table I)",
    EvalArgs,
    run
);

pub fn run(a: EvalArgs) -> CliResult {
    match a.what {
        EvalKind::Planning(p) => planning(p),
        EvalKind::Retrieval(r) => super::eval_retrieval::run(r),
    }
}

fn planning(a: EvalPlanningArgs) -> CliResult {
    let files = drkl_planner::data::scene_files(&a.dir)?;
    for f in &files {
        crate::output::register_input(f);
    }
    let scenes = drkl_planner::data::read_scene_files(&files)?;
    let total = scenes.len();
    let scenes = held_out(scenes, a.all);
    if scenes.is_empty() {
        // --all keeps every scene, so an empty set means an empty folder, not the split.
        return Err(CliError::msg(if total == 0 {
            format!(
                "{}: no scene files (*.json, searched recursively); pass a folder of scenes with \
                 logged ego futures, e.g. one written by `drkl train-planner --export-synthetic DIR`",
                a.dir.display()
            )
        } else {
            format!(
                "{}: none of its {total} scenes is in the test split (15 % by scene id); pass --all \
                 to score every scene",
                a.dir.display()
            )
        }));
    }
    let planner = load_planner(a.checkpoint.as_deref())?;
    let mut pipeline = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut pipeline)?;
    let source = ChainSource::new(pipeline, &a.chain, all_conditions())?;
    let report = evaluate(&scenes, &planner, &source)
        .map_err(|e| CliError::msg(format!("{}: {e}", a.dir.display())))?;
    emit(None, &render(&report, a.format))?;
    if a.format != Format::Text {
        eprintln!("{}", report.caption);
    }
    Ok(())
}
