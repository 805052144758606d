//! Importers: other formats → [`crate::Scene`]. Each validates what it builds.

pub mod commonroad;
pub mod highway_env;
pub mod nureasoning;

pub use commonroad::{driving_side_of_benchmark, import_commonroad, CommonRoadOptions};
pub use highway_env::import_highway_env;
pub use nureasoning::{driving_side_of_location, import_nureasoning};

use crate::format::{DrivingSide, Scene};

/// The importers' `--driving-side` override: states `side` on every imported scene, in place
/// of what the importer read from the source (CommonRoad: the benchmark id's country code;
/// nuReasoning: the clip location; highway-env: right), and raises their format version to 2.
pub fn override_driving_side(scenes: &mut [Scene], side: DrivingSide) {
    for s in scenes {
        s.set_driving_side(side);
    }
}

/// Which steps become scenes.
#[derive(Debug, Clone, Default)]
pub struct StepOptions {
    /// The current step (highway-env step or nuReasoning frame index). Default: the first
    /// step with 2 s of history (or the last step of a shorter log).
    pub at: Option<i64>,
    /// One scene every `every` steps from the default first one, instead of a single scene.
    pub every: Option<usize>,
}
