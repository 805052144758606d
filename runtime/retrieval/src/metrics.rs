//! Rule recall and applicability against the SWRL-activated reference (METRICS.md, the paper's
//! Table I).
//!
//! Reference for scene s (from the reasoner's provenance):
//! - risk rules: the rules that derive some `poses_risk_to` fact of s;
//! - risk chains: every DSL rule on some derivation of those facts (risk rules included;
//!   ontology axioms are not retrievable and are left out).
//!
//! Recall = mean over scenes with a nonempty reference of |retrieved ∩ ref| / |ref|.
//! Applicability = mean over scenes with nonempty retrieval (scenes without an inferred risk
//! included) of |retrieved ∩ ref| / |retrieved|.

use drkl_ir::closure::Closure;
use drkl_ir::{RuleBase, RuleKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// The SWRL-activated reference of one scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneReference {
    pub risk_rules: BTreeSet<String>,
    pub chain_rules: BTreeSet<String>,
}

impl SceneReference {
    /// Reads the reference off a closure computed with provenance (rules per fact or full).
    pub fn from_closure(rb: &RuleBase, closure: &Closure) -> Self {
        let mut reference = SceneReference::default();
        let Some(risk) = rb.pred_by_name("poses_risk_to") else {
            return reference;
        };
        for fact in closure.facts_of(risk) {
            for rule in closure.rules_for(fact) {
                if rb.rule(rule).kind == RuleKind::Risk {
                    reference.risk_rules.insert(rb.rule(rule).name.clone());
                }
            }
            for rule in closure.rule_chain(fact).into_iter().flatten() {
                if rb.rule(rule).kind != RuleKind::Axiom {
                    reference.chain_rules.insert(rb.rule(rule).name.clone());
                }
            }
        }
        reference
    }
}

/// What one method retrieved for one scene, for both pools.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SceneRetrieval {
    /// Top-k among the risk rules (scored against the risk-rule reference).
    pub risk_rules: Vec<String>,
    /// Top-k among all rules (scored against the risk-chain reference).
    pub chain_rules: Vec<String>,
}

/// Recall and applicability of one method on one reference kind, with the number of scenes each
/// mean was taken over. `None` when no scene qualified.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct MethodScores {
    pub recall: Option<f64>,
    pub applicability: Option<f64>,
    pub recall_scenes: usize,
    pub applicability_scenes: usize,
}

/// One row of Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableRow {
    pub method: String,
    pub risk_rules: MethodScores,
    pub risk_chains: MethodScores,
}

/// Scores one retrieval per scene against one reference set per scene.
pub fn score<'a>(
    pairs: impl IntoIterator<Item = (&'a [String], &'a BTreeSet<String>)>,
) -> MethodScores {
    let (mut recall_sum, mut recall_n, mut appl_sum, mut appl_n) = (0.0, 0usize, 0.0, 0usize);
    for (retrieved, reference) in pairs {
        let retrieved: BTreeSet<&String> = retrieved.iter().collect();
        let hits = retrieved.iter().filter(|r| reference.contains(**r)).count() as f64;
        if !reference.is_empty() {
            recall_sum += hits / reference.len() as f64;
            recall_n += 1;
        }
        if !retrieved.is_empty() {
            appl_sum += hits / retrieved.len() as f64;
            appl_n += 1;
        }
    }
    MethodScores {
        recall: (recall_n > 0).then(|| recall_sum / recall_n as f64),
        applicability: (appl_n > 0).then(|| appl_sum / appl_n as f64),
        recall_scenes: recall_n,
        applicability_scenes: appl_n,
    }
}

/// The table row of one method over all scenes (`retrievals[i]` belongs to `references[i]`).
pub fn evaluate(
    method: &str,
    retrievals: &[SceneRetrieval],
    references: &[SceneReference],
) -> TableRow {
    let risk = score(
        retrievals
            .iter()
            .zip(references)
            .map(|(r, s)| (r.risk_rules.as_slice(), &s.risk_rules)),
    );
    let chains = score(
        retrievals
            .iter()
            .zip(references)
            .map(|(r, s)| (r.chain_rules.as_slice(), &s.chain_rules)),
    );
    TableRow {
        method: method.to_string(),
        risk_rules: risk,
        risk_chains: chains,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set(xs: &[&str]) -> BTreeSet<String> {
        xs.iter().map(|s| s.to_string()).collect()
    }
    fn list(xs: &[&str]) -> Vec<String> {
        xs.iter().map(|s| s.to_string()).collect()
    }

    /// Three hand-made scenes, computed by hand:
    /// s1: ref {a, b}, retrieved {a, x}  → recall 1/2, applicability 1/2
    /// s2: ref {c},    retrieved {y, z}  → recall 0,   applicability 0
    /// s3: ref {},     retrieved {a}     → no recall term, applicability 0
    /// recall = (0.5 + 0) / 2 = 0.25; applicability = (0.5 + 0 + 0) / 3 = 1/6.
    #[test]
    fn recall_and_applicability_by_hand() {
        let refs = [set(&["a", "b"]), set(&["c"]), set(&[])];
        let got = [list(&["a", "x"]), list(&["y", "z"]), list(&["a"])];
        let s = score(got.iter().map(Vec::as_slice).zip(refs.iter()));
        assert_eq!(s.recall_scenes, 2);
        assert_eq!(s.applicability_scenes, 3);
        assert!((s.recall.unwrap() - 0.25).abs() < 1e-12);
        assert!((s.applicability.unwrap() - 1.0 / 6.0).abs() < 1e-12);
    }

    /// Empty retrieval is excluded from applicability but counts as zero recall.
    #[test]
    fn empty_retrieval_is_not_an_applicability_sample() {
        let refs = [set(&["a"]), set(&["b"])];
        let got = [list(&[]), list(&["b"])];
        let s = score(got.iter().map(Vec::as_slice).zip(refs.iter()));
        assert_eq!(s.recall, Some(0.5));
        assert_eq!(s.applicability, Some(1.0));
        assert_eq!(s.applicability_scenes, 1);
    }

    /// Retrieving exactly the reference scores 100 % on both, as the SWRL-activated row must.
    #[test]
    fn the_reference_itself_scores_full_marks() {
        let refs = [set(&["a", "b"]), set(&[])];
        let got: Vec<Vec<String>> = refs.iter().map(|r| r.iter().cloned().collect()).collect();
        let s = score(got.iter().map(Vec::as_slice).zip(refs.iter()));
        assert_eq!(s.recall, Some(1.0));
        assert_eq!(s.applicability, Some(1.0));
        assert_eq!(s.applicability_scenes, 1);
    }
}
