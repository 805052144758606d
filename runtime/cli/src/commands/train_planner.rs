//! `drkl train-planner`: the planner's two training stages (engine: `drkl_planner::command::train`).

use crate::error::{CliError, CliResult};
use crate::output::{
    check_folder, check_output, emit, refuse_same_outputs, register_input, write_all_atomic,
    Folders,
};
use drkl_planner::command::train::{
    export_files, input_files, output_paths, render, train_files, validate, TrainPlannerArgs,
};
use std::path::Path;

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
    // The scene files it reads are inputs no output may replace (`--export-synthetic` into a
    // `--scenes` folder would otherwise overwrite a training scene of the same id).
    let inputs = input_files(&a)?;
    for f in inputs.all() {
        register_input(f);
    }
    let outs = output_paths(&a);
    let exported = export_files(&a).map_err(|e| CliError::msg(e.to_string()))?;
    let curve_flag = if a.loss_curve.is_some() {
        "--loss-curve"
    } else {
        "the loss curve (default beside -o)"
    };
    let log_flag = "the training log (beside -o)";
    let mut named: Vec<(&str, &Path)> = vec![
        ("-o", &outs.checkpoint),
        (curve_flag, &outs.loss_curve),
        (log_flag, &outs.train_json),
    ];
    if let Some(dir) = &outs.export_dir {
        check_folder("--export-synthetic", dir)?;
        named.extend(
            exported
                .iter()
                .map(|(p, _)| ("--export-synthetic", p.as_path())),
        );
    }
    refuse_same_outputs(&named)?;
    for (flag, path) in &named {
        check_output(flag, path, Folders::Made)?;
    }
    let trained = train_files(&a, &inputs).map_err(|e| CliError::msg(e.to_string()))?;
    // All or none: the checkpoint, the curve, the log and the exported scenes (their folders,
    // the export folder included, are made here and removed again if the write fails).
    let mut files = trained.files;
    files.extend(exported);
    write_all_atomic(&files, Folders::Made)?;
    emit(
        None,
        &format!(
            "{}training log {}\n",
            render(&trained.summary),
            outs.train_json.display()
        ),
    )
}
