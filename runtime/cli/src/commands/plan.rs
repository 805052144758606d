//! `drkl plan SCENE [-o FILE] [--vlm URL]`: the whole chain for one scene — adapter → reasoner →
//! evidence → prompt → VLM or fallback → d_s → planner — writing the trajectory JSON (51 poses at
//! 0.1 s in the ego frame) and a PNG of it over the BEV.

use std::path::PathBuf;

use super::common::{AdapterArgs, ModeArg};
use super::planning_chain::{load_planner, ChainArgs, ChainSource};
use crate::error::{CliError, CliResult};
use crate::output::{
    check_output, emit, read_scene, refuse_same_outputs, write_all_atomic, Folders,
};
use crate::pipeline::Pipeline;
use drkl_evidence::prompt::Mode;
use drkl_planner::command::plan::plan_scene_with_png;
use drkl_planner::command::source::{Comparison, Condition, DecisionSource, Origin};

#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// The scene file (DRKL scene format, JSON).
    pub scene: PathBuf,
    /// The trajectory JSON; default `<scene id>.plan.json`.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// The PNG of the plan over the BEV; default the JSON's path with extension `.png`. The two
    /// are written together or not at all.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Planner weights; default models/planner.safetensors (the committed checkpoint).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Evidence mode of the prompt (or of the fallback policy's input). Rules chosen by a
    /// retrieval baseline need the baseline and its depth, which `drkl eval planning` runs, so
    /// plan takes the four evidence modes.
    #[arg(long, value_parser = ModeArg::evidence_modes(), default_value = "both")]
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
    let scene = read_scene(&a.scene)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.plan.json", scene.id)));
    let png = a.png.clone().unwrap_or_else(|| out.with_extension("png"));
    // Both outputs are checked before the planner runs, so that a bad path costs nothing. The
    // default PNG path is -o's with extension .png: for `-o x.png` that is -o itself, which the
    // check of two outputs on one file refuses like any other pair.
    let png_flag = if a.png.is_some() {
        "--png"
    } else {
        "the PNG (default: -o's path with extension .png; choose it with --png FILE)"
    };
    refuse_same_outputs(&[("-o", &out), (png_flag, &png)])?;
    check_output("-o", &out, Folders::MustExist)?;
    check_output(png_flag, &png, Folders::MustExist)?;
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
    let (file, image) = plan_scene_with_png(&planner, &scene, &decision)
        .map_err(|e| CliError::msg(format!("{}: {e}", a.scene.display())))?;
    let json =
        serde_json::to_string_pretty(&file).map_err(|e| CliError::msg(e.to_string()))? + "\n";
    write_all_atomic(
        &[(out.clone(), json.into_bytes()), (png.clone(), image)],
        Folders::MustExist,
    )?;
    let who = match decision.origin {
        Origin::Vlm => "the VLM".to_string(),
        Origin::FallbackPolicy => {
            "the fallback (stand-in policy + seeded embedding; no --vlm)".to_string()
        }
    };
    emit(
        None,
        &format!(
            "{}: decision {} / {} from {who}\ntrajectory: {} ({} poses at 0.1 s, ego frame)\nimage: {}\n",
            scene.id,
            decision.command.lon,
            decision.command.lat,
            out.display(),
            file.trajectory_steps,
            png.display()
        ),
    )
}
