//! The five NPS terms, one module each.

pub mod collision;
pub mod comfort;
pub mod drivable;
pub mod human;
pub mod progress;
