//! The rule base as a retrieval corpus: one document per DSL rule (ontology axioms are not
//! retrievable knowledge), with the keywords and text that the baselines index.

use crate::text::tokenize;
use drkl_ir::{BodyAtom, RuleBase, RuleKind, TemplatePart};
use serde::{Deserialize, Serialize};

/// Predicates that every rule uses for temporal bookkeeping; they say nothing about a rule's
/// topic and would link every node to every other.
const BOOKKEEPING: &[&str] = &["has_state", "at_frame", "Frame", "CurrentFrame", "State"];

/// One retrievable rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleDoc {
    pub id: String,
    pub is_risk: bool,
    /// Normalised keywords from the rule's ontology terms (names and labels) and its risk type.
    pub keywords: Vec<String>,
    /// Normalised words of the rule's prose: doc comment, description template, term labels.
    pub words: Vec<String>,
}

/// Every DSL rule of a rule base, in rule order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RuleCorpus {
    pub docs: Vec<RuleDoc>,
}

impl RuleCorpus {
    pub fn from_rule_base(rb: &RuleBase) -> Self {
        let docs = rb
            .rules
            .iter()
            .filter(|r| r.kind != RuleKind::Axiom)
            .map(|rule| {
                let mut terms: Vec<String> = Vec::new();
                let atoms = rule
                    .body
                    .iter()
                    .filter_map(|b| match b {
                        BodyAtom::Atom(a) => Some(a),
                        BodyAtom::Builtin(_) => None,
                    })
                    .chain(rule.head.iter());
                for atom in atoms {
                    let pred = rb.pred(atom.pred);
                    if BOOKKEEPING.contains(&pred.name.as_str()) || pred.name == "poses_risk_to" {
                        continue;
                    }
                    terms.push(pred.name.clone());
                    if let Some(label) = &pred.label {
                        terms.push(label.clone());
                    }
                }
                if let Some(t) = &rule.meta.risk_type {
                    terms.push(t.clone());
                }
                let mut keywords: Vec<String> = terms.iter().flat_map(|t| tokenize(t)).collect();
                keywords.sort();
                keywords.dedup();

                let mut prose = String::new();
                if let Some(doc) = &rule.meta.doc {
                    prose.push_str(doc);
                    prose.push(' ');
                }
                for part in rule.meta.describe.iter().flatten() {
                    if let TemplatePart::Text(t) = part {
                        prose.push_str(t);
                    }
                }
                prose.push(' ');
                prose.push_str(&terms.join(" "));
                RuleDoc {
                    id: rule.name.clone(),
                    is_risk: rule.kind == RuleKind::Risk,
                    keywords,
                    words: tokenize(&prose),
                }
            })
            .collect();
        RuleCorpus { docs }
    }

    /// Indices of the documents a pool admits.
    pub fn in_pool(&self, pool: crate::Pool) -> impl Iterator<Item = usize> + '_ {
        self.docs
            .iter()
            .enumerate()
            .filter(move |(_, d)| pool == crate::Pool::AllRules || d.is_risk)
            .map(|(i, _)| i)
    }
}
