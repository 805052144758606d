//! `drkl train-planner`: the planner's two training stages (engine: `drkl_planner::command::train`).

use crate::error::{CliError, CliResult};
use drkl_planner::command::train::{render, run as train, TrainPlannerArgs};

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "train-planner",
    "Train the diffusion planner (stage 1: d_s → trajectory; stage 2: + BEV, agents, ego history)",
    TrainPlannerArgs,
    run
);

pub fn run(a: TrainPlannerArgs) -> CliResult {
    let summary = train(&a).map_err(|e| CliError::msg(e.to_string()))?;
    print!("{}", render(&summary));
    Ok(())
}
