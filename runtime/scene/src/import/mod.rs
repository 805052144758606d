//! Importers: other formats → [`crate::Scene`]. Each validates what it builds.

pub mod commonroad;

pub use commonroad::{import_commonroad, CommonRoadOptions};
