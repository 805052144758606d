//! drkl-planner: the conditional diffusion planner of the paper (adapted from ReCogDrive) in
//! candle on the CPU, with its inputs (BEV raster, agent and ego-history features), its training
//! data (drkl-scene scenes with logged ego futures, and a bundled synthetic generator), the
//! non-learned baselines, and the conversion of scenes into the metric inputs of drkl-metrics.
//! `docs/planning.md` describes the model, the loss, the two training stages and the formats.

pub mod baselines;
pub mod bev;
pub mod clip;
pub mod features;
pub mod labels;
pub mod map_geometry;
pub mod rng;
pub mod synth;
pub mod track;
