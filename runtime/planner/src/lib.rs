//! drkl-planner: the conditional diffusion planner of the paper (adapted from ReCogDrive) in
//! candle on the CPU, with its inputs (BEV raster, agent and ego-history features), its training
//! data (drkl-scene scenes with logged ego futures, and a bundled synthetic generator), the
//! non-learned baselines, and the conversion of scenes into the metric inputs of drkl-metrics.
//! `docs/planning.md` describes the model, the loss, the two training stages and the formats.

pub mod baselines;
pub mod batch;
pub mod bev;
pub mod checkpoint;
pub mod clip;
pub mod command;
pub mod data;
pub mod diffusion;
pub mod features;
pub mod labels;
pub mod loss;
pub mod map_geometry;
pub mod model;
pub mod planner;
pub mod plot;
pub mod policy;
pub mod rng;
pub mod synth;
pub mod track;
pub mod train;

pub use batch::{Command, Sample};
pub use planner::{PlannedTrajectory, Planner};
pub use train::{train, TrainConfig, TrainLog};

#[derive(Debug, thiserror::Error)]
pub enum PlannerError {
    #[error("tensor computation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    #[error("{path}: {detail}")]
    Checkpoint { path: String, detail: String },
    #[error("scene `{scene}`: d_s vectors have width {found} but the checkpoint was trained on width {expected}; use the decision source the checkpoint names, or retrain with `drkl train-planner`")]
    DecisionWidth {
        scene: String,
        expected: usize,
        found: usize,
    },
    #[error("scene `{scene}`: d_s comes from the fallback embedding table {found} but the checkpoint was trained on table {expected}; pass {fix}, or retrain with `drkl train-planner` on table {found}")]
    DecisionTable {
        scene: String,
        expected: String,
        found: String,
        /// The option that selects the checkpoint's table (`--embedding-seed 0`).
        fix: String,
    },
    #[error("no training samples: every scene lacks a 5-s logged ego future")]
    NoTrainingData,
    #[error("a weight table lock was poisoned by an earlier panic")]
    Poisoned,
    #[error("{path}: {detail}")]
    Output { path: String, detail: String },
}
