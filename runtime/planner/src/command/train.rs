//! `drkl train-planner`: gather scenes with logged futures (scene directories, CommonRoad
//! scenarios, the bundled generator), run the two stages, write the checkpoint, the loss curve
//! and a training summary.

use std::path::{Path, PathBuf};

use drkl_scene::Scene;
use drkl_vlm::repr::{TokenEmbedding, DEFAULT_FALLBACK_WIDTH};

use crate::batch::Sample;
use crate::data::{read_commonroad_dir, read_scene_dir, split_of, Split};
use crate::features;
use crate::plot::loss_curve;
use crate::synth;
use crate::train::{train, TrainConfig, TrainLog};
use crate::PlannerError;

/// Where `drkl plan` looks for weights unless told otherwise.
pub const DEFAULT_CHECKPOINT: &str = "models/planner.safetensors";

#[derive(Debug, Clone, clap::Args)]
pub struct TrainPlannerArgs {
    /// Directories of scene files (DRKL scene format, *.json, searched recursively); their
    /// train split (75 % by scene id) is used.
    #[arg(long = "scenes")]
    pub scenes: Vec<PathBuf>,
    /// Directories of CommonRoad scenarios (*.xml), imported through the scene importer.
    #[arg(long = "commonroad")]
    pub commonroad: Vec<PathBuf>,
    /// Synthetic scenes from the bundled generator (0 for none).
    #[arg(long, default_value_t = 1500)]
    pub synthetic: usize,
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    #[arg(long, default_value_t = 32)]
    pub batch_size: usize,
    /// Stage 1 steps (d_s → trajectory).
    #[arg(long, default_value_t = 300)]
    pub stage1_steps: usize,
    /// Stage 2 steps (+ BEV, agents, ego history; fine-tuning).
    #[arg(long, default_value_t = 900)]
    pub stage2_steps: usize,
    #[arg(long, default_value_t = 2e-3)]
    pub learning_rate: f64,
    /// Seed and width of the fallback embedding that supplies training d_s; keep them equal to
    /// what `drkl decide`/`drkl plan` use (`--embedding-seed`, `--embedding-width`).
    #[arg(long, default_value_t = 0)]
    pub embedding_seed: u64,
    #[arg(long, default_value_t = DEFAULT_FALLBACK_WIDTH)]
    pub embedding_width: usize,
    /// The checkpoint to write.
    #[arg(long, short, default_value = DEFAULT_CHECKPOINT)]
    pub out: PathBuf,
    /// Loss-curve PNG; default `<out>` with extension `loss.png`.
    #[arg(long)]
    pub loss_curve: Option<PathBuf>,
    /// Also write held-out synthetic scenes (a different seed) here, for `drkl eval planning`.
    #[arg(long, value_name = "DIR")]
    pub export_synthetic: Option<PathBuf>,
    /// How many scenes `--export-synthetic` writes.
    #[arg(long, default_value_t = 50)]
    pub export_count: usize,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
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

pub fn run(args: &TrainPlannerArgs) -> Result<TrainSummary, Box<dyn std::error::Error>> {
    let mut scenes: Vec<Scene> = Vec::new();
    for dir in &args.scenes {
        scenes.extend(read_scene_dir(dir)?);
    }
    for dir in &args.commonroad {
        scenes.extend(read_commonroad_dir(dir)?);
    }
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
    planner.save(&args.out)?;
    let curve = args
        .loss_curve
        .clone()
        .unwrap_or_else(|| with_extension(&args.out, "loss.png"));
    loss_curve(&log.records, &curve)?;
    let summary = TrainSummary {
        checkpoint: args.out.clone(),
        loss_curve: curve,
        samples: samples.len(),
        from_files,
        synthetic: args.synthetic,
        skipped_without_future: skipped,
        parameters: log.parameters,
        seconds: log.seconds,
        samples_per_s: log.samples_per_s,
        final_loss: log.records.last().map_or(f32::NAN, |r| r.total),
        checkpoint_bytes: std::fs::metadata(&args.out).map(|m| m.len()).unwrap_or(0),
    };
    let log_path = with_extension(&args.out, "train.json");
    let json = serde_json::json!({"summary": summary, "config": cfg, "log": log});
    std::fs::write(&log_path, serde_json::to_string_pretty(&json)? + "\n")
        .map_err(|e| format!("{}: {e}", log_path.display()))?;
    if let Some(dir) = &args.export_synthetic {
        export_synthetic(dir, args.seed.wrapping_add(1_000_003), args.export_count)?;
    }
    Ok(summary)
}

/// Write `count` synthetic scenes (one JSON file each) into `dir`.
pub fn export_synthetic(
    dir: &Path,
    seed: u64,
    count: usize,
) -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    for scene in synth::generate_set(seed, count)? {
        let path = dir.join(format!("{}.json", scene.id));
        std::fs::write(&path, drkl_scene::to_json(&scene))
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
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
