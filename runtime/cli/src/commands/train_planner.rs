//! `drkl train-planner`: the planner's two training stages (engine: `drkl_planner::command::train`).

use crate::error::{CliError, CliResult};
use crate::output::{
    check_folder, check_output_in_new_folder, emit, make_parent_folders, refuse_same_outputs,
    remove_made_folders, write_all_atomic,
};
use drkl_planner::command::train::{output_paths, render, train_files, validate, TrainPlannerArgs};

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "train-planner",
    "Train the diffusion planner (stage 1: d_s → trajectory; stage 2: + BEV, agents, ego history)",
    TrainPlannerArgs,
    run
);

pub fn run(a: TrainPlannerArgs) -> CliResult {
    // Training takes minutes: every option and output location is checked first, so that a
    // bad one fails at once and not after the work.
    validate(&a).map_err(CliError::msg)?;
    let outs = output_paths(&a);
    let curve_flag = if a.loss_curve.is_some() {
        "--loss-curve"
    } else {
        "the loss curve (default beside -o)"
    };
    let log_flag = "the training log (beside -o)";
    refuse_same_outputs(&[
        ("-o", &outs.checkpoint),
        (curve_flag, &outs.loss_curve),
        (log_flag, &outs.train_json),
    ])?;
    check_output_in_new_folder("-o", &outs.checkpoint)?;
    check_output_in_new_folder(curve_flag, &outs.loss_curve)?;
    check_output_in_new_folder(log_flag, &outs.train_json)?;
    if let Some(dir) = &outs.export_dir {
        check_folder("--export-synthetic", dir)?;
        check_output_in_new_folder("--export-synthetic", &dir.join("scene.json"))?;
    }
    let trained = train_files(&a).map_err(|e| CliError::msg(e.to_string()))?;
    // All or none: the checkpoint, the curve, the log and the exported scenes (their folders,
    // the export folder included, are made here and removed again if the write fails).
    let made = make_parent_folders(&trained.files)?;
    write_all_atomic(&trained.files).inspect_err(|_| remove_made_folders(&made))?;
    emit(
        None,
        &format!(
            "{}training log {}\n",
            render(&trained.summary),
            outs.train_json.display()
        ),
    )
}
