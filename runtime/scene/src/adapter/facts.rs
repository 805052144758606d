//! The adapter's output: initial facts F_s by predicate name, and their conversion to the
//! rule IR's interned facts at the boundary with a compiled rule base.

use drkl_ir::{Fact, RuleBase, Value};
use std::collections::{BTreeMap, BTreeSet};

/// A fact argument: an individual (scene-local or ontology name) or a number (SI units).
#[derive(Debug, Clone, PartialEq)]
pub enum Arg {
    Ind(String),
    Num(f64),
}

/// A ground fact over the ontology's vocabulary: a class (one argument) or a property (two).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFact {
    /// The predicate's DSL name = the IRI local name (`Car`, `in_lane`, `speed`).
    pub pred: &'static str,
    pub args: Vec<Arg>,
}

/// Everything the adapter asserts about one scene.
#[derive(Debug, Clone, Default)]
pub struct SceneFacts {
    pub facts: Vec<SceneFact>,
    /// Display name of each entity individual (`car_12` → `car 12`), for descriptions.
    pub display: BTreeMap<String, String>,
    /// The current frame's individual (`f0`).
    pub current_frame: String,
}

/// Facts whose predicate the rule base does not know (the contract and the compiled rule base
/// disagree); reported, never silently dropped.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownPredicates(pub BTreeSet<&'static str>);

impl std::fmt::Display for UnknownPredicates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = self.0.iter().copied().collect();
        write!(
            f,
            "the rule base does not declare {} predicate(s) the scene adapter asserts: {}",
            names.len(),
            names.join(", ")
        )
    }
}

impl SceneFacts {
    pub fn class(&mut self, class: &'static str, ind: &str) {
        self.facts.push(SceneFact {
            pred: class,
            args: vec![Arg::Ind(ind.to_string())],
        });
    }

    pub fn object(&mut self, prop: &'static str, s: &str, o: &str) {
        self.facts.push(SceneFact {
            pred: prop,
            args: vec![Arg::Ind(s.to_string()), Arg::Ind(o.to_string())],
        });
    }

    /// A data value; non-finite numbers are never asserted (guaranteed by the contract).
    pub fn data(&mut self, prop: &'static str, s: &str, x: f64) {
        debug_assert!(x.is_finite(), "{prop}({s}) = {x}");
        if x.is_finite() {
            self.facts.push(SceneFact {
                pred: prop,
                args: vec![Arg::Ind(s.to_string()), Arg::Num(x)],
            });
        }
    }

    /// Facts with one of these predicates.
    pub fn with_pred<'a>(&'a self, pred: &'a str) -> impl Iterator<Item = &'a SceneFact> + 'a {
        self.facts.iter().filter(move |f| f.pred == pred)
    }

    /// Whether exactly this fact was asserted.
    pub fn has(&self, pred: &str, args: &[&str]) -> bool {
        self.facts.iter().any(|f| {
            f.pred == pred
                && f.args.len() == args.len()
                && f.args
                    .iter()
                    .zip(args)
                    .all(|(a, b)| matches!(a, Arg::Ind(x) if x == b))
        })
    }

    /// The value of a data property on a subject, if asserted.
    pub fn value(&self, pred: &str, subject: &str) -> Option<f64> {
        self.facts
            .iter()
            .find_map(|f| match (&f.args[..], f.pred == pred) {
                ([Arg::Ind(s), Arg::Num(x)], true) if s == subject => Some(*x),
                _ => None,
            })
    }

    /// Converts to the IR's interned facts. Facts over predicates the rule base lacks are
    /// left out and named in the second result so that the caller can report them.
    pub fn to_ir(&self, rb: &RuleBase) -> (Vec<Fact>, Option<UnknownPredicates>) {
        let mut ids = BTreeMap::new();
        let mut missing = BTreeSet::new();
        let mut out = Vec::with_capacity(self.facts.len());
        for f in &self.facts {
            let id = *ids.entry(f.pred).or_insert_with(|| rb.pred_by_name(f.pred));
            match id {
                Some(pred) => out.push(Fact {
                    pred,
                    args: f
                        .args
                        .iter()
                        .map(|a| match a {
                            Arg::Ind(s) => Value::Ind(s.clone()),
                            Arg::Num(x) => Value::Num(*x),
                        })
                        .collect(),
                }),
                None => {
                    missing.insert(f.pred);
                }
            }
        }
        (
            out,
            (!missing.is_empty()).then_some(UnknownPredicates(missing)),
        )
    }
}
