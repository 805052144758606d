//! `drkl statistics SCENES… -o FILE`: measures how large each predicate is in the closure of
//! the given scenes, for the join planner (drkl_ir::statistics). A project names the file in
//! its `drkl.toml` (`statistics = "…"`); the compiler then orders each rule's atoms by
//! estimated cost instead of by what it knows statically. Plans change, closures do not.

use super::common::{at_most, out_path, scene_args_files, warn_all, AdapterArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use crate::pipeline::Pipeline;
use drkl_ir::closure::ProvenanceLevel;
use drkl_ir::statistics::Measurement;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Args)]
pub struct StatisticsArgs {
    /// Scene files, or folders of them (*.json; sidecars such as *.expect.json are skipped).
    #[arg(required_unless_present = "synthetic")]
    pub scenes: Vec<PathBuf>,
    /// Also measure this many generated busy-road scenes (drkl_scene::synthetic, seeds from
    /// 10000), the load the runtime is benchmarked on (at most 10000 scenes). Measure scenes
    /// like those you run: plans fitted to small scenes can be slow on crowded ones.
    #[arg(long, value_name = "N")]
    pub synthetic: Option<usize>,
    /// Participants per generated scene (at most 500).
    #[arg(long, default_value_t = 30, requires = "synthetic")]
    pub agents: usize,
    /// Where to write the statistics (JSON); stdout when absent.
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Measure this rule base (a folder of .drkl files or a drkl.toml) through the reference
    /// interpreter instead of the built-in generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "statistics",
    "Measure predicate sizes over scenes for the join planner",
    StatisticsArgs,
    run
);

/// The first seed of `--synthetic` scenes: apart from the benchmarks' seeds, so that the
/// measured scenes are not the timed ones.
const SYNTHETIC_SEED: u64 = 10_000;

/// Below this many participants per scene, [`run`] warns that the plans may not fit crowded
/// scenes: statistics from the 2-participant example scenes made the DRKG reasoner 2.3 times
/// slower on 30-agent scenes than the static order (docs/reasoner-api.md, "Statistics").
const SMALL_SCENE: f64 = 10.0;

/// The most generated scenes (`--synthetic`).
pub const MAX_SYNTHETIC: usize = 10_000;
/// The most participants per generated scene (`--agents`): the closure grows with the pairs of
/// participants, and 500 is 16 times the benchmarks' crowded scenes.
pub const MAX_AGENTS: usize = 500;

pub fn run(a: StatisticsArgs) -> CliResult {
    if let Some(n) = a.synthetic {
        at_most("--synthetic", n, MAX_SYNTHETIC, "scenes", "")?;
    }
    at_most(
        "--agents",
        a.agents,
        MAX_AGENTS,
        "participants per generated scene",
        "default 30",
    )?;
    let mut p = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut p)?;
    let files = scene_args_files(&a.scenes)?;
    let synthetic = a.synthetic.unwrap_or(0);
    if files.is_empty() && synthetic == 0 {
        return Err(CliError::msg(
            "no scenes to measure: give scene files, folders that hold some, or --synthetic N",
        ));
    }
    let rb = p.rule_base();
    let mut m = Measurement::default();
    let mut measure = |scene: &drkl_scene::Scene, file: &str| -> CliResult {
        let loaded = p.load(scene, file)?;
        warn_all(&loaded.warnings);
        let closed = p.run(loaded, ProvenanceLevel::Off, file);
        m.add(rb, &closed.closure);
        Ok(())
    };
    for f in &files {
        measure(&crate::output::read_scene(f)?, &f.display().to_string())?;
    }
    for i in 0..synthetic {
        let scene = drkl_scene::synthetic::busy_road(SYNTHETIC_SEED + i as u64, a.agents);
        let file = format!("<synthetic scene {i}>");
        measure(&drkl_scene::check(scene, &file)?, &file)?;
    }
    let mut args: Vec<String> = a.scenes.iter().map(|s| s.display().to_string()).collect();
    if synthetic > 0 {
        args.push(format!("--synthetic {synthetic}"));
        if a.agents != 30 {
            args.push(format!("--agents {}", a.agents));
        }
    }
    if a.rules.is_some() {
        args.push("--rules …".into());
    }
    let about = format!(
        "Mean predicate sizes per scene for the join planner, over the closures of {} scene(s); \
         measured by `drkl statistics {} -o FILE`.",
        files.len() + synthetic,
        args.join(" "),
    );
    let stats = m.finish(rb, about);
    // Entities with states per scene: the adapter asserts `has_state` for every participant.
    let participants = stats
        .predicates
        .get("has_state")
        .and_then(|s| s.distinct.first().copied())
        .unwrap_or(0.0);
    if participants < SMALL_SCENE {
        eprintln!(
            "warning: the measured scenes have {participants:.1} participants on average; plans \
             fitted to small scenes can be slow on crowded ones (measure scenes like those you \
             run, or add --synthetic N)"
        );
    }
    emit(out_path(&a.output), &stats.to_json())
}
