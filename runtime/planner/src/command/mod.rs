//! The engines behind `drkl train-planner`, `drkl plan` and `drkl eval planning`. The `drkl`
//! binary's modules parse arguments and supply the decision chain (adapter → reasoner →
//! evidence → prompt → VLM or the fallback policy) as a [`DecisionSource`].

pub mod eval;
pub mod plan;
pub mod source;
pub mod train;

pub use source::{Comparison, Condition, DecisionSource, Origin, SourcedDecision};
