//! Support code for the generated reasoner: append-only relations with the column indexes a
//! predicate's join plans need (chosen by const parameters, so unused ones cost nothing), and
//! the provenance recorder. Hand-written; the generated code calls it.

use drkl_ir::closure::{DerivationLog, FactRef, ProvenanceLevel, Relation, Row, NO_RULE};
use drkl_ir::{PredId, RuleId};
use rustc_hash::{FxHashMap, FxHashSet};
use std::collections::hash_map::Entry;

/// Marks the end of an index chain.
const END: u32 = u32::MAX;

/// A predicate's facts. `I0`/`I1`: whether the index on column 0/1 is kept.
///
/// An index is a chain through the rows rather than a `Vec` per key: most keys of scene facts
/// hold one or a few rows (a state's speed, an entity's states), so a bucket allocation per
/// key would cost more than the facts themselves. `heads[c]` maps a key to the first and last
/// row holding it; `next[c][row]` is the following row with the same key, in ascending order.
#[derive(Debug, Default)]
pub struct Rel<const I0: bool, const I1: bool> {
    pub rows: Vec<Row>,
    index: FxHashMap<Row, u32>,
    heads: [FxHashMap<u64, (u32, u32)>; 2],
    next: [Vec<u32>; 2],
    first_rule: Vec<u32>,
    asserted: u32,
}

/// The rows of one index key in `lo..hi`, ascending.
pub struct Bucket<'a> {
    next: &'a [u32],
    at: u32,
    hi: u32,
}

impl Iterator for Bucket<'_> {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        let r = self.at;
        if r >= self.hi {
            return None;
        }
        self.at = self.next[r as usize];
        Some(r)
    }
}

impl<const I0: bool, const I1: bool> Rel<I0, I1> {
    /// An empty relation with room for `rows` rows (and their index entries).
    pub fn with_capacity(rows: usize) -> Self {
        if rows == 0 {
            return Self::default();
        }
        let map = |keep: bool| {
            if keep {
                FxHashMap::with_capacity_and_hasher(rows, Default::default())
            } else {
                FxHashMap::default()
            }
        };
        let chain = |keep: bool| {
            if keep {
                Vec::with_capacity(rows)
            } else {
                Vec::new()
            }
        };
        Rel {
            rows: Vec::with_capacity(rows),
            index: FxHashMap::with_capacity_and_hasher(rows, Default::default()),
            heads: [map(I0), map(I1)],
            next: [chain(I0), chain(I1)],
            first_rule: Vec::new(),
            asserted: 0,
        }
    }

    /// Adds a row: `Ok(id)` when it is new, `Err(id)` of the existing row otherwise.
    #[inline]
    pub fn add(&mut self, row: Row) -> Result<u32, u32> {
        let id = self.rows.len() as u32;
        match self.index.entry(row) {
            Entry::Occupied(o) => Err(*o.get()),
            Entry::Vacant(v) => {
                v.insert(id);
                self.rows.push(row);
                if I0 {
                    self.link(0, row[0], id);
                }
                if I1 {
                    self.link(1, row[1], id);
                }
                Ok(id)
            }
        }
    }

    /// Adds a row; its index when it is new.
    #[inline]
    pub fn insert(&mut self, row: Row) -> Option<u32> {
        self.add(row).ok()
    }

    #[inline]
    fn link(&mut self, col: usize, key: u64, id: u32) {
        self.next[col].push(END);
        match self.heads[col].entry(key) {
            Entry::Occupied(mut o) => {
                let (_, last) = o.get_mut();
                self.next[col][*last as usize] = id;
                *last = id;
            }
            Entry::Vacant(v) => {
                v.insert((id, id));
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
    pub fn bucket(&self, col: usize, key: u64) -> Bucket<'_> {
        self.bucket_range(col, key, 0, END)
    }

    /// Those of [`Rel::bucket`] in `lo..hi`.
    #[inline]
    pub fn bucket_range(&self, col: usize, key: u64, lo: u32, hi: u32) -> Bucket<'_> {
        let next = &self.next[col][..];
        let mut at = self.heads[col].get(&key).map_or(END, |&(first, _)| first);
        while at < lo {
            at = next[at as usize];
        }
        Bucket { next, at, hi }
    }

    #[inline]
    pub fn find(&self, row: Row) -> Option<u32> {
        self.index.get(&row).copied()
    }

    #[inline]
    pub fn find_in(&self, row: Row, lo: u32, hi: u32) -> Option<u32> {
        self.find(row).filter(|&r| r >= lo && r < hi)
    }

    /// How many rows were asserted before the strata ran ([`Rel::start`]).
    #[inline]
    pub fn asserted(&self) -> u32 {
        self.asserted
    }

    /// Marks the rows so far as asserted, before the first stratum runs.
    pub fn start(&mut self, level: ProvenanceLevel) {
        self.asserted = self.len();
        if level >= ProvenanceLevel::RulesPerFact {
            self.first_rule = Vec::with_capacity(self.rows.capacity());
            self.first_rule.resize(self.rows.len(), NO_RULE);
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
    /// The (fact, rule) pairs beyond each fact's first rule: the set dedups, the list keeps
    /// them in the (deterministic) order found, so nothing needs sorting at the end.
    extra: FxHashSet<(FactRef, RuleId)>,
    extra_list: Vec<(FactRef, RuleId)>,
    derivations: DerivationLog,
}

impl Prov {
    pub fn new(level: ProvenanceLevel) -> Self {
        Self::with_capacity(level, 0, 0)
    }

    /// With room for `extra` (fact, rule) pairs beyond the first rules and, at `Full`,
    /// `derivations` derivations.
    pub fn with_capacity(level: ProvenanceLevel, extra: usize, derivations: usize) -> Self {
        let extra = if level >= ProvenanceLevel::RulesPerFact {
            extra
        } else {
            0
        };
        let derivations = if level == ProvenanceLevel::Full {
            DerivationLog::with_capacity(derivations, 4)
        } else {
            DerivationLog::default()
        };
        Prov {
            level,
            extra: FxHashSet::with_capacity_and_hasher(extra, Default::default()),
            extra_list: Vec::with_capacity(extra),
            derivations,
        }
    }

    /// How many derivations were recorded.
    pub fn derivation_count(&self) -> usize {
        self.derivations.len()
    }

    /// How many extra (fact, rule) pairs were recorded.
    pub fn extra_len(&self) -> usize {
        self.extra_list.len()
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

    /// The extra (fact, rule) pairs, in the order found, and the derivations.
    pub fn finish(self) -> (Vec<(FactRef, RuleId)>, DerivationLog) {
        (self.extra_list, self.derivations)
    }
}

/// Records that `rule` derives `row` of predicate `pred`; `details` gives the premises and
/// bindings, asked for only at [`ProvenanceLevel::Full`].
#[inline]
pub fn derive<const I0: bool, const I1: bool, F, P, B>(
    rel: &mut Rel<I0, I1>,
    pred: u32,
    row: Row,
    rule: u32,
    prov: &mut Prov,
    details: F,
) where
    F: FnOnce() -> (P, B),
    P: AsRef<[FactRef]>,
    B: AsRef<[u64]>,
{
    let row_id = match rel.add(row) {
        Ok(id) => {
            if prov.level >= ProvenanceLevel::RulesPerFact {
                rel.first_rule.push(rule);
            }
            id
        }
        Err(id) => {
            if prov.level == ProvenanceLevel::Off {
                return;
            }
            let first = &mut rel.first_rule[id as usize];
            if *first == NO_RULE {
                *first = rule;
            } else if *first != rule {
                let pair = (
                    FactRef {
                        pred: PredId(pred),
                        row: id,
                    },
                    RuleId(rule),
                );
                if prov.extra.insert(pair) {
                    prov.extra_list.push(pair);
                }
            }
            id
        }
    };
    if prov.level == ProvenanceLevel::Full {
        let (premises, bindings) = details();
        let head = FactRef {
            pred: PredId(pred),
            row: row_id,
        };
        prov.derivations
            .push(head, RuleId(rule), premises.as_ref(), bindings.as_ref());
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
