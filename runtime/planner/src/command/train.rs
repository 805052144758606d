//! `drkl train-planner`: gather scenes with logged futures (scene directories, CommonRoad
//! scenarios, the bundled generator), run the two stages, write the checkpoint, the loss curve
//! and a training summary.

use std::path::{Path, PathBuf};

use drkl_scene::Scene;
use drkl_vlm::cli::at_most;
use drkl_vlm::repr::{TokenEmbedding, DEFAULT_FALLBACK_WIDTH, MAX_FALLBACK_WIDTH};

use crate::batch::Sample;
use crate::data::{
    commonroad_files, read_commonroad_files, read_scene_files, scene_files, split_of, Split,
};
use crate::features;
use crate::plot::loss_curve_png;
use crate::synth;
use crate::train::{train, TrainConfig, TrainLog};
use crate::PlannerError;

/// Where `drkl plan` looks for weights unless told otherwise.
pub const DEFAULT_CHECKPOINT: &str = "models/planner.safetensors";

/// The most synthetic training scenes (`--synthetic`): each sample holds a 4 × 64 × 64 BEV
/// raster (64 KiB), so 20 000 take about 1.3 GiB.
pub const MAX_SYNTHETIC: usize = 20_000;
/// The most held-out scenes `--export-synthetic` writes (`--export-count`).
pub const MAX_EXPORT: usize = 10_000;
/// The largest batch (`--batch-size`).
pub const MAX_BATCH: usize = 1024;
/// The most steps of one stage (`--stage1-steps`, `--stage2-steps`): the committed checkpoint
/// took 1200 steps in all.
pub const MAX_STEPS: usize = 100_000;
/// The largest learning rate (`--learning-rate`).
pub const MAX_LEARNING_RATE: f64 = 1.0;

#[derive(Debug, Clone, clap::Args)]
pub struct TrainPlannerArgs {
    /// Directories of scene files (DRKL scene format, *.json, searched recursively); their
    /// train split (75 % by scene id) is used.
    #[arg(long = "scenes")]
    pub scenes: Vec<PathBuf>,
    /// Directories of CommonRoad scenarios (*.xml), imported through the scene importer.
    #[arg(long = "commonroad")]
    pub commonroad: Vec<PathBuf>,
    /// Synthetic scenes from the bundled generator (0 for none, at most 20000).
    #[arg(long, default_value_t = 1500)]
    pub synthetic: usize,
    /// Seed of the synthetic scenes, the initial weights and the batch order.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Samples per training step (1 to 1024).
    #[arg(long, default_value_t = 32)]
    pub batch_size: usize,
    /// Stage 1 steps (d_s → trajectory; at most 100000).
    #[arg(long, default_value_t = 300)]
    pub stage1_steps: usize,
    /// Stage 2 steps (+ BEV, agents, ego history; fine-tuning; at most 100000). The two stages
    /// together need at least one step.
    #[arg(long, default_value_t = 900)]
    pub stage2_steps: usize,
    /// Learning rate of the optimiser (a positive number, at most 1).
    #[arg(long, default_value_t = 2e-3, allow_negative_numbers = true)]
    pub learning_rate: f64,
    /// Seed and width of the fallback embedding that supplies training d_s; keep them equal to
    /// what `drkl decide`/`drkl plan` use (`--embedding-seed`, `--embedding-width`). The
    /// checkpoint records the seed, and `drkl plan` refuses another.
    #[arg(long, default_value_t = 0)]
    pub embedding_seed: u64,
    /// Width of the fallback embedding (the planner's d_s width; 1 to 65536).
    #[arg(long, default_value_t = DEFAULT_FALLBACK_WIDTH)]
    pub embedding_width: usize,
    /// The checkpoint to write. Beside it go `<out stem>.train.json` (summary, configuration
    /// and per-step log) and, unless --loss-curve says otherwise, `<out stem>.loss.png`. Every
    /// output location is checked before training, and the outputs are written together or
    /// not at all.
    #[arg(long, short, default_value = DEFAULT_CHECKPOINT)]
    pub out: PathBuf,
    /// Loss-curve PNG; default `<out stem>.loss.png` beside the checkpoint.
    #[arg(long)]
    pub loss_curve: Option<PathBuf>,
    /// Also write held-out synthetic scenes (a different seed) into this folder (created if
    /// missing), for `drkl eval planning`.
    #[arg(long, value_name = "DIR")]
    pub export_synthetic: Option<PathBuf>,
    /// How many scenes `--export-synthetic` writes (at most 10000).
    #[arg(long, default_value_t = 50)]
    pub export_count: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Where a run writes.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutputs {
    pub checkpoint: PathBuf,
    pub loss_curve: PathBuf,
    pub train_json: PathBuf,
    pub export_dir: Option<PathBuf>,
}

/// The files of a run, made but not written: the caller writes them as one step, with the
/// scenes of [`export_files`].
pub struct Trained {
    pub summary: TrainSummary,
    /// `(path, bytes)`: the checkpoint, the loss curve and the training log.
    pub files: Files,
}

/// The files a run reads, listed before any is read, so that a caller can refuse an output
/// that would replace one of them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainInputs {
    /// The scene files under `--scenes` (`*.json`, sidecars skipped).
    pub scenes: Vec<PathBuf>,
    /// The scenarios under `--commonroad` (`*.xml`).
    pub commonroad: Vec<PathBuf>,
}

impl TrainInputs {
    /// Every file, scenes first.
    pub fn all(&self) -> impl Iterator<Item = &Path> {
        self.scenes
            .iter()
            .chain(&self.commonroad)
            .map(PathBuf::as_path)
    }
}

/// Lists the files of `--scenes` and `--commonroad` (an error naming a folder that cannot be
/// listed).
pub fn input_files(args: &TrainPlannerArgs) -> Result<TrainInputs, drkl_scene::SceneError> {
    let mut inputs = TrainInputs::default();
    for dir in &args.scenes {
        inputs.scenes.extend(scene_files(dir)?);
    }
    for dir in &args.commonroad {
        inputs.commonroad.extend(commonroad_files(dir)?);
    }
    Ok(inputs)
}

/// The held-out synthetic scenes of `--export-synthetic` as files (none without it), made
/// before training so that their paths can be checked first.
pub fn export_files(args: &TrainPlannerArgs) -> Result<Files, Box<dyn std::error::Error>> {
    match &args.export_synthetic {
        Some(dir) => synthetic_files(dir, args.seed.wrapping_add(1_000_003), args.export_count),
        None => Ok(Vec::new()),
    }
}

/// Every path a run writes, from the arguments alone.
pub fn output_paths(args: &TrainPlannerArgs) -> TrainOutputs {
    TrainOutputs {
        checkpoint: args.out.clone(),
        loss_curve: args
            .loss_curve
            .clone()
            .unwrap_or_else(|| with_extension(&args.out, "loss.png")),
        train_json: with_extension(&args.out, "train.json"),
        export_dir: args.export_synthetic.clone(),
    }
}

/// Refuses numeric options that cannot train (checked before any work), naming the flag.
pub fn validate(args: &TrainPlannerArgs) -> Result<(), String> {
    if args.batch_size == 0 {
        return Err(
            "--batch-size 0: a training step needs at least one sample; give 1 or more \
                    (default 32)"
                .into(),
        );
    }
    if args.stage1_steps == 0 && args.stage2_steps == 0 {
        return Err(
            "--stage1-steps 0 --stage2-steps 0: no training step would run and the \
                    checkpoint would hold untrained weights; give either stage at least 1 step"
                .into(),
        );
    }
    if !(args.learning_rate.is_finite() && args.learning_rate > 0.0) {
        return Err(format!(
            "--learning-rate {}: must be a positive finite number (default 0.002)",
            args.learning_rate
        ));
    }
    if args.embedding_width == 0 {
        return Err(
            "--embedding-width 0: the fallback embedding needs a width above 0 (default 64)".into(),
        );
    }
    at_most(
        "--synthetic",
        args.synthetic,
        MAX_SYNTHETIC,
        "scenes",
        "each takes about 64 KiB while training; default 1500",
    )?;
    at_most(
        "--batch-size",
        args.batch_size,
        MAX_BATCH,
        "samples",
        "default 32",
    )?;
    at_most(
        "--stage1-steps",
        args.stage1_steps,
        MAX_STEPS,
        "steps",
        "default 300",
    )?;
    at_most(
        "--stage2-steps",
        args.stage2_steps,
        MAX_STEPS,
        "steps",
        "default 900",
    )?;
    at_most(
        "--learning-rate",
        args.learning_rate,
        MAX_LEARNING_RATE,
        "",
        "default 0.002",
    )?;
    at_most(
        "--embedding-width",
        args.embedding_width,
        MAX_FALLBACK_WIDTH,
        "values per vector",
        "default 64",
    )?;
    at_most(
        "--export-count",
        args.export_count,
        MAX_EXPORT,
        "scenes",
        "default 50",
    )
}
/// What a run produced.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrainSummary {
    pub checkpoint: PathBuf,
    pub loss_curve: PathBuf,
    pub samples: usize,
    pub from_files: usize,
    pub synthetic: usize,
    pub skipped_without_future: usize,
    pub parameters: usize,
    pub seconds: f64,
    pub samples_per_s: f64,
    pub final_loss: f32,
    pub checkpoint_bytes: u64,
}

fn with_extension(path: &Path, ext: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.{ext}"))
}

/// Trains on the files of `inputs` ([`input_files`]) and the synthetic scenes, and makes the
/// checkpoint, the curve and the log, writing none (the caller writes them together).
pub fn train_files(
    args: &TrainPlannerArgs,
    inputs: &TrainInputs,
) -> Result<Trained, Box<dyn std::error::Error>> {
    validate(args)?;
    let outputs = output_paths(args);
    let mut scenes: Vec<Scene> = read_scene_files(&inputs.scenes)?;
    scenes.extend(read_commonroad_files(&inputs.commonroad)?);
    scenes.retain(|s| split_of(&s.id) == Split::Train);
    let from_files = scenes.len();
    scenes.extend(synth::generate_set(args.seed, args.synthetic)?);
    let table = TokenEmbedding::seeded(args.embedding_seed, args.embedding_width)?;
    let mut samples = Vec::with_capacity(scenes.len());
    let mut skipped = 0;
    for scene in &scenes {
        let f = features::extract(scene)?;
        match Sample::from_logged(f, &table) {
            Some(s) => samples.push(s),
            None => skipped += 1,
        }
    }
    if samples.is_empty() {
        return Err(Box::new(PlannerError::NoTrainingData));
    }
    let cfg = TrainConfig {
        seed: args.seed,
        batch_size: args.batch_size,
        stage1_steps: args.stage1_steps,
        stage2_steps: args.stage2_steps,
        learning_rate: args.learning_rate,
        show_progress: !args.quiet,
        ..TrainConfig::default()
    };
    let (planner, log): (_, TrainLog) = train(
        &samples,
        &cfg,
        Some(format!("seed:{}", args.embedding_seed)),
    )?;
    let checkpoint = planner.to_bytes()?;
    let curve = loss_curve_png(&log.records)?;
    let summary = TrainSummary {
        checkpoint: outputs.checkpoint.clone(),
        loss_curve: outputs.loss_curve.clone(),
        samples: samples.len(),
        from_files,
        synthetic: args.synthetic,
        skipped_without_future: skipped,
        parameters: log.parameters,
        seconds: log.seconds,
        samples_per_s: log.samples_per_s,
        final_loss: log.records.last().map_or(f32::NAN, |r| r.total),
        checkpoint_bytes: checkpoint.len() as u64,
    };
    let json = serde_json::json!({"summary": summary, "config": cfg, "log": log});
    let files = vec![
        (outputs.checkpoint.clone(), checkpoint),
        (outputs.loss_curve.clone(), curve),
        (
            outputs.train_json.clone(),
            (serde_json::to_string_pretty(&json)? + "\n").into_bytes(),
        ),
    ];
    Ok(Trained { summary, files })
}

/// Files made but not written: `(path, bytes)`.
pub type Files = Vec<(PathBuf, Vec<u8>)>;

/// `count` synthetic scenes as `(dir/<id>.json, bytes)`.
pub fn synthetic_files(
    dir: &Path,
    seed: u64,
    count: usize,
) -> Result<Files, Box<dyn std::error::Error>> {
    Ok(synth::generate_set(seed, count)?
        .into_iter()
        .map(|scene| {
            (
                dir.join(format!("{}.json", scene.id)),
                drkl_scene::to_json(&scene).into_bytes(),
            )
        })
        .collect())
}

/// The summary as the command prints it.
pub fn render(s: &TrainSummary) -> String {
    format!(
        "trained on {} scenes ({} from files, {} synthetic; {} skipped without a 5-s future)\n\
         {} parameters, {:.1} s, {:.0} samples/s, final loss {:.4}\n\
         checkpoint {} ({} bytes)\nloss curve {}\n",
        s.samples,
        s.from_files,
        s.synthetic,
        s.skipped_without_future,
        s.parameters,
        s.seconds,
        s.samples_per_s,
        s.final_loss,
        s.checkpoint.display(),
        s.checkpoint_bytes,
        s.loss_curve.display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        args: TrainPlannerArgs,
    }

    fn args(extra: &[&str]) -> TrainPlannerArgs {
        Cli::try_parse_from(std::iter::once("train-planner").chain(extra.iter().copied()))
            .unwrap()
            .args
    }

    /// Options that cannot train are refused before any work, naming the flag.
    #[test]
    fn untrainable_options_are_refused_by_flag() {
        validate(&args(&[])).unwrap();
        for (extra, flag) in [
            (&["--batch-size", "0"][..], "--batch-size 0"),
            (
                &["--stage1-steps", "0", "--stage2-steps", "0"],
                "--stage1-steps 0",
            ),
            (&["--learning-rate", "0"], "--learning-rate 0"),
            (&["--learning-rate", "-0.5"], "--learning-rate -0.5"),
            (&["--learning-rate", "inf"], "--learning-rate inf"),
            (&["--embedding-width", "0"], "--embedding-width 0"),
            (
                &["--synthetic", "20001"],
                "--synthetic 20001: at most 20000 scenes",
            ),
            (
                &["--batch-size", "1025"],
                "--batch-size 1025: at most 1024 samples",
            ),
            (
                &["--stage1-steps", "100001"],
                "--stage1-steps 100001: at most",
            ),
            (
                &["--stage2-steps", "100001"],
                "--stage2-steps 100001: at most",
            ),
            (&["--learning-rate", "2"], "--learning-rate 2: at most 1"),
            (
                &["--embedding-width", "100000000"],
                "--embedding-width 100000000: at most 65536",
            ),
            (
                &["--export-count", "10001"],
                "--export-count 10001: at most 10000",
            ),
        ] {
            let err = validate(&args(extra)).unwrap_err();
            assert!(err.starts_with(flag), "{extra:?}: {err}");
        }
        // One stage alone is enough.
        validate(&args(&["--stage1-steps", "0"])).unwrap();
        let err = train_files(&args(&["--batch-size", "0"]), &TrainInputs::default())
            .err()
            .unwrap();
        assert!(err.to_string().contains("--batch-size"), "{err}");
    }

    #[test]
    fn the_outputs_sit_beside_the_checkpoint() {
        let o = output_paths(&args(&["-o", "m/p.safetensors"]));
        assert_eq!(o.loss_curve, PathBuf::from("m/p.loss.png"));
        assert_eq!(o.train_json, PathBuf::from("m/p.train.json"));
    }
}
