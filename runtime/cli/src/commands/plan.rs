//! `drkl plan SCENE [-o FILE] [--vlm URL]`: the whole chain for one scene — adapter → reasoner →
//! evidence → prompt → VLM or fallback → d_s → planner — writing the trajectory JSON (51 poses at
//! 0.1 s in the ego frame) and a PNG of it over the BEV.

use std::path::PathBuf;

use super::common::AdapterArgs;
use super::planning_chain::{load_planner, ChainArgs, ChainSource};
use super::prompt::ModeArg;
use crate::error::{CliError, CliResult};
use crate::pipeline::Pipeline;
use drkl_evidence::prompt::Mode;
use drkl_planner::command::plan::plan_scene;
use drkl_planner::command::source::{Comparison, Condition, DecisionSource, Origin};

#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// The scene file (DRKL scene format, JSON).
    pub scene: PathBuf,
    /// The trajectory JSON; default `<scene id>.plan.json`.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// The PNG of the plan over the BEV; default beside the JSON (`.png`).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Planner weights; default models/planner.safetensors (the committed checkpoint).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Evidence mode of the prompt (or of the fallback policy's input).
    #[arg(long, value_enum, default_value = "both")]
    pub mode: ModeArg,
    /// Run this rule base through the reference interpreter instead of the generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub chain: ChainArgs,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "plan",
    "Plan a scene: risk evidence → VLM (or fallback) → d_s → diffusion planner → trajectory JSON + PNG",
    PlanArgs,
    run
);

pub fn run(a: PlanArgs) -> CliResult {
    let mode = Mode::from(a.mode);
    if mode == Mode::Retrieved {
        return Err(CliError::msg(
            "--mode retrieved is not a plan mode; use none, inferred, descriptions or both",
        ));
    }
    let scene = drkl_scene::read_scene(&a.scene)?;
    let planner = load_planner(a.checkpoint.as_deref())?;
    let mut pipeline = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut pipeline)?;
    let condition = Condition::new(mode.as_str(), Comparison::Both);
    let source = ChainSource::new(pipeline, &a.chain, vec![condition.clone()])?;
    let f = drkl_planner::features::extract(&scene)
        .map_err(|e| CliError::msg(format!("{}: {e}", a.scene.display())))?;
    let decision = source
        .decide(&scene, &f, &condition)
        .map_err(|e| CliError::msg(format!("{}: {e}", a.scene.display())))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.plan.json", scene.id)));
    let png = a.png.clone().unwrap_or_else(|| out.with_extension("png"));
    let file = plan_scene(&planner, &scene, &decision, Some(&png))
        .map_err(|e| CliError::msg(e.to_string()))?;
    let json =
        serde_json::to_string_pretty(&file).map_err(|e| CliError::msg(e.to_string()))? + "\n";
    std::fs::write(&out, json).map_err(|source| CliError::Write {
        path: out.display().to_string(),
        source,
    })?;
    let who = match decision.origin {
        Origin::Vlm => "the VLM".to_string(),
        Origin::FallbackPolicy => {
            "the fallback (stand-in policy + seeded embedding; no --vlm)".to_string()
        }
    };
    println!(
        "{}: decision {} / {} from {who}\ntrajectory: {} ({} poses at 0.1 s, ego frame)\nimage: {}",
        scene.id,
        decision.command.lon,
        decision.command.lat,
        out.display(),
        file.trajectory_steps,
        png.display()
    );
    Ok(())
}
