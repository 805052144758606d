//! Measured predicate sizes for the join planner: how many rows each predicate holds in the
//! closure of typical scenes, and how many distinct values each column has. `drkl statistics`
//! measures them over scenes and writes a [`Statistics`] file; a project names it
//! (`statistics = "…"` in `drkl.toml`) and the compiler turns it into the rule base's
//! [`RuleBase::row_estimates`], from which the analysis orders each rule's atoms by cost.
//!
//! Statistics change plans, never closures: a stale file only costs speed. The file is keyed
//! by predicate name, so it survives edits that renumber predicates.

use crate::closure::{Closure, Row};
use crate::ir::{PredKind, RowEstimate, RuleBase};
use rustc_hash::FxHashSet;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The version of the statistics file this code reads and writes.
pub const STATISTICS_FORMAT: u32 = 1;

/// A statistics file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Statistics {
    pub format: u32,
    /// What was measured, and the command that did it.
    pub about: String,
    /// How many scenes the means are over.
    pub scenes: usize,
    /// Every predicate of the rule base, by name (a predicate no scene had is listed with 0).
    pub predicates: BTreeMap<String, PredicateSize>,
}

/// A predicate's mean size per scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PredicateSize {
    pub rows: f64,
    /// Distinct values of each column: one for a class, two for a property.
    pub distinct: Vec<f64>,
}

/// Sums over scenes, for [`Statistics`].
#[derive(Debug, Clone, Default)]
pub struct Measurement {
    scenes: usize,
    /// Per predicate: rows, distinct values of column 0 and of column 1, summed over scenes.
    sums: Vec<[f64; 3]>,
}

impl Measurement {
    /// Adds one scene's closure.
    pub fn add(&mut self, rb: &RuleBase, closure: &Closure) {
        self.sums.resize(rb.predicates.len(), [0.0; 3]);
        self.scenes += 1;
        let mut seen: [FxHashSet<u64>; 2] = Default::default();
        for (p, sum) in self.sums.iter_mut().enumerate() {
            let rows: Vec<Row> = closure
                .facts_of(crate::PredId(p as u32))
                .map(|f| closure.row(f))
                .collect();
            seen[0].clear();
            seen[1].clear();
            for r in &rows {
                seen[0].insert(r[0]);
                seen[1].insert(r[1]);
            }
            sum[0] += rows.len() as f64;
            sum[1] += seen[0].len() as f64;
            if rb.predicates[p].kind != PredKind::Class {
                sum[2] += seen[1].len() as f64;
            }
        }
    }

    /// The means, rounded to hundredths (so that the file stays readable and diffs stay small).
    pub fn finish(&self, rb: &RuleBase, about: String) -> Statistics {
        let n = self.scenes.max(1) as f64;
        let mean = |x: f64| (x / n * 100.0).round() / 100.0;
        let predicates = rb
            .predicates
            .iter()
            .enumerate()
            .map(|(p, pred)| {
                let s = self.sums.get(p).copied().unwrap_or_default();
                let distinct = if pred.kind == PredKind::Class {
                    vec![mean(s[1])]
                } else {
                    vec![mean(s[1]), mean(s[2])]
                };
                (
                    pred.name.clone(),
                    PredicateSize {
                        rows: mean(s[0]),
                        distinct,
                    },
                )
            })
            .collect();
        Statistics {
            format: STATISTICS_FORMAT,
            about,
            scenes: self.scenes,
            predicates,
        }
    }
}

/// What [`Statistics::estimates`] could not use.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Unmatched {
    /// Names the rule base does not declare (renamed or removed since the measurement).
    pub unknown: Vec<String>,
    /// Names whose column count does not fit the predicate's kind.
    pub misshapen: Vec<String>,
    /// Predicates of the rule base the file does not list (added since the measurement).
    pub missing: Vec<String>,
}

impl Statistics {
    /// The file's text: JSON with one predicate per line, so that a re-measurement diffs
    /// line by line.
    pub fn to_json(&self) -> String {
        let mut out = String::from("{\n");
        out.push_str(&format!("  \"format\": {},\n", self.format));
        out.push_str(&format!("  \"about\": {},\n", json(&self.about)));
        out.push_str(&format!("  \"scenes\": {},\n", self.scenes));
        out.push_str("  \"predicates\": {");
        for (i, (name, size)) in self.predicates.iter().enumerate() {
            out.push_str(if i == 0 { "\n" } else { ",\n" });
            out.push_str(&format!("    {}: {}", json(name), json(size)));
        }
        out.push_str("\n  }\n}\n");
        out
    }

    /// The rule base's row estimates (`RuleBase::row_estimates`), and what did not match.
    pub fn estimates(&self, rb: &RuleBase) -> (Vec<Option<RowEstimate>>, Unmatched) {
        let mut out = vec![None; rb.predicates.len()];
        let mut unmatched = Unmatched::default();
        let index = rb.predicate_index();
        for (name, size) in &self.predicates {
            let Some(id) = index.get(name) else {
                unmatched.unknown.push(name.clone());
                continue;
            };
            let columns = if rb.pred(id).kind == PredKind::Class {
                1
            } else {
                2
            };
            let finite = size.rows.is_finite() && size.distinct.iter().all(|d| d.is_finite());
            if size.distinct.len() != columns || !finite {
                unmatched.misshapen.push(name.clone());
                continue;
            }
            out[id.0 as usize] = Some(RowEstimate {
                rows: size.rows,
                distinct: [
                    size.distinct[0],
                    size.distinct.get(1).copied().unwrap_or(0.0),
                ],
            });
        }
        for (p, e) in out.iter().enumerate() {
            if e.is_none() && !self.predicates.contains_key(&rb.predicates[p].name) {
                unmatched.missing.push(rb.predicates[p].name.clone());
            }
        }
        (out, unmatched)
    }
}

/// One value as compact JSON.
fn json<T: Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).expect("plain data serializes")
}
