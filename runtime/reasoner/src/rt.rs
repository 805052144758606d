//! Support code for the generated reasoner: append-only relations with the column indexes a
//! predicate's join plans need (chosen by const parameters, so unused ones cost nothing), and
//! the provenance recorder. Hand-written; the generated code calls it.

use drkl_ir::closure::{
    chain_append, dense_get, dense_insert, ClosureStorage, DerivationLog, ExtraPair, FactRef,
    ProvenanceLevel, Relation, Row, RowIndex, RowTable, SymbolChains, FROM_HEAD, NO_ROW, NO_RULE,
};
use drkl_ir::{PredId, RuleId};
use rustc_hash::FxHashMap;

/// `Rel`'s `KIND`: a class (one column, an individual).
pub const CLASS: u8 = 0;
/// `Rel`'s `KIND`: an object property (two individuals).
pub const OBJECT: u8 = 1;
/// `Rel`'s `KIND`: a data property (an individual and a number).
pub const DATA: u8 = 2;
/// `Rel`'s `KIND`: a functional data property — one number per individual in a consistent
/// closure, so its rows are found by walking the subject's chain in the column-0 index (kept
/// whatever `I0` says) instead of hashing them. Most asserted scene facts are of this kind.
pub const FUNCTIONAL: u8 = 3;
/// `Rel`'s `KIND`: a functional object property — one object per subject (a state's frame,
/// an event's subject), found through the subject's chain like [`FUNCTIONAL`]. Joins look
/// these up with both columns bound (`at_frame(s, f)` for a state of frame `f`), where a
/// walk of one row beats hashing the pair.
pub const FUNCTIONAL_OBJECT: u8 = 4;

/// A predicate's facts. `I0`/`I1`: whether the index on column 0/1 is kept; `KIND`: what the
/// columns hold ([`CLASS`], [`OBJECT`], [`DATA`], [`FUNCTIONAL`], [`FUNCTIONAL_OBJECT`]).
///
/// Individuals are dense symbols, so whatever is keyed by one is an array lookup rather than
/// a hash: a class's rows by individual ([`RowIndex::Dense`]; typing rules derive the same
/// class facts many times over), and every index on an individual column. Only whole rows of
/// properties, and a data property's numbers, are hashed.
///
/// An index is a chain through the rows rather than a `Vec` per key: most keys of scene facts
/// hold one or a few rows (a state's speed, an entity's states), so a bucket allocation per
/// key would cost more than the facts themselves. `chains[c]` indexes a column of individuals
/// ([`SymbolChains`]); a data property's column 1 keeps its heads in `number_heads` (hashed)
/// and the links in `number_next`.
///
/// Every row id an index holds (a chain's head or link) is a row of the relation, and each
/// index's links are one per row: a row is pushed before it is linked, and the rows and the
/// indexes are only ever emptied together ([`Rel::refill`], [`Rel::finish`]). The rows are
/// private so that nothing else changes them; walking a chain ([`Bucket`]) therefore reads
/// links and rows without checking bounds, a fifth of a join's instructions.
#[derive(Debug, Default)]
pub struct Rel<const I0: bool, const I1: bool, const KIND: u8> {
    rows: Vec<Row>,
    index: RowTable,
    /// A class's rows by individual ([`RowIndex::Dense`]).
    class_rows: Vec<u32>,
    chains: [SymbolChains; 2],
    number_heads: FxHashMap<u64, (u32, u32)>,
    number_next: Vec<u32>,
    first_rule: Vec<u32>,
    first_derivation: Vec<u32>,
    asserted: u32,
}

/// The rows of one index key in `lo..hi`, ascending, with their ids.
pub struct Bucket<'a> {
    rows: &'a [Row],
    next: &'a [u32],
    at: u32,
    hi: u32,
}

impl Iterator for Bucket<'_> {
    type Item = (u32, Row);

    #[inline]
    fn next(&mut self) -> Option<(u32, Row)> {
        let r = self.at;
        if r >= self.hi {
            return None;
        }
        // `r` is not `NO_ROW` (`hi` is at most that), so it came from the chain: a row id.
        debug_assert!((r as usize) < self.rows.len() && (r as usize) < self.next.len());
        // SAFETY: a chain holds only ids of its relation's rows, and its links are one per
        // row (`Rel`'s invariant; `rows` and `next` are that relation's).
        unsafe {
            self.at = *self.next.get_unchecked(r as usize);
            Some((r, *self.rows.get_unchecked(r as usize)))
        }
    }
}

/// The rows `lo..hi` of a relation with their ids ([`Rel::scan`]).
pub struct Scan<'a> {
    rows: std::slice::Iter<'a, Row>,
    at: u32,
}

impl Iterator for Scan<'_> {
    type Item = (u32, Row);

    #[inline]
    fn next(&mut self) -> Option<(u32, Row)> {
        let row = *self.rows.next()?;
        let r = self.at;
        self.at += 1;
        Some((r, row))
    }
}

impl<const I0: bool, const I1: bool, const KIND: u8> Rel<I0, I1, KIND> {
    /// Whether column `col`'s index is keyed by numbers (hashed) rather than by symbols.
    const fn numbers(col: usize) -> bool {
        col == 1 && (KIND == DATA || KIND == FUNCTIONAL)
    }

    /// Whether rows are found through the subject's chain rather than hashed.
    const fn by_subject() -> bool {
        KIND == FUNCTIONAL || KIND == FUNCTIONAL_OBJECT
    }

    /// Whether column `col`'s index is kept.
    const fn indexed(col: usize) -> bool {
        if col == 0 {
            I0 || Self::by_subject()
        } else {
            I1
        }
    }

    /// An empty relation with room for `rows` rows (and their index entries) and, when it
    /// will hold any, for individuals up to symbol `symbols` in its arrays.
    pub fn with_capacity(rows: usize, symbols: usize) -> Self {
        let symbols = if rows == 0 { 0 } else { symbols };
        let numbers = I1 && Self::numbers(1);
        Rel {
            rows: Vec::with_capacity(rows),
            index: if KIND == CLASS || Self::by_subject() {
                RowTable::default()
            } else {
                RowTable::with_capacity(rows)
            },
            class_rows: if KIND == CLASS {
                vec![0; symbols]
            } else {
                Vec::new()
            },
            chains: [
                Self::fresh_chains(0, rows, symbols),
                Self::fresh_chains(1, rows, symbols),
            ],
            number_heads: if numbers {
                FxHashMap::with_capacity_and_hasher(rows, Default::default())
            } else {
                FxHashMap::default()
            },
            number_next: if numbers {
                Vec::with_capacity(rows)
            } else {
                Vec::new()
            },
            first_rule: Vec::new(),
            first_derivation: Vec::new(),
            asserted: 0,
        }
    }

    /// Sizes an empty relation (new, or emptied by [`Rel::finish`]) as
    /// [`Rel::with_capacity`] would, in place: the buffers the closure kept come back in
    /// `spare` (`Reasoner::recycle`), the indexes it did not keep are still here, emptied, and
    /// both are reused, so a steady run allocates nothing. A relation that no run so far has
    /// given a row (`rows` is the most any run ended with) is left as it is: half a rule
    /// base's relations are empty in a scene. Buffers another kind of relation kept are left
    /// for a fresh allocation.
    pub fn refill(&mut self, spare: Option<Relation>, rows: usize, symbols: usize) {
        debug_assert!(self.rows.is_empty(), "refilled while holding rows");
        if rows == 0 {
            return;
        }
        let (kept_rows, index, first_rule, first_derivation) = match spare {
            Some(Relation {
                rows,
                index,
                first_rule,
                first_derivation,
                ..
            }) => (rows, Some(index), first_rule, first_derivation),
            None => (Vec::new(), None, Vec::new(), Vec::new()),
        };
        match index {
            Some(RowIndex::Dense(class_rows)) if KIND == CLASS => self.class_rows = class_rows,
            Some(RowIndex::BySubject(chains)) if Self::by_subject() => self.chains[0] = chains,
            Some(RowIndex::Hash(table)) if KIND != CLASS && !Self::by_subject() => {
                self.index = table
            }
            _ => {}
        }
        if KIND == CLASS {
            self.class_rows.clear();
            self.class_rows.resize(symbols, 0);
        } else if !Self::by_subject() {
            self.index.clear_with_room(rows);
        }
        for col in 0..2 {
            if Self::indexed(col) && !Self::numbers(col) {
                self.chains[col].clear_with_room(rows, symbols);
            }
        }
        if I1 && Self::numbers(1) {
            self.number_heads.clear();
            self.number_heads.reserve(rows);
            self.number_next.clear();
            self.number_next.reserve(rows);
        }
        self.rows = kept_rows;
        self.rows.clear();
        self.rows.reserve(rows);
        self.first_rule = first_rule;
        self.first_rule.clear();
        self.first_derivation = first_derivation;
        self.first_derivation.clear();
        self.asserted = 0;
    }

    /// Column `col`'s chains, when that column is indexed by symbol: room for `rows` rows and
    /// for symbols below `symbols`.
    fn fresh_chains(col: usize, rows: usize, symbols: usize) -> SymbolChains {
        if Self::indexed(col) && !Self::numbers(col) {
            SymbolChains::with_capacity(rows, symbols)
        } else {
            SymbolChains::default()
        }
    }

    /// Adds a row: `Ok(id)` when it is new, `Err(id)` of the existing row otherwise.
    #[inline]
    pub fn add(&mut self, row: Row) -> Result<u32, u32> {
        self.add_inline(row)
    }

    /// The insert itself, always inlined: into [`Rel::add`] (which the derivation sites
    /// inline in turn) and into [`Rel::insert`].
    #[inline(always)]
    fn add_inline(&mut self, row: Row) -> Result<u32, u32> {
        let id = self.rows.len() as u32;
        if id == NO_ROW {
            // Ids are u32 with `NO_ROW` for none: 2^32 - 1 rows (64 GiB of them) at most.
            too_many_rows();
        }
        if KIND == CLASS {
            dense_insert(&mut self.class_rows, row, id)?;
        } else if Self::by_subject() {
            if let Some(found) = self.find_by_subject(row) {
                return Err(found);
            }
        } else {
            self.index.insert(&self.rows, row, id)?;
        }
        self.rows.push(row);
        if Self::indexed(0) {
            self.link(0, row[0], id);
        }
        if I1 {
            self.link(1, row[1], id);
        }
        Ok(id)
    }

    /// Adds a row; its index when it is new. Out of line: the asserted facts'
    /// `Engine::insert_row` matches on the predicate and calls this, one function per kind of
    /// relation (a dozen). With the insert inlined into each of its 253 arms, the match was one
    /// large function that saved every register on every call (~1.5 % of a scene's path).
    #[inline(never)]
    pub fn insert(&mut self, row: Row) -> Option<u32> {
        self.add_inline(row).ok()
    }

    #[inline]
    fn link(&mut self, col: usize, key: u64, id: u32) {
        if Self::numbers(col) {
            let head = self.number_heads.entry(key).or_insert((NO_ROW, NO_ROW));
            chain_append(head, &mut self.number_next, id);
        } else {
            self.chains[col].link(key, id);
        }
    }

    #[inline]
    pub fn len(&self) -> u32 {
        self.rows.len() as u32
    }

    /// The rows, by id.
    #[inline]
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Row `r`.
    #[inline]
    pub fn row(&self, r: u32) -> Row {
        self.rows[r as usize]
    }

    /// Rows `lo..hi` with their ids.
    #[inline]
    pub fn scan(&self, lo: u32, hi: u32) -> Scan<'_> {
        Scan {
            rows: self.rows[lo as usize..hi as usize].iter(),
            at: lo,
        }
    }

    #[inline]
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Rows whose column `col` holds `key`, ascending.
    #[inline]
    pub fn bucket(&self, col: usize, key: u64) -> Bucket<'_> {
        self.bucket_range(col, key, 0, NO_ROW)
    }

    /// Those of [`Rel::bucket`] in `lo..hi`.
    #[inline]
    pub fn bucket_range(&self, col: usize, key: u64, lo: u32, hi: u32) -> Bucket<'_> {
        let (next, mut at) = if Self::numbers(col) {
            let first = self.number_heads.get(&key).map_or(NO_ROW, |h| h.0);
            (&self.number_next[..], first)
        } else {
            (self.chains[col].next(), self.chains[col].first(key))
        };
        while at < lo {
            at = next[at as usize];
        }
        Bucket {
            rows: &self.rows,
            next,
            at,
            hi,
        }
    }

    #[inline]
    pub fn find(&self, row: Row) -> Option<u32> {
        if Self::by_subject() {
            self.find_by_subject(row)
        } else if KIND == CLASS {
            dense_get(&self.class_rows, &row)
        } else {
            self.index.get(&self.rows, &row)
        }
    }

    /// A row found through its subject's chain ([`FUNCTIONAL`], [`FUNCTIONAL_OBJECT`]).
    #[inline]
    fn find_by_subject(&self, row: Row) -> Option<u32> {
        self.bucket(0, row[0])
            .find(|&(_, found)| found == row)
            .map(|(r, _)| r)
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

    /// Marks the rows so far as asserted, before the first stratum runs, and makes room for
    /// the provenance `level` keeps (a predicate no rule derives starts at `Off`: it has none).
    pub fn start(&mut self, level: ProvenanceLevel) {
        self.asserted = self.len();
        // Empty here (new, or emptied by `finish` and sized by `refill`), perhaps with room already.
        if level >= ProvenanceLevel::RulesPerFact {
            self.first_rule.reserve(self.rows.capacity());
            self.first_rule.resize(self.rows.len(), NO_RULE);
        }
        if level >= ProvenanceLevel::FirstPerRule {
            self.first_derivation.reserve(self.rows.capacity());
            self.first_derivation.resize(self.rows.len(), NO_ROW);
        }
    }

    /// The relation as the closure keeps it, taken out of this one (which is left empty: the
    /// reasoner computes its closure in place, see `Engine::run_boxed`).
    pub fn finish(&mut self) -> Relation {
        use std::mem::take;
        let relation = Relation {
            rows: take(&mut self.rows),
            index: if KIND == CLASS {
                RowIndex::Dense(take(&mut self.class_rows))
            } else if Self::by_subject() {
                RowIndex::BySubject(take(&mut self.chains[0]))
            } else {
                RowIndex::Hash(take(&mut self.index))
            },
            asserted: self.asserted,
            first_rule: take(&mut self.first_rule),
            first_derivation: take(&mut self.first_derivation),
        };
        // The indexes the closure does not keep are emptied with the rows (`Bucket` relies on
        // it); their buffers stay for `refill`.
        for chains in &mut self.chains {
            chains.clear_with_room(0, 0);
        }
        self.number_heads.clear();
        self.number_next.clear();
        self.asserted = 0;
        relation
    }
}

/// The pairs of rows of two complete relations `A` and `B` that share an individual `x` in
/// their column 0, by their column 1: for a join that walks `B`'s rows with column 1 bound
/// and then tests `A(x, y)` with `y` bound, such as the states of a frame (`at_frame(s, f)`)
/// that are in a lane (`in_lane(s, l)`). The walk visits every state of the frame to keep a
/// few; the pairs of key (`l`, `f`) are those few.
///
/// The generated code builds it on first use in a closure, from relations of lower strata
/// (which no longer change), and clears it when the next closure starts. A key's pairs are
/// in ascending row of `B`, so a join over them meets its matches in the order of the walk
/// it replaces: the same derivations, recorded in the same order.
#[derive(Debug, Default)]
pub struct PairIndex {
    built: bool,
    heads: FxHashMap<[u64; 2], (u32, u32)>,
    /// (row of `A`, row of `B`).
    pairs: Vec<(u32, u32)>,
    next: Vec<u32>,
}

/// The pairs of one [`PairIndex`] key, in ascending row of `B`.
pub struct Pairs<'a> {
    index: &'a PairIndex,
    at: u32,
}

impl Iterator for Pairs<'_> {
    type Item = (u32, u32);

    #[inline]
    fn next(&mut self) -> Option<(u32, u32)> {
        let i = self.at as usize;
        let pair = *self.index.pairs.get(i)?;
        self.at = self.index.next[i];
        Some(pair)
    }
}

impl PairIndex {
    /// Builds the index of `a` (which must index column 0) and `b` unless it is built
    /// already in this closure.
    #[inline]
    pub fn ensure<
        const A0: bool,
        const A1: bool,
        const AK: u8,
        const B0: bool,
        const B1: bool,
        const BK: u8,
    >(
        &mut self,
        a: &Rel<A0, A1, AK>,
        b: &Rel<B0, B1, BK>,
    ) {
        if !self.built {
            debug_assert!(Rel::<A0, A1, AK>::indexed(0), "the generated code checks");
            self.build(b.rows(), |x| a.bucket(0, x));
        }
    }

    /// The index of `b_rows` with the rows of `A` that `a_rows_of(x)` walks.
    #[inline(never)]
    fn build<'a>(&mut self, b_rows: &[Row], a_rows_of: impl Fn(u64) -> Bucket<'a>) {
        self.built = true;
        for (rb, &[x, z]) in b_rows.iter().enumerate() {
            for (ra, [_, y]) in a_rows_of(x) {
                let id = self.pairs.len() as u32;
                self.pairs.push((ra, rb as u32));
                let head = self.heads.entry([y, z]).or_insert((NO_ROW, NO_ROW));
                chain_append(head, &mut self.next, id);
            }
        }
    }

    /// The pairs whose row of `A` holds `y` and whose row of `B` holds `z`.
    #[inline]
    pub fn pairs(&self, y: u64, z: u64) -> Pairs<'_> {
        let at = self.heads.get(&[y, z]).map_or(NO_ROW, |h| h.0);
        Pairs { index: self, at }
    }

    /// Empty, for the next closure, keeping the room it has.
    pub fn clear(&mut self) {
        self.built = false;
        self.heads.clear();
        self.pairs.clear();
        self.next.clear();
    }
}

#[cold]
#[inline(never)]
fn too_many_rows() -> ! {
    panic!("a relation holds at most 2^32 - 1 rows");
}

/// A dropped closure's buffers, kept for the next reasoner of a thread (`Reasoner::recycle`).
/// Only room is reused: every buffer is emptied before use.
#[derive(Debug, Default)]
pub struct Spare(ClosureStorage);

impl Spare {
    pub fn from_storage(storage: ClosureStorage) -> Self {
        Spare(storage)
    }

    /// The buffers of relation `i` (none when there is no closure, or it had fewer).
    pub fn relation(&mut self, i: usize) -> Option<Relation> {
        self.0.relations.get_mut(i).map(std::mem::take)
    }

    /// The buffers of the extra (fact, rule) pairs and of the derivation log.
    pub fn provenance(self) -> (Vec<ExtraPair>, DerivationLog) {
        (self.0.extra_rules, self.0.derivations)
    }
}

/// What the strata record besides the facts.
#[derive(Debug)]
pub struct Prov {
    level: ProvenanceLevel,
    /// The (fact, rule) pairs beyond each fact's first rule, in the (deterministic) order
    /// found, so nothing needs sorting at the end; `seen` dedups them.
    extra_list: Vec<ExtraPair>,
    seen: SeenPairs,
    derivations: DerivationLog,
}

impl Prov {
    pub fn new(level: ProvenanceLevel) -> Self {
        Self::with_capacity(level, 0, [0; 3])
    }

    /// With room for `extra` (fact, rule) pairs beyond the first rules and, at `FirstPerRule`
    /// and `Full`, for `derivations` = [derivations, premises, bindings]
    /// ([`Prov::derivation_sizes`]).
    pub fn with_capacity(level: ProvenanceLevel, extra: usize, derivations: [usize; 3]) -> Self {
        Self::reusing(
            level,
            extra,
            derivations,
            Vec::new(),
            DerivationLog::default(),
            SeenPairs::default(),
        )
    }

    /// [`Prov::with_capacity`] in the buffers of a dropped closure (`Reasoner::recycle`) and
    /// the pair marks of the reasoner's last run ([`Prov::finish`]), emptied.
    pub fn reusing(
        level: ProvenanceLevel,
        extra: usize,
        derivations: [usize; 3],
        mut spare_extra: Vec<ExtraPair>,
        mut spare_log: DerivationLog,
        mut seen: SeenPairs,
    ) -> Self {
        seen.clear();
        // Only what the level keeps gets room; the rest is dropped.
        spare_extra.clear();
        if level >= ProvenanceLevel::RulesPerFact {
            spare_extra.reserve(extra);
        } else {
            spare_extra = Vec::new();
        }
        if level >= ProvenanceLevel::FirstPerRule {
            let [n, premises, bindings] = derivations;
            spare_log.clear_with_room(n, premises, bindings);
        } else {
            spare_log = DerivationLog::default();
        }
        Prov {
            level,
            extra_list: spare_extra,
            seen,
            derivations: spare_log,
        }
    }

    /// How many derivations, premises and bindings were recorded.
    pub fn derivation_sizes(&self) -> [usize; 3] {
        [
            self.derivations.len(),
            self.derivations.premise_count(),
            self.derivations.binding_count(),
        ]
    }

    /// How many extra (fact, rule) pairs were recorded.
    pub fn extra_len(&self) -> usize {
        self.extra_list.len()
    }

    /// Whether every derivation is recorded (`Full`); below it the closure computes the lazy
    /// typing rules' pairs itself (`drkl_ir::closure::LazyTypingRule`).
    #[inline]
    pub fn keeps_every_derivation(&self) -> bool {
        self.level == ProvenanceLevel::Full
    }

    /// Whether the rules behind each fact are kept (any level but `Off`).
    #[inline]
    pub fn keeps_rules(&self) -> bool {
        self.level >= ProvenanceLevel::RulesPerFact
    }

    /// The extra (fact, rule) pairs, in the order found, and the derivations; and the pair
    /// marks, for the next run's [`Prov::reusing`].
    pub fn finish(self) -> (Vec<ExtraPair>, DerivationLog, SeenPairs) {
        (self.extra_list, self.derivations, self.seen)
    }
}

/// Which (fact, rule) pairs are recorded: per rule and head predicate, a bit per row. A rule
/// derives the same fact again and again (a class from each of an entity's states), and a bit
/// test is much cheaper than a hash-set insert. `first[rule]` holds the rule's first head
/// predicate seen; further heads of a multi-head rule go to `more`. A reasoner keeps its last
/// run's, cleared, for the next: a scene's marks took some twenty allocations, each grown by
/// doubling.
#[derive(Debug, Default)]
pub struct SeenPairs {
    first: Vec<(u32, Vec<u64>)>,
    more: Vec<(u32, u32, Vec<u64>)>,
}

impl SeenPairs {
    /// Every pair unmarked; the buffers (and each rule's first head predicate) kept.
    ///
    /// Most rules mark nothing in a scene, and filling their empty bit vectors is not free:
    /// `fill` on an empty `Vec<u64>` calls `memset` with length 0 at the vector's dangling
    /// address, and glibc's AVX-512 `memset` takes ~120 ns for that (a masked store to an
    /// unmapped page). Over ~620 rules it was ~75 µs a scene, a tenth of the per-scene path
    /// (BENCHMARKS.md, session 24), so empty vectors are skipped.
    fn clear(&mut self) {
        let marked = self
            .first
            .iter_mut()
            .map(|(_, bits)| bits)
            .chain(self.more.iter_mut().map(|(_, _, bits)| bits));
        for bits in marked.filter(|bits| !bits.is_empty()) {
            bits.fill(0);
        }
    }

    /// Marks the pair; whether it is new.
    #[inline]
    fn insert(&mut self, rule: u32, pred: u32, row: u32) -> bool {
        let word = row as usize / 64;
        let mask = 1u64 << (row % 64);
        if let Some((p, bits)) = self.first.get_mut(rule as usize) {
            if *p == pred && word < bits.len() {
                let new = bits[word] & mask == 0;
                bits[word] |= mask;
                return new;
            }
        }
        self.insert_slow(rule, pred, word, mask)
    }

    #[cold]
    fn insert_slow(&mut self, rule: u32, pred: u32, word: usize, mask: u64) -> bool {
        let r = rule as usize;
        if r >= self.first.len() {
            self.first.resize_with(r + 1, || (u32::MAX, Vec::new()));
        }
        let bits = match &mut self.first[r] {
            (p, bits) if *p == pred => bits,
            (p, bits) if *p == u32::MAX => {
                *p = pred;
                bits
            }
            _ => match self
                .more
                .iter()
                .position(|(r2, p2, _)| *r2 == rule && *p2 == pred)
            {
                Some(at) => &mut self.more[at].2,
                None => {
                    self.more.push((rule, pred, Vec::new()));
                    &mut self.more.last_mut().expect("just pushed").2
                }
            },
        };
        if word >= bits.len() {
            bits.resize((word + 1).max(bits.len() * 2), 0);
        }
        let new = bits[word] & mask == 0;
        bits[word] |= mask;
        new
    }
}

/// The public derivation calls of the generated code. Each fixes the two consts of
/// [`add_and_record`], so that a call site names a function, not a turbofish: the generated
/// code has ~360 of them.
macro_rules! derivation_call {
    ($(#[$doc:meta])* $name:ident, lazy: $lazy:literal, by_head: $by_head:literal) => {
        $(#[$doc])*
        #[inline]
        pub fn $name<const I0: bool, const I1: bool, const KIND: u8, F, P, B>(
            rel: &mut Rel<I0, I1, KIND>,
            pred: u32,
            row: Row,
            rule: u32,
            prov: &mut Prov,
            details: F,
        ) where
            F: FnOnce() -> (P, B),
            P: AsRef<[u32]>,
            B: AsRef<[u64]>,
        {
            add_and_record::<I0, I1, KIND, $lazy, $by_head, F, P, B>(
                rel, pred, row, rule, prov, details,
            );
        }
    };
}

derivation_call! {
    /// Records that `rule` derives `row` of predicate `pred`; `details` gives the premises'
    /// rows (their predicates are the rule's, `PREMISE_PREDS`) and the stored bindings, asked
    /// for only when the derivation is recorded (`Full`; `FirstPerRule` for a new (fact, rule)
    /// pair).
    derive, lazy: false, by_head: false
}

derivation_call! {
    /// [`derive`](fn@derive) for a rule whose derivation the fact fixes
    /// (`drkl_ir::closure::PremiseFromHead`, `PREMISES_FROM_HEAD`): at `FirstPerRule` the first
    /// derivation of a fact is marked [`FROM_HEAD`], not logged, and the closure finds its
    /// premise when asked.
    derive_from_head, lazy: false, by_head: true
}

derivation_call! {
    /// [`derive`](fn@derive) for a lazy typing rule outside the provenance-only stratum
    /// (`drkl_ir::closure::LazyTypingRule`): below `Full` only a derivation that adds a fact
    /// is recorded, and the closure computes the rule's other pairs when they are asked for.
    derive_lazily, lazy: true, by_head: false
}

derivation_call! {
    /// [`derive_lazily`] for a rule whose derivation the fact fixes ([`derive_from_head`]).
    derive_lazily_from_head, lazy: true, by_head: true
}

/// What the four derivation calls do: add the row, then record what the level keeps of the
/// derivation, now that the row is added (`Ok`) or found (`Err`). `LAZY`: a lazy typing
/// rule's, which below `Full` records only a derivation that adds the row. `BY_HEAD`: a
/// [`derive_from_head`] rule's.
#[inline]
fn add_and_record<
    const I0: bool,
    const I1: bool,
    const KIND: u8,
    const LAZY: bool,
    const BY_HEAD: bool,
    F,
    P,
    B,
>(
    rel: &mut Rel<I0, I1, KIND>,
    pred: u32,
    row: Row,
    rule: u32,
    prov: &mut Prov,
    details: F,
) where
    F: FnOnce() -> (P, B),
    P: AsRef<[u32]>,
    B: AsRef<[u64]>,
{
    let added = if !LAZY {
        rel.add(row)
    } else if KIND == CLASS {
        // A class's lookup is an array read: most rows are there already (the ~110 typing
        // rules of `State`), so it asks first.
        if !adds_lazily(rel, row, prov) {
            return;
        }
        rel.add(row)
    } else {
        // A property's row is hashed: added or found with one probe (asking first probed
        // twice).
        let added = rel.add(row);
        if added.is_err() && !prov.keeps_every_derivation() {
            return;
        }
        added
    };
    // Whether (fact, rule) is a new pair (the first derivation by this rule), and whether it
    // is the fact's first pair (its record is the fact's first derivation).
    let (row_id, new_pair, first_pair) = match added {
        Ok(id) => {
            if prov.level >= ProvenanceLevel::RulesPerFact {
                rel.first_rule.push(rule);
            }
            if prov.level >= ProvenanceLevel::FirstPerRule {
                if BY_HEAD && prov.level == ProvenanceLevel::FirstPerRule {
                    rel.first_derivation.push(FROM_HEAD);
                    return;
                }
                rel.first_derivation.push(prov.derivations.len() as u32);
            }
            (id, true, false)
        }
        Err(id) => {
            if prov.level == ProvenanceLevel::Off {
                return;
            }
            let first = &mut rel.first_rule[id as usize];
            if *first == NO_RULE {
                *first = rule;
                if BY_HEAD && prov.level == ProvenanceLevel::FirstPerRule {
                    rel.first_derivation[id as usize] = FROM_HEAD;
                    return;
                }
                (id, true, true)
            } else if *first != rule {
                let new = prov.seen.insert(rule, pred, id);
                if new {
                    let record = if prov.level >= ProvenanceLevel::FirstPerRule {
                        prov.derivations.len() as u32
                    } else {
                        NO_ROW
                    };
                    prov.extra_list.push(ExtraPair {
                        fact: FactRef {
                            pred: PredId(pred),
                            row: id,
                        },
                        rule: RuleId(rule),
                        record,
                    });
                }
                (id, new, false)
            } else {
                (id, false, false)
            }
        }
    };
    if prov.level == ProvenanceLevel::Full
        || (new_pair && prov.level == ProvenanceLevel::FirstPerRule)
    {
        if first_pair {
            // An asserted fact's first derivation.
            rel.first_derivation[row_id as usize] = prov.derivations.len() as u32;
        }
        let (premises, bindings) = details();
        let head = FactRef {
            pred: PredId(pred),
            row: row_id,
        };
        prov.derivations
            .push(head, RuleId(rule), premises.as_ref(), bindings.as_ref());
    }
}

/// A lazy typing rule `B(.. x ..) ⇒ C(x)` of a one-pass stratum ([`derive_lazily`]) over
/// `B`'s rows `lo..hi`, `x` in column `col`: what the generated loop of `derive_lazily` calls
/// does, with the same derivations in the same order. Below `Full` only a row whose
/// individual is not in `C` yet derives anything, and nearly every row's is (the ~110 typing
/// rules of `State` read every state's properties): the search for the next such row reads
/// `C`'s array alone, where the loop around each call reloaded it and the level per row.
/// `from_head`: the rule is a [`derive_from_head`] one (a subclass axiom; not a domain or
/// range axiom, which many rows give one fact).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn type_lazily<
    const I0: bool,
    const I1: bool,
    const KIND: u8,
    const J0: bool,
    const J1: bool,
>(
    body: &Rel<I0, I1, KIND>,
    lo: u32,
    hi: u32,
    col: usize,
    class: &mut Rel<J0, J1, CLASS>,
    pred: u32,
    rule: u32,
    from_head: bool,
    prov: &mut Prov,
) {
    let rows = &body.rows[lo as usize..hi as usize];
    let premise = |r: usize| ([lo + r as u32], [0u64; 0]);
    if prov.keeps_every_derivation() {
        for (r, row) in rows.iter().enumerate() {
            derive(class, pred, [row[col], 0], rule, prov, || premise(r));
        }
        return;
    }
    let mut r = 0;
    loop {
        // The next row whose individual has no row in `C`.
        let typed: &Rel<J0, J1, CLASS> = class;
        while r < rows.len() && typed.find([rows[r][col], 0]).is_some() {
            r += 1;
        }
        if r == rows.len() {
            return;
        }
        let row = [rows[r][col], 0];
        if from_head {
            derive_from_head(class, pred, row, rule, prov, || premise(r));
        } else {
            derive(class, pred, row, rule, prov, || premise(r));
        }
        r += 1;
    }
}

/// Whether every row `lo..hi` of `body` has the individuals of its columns `cols` in `class`:
/// the one pass that stands for the typing scans of a property's domain and range axioms
/// ([`type_lazily`] on each column), which below `Full` derive nothing when it holds.
#[inline]
pub fn all_typed<
    const I0: bool,
    const I1: bool,
    const KIND: u8,
    const J0: bool,
    const J1: bool,
    const K: usize,
>(
    body: &Rel<I0, I1, KIND>,
    lo: u32,
    hi: u32,
    cols: [usize; K],
    class: &Rel<J0, J1, CLASS>,
) -> bool {
    body.rows[lo as usize..hi as usize]
        .iter()
        .all(|row| cols.iter().all(|&c| class.find([row[c], 0]).is_some()))
}

/// Whether [`derive_lazily`] would record a derivation of `row`: at `Full` each one, below
/// it only one that adds the row. (Rows are never removed, so a row present now is present
/// later: a buffered plan can ask before buffering.)
#[inline]
pub fn adds_lazily<const I0: bool, const I1: bool, const KIND: u8>(
    rel: &Rel<I0, I1, KIND>,
    row: Row,
    prov: &Prov,
) -> bool {
    prov.keeps_every_derivation() || rel.find(row).is_none()
}

/// Rows `lo..hi` less the ranges in `skips` (ascending and disjoint, each maybe empty or
/// reaching past `lo..hi`), as the ranges between them, in order: a lazy copy rule's delta
/// without the rows that its skippable sources added last round
/// (`drkl_ir::analysis::skippable_sources`).
#[inline]
pub fn scan_gaps(lo: u32, hi: u32, skips: &[(u32, u32)]) -> Gaps<'_> {
    Gaps {
        at: lo,
        hi,
        skips: skips.iter(),
        done: false,
    }
}

/// The ranges of [`scan_gaps`].
pub struct Gaps<'a> {
    at: u32,
    hi: u32,
    skips: std::slice::Iter<'a, (u32, u32)>,
    done: bool,
}

impl Iterator for Gaps<'_> {
    type Item = (u32, u32);

    #[inline]
    fn next(&mut self) -> Option<(u32, u32)> {
        if self.done {
            return None;
        }
        match self.skips.next() {
            Some(&(from, to)) => {
                let from = from.clamp(self.at, self.hi);
                let gap = (self.at, from);
                self.at = to.clamp(from, self.hi);
                Some(gap)
            }
            None => {
                self.done = true;
                Some((self.at, self.hi))
            }
        }
    }
}

/// Per predicate (of `N`, the rule base's), the delta of the current round of a recursive
/// stratum: `start..end` (`Full` reads `0..end`, `Old` reads `0..start`). Arrays, so that each
/// of a scene's two dozen recursive strata zeroes a few kilobytes of stack rather than
/// allocating and freeing two vectors.
#[derive(Debug)]
pub struct Bounds<const N: usize> {
    pub start: [u32; N],
    pub end: [u32; N],
}

impl<const N: usize> Bounds<N> {
    pub fn new() -> Self {
        Bounds {
            start: [0; N],
            end: [0; N],
        }
    }
}

impl<const N: usize> Default for Bounds<N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::SeenPairs;

    #[test]
    fn cleared_marks_are_new_again_and_keep_their_buffers() {
        let mut seen = SeenPairs::default();
        // Rule 3 marks rows of predicate 7 (its first head) and of predicate 9 (a second
        // head); rule 1 marks nothing and stays an empty vector.
        assert!(seen.insert(3, 7, 130));
        assert!(!seen.insert(3, 7, 130));
        assert!(seen.insert(3, 9, 2));
        assert!(!seen.insert(3, 9, 2));
        assert!(seen.insert(0, 7, 0));
        let capacity = seen.first[3].1.capacity();
        seen.clear();
        assert!(seen.first[1].1.is_empty(), "a rule that marked nothing");
        assert_eq!(seen.first[3].1.capacity(), capacity);
        assert!(seen.first[3].1.iter().all(|&w| w == 0));
        assert!(seen.insert(3, 7, 130), "cleared, so new again");
        assert!(
            seen.insert(3, 9, 2),
            "a second head's marks are cleared too"
        );
        assert!(seen.insert(0, 7, 0));
        assert!(!seen.insert(0, 7, 0));
    }
}
