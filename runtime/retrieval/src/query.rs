//! What a retriever knows of a scene: keywords and a one-paragraph summary drawn from structured
//! perception (the scene's initial facts: participant categories, road elements, the adapter's
//! geometric relations and perception states). It never looks at the closure, so the baselines
//! see exactly what a retrieval pipeline upstream of the reasoner would see.

use crate::text::tokenize;
use drkl_ir::{Fact, PredKind, RuleBase};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Where the keywords and summary came from (reported beside the table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum QuerySource {
    /// Built from the scene's initial facts (the default).
    StructuredPerception,
    /// Supplied by a VLM backend.
    Vlm,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneQuery {
    pub keywords: Vec<String>,
    pub summary: String,
    pub source: QuerySource,
}

/// Classes that every scene has; they would match every rule.
const UBIQUITOUS: &[&str] = &["Frame", "CurrentFrame", "State", "EgoVehicle"];

impl SceneQuery {
    /// Builds the query from the initial facts F_s: class assertions and object properties only
    /// (measured numbers are not keywords).
    pub fn from_facts(rb: &RuleBase, facts: &[Fact]) -> Self {
        let mut class_counts: BTreeMap<String, usize> = BTreeMap::new();
        let mut relations: BTreeMap<String, usize> = BTreeMap::new();
        for fact in facts {
            let pred = rb.pred(fact.pred);
            match pred.kind {
                PredKind::Class if !UBIQUITOUS.contains(&pred.name.as_str()) => {
                    *class_counts.entry(pred.name.clone()).or_default() += 1;
                }
                PredKind::ObjectProperty if pred.name != "has_state" && pred.name != "at_frame" => {
                    *relations.entry(pred.name.clone()).or_default() += 1;
                }
                _ => {}
            }
        }
        let mut keywords: Vec<String> = class_counts
            .keys()
            .chain(relations.keys())
            .flat_map(|t| tokenize(t))
            .collect();
        keywords.sort();
        keywords.dedup();

        let label = |name: &str| {
            rb.pred_by_name(name)
                .and_then(|p| rb.pred(p).label.clone())
                .unwrap_or_else(|| name.replace('_', " "))
        };
        let things: Vec<String> = class_counts
            .iter()
            .map(|(c, n)| format!("{n} × {}", label(c)))
            .collect();
        let rels: Vec<String> = relations.keys().map(|r| label(r)).collect();
        let summary = format!(
            "The scene contains {}. Observed relations: {}.",
            if things.is_empty() {
                "no classified entities".to_string()
            } else {
                things.join(", ")
            },
            if rels.is_empty() {
                "none".to_string()
            } else {
                rels.join(", ")
            }
        );
        SceneQuery {
            keywords,
            summary,
            source: QuerySource::StructuredPerception,
        }
    }

    /// A query given directly (e.g. by a VLM backend, or in tests).
    pub fn new(keywords: &[&str], summary: &str, source: QuerySource) -> Self {
        let mut kw: Vec<String> = keywords.iter().flat_map(|k| tokenize(k)).collect();
        kw.sort();
        kw.dedup();
        SceneQuery {
            keywords: kw,
            summary: summary.to_string(),
            source,
        }
    }
}
