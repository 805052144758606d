//! drkl-metrics: the nuReasoning Planning Score (NPS) and ADE, as the nuReasoning devkit v0.1
//! defines them (see `docs/planning.md`).
//!
//! NPS = NC · DA · (0.3·EP + 0.2·CF + 0.5·HL), scored open-loop on 51 poses at 0.1 s (t = 0 to
//! 5 s) against the logged future. ADE comes in two conventions ([`AdeConvention`]): the devkit's
//! 51-point mean including t = 0, and the 10-point mean at 0.5-s steps.

pub mod clip;
pub mod geometry;
pub mod route;
pub mod savgol;
pub mod score;
pub mod terms;
pub mod trajectory;

pub use clip::{classify_category, ClipInput, MetricMap, ObjectBox, ObjectClass};
pub use geometry::{Point, Polygon};
pub use score::{ego_plan_to_map, mean, nps, score_clip, ClipScore};
pub use trajectory::{
    ade, normalize_to_grid, AdeConvention, Pose, TrajectoryError, GRID_DT_S, GRID_STEPS,
};
