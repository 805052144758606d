//! Support code for the generated reasoner: append-only relations with the column indexes a
//! predicate's join plans need (chosen by const parameters, so unused ones cost nothing), and
//! the provenance recorder. Hand-written; the generated code calls it.

use drkl_ir::closure::{Derivation, FactRef, ProvenanceLevel, Relation, Row, NO_RULE};
use drkl_ir::{PredId, RuleId};
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::hash_map::Entry;

/// A predicate's facts. `I0`/`I1`: whether the index on column 0/1 is kept.
#[derive(Debug, Default)]
pub struct Rel<const I0: bool, const I1: bool> {
    pub rows: Vec<Row>,
    index: FxHashMap<Row, u32>,
    idx: [FxHashMap<u64, Vec<u32>>; 2],
    first_rule: Vec<u32>,
    asserted: u32,
}

impl<const I0: bool, const I1: bool> Rel<I0, I1> {
    /// Adds a row; its index when it is new.
    #[inline]
    pub fn insert(&mut self, row: Row) -> Option<u32> {
        let id = self.rows.len() as u32;
        match self.index.entry(row) {
            Entry::Occupied(_) => None,
            Entry::Vacant(v) => {
                v.insert(id);
                self.rows.push(row);
                if I0 {
                    self.idx[0].entry(row[0]).or_default().push(id);
                }
                if I1 {
                    self.idx[1].entry(row[1]).or_default().push(id);
                }
                Some(id)
            }
        }
    }

    #[inline]
    pub fn len(&self) -> u32 {
        self.rows.len() as u32
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Rows whose column `col` holds `key`, ascending.
    #[inline]
    pub fn bucket(&self, col: usize, key: u64) -> &[u32] {
        self.idx[col].get(&key).map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// Those of [`Rel::bucket`] in `lo..hi`.
    #[inline]
    pub fn bucket_range(&self, col: usize, key: u64, lo: u32, hi: u32) -> &[u32] {
        let b = self.bucket(col, key);
        let from = if lo == 0 {
            0
        } else {
            b.partition_point(|&r| r < lo)
        };
        let to = b.partition_point(|&r| r < hi);
        &b[from..to.max(from)]
    }

    /// How many rows were asserted before the strata ran ([`Rel::start`]).
    #[inline]
    pub fn asserted(&self) -> u32 {
        self.asserted
    }

    #[inline]
    pub fn find(&self, row: Row) -> Option<u32> {
        self.index.get(&row).copied()
    }

    #[inline]
    pub fn find_in(&self, row: Row, lo: u32, hi: u32) -> Option<u32> {
        self.find(row).filter(|&r| r >= lo && r < hi)
    }

    /// Marks the rows so far as asserted, before the first stratum runs.
    pub fn start(&mut self, level: ProvenanceLevel) {
        self.asserted = self.len();
        if level >= ProvenanceLevel::RulesPerFact {
            self.first_rule = vec![NO_RULE; self.rows.len()];
        }
    }

    pub fn finish(self) -> Relation {
        Relation {
            rows: self.rows,
            index: self.index,
            asserted: self.asserted,
            first_rule: self.first_rule,
        }
    }
}

/// What the strata record besides the facts.
#[derive(Debug)]
pub struct Prov {
    level: ProvenanceLevel,
    extra: FxHashSet<(FactRef, RuleId)>,
    derivations: Vec<Derivation>,
}

impl Prov {
    pub fn new(level: ProvenanceLevel) -> Self {
        Prov {
            level,
            extra: FxHashSet::default(),
            derivations: Vec::new(),
        }
    }

    /// Whether the rules behind each fact are kept (any level but `Off`).
    #[inline]
    pub fn keeps_rules(&self) -> bool {
        self.level >= ProvenanceLevel::RulesPerFact
    }

    #[inline]
    pub fn full(&self) -> bool {
        self.level == ProvenanceLevel::Full
    }

    /// The extra (fact, rule) pairs, sorted, and the derivations.
    pub fn finish(self) -> (Vec<(FactRef, RuleId)>, Vec<Derivation>) {
        let mut extra: Vec<_> = self.extra.into_iter().collect();
        extra.sort();
        (extra, self.derivations)
    }
}

/// Records that `rule` derives `row` of predicate `pred`; `details` gives the premises and
/// bindings, asked for only at [`ProvenanceLevel::Full`].
#[inline]
pub fn derive<const I0: bool, const I1: bool, F>(
    rel: &mut Rel<I0, I1>,
    pred: u32,
    row: Row,
    rule: u32,
    prov: &mut Prov,
    details: F,
) where
    F: FnOnce() -> (Vec<FactRef>, Vec<u64>),
{
    let row_id = match rel.insert(row) {
        Some(id) => {
            if prov.level >= ProvenanceLevel::RulesPerFact {
                rel.first_rule.push(rule);
            }
            id
        }
        None => {
            if prov.level == ProvenanceLevel::Off {
                return;
            }
            let id = rel.index[&row];
            let first = &mut rel.first_rule[id as usize];
            if *first == NO_RULE {
                *first = rule;
            } else if *first != rule {
                prov.extra.insert((
                    FactRef {
                        pred: PredId(pred),
                        row: id,
                    },
                    RuleId(rule),
                ));
            }
            id
        }
    };
    if prov.level == ProvenanceLevel::Full {
        let (premises, bindings) = details();
        prov.derivations.push(Derivation {
            head: FactRef {
                pred: PredId(pred),
                row: row_id,
            },
            rule: RuleId(rule),
            premises,
            bindings,
        });
    }
}

/// Per predicate, the delta of the current round of a recursive stratum: `start..end`
/// (`Full` reads `0..end`, `Old` reads `0..start`).
#[derive(Debug)]
pub struct Bounds {
    pub start: Vec<u32>,
    pub end: Vec<u32>,
}

impl Bounds {
    pub fn new(preds: usize) -> Self {
        Bounds {
            start: vec![0; preds],
            end: vec![0; preds],
        }
    }
}
