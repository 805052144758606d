//! Retrieval baselines and the applicability experiment (the paper's Table I).
//!
//! The paper's claim is that *relevance is not applicability*: rules retrieved by semantic
//! similarity are often inapplicable to the scene, while the rules the reasoner activates are
//! applicable by construction. This crate rebuilds the two retrieval families the paper compares
//! against, over the same rule base the reasoner uses, and scores any retrieval against the
//! SWRL-activated reference:
//!
//! - [`knowval`]: rules as keyword nodes linked by keyword similarity; scene keywords pick seed
//!   nodes, which are expanded by their neighbours (after KnowVal).
//! - [`drivereg`]: rules grouped into paragraphs of similar text; a scene summary is matched
//!   against paragraphs, then against the rules inside the chosen ones (after DriveReg).
//! - [`metrics`]: recall and applicability of risk rules and risk chains (METRICS.md).
//!
//! Inputs are plain data: a [`corpus::RuleCorpus`] built from the compiled rule base, a
//! [`query::SceneQuery`] built from the scene's initial facts (structured perception), and a
//! [`metrics::SceneReference`] built from the reasoner's provenance.

pub mod baselines;
pub mod bm25;
pub mod corpus;
pub mod drivereg;
pub mod knowval;
pub mod metrics;
pub mod query;
pub mod text;

pub use baselines::{Baselines, Method, MethodAt};
pub use corpus::{RuleCorpus, RuleDoc};
pub use drivereg::DriveRegIndex;
pub use knowval::KnowValIndex;
pub use metrics::{evaluate, MethodScores, SceneReference, SceneRetrieval, TableRow};
pub use query::SceneQuery;

/// Which rules a retrieval may return.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Pool {
    /// Only risk rules (those concluding `poses_risk_to`): scored against the risk-rule reference.
    RiskRules,
    /// Every rule of the rule base: scored against the risk-chain reference.
    AllRules,
}

/// A retrieval method over a rule corpus.
pub trait Retriever {
    /// Short name used in tables (`KnowVal`, `DriveReg`).
    fn name(&self) -> &'static str;
    /// The ids of the top-`k` rules for the scene, best first, drawn from `pool`.
    fn retrieve(&self, query: &SceneQuery, k: usize, pool: Pool) -> Vec<String>;
}
