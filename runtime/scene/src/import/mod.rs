//! Importers: other formats → [`crate::Scene`]. Each validates what it builds.

pub mod commonroad;
pub mod highway_env;
pub mod nureasoning;

pub use commonroad::{import_commonroad, CommonRoadOptions};
pub use highway_env::import_highway_env;
pub use nureasoning::import_nureasoning;

/// Which steps become scenes.
#[derive(Debug, Clone, Default)]
pub struct StepOptions {
    /// The current step (highway-env step or nuReasoning frame index). Default: the first
    /// step with 2 s of history (or the last step of a shorter log).
    pub at: Option<i64>,
    /// One scene every `every` steps from the default first one, instead of a single scene.
    pub every: Option<usize>,
}
