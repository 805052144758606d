//! The result of reasoning, shared by the reference interpreter and the generated reasoner,
//! so that the runtime can swap one engine for the other.
//!
//! Facts are stored per predicate as rows of two raw 64-bit columns: an individual is its
//! [`Sym`] (index in [`Symbols`]), a number its canonical f64 bits ([`num_raw`]); a class
//! row leaves its second column 0. Rows are append-only, so a [`FactRef`] (predicate, row)
//! stays valid and the asserted facts are the first [`Relation::asserted`] rows.

use crate::bindings::{BindingSource, Bindings};
use crate::ir::*;
use std::collections::{BTreeSet, HashSet};
use std::fmt;
use std::sync::{Arc, OnceLock};

/// An interned individual: index into [`Symbols`].
pub type Sym = u32;

/// A stored fact's columns (raw encoding, see the module docs).
pub type Row = [u64; 2];

/// Marks a row that no rule derived (asserted only) in [`Relation::first_rule`].
pub const NO_RULE: u32 = u32::MAX;

/// How much of each derivation the engine keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ProvenanceLevel {
    /// Only the facts.
    Off,
    /// For every fact, the set of rules that derive it.
    RulesPerFact,
    /// The rules per fact and, for every (fact, rule) pair, the first derivation found (rule,
    /// premises, bindings): what evidence and derivation trees read, without the repeats by
    /// which typing axioms re-derive each fact many times over.
    FirstPerRule,
    /// Every derivation: rule, premise facts and variable bindings.
    Full,
}

impl ProvenanceLevel {
    /// Every level, from the least kept to the most.
    pub const ALL: [ProvenanceLevel; 4] = [
        ProvenanceLevel::Off,
        ProvenanceLevel::RulesPerFact,
        ProvenanceLevel::FirstPerRule,
        ProvenanceLevel::Full,
    ];
}

/// Canonical raw bits of a number: `-0.0` is stored as `0.0`, so equal numbers have equal bits.
/// Engines never store NaN or infinities (inputs are rejected, such results fail their rule).
#[inline]
pub fn num_raw(x: f64) -> u64 {
    if x == 0.0 {
        0
    } else {
        x.to_bits()
    }
}

#[inline]
pub fn raw_num(r: u64) -> f64 {
    f64::from_bits(r)
}

/// The individuals' names, interned.
///
/// A table may rest on a frozen prefix shared between its clones ([`Symbols::freeze`]): a
/// reasoner per scene starts from the rule base's constants, and cloning that template then
/// costs a reference count instead of a copy of every name.
#[derive(Debug, Clone, Default)]
pub struct Symbols {
    frozen: Arc<SymbolTable>,
    own: SymbolTable,
}

/// One table of names: their text end to end (one allocation for all of them, not one per
/// name) and an [`IdSlots`] index of their positions, probed with a hash computed once per
/// lookup for both of a [`Symbols`]' tables. A scene interns a name for nearly every fact it
/// asserts, so this lookup is on the adapter's hot path.
#[derive(Debug, Clone, Default)]
struct SymbolTable {
    text: String,
    /// Where each name ends in `text`; it starts where the one before it ends.
    ends: Vec<u32>,
    index: IdSlots<IdSlot>,
}

#[inline]
fn name_hash(name: &str) -> u64 {
    use std::hash::Hasher;
    let mut h = rustc_hash::FxHasher::default();
    h.write(name.as_bytes());
    // Spread into the top bits, which index the slots.
    h.finish().wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

/// Name `i` of a table's `text` and `ends`.
fn name_at<'t>(text: &'t str, ends: &[u32], i: usize) -> &'t str {
    let start = if i == 0 { 0 } else { ends[i - 1] as usize };
    &text[start..ends[i] as usize]
}

impl SymbolTable {
    fn len(&self) -> usize {
        self.ends.len()
    }

    fn name(&self, i: usize) -> &str {
        name_at(&self.text, &self.ends, i)
    }

    /// The position of `name`, whose [`name_hash`] is `h`.
    #[inline]
    fn find(&self, name: &str, h: u64) -> Option<u32> {
        self.index.find(h, |at| self.name(at as usize) == name)
    }

    /// Room for `names` more names of about `bytes` bytes in all.
    fn reserve(&mut self, names: usize, bytes: usize) {
        let (text, ends) = (&self.text, &self.ends);
        self.index
            .reserve(names, |i| name_hash(name_at(text, ends, i as usize)));
        self.text.reserve(bytes);
        self.ends.reserve(names);
    }

    /// Appends `name` (not in the table), whose hash is `h`; returns its position.
    fn push(&mut self, name: &str, h: u64) -> u32 {
        let at = self.len() as u32;
        let (text, ends) = (&self.text, &self.ends);
        self.index
            .add(h, at, |i| name_hash(name_at(text, ends, i as usize)));
        self.text.push_str(name);
        self.ends.push(self.text.len() as u32);
        at
    }
}

impl Symbols {
    pub fn intern(&mut self, name: &str) -> Sym {
        let h = name_hash(name);
        match self.find(name, h) {
            Some(id) => id,
            None => self.own.push(name, h) + self.frozen.len() as Sym,
        }
    }

    pub fn get(&self, name: &str) -> Option<Sym> {
        self.find(name, name_hash(name))
    }

    /// Room for `names` more names without growing: a reasoner sizes a scene's table for the
    /// scenes before it, where interning ~200 names grew it half a dozen times (rehashing).
    pub fn reserve(&mut self, names: usize) {
        // Scene names (`car_12_at_f_1`) are about this long.
        const NAME_BYTES: usize = 16;
        self.own.reserve(names, names * NAME_BYTES);
    }

    #[inline]
    fn find(&self, name: &str, h: u64) -> Option<Sym> {
        self.frozen
            .find(name, h)
            .or_else(|| Some(self.own.find(name, h)? + self.frozen.len() as Sym))
    }

    pub fn name(&self, sym: Sym) -> &str {
        let shared = self.frozen.len();
        let i = sym as usize;
        if i < shared {
            self.frozen.name(i)
        } else {
            self.own.name(i - shared)
        }
    }

    pub fn len(&self) -> usize {
        self.frozen.len() + self.own.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The same table with every name in the shared prefix, so that clones share them.
    pub fn freeze(self) -> Symbols {
        if self.own.len() == 0 {
            return self;
        }
        let mut table = Arc::unwrap_or_clone(self.frozen);
        for i in 0..self.own.len() {
            let name = self.own.name(i);
            table.push(name, name_hash(name));
        }
        Symbols {
            frozen: Arc::new(table),
            own: SymbolTable::default(),
        }
    }

    /// Whether this table starts with all of `base`'s names, known without comparing them:
    /// `base` is frozen and this table was cloned from it (or from a table cloned from it).
    pub fn shares_prefix(&self, base: &Symbols) -> bool {
        base.own.len() == 0 && Arc::ptr_eq(&self.frozen, &base.frozen)
    }
}

/// The sort of column `col` of a predicate of kind `kind`.
pub fn column_sort(kind: PredKind, col: usize) -> Sort {
    match (kind, col) {
        (PredKind::DataProperty, 1) => Sort::Number,
        _ => Sort::Individual,
    }
}

/// Why a fact could not be inserted.
#[derive(Debug, Clone, PartialEq)]
pub enum FactError {
    UnknownPredicate(String),
    Arity {
        pred: String,
        expected: usize,
        found: usize,
    },
    /// A value of the wrong sort (a number where an individual goes, or the reverse).
    Sort {
        pred: String,
        position: usize,
        expected: Sort,
    },
    /// NaN or an infinity: not an xsd:double Pellet accepts.
    NotFinite {
        pred: String,
        value: f64,
    },
}

impl fmt::Display for FactError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FactError::UnknownPredicate(p) => {
                write!(
                    f,
                    "unknown predicate `{p}`: it is no class or property of the rule base"
                )
            }
            FactError::Arity {
                pred,
                expected,
                found,
            } => {
                write!(
                    f,
                    "`{pred}` takes {expected} argument(s), this fact gives {found}"
                )
            }
            FactError::Sort {
                pred,
                position,
                expected,
            } => {
                let what = match expected {
                    Sort::Individual => "an individual (a name)",
                    Sort::Number => "a number",
                };
                write!(f, "argument {} of `{pred}` must be {what}", position + 1)
            }
            FactError::NotFinite { pred, value } => {
                write!(f, "`{pred}` got {value}, which is not a finite number")
            }
        }
    }
}

impl std::error::Error for FactError {}

/// Checks a named fact against the rule base and encodes it into a row.
pub fn encode_fact(
    rb: &RuleBase,
    symbols: &mut Symbols,
    pred: PredId,
    args: &[Value],
) -> Result<Row, FactError> {
    let p = rb.pred(pred);
    if args.len() != p.kind.arity() {
        return Err(FactError::Arity {
            pred: p.name.clone(),
            expected: p.kind.arity(),
            found: args.len(),
        });
    }
    let mut row = [0u64; 2];
    for (i, a) in args.iter().enumerate() {
        let expected = column_sort(p.kind, i);
        row[i] = match (a, expected) {
            (Value::Ind(n), Sort::Individual) => symbols.intern(n) as u64,
            (Value::Num(x), Sort::Number) if x.is_finite() => num_raw(*x),
            (Value::Num(x), Sort::Number) => {
                return Err(FactError::NotFinite {
                    pred: p.name.clone(),
                    value: *x,
                })
            }
            _ => {
                return Err(FactError::Sort {
                    pred: p.name.clone(),
                    position: i,
                    expected,
                })
            }
        };
    }
    Ok(row)
}

/// The error [`encode_fact`] gives `pred` for a value shaped as a fact of `kind` (a class's
/// one individual, an object property's two, a data property's individual and number), if
/// any: for a caller that checks a predicate's kind once rather than each fact.
pub fn kind_error(rb: &RuleBase, pred: PredId, kind: PredKind) -> Option<FactError> {
    let p = rb.pred(pred);
    if p.kind == kind {
        return None;
    }
    Some(if p.kind.arity() != kind.arity() {
        FactError::Arity {
            pred: p.name.clone(),
            expected: p.kind.arity(),
            found: kind.arity(),
        }
    } else {
        FactError::Sort {
            pred: p.name.clone(),
            position: 1,
            expected: column_sort(p.kind, 1),
        }
    })
}

/// A reasoning engine: takes initial facts by name (or typed, in the generated reasoner) and
/// computes the closure. Both the reference interpreter and the generated reasoner implement it.
pub trait Engine {
    fn rule_base(&self) -> &RuleBase;
    /// The rule base and the symbol table at once (to encode a fact while interning).
    fn split(&mut self) -> (&RuleBase, &mut Symbols);
    /// Inserts an already-encoded row (no checks beyond the predicate index).
    fn insert_row(&mut self, pred: PredId, row: Row);
    /// Computes the closure of the facts inserted so far.
    fn run(self, level: ProvenanceLevel) -> Closure
    where
        Self: Sized;

    /// [`Engine::run`] on a boxed engine. The generated reasoner (a relation per predicate,
    /// tens of KB) computes in its box instead of being moved out of it first.
    fn run_boxed(self: Box<Self>, level: ProvenanceLevel) -> Closure
    where
        Self: Sized,
    {
        (*self).run(level)
    }

    fn intern(&mut self, name: &str) -> Sym {
        self.split().1.intern(name)
    }

    /// The rule base's predicate of this name ([`RuleBase::pred_by_name`]; an engine that
    /// lives long may keep an index instead of scanning).
    fn pred_by_name(&self, name: &str) -> Option<PredId> {
        self.rule_base().pred_by_name(name)
    }

    /// Inserts a fact whose individuals are given by name.
    fn insert_fact(&mut self, fact: &Fact) -> Result<(), FactError> {
        let (rb, symbols) = self.split();
        if fact.pred.0 as usize >= rb.predicates.len() {
            return Err(FactError::UnknownPredicate(format!("#{}", fact.pred.0)));
        }
        let row = encode_fact(rb, symbols, fact.pred, &fact.args)?;
        self.insert_row(fact.pred, row);
        Ok(())
    }

    /// Inserts `pred(args…)` with the predicate given by name.
    fn insert_named(&mut self, pred: &str, args: &[Value]) -> Result<(), FactError> {
        let id = self
            .pred_by_name(pred)
            .ok_or_else(|| FactError::UnknownPredicate(pred.to_string()))?;
        self.insert_fact(&Fact {
            pred: id,
            args: args.to_vec(),
        })
    }
}

/// A fact of a closure: its predicate and row.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FactRef {
    pub pred: PredId,
    pub row: u32,
}

/// The facts of one predicate.
#[derive(Debug, Clone, Default)]
pub struct Relation {
    pub rows: Vec<Row>,
    /// Row of each stored fact.
    pub index: RowIndex,
    /// The first `asserted` rows are the initial facts.
    pub asserted: u32,
    /// The first rule that derived each row, or [`NO_RULE`]; empty at [`ProvenanceLevel::Off`].
    pub first_rule: Vec<u32>,
    /// The log record of each row's first derivation (the one that added it), or [`NO_ROW`],
    /// or [`FROM_HEAD`]; empty below [`ProvenanceLevel::FirstPerRule`]. At `FirstPerRule` a
    /// fact's derivations are this one and those of its extra pairs, so none of them needs
    /// the log linked by fact.
    pub first_derivation: Vec<u32>,
}

/// In [`Relation::first_derivation`] at [`ProvenanceLevel::FirstPerRule`]: the row's first
/// rule is a [`PremiseFromHead`] rule, whose derivation the engine did not log, since the
/// closure finds its one premise from the row ([`Closure::with_premises_from_head`]).
pub const FROM_HEAD: u32 = NO_ROW - 1;

/// A rule whose derivation of a fact is fixed by the fact: one body atom, recorded as its
/// one premise, whose arguments are all variables of the head (a subclass, subproperty,
/// inverse, symmetric or equivalence axiom). It derives each head fact at most once, from the
/// body row that the head's values give, so an engine at `FirstPerRule` need not log the
/// first derivation of a fact it adds (~4 800 of a busy-road scene's ~10 600): it marks the
/// fact [`FROM_HEAD`] and the closure looks the premise up when asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PremiseFromHead {
    pub rule: RuleId,
    pub body: PredId,
    /// How many columns the body atom has (1: a class, 2: a property).
    pub arity: u8,
    /// The head column that holds each body column's value (the second unused for a class).
    pub cols: [u8; 2],
}

impl PremiseFromHead {
    /// The shape of rule `id` when its derivation follows from its head, `premises` being the
    /// body atoms its derivations record (`StratumRule::premises`): a [`LazyTypingRule`]'s
    /// shape (one body atom of distinct variables, one head atom of variables) whose head has
    /// every variable, recorded as its one premise. Then every variable is in the premise, so
    /// the derivation stores no binding either.
    pub fn of(rb: &RuleBase, id: RuleId, premises: &[usize]) -> Option<PremiseFromHead> {
        let l = LazyTypingRule::of(rb, id, LazyRows::All)?;
        let distinct = l.arity < 2 || l.cols[0] != l.cols[1];
        if premises != [0] || l.arity != l.vars || !distinct {
            return None;
        }
        // The head's columns in the body (`l.cols`) turned around: a permutation, as the head
        // has each variable once.
        let mut cols = [0u8; 2];
        for (h, &b) in l.cols.iter().enumerate().take(usize::from(l.arity)) {
            cols[usize::from(b)] = h as u8;
        }
        Some(PremiseFromHead {
            rule: id,
            body: l.body,
            arity: l.arity,
            cols,
        })
    }
}

/// What [`Closure::into_storage`] hands back: the buffers an engine filled.
#[derive(Debug, Default)]
pub struct ClosureStorage {
    pub relations: Vec<Relation>,
    pub extra_rules: Vec<ExtraPair>,
    pub derivations: DerivationLog,
}

/// A (fact, rule) pair beyond the fact's first rule, in the order found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExtraPair {
    pub fact: FactRef,
    pub rule: RuleId,
    /// The log record of the pair's first derivation, or [`NO_ROW`] (below `FirstPerRule`).
    pub record: u32,
}

/// Open addressing with linear probing, at most half full: each slot holds an id, and the key
/// itself stays with the owner, which is asked to compare it. The symbol table's slots
/// ([`IdSlot`]) also hold 32 bits of the name's hash, so that a name is compared only when
/// those match; the row index's ([`RowTable`], [`BareSlot`]) hold the id alone, as a row is
/// two words to compare, and a table of half the bytes is fewer cache misses (a busy-road
/// scene's ~50 row tables went from ~320 to ~160 KB of a working set larger than a core's
/// L2).
/// `std`'s map paid for its generic entry API (hash, group probe and a room check, separately)
/// several times over on these small keys, and kept each key a second time.
#[derive(Debug, Clone)]
struct IdSlots<S> {
    slots: Vec<S>,
    len: u32,
    /// 64 − log2(slots): the hash's top bits index the slots.
    shift: u32,
}

impl<S> Default for IdSlots<S> {
    fn default() -> Self {
        IdSlots {
            slots: Vec::new(),
            len: 0,
            shift: 0,
        }
    }
}

/// What a slot of [`IdSlots`] holds: an id, or nothing (all zero bytes, so that emptying a
/// table is a `memset`, which a recycled reasoner does to every index of every relation per
/// scene), and maybe some bits of the id's key's hash.
trait Slot: Copy {
    const FREE: Self;
    fn new(h: u64, id: u32) -> Self;
    fn id(self) -> u32;
    fn is_free(self) -> bool;
    /// Whether the slot's key may have hash `h` (false: it has not, and its key need not be
    /// compared).
    fn may_have(self, h: u64) -> bool;
}

/// An id and 32 bits of its key's hash: for keys that cost a comparison (names).
#[derive(Debug, Clone, Copy)]
struct IdSlot {
    /// The low 32 bits of the key's hash.
    check: u32,
    id: BareSlot,
}

impl Slot for IdSlot {
    const FREE: Self = IdSlot {
        check: 0,
        id: BareSlot::FREE,
    };

    #[inline]
    fn new(h: u64, id: u32) -> Self {
        IdSlot {
            check: h as u32,
            id: BareSlot::new(h, id),
        }
    }

    #[inline]
    fn id(self) -> u32 {
        self.id.id()
    }

    #[inline]
    fn is_free(self) -> bool {
        self.id.is_free()
    }

    #[inline]
    fn may_have(self, h: u64) -> bool {
        self.check == h as u32
    }
}

/// An id alone, as its complement: 0 (the complement of [`NO_ROW`], never an id) in a free
/// slot. For keys that are cheap to compare (rows), so that the table is half the bytes.
#[derive(Debug, Clone, Copy)]
struct BareSlot(u32);

impl Slot for BareSlot {
    const FREE: Self = BareSlot(0);

    #[inline]
    fn new(_: u64, id: u32) -> Self {
        debug_assert_ne!(id, NO_ROW, "NO_ROW is no id");
        BareSlot(!id)
    }

    #[inline]
    fn id(self) -> u32 {
        !self.0
    }

    #[inline]
    fn is_free(self) -> bool {
        self.0 == 0
    }

    #[inline]
    fn may_have(self, _: u64) -> bool {
        true
    }
}

impl<S: Slot> IdSlots<S> {
    /// Room for `n` ids without growing.
    fn with_capacity(n: usize) -> Self {
        let mut t = IdSlots::default();
        if n > 0 {
            t.allocate((n * 2).next_power_of_two().max(16));
        }
        t
    }

    fn allocate(&mut self, slots: usize) {
        self.slots = vec![S::FREE; slots];
        self.shift = 64 - slots.trailing_zeros();
    }

    /// Empty, keeping the slots (and so the room) it has, and with room for `n` ids.
    fn clear_with_room(&mut self, n: usize) {
        let want = if n > 0 {
            (n * 2).next_power_of_two().max(16)
        } else {
            0
        };
        if want > self.slots.len() {
            self.allocate(want);
        } else if !self.slots.is_empty() {
            // Not on an empty table: glibc's AVX-512 `memset` of length 0 at an empty `Vec`'s
            // dangling address takes ~120 ns (`SeenPairs::clear` in the reasoner's support
            // code; BENCHMARKS.md, session 24).
            self.slots.fill(S::FREE);
        }
        self.len = 0;
    }

    /// The id whose key has hash `h` and for which `is` holds.
    #[inline]
    fn find(&self, h: u64, is: impl Fn(u32) -> bool) -> Option<u32> {
        if self.slots.is_empty() {
            return None;
        }
        let mask = self.slots.len() - 1;
        let mut i = (h >> self.shift) as usize;
        loop {
            let slot = self.slots[i];
            if slot.is_free() {
                return None;
            }
            if slot.may_have(h) && is(slot.id()) {
                return Some(slot.id());
            }
            i = (i + 1) & mask;
        }
    }

    /// Records `id` for a key of hash `h` unless an id for which `is` holds is there already:
    /// `Ok(id)`, or `Err` with the id found. `rehash` gives the hash of a stored id's key.
    #[inline]
    fn insert(
        &mut self,
        h: u64,
        id: u32,
        is: impl Fn(u32) -> bool,
        rehash: impl Fn(u32) -> u64,
    ) -> Result<u32, u32> {
        self.make_room(rehash);
        let mask = self.slots.len() - 1;
        let mut i = (h >> self.shift) as usize;
        loop {
            let slot = &mut self.slots[i];
            if slot.is_free() {
                *slot = S::new(h, id);
                self.len += 1;
                return Ok(id);
            }
            if slot.may_have(h) && is(slot.id()) {
                return Err(slot.id());
            }
            i = (i + 1) & mask;
        }
    }

    /// Records `id`, whose key is known to be absent.
    #[inline]
    fn add(&mut self, h: u64, id: u32, rehash: impl Fn(u32) -> u64) {
        self.make_room(rehash);
        self.place(S::new(h, id), h);
        self.len += 1;
    }

    /// Room for `n` more ids without growing.
    fn reserve(&mut self, n: usize, rehash: impl Fn(u32) -> u64) {
        let want = ((self.len as usize + n) * 2).next_power_of_two().max(16);
        if n > 0 && want > self.slots.len() {
            self.regrow(want, rehash);
        }
    }

    #[inline]
    fn make_room(&mut self, rehash: impl Fn(u32) -> u64) {
        if (self.len as usize + 1) * 2 > self.slots.len() {
            self.grow(rehash);
        }
    }

    #[inline]
    fn place(&mut self, slot: S, h: u64) {
        let mask = self.slots.len() - 1;
        let mut i = (h >> self.shift) as usize;
        while !self.slots[i].is_free() {
            i = (i + 1) & mask;
        }
        self.slots[i] = slot;
    }

    #[cold]
    #[inline(never)]
    fn grow(&mut self, rehash: impl Fn(u32) -> u64) {
        self.regrow((self.slots.len() * 2).max(16), rehash);
    }

    /// `slots` slots (a power of two, more than the ids stored), the ids placed again.
    fn regrow(&mut self, slots: usize, rehash: impl Fn(u32) -> u64) {
        let old = std::mem::take(&mut self.slots);
        self.allocate(slots);
        for slot in old.into_iter().filter(|s| !s.is_free()) {
            self.place(slot, rehash(slot.id()));
        }
    }
}

/// A relation's rows by their columns: an `IdSlots` table of row ids (`BareSlot`), whose
/// rows are read from the relation. Rows are two 64-bit words and most are pairs of small
/// symbols, so one multiply spreads them (Fibonacci hashing on the top bits).
#[derive(Debug, Clone, Default)]
pub struct RowTable(IdSlots<BareSlot>);

#[inline]
fn row_hash(row: &Row) -> u64 {
    (row[0].wrapping_mul(0x9e37_79b9_7f4a_7c15).rotate_left(29) ^ row[1])
        .wrapping_mul(0x9e37_79b9_7f4a_7c15)
}

impl RowTable {
    /// Room for `rows` rows without growing.
    pub fn with_capacity(rows: usize) -> Self {
        RowTable(IdSlots::with_capacity(rows))
    }

    /// Empty, with room for `rows` rows, keeping what it has allocated (a recycled index).
    pub fn clear_with_room(&mut self, rows: usize) {
        self.0.clear_with_room(rows);
    }

    /// How many rows are stored.
    pub fn len(&self) -> usize {
        self.0.len as usize
    }

    pub fn is_empty(&self) -> bool {
        self.0.len == 0
    }

    /// The id of `row`, whose rows are `rows` (row `id` is `rows[id]`).
    #[inline]
    pub fn get(&self, rows: &[Row], row: &Row) -> Option<u32> {
        self.0
            .find(row_hash(row), |id| rows.get(id as usize) == Some(row))
    }

    /// Records `id` for `row` unless `rows` holds it already: `Ok(id)`, or `Err` with the id
    /// found. `rows` are the rows recorded so far; `row` becomes `rows[id]` afterwards (every
    /// stored id is a row already pushed, so growing can rehash it).
    #[inline]
    pub fn insert(&mut self, rows: &[Row], row: Row, id: u32) -> Result<u32, u32> {
        self.0.insert(
            row_hash(&row),
            id,
            |found| rows.get(found as usize) == Some(&row),
            |stored| row_hash(&rows[stored as usize]),
        )
    }
}

/// Where each row of a relation is, by its columns.
#[derive(Debug, Clone)]
pub enum RowIndex {
    /// Any row.
    Hash(RowTable),
    /// A class's rows by individual (column 1 is 0): `ids[x]` is the row of `x` plus one, 0
    /// where `x` is absent. Symbols are dense, so this is a plain array lookup.
    Dense(Vec<u32>),
    /// A functional property's rows by subject (column 0). A consistent closure has one row
    /// per subject, so a lookup reads one row.
    BySubject(SymbolChains),
}

/// No row (no record): the end of an index chain, or of a `FactChains` chain.
pub const NO_ROW: u32 = u32::MAX;

/// Chains through a relation's rows by the symbol in one column: `heads[x]` holds the first
/// and last row whose column holds symbol `x` (`NO_ROW` where none), `next[r]` the row after
/// `r` with the same symbol. Every row is linked, in ascending order. Symbols are dense, so a
/// key is an array index; most keys of scene facts hold one or a few rows.
#[derive(Debug, Clone, Default)]
pub struct SymbolChains {
    heads: Vec<(u32, u32)>,
    next: Vec<u32>,
}

impl SymbolChains {
    /// Room for `rows` rows and for symbols below `symbols`.
    pub fn with_capacity(rows: usize, symbols: usize) -> Self {
        SymbolChains {
            heads: vec![(NO_ROW, NO_ROW); symbols],
            next: Vec::with_capacity(rows),
        }
    }

    /// Empty, with room for `rows` rows and for symbols below `symbols`, keeping what it has
    /// allocated (recycled chains).
    pub fn clear_with_room(&mut self, rows: usize, symbols: usize) {
        self.heads.clear();
        self.heads.resize(symbols, (NO_ROW, NO_ROW));
        self.next.clear();
        self.next.reserve(rows);
    }

    /// Chains for rows `0..n` whose keys (all below `symbols`) come in row order, built in one
    /// backwards pass: each row goes in front of the later ones with its key. The same
    /// chains as linking the rows one by one, for a batch known in advance.
    pub fn from_keys(
        keys: impl DoubleEndedIterator<Item = u64> + ExactSizeIterator,
        symbols: usize,
    ) -> Self {
        let mut heads = vec![(NO_ROW, NO_ROW); symbols];
        let mut next = vec![NO_ROW; keys.len()];
        for (i, k) in keys.enumerate().rev() {
            let head = &mut heads[k as usize];
            if head.1 == NO_ROW {
                head.1 = i as u32;
            }
            next[i] = head.0;
            head.0 = i as u32;
        }
        SymbolChains { heads, next }
    }

    /// Links row `id` — the next row of the relation — under symbol `key`.
    #[inline]
    pub fn link(&mut self, key: u64, id: u32) {
        let k = key as usize;
        if k >= self.heads.len() || self.next.len() == self.next.capacity() {
            // Growing is out of line, so the common case makes no call (and saves no
            // registers for one): a chain is linked for most rows of most relations.
            return self.link_growing(key, id);
        }
        chain_append(&mut self.heads[k], &mut self.next, id);
    }

    #[cold]
    #[inline(never)]
    fn link_growing(&mut self, key: u64, id: u32) {
        let k = key as usize;
        if k >= self.heads.len() {
            grow_heads(&mut self.heads, k);
        }
        chain_append(&mut self.heads[k], &mut self.next, id);
    }

    /// The first row with symbol `key`, or [`NO_ROW`].
    #[inline]
    pub fn first(&self, key: u64) -> u32 {
        usize::try_from(key)
            .ok()
            .and_then(|k| self.heads.get(k))
            .map_or(NO_ROW, |h| h.0)
    }

    /// The row after each row with the same key.
    #[inline]
    pub fn next(&self) -> &[u32] {
        &self.next
    }

    /// The rows with symbol `key`, ascending.
    pub fn rows(&self, key: u64) -> impl Iterator<Item = u32> + '_ {
        let first = self.first(key);
        std::iter::successors((first != NO_ROW).then_some(first), |&r| {
            let n = self.next[r as usize];
            (n != NO_ROW).then_some(n)
        })
    }
}

/// Appends row `id` to the chain whose first and last rows `head` holds (`NO_ROW` when
/// empty); `next` gets the row's own link, at its end.
#[inline]
pub fn chain_append(head: &mut (u32, u32), next: &mut Vec<u32>, id: u32) {
    next.push(NO_ROW);
    if head.0 == NO_ROW {
        *head = (id, id);
    } else {
        next[head.1 as usize] = id;
        head.1 = id;
    }
}

/// Makes room for key `k` in an array of chain heads.
#[cold]
#[inline(never)]
fn grow_heads(heads: &mut Vec<(u32, u32)>, k: usize) {
    heads.resize((k + 1).max(heads.len() * 2), (NO_ROW, NO_ROW));
}

impl Default for RowIndex {
    fn default() -> Self {
        RowIndex::Hash(RowTable::default())
    }
}

impl RowIndex {
    /// The row stored with these columns (`rows`: the relation's rows, which the index is of).
    #[inline]
    pub fn get(&self, rows: &[Row], row: &Row) -> Option<u32> {
        match self {
            RowIndex::Hash(t) => t.get(rows, row),
            RowIndex::Dense(ids) => dense_get(ids, row),
            RowIndex::BySubject(chains) => chains.rows(row[0]).find(|&r| rows[r as usize] == *row),
        }
    }

    /// Records `id` (the next row of `rows`) for `row` unless a row is there: `Ok(id)`, or
    /// `Err` with the row found. A dense index takes only class rows (`row[1] == 0`); dense
    /// and by-subject indexes need `row[0]` to be a symbol.
    #[inline]
    pub fn insert(&mut self, rows: &[Row], row: Row, id: u32) -> Result<u32, u32> {
        match self {
            RowIndex::Hash(t) => t.insert(rows, row, id),
            RowIndex::Dense(ids) => dense_insert(ids, row, id),
            RowIndex::BySubject(_) => {
                if let Some(found) = self.get(rows, &row) {
                    return Err(found);
                }
                if let RowIndex::BySubject(chains) = self {
                    chains.link(row[0], id);
                }
                Ok(id)
            }
        }
    }
}

/// A row of a [`RowIndex::Dense`] index's array.
#[inline]
pub fn dense_get(ids: &[u32], row: &Row) -> Option<u32> {
    if row[1] != 0 {
        return None;
    }
    let slot = *usize::try_from(row[0]).ok().and_then(|i| ids.get(i))?;
    slot.checked_sub(1)
}

/// [`RowIndex::insert`] on a [`RowIndex::Dense`] index's array.
#[inline]
pub fn dense_insert(ids: &mut Vec<u32>, row: Row, id: u32) -> Result<u32, u32> {
    debug_assert!(row[1] == 0 && row[0] <= Sym::MAX as u64, "{row:?}");
    let x = row[0] as usize;
    if x >= ids.len() {
        grow_dense(ids, x);
    }
    match ids[x] {
        0 => {
            ids[x] = id + 1;
            Ok(id)
        }
        found => Err(found - 1),
    }
}

/// Makes room for individual `x` in a dense index.
#[cold]
#[inline(never)]
fn grow_dense(ids: &mut Vec<u32>, x: usize) {
    ids.resize((x + 1).max(ids.len() * 2), 0);
}

impl Relation {
    /// Adds a row; its index when it is new.
    #[inline]
    pub fn insert(&mut self, row: Row) -> Option<u32> {
        let next = self.rows.len() as u32;
        let id = self.index.insert(&self.rows, row, next).ok()?;
        self.rows.push(row);
        Some(id)
    }

    /// The row stored with these columns.
    #[inline]
    pub fn find(&self, row: &Row) -> Option<u32> {
        self.index.get(&self.rows, row)
    }
}

/// One way a fact was derived: a rule, the facts matching its body atoms (in body order,
/// built-ins and implied guards skipped; `StratumRule::premises`) and the value of every rule
/// variable (raw encoding, in `Rule::vars` order). Borrowed from a [`DerivationLog`] (and, for
/// the values an engine did not store, the premises' rows: [`crate::bindings`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Derivation<'a> {
    pub head: FactRef,
    pub rule: RuleId,
    pub premises: Premises<'a>,
    pub bindings: Bindings<'a>,
}

/// The premises of a [`Derivation`], in body order. The log keeps each premise's row alone:
/// its predicate is fixed by the rule ([`PremisePreds`]), which halves what a run writes per
/// premise (~43 000 premises a busy-road scene).
#[derive(Debug, Clone, Copy)]
pub struct Premises<'a> {
    preds: &'a [PredId],
    rows: PremiseRows<'a>,
}

/// Where a [`Premises`]' rows are: in a log, or the one row the closure found for a
/// [`PremiseFromHead`] rule.
#[derive(Debug, Clone, Copy)]
enum PremiseRows<'a> {
    Logged(&'a [u32]),
    FromHead(u32),
}

impl<'a> Premises<'a> {
    /// The premises with these predicates and rows, pairwise.
    ///
    /// # Panics
    /// If the lengths differ: the rows were recorded for another rule's premises.
    pub fn new(preds: &'a [PredId], rows: &'a [u32]) -> Self {
        assert_eq!(
            preds.len(),
            rows.len(),
            "a derivation's premise rows match its rule's premise predicates"
        );
        Premises {
            preds,
            rows: PremiseRows::Logged(rows),
        }
    }

    /// The one premise of a [`PremiseFromHead`] rule, `pred` its predicate's one-entry list.
    fn from_head(pred: &'a [PredId], row: u32) -> Self {
        debug_assert_eq!(pred.len(), 1, "one premise");
        Premises {
            preds: pred,
            rows: PremiseRows::FromHead(row),
        }
    }

    fn rows(&self) -> &[u32] {
        match &self.rows {
            PremiseRows::Logged(rows) => rows,
            PremiseRows::FromHead(row) => std::slice::from_ref(row),
        }
    }

    pub fn len(&self) -> usize {
        self.preds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.preds.is_empty()
    }

    /// The `i`-th premise; `None` past the last.
    pub fn get(&self, i: usize) -> Option<FactRef> {
        Some(FactRef {
            pred: *self.preds.get(i)?,
            row: *self.rows().get(i)?,
        })
    }

    pub fn iter(&self) -> PremisesIter<'a> {
        PremisesIter {
            premises: *self,
            next: 0,
        }
    }

    pub fn to_vec(&self) -> Vec<FactRef> {
        self.iter().collect()
    }
}

// By the facts, wherever their rows are kept.
impl PartialEq for Premises<'_> {
    fn eq(&self, other: &Self) -> bool {
        self.preds == other.preds && self.rows() == other.rows()
    }
}

impl Eq for Premises<'_> {}

impl std::hash::Hash for Premises<'_> {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.preds.hash(state);
        self.rows().hash(state);
    }
}

impl<'a> IntoIterator for Premises<'a> {
    type Item = FactRef;
    type IntoIter = PremisesIter<'a>;

    fn into_iter(self) -> PremisesIter<'a> {
        self.iter()
    }
}

/// The facts of a [`Premises`], in body order.
#[derive(Debug, Clone)]
pub struct PremisesIter<'a> {
    premises: Premises<'a>,
    next: usize,
}

impl Iterator for PremisesIter<'_> {
    type Item = FactRef;

    fn next(&mut self) -> Option<FactRef> {
        let f = self.premises.get(self.next)?;
        self.next += 1;
        Some(f)
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        let left = self.premises.len() - self.next;
        (left, Some(left))
    }
}

impl ExactSizeIterator for PremisesIter<'_> {}

/// Per rule (by id), the predicates of the premises its derivations record, in body order
/// (`StratumRule::premises`; `Analysis::premise_preds` makes them): how a [`DerivationLog`]'s
/// premise rows are read. The generated reasoner's are a static table; the interpreter's are
/// made from its analysis.
#[derive(Debug, Clone)]
pub enum PremisePreds {
    Static(&'static [&'static [PredId]]),
    Shared(Arc<[Box<[PredId]>]>),
}

impl Default for PremisePreds {
    fn default() -> Self {
        PremisePreds::Static(&[])
    }
}

impl PremisePreds {
    /// The predicates of `rule`'s premises; none for a rule the table does not know.
    pub fn of(&self, rule: RuleId) -> &[PredId] {
        let r = rule.0 as usize;
        match self {
            PremisePreds::Static(t) => t.get(r).copied().unwrap_or(&[]),
            PremisePreds::Shared(t) => t.get(r).map(|p| &p[..]).unwrap_or(&[]),
        }
    }
}

/// Every derivation of a run, stored flat: the premises and bindings of all derivations sit in
/// two shared arrays, so recording one costs no allocation of its own (at
/// [`ProvenanceLevel::Full`] there are more derivations than facts). A premise is its row
/// alone; [`PremisePreds`] gives its predicate.
#[derive(Debug, Clone, Default)]
pub struct DerivationLog {
    entries: Vec<LogEntry>,
    premises: Vec<u32>,
    bindings: Vec<u64>,
}

#[derive(Debug, Clone, Copy)]
struct LogEntry {
    head: FactRef,
    rule: RuleId,
    /// Where this derivation's premises and bindings start; they end where the next one's do.
    premises: u32,
    bindings: u32,
}

impl DerivationLog {
    /// Empty, with room for `derivations`, `premises` and `bindings` in all, keeping what it
    /// has allocated (a recycled log).
    pub fn clear_with_room(&mut self, derivations: usize, premises: usize, bindings: usize) {
        self.entries.clear();
        self.entries.reserve(derivations);
        self.premises.clear();
        self.premises.reserve(premises);
        self.bindings.clear();
        self.bindings.reserve(bindings);
    }

    /// Room for `derivations` derivations with `premises` premises and `bindings` bindings
    /// in all.
    pub fn with_capacity(derivations: usize, premises: usize, bindings: usize) -> Self {
        DerivationLog {
            entries: Vec::with_capacity(derivations),
            premises: Vec::with_capacity(premises),
            bindings: Vec::with_capacity(bindings),
        }
    }

    /// Records that `rule` derived `head` from the premises in `premise_rows` (the rows of
    /// its rule's premise atoms, in body order).
    #[inline]
    pub fn push(&mut self, head: FactRef, rule: RuleId, premise_rows: &[u32], bindings: &[u64]) {
        self.entries.push(LogEntry {
            head,
            rule,
            premises: self.premises.len() as u32,
            bindings: self.bindings.len() as u32,
        });
        self.premises.extend_from_slice(premise_rows);
        self.bindings.extend_from_slice(bindings);
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Total premises recorded (for capacity hints).
    pub fn premise_count(&self) -> usize {
        self.premises.len()
    }

    /// Total bindings recorded (for capacity hints).
    pub fn binding_count(&self) -> usize {
        self.bindings.len()
    }

    /// The `i`-th derivation, in the order the engine found them, its premises read with
    /// `preds` (the table of the engine that recorded it).
    pub fn get<'a>(&'a self, i: usize, preds: &'a PremisePreds) -> Derivation<'a> {
        let e = self.entries[i];
        let (p_end, b_end) = match self.entries.get(i + 1) {
            Some(n) => (n.premises as usize, n.bindings as usize),
            None => (self.premises.len(), self.bindings.len()),
        };
        Derivation {
            head: e.head,
            rule: e.rule,
            premises: Premises::new(preds.of(e.rule), &self.premises[e.premises as usize..p_end]),
            bindings: Bindings::stored(&self.bindings[e.bindings as usize..b_end]),
        }
    }

    pub fn iter<'a>(
        &'a self,
        preds: &'a PremisePreds,
    ) -> impl ExactSizeIterator<Item = Derivation<'a>> + 'a {
        (0..self.entries.len()).map(move |i| self.get(i, preds))
    }
}

/// Records linked by fact (built once, on first use; derivations by head, extra rules by
/// fact): the facts of the predicates that have records are numbered predicate by predicate
/// (the others get no number, and no records), and record `i` is linked under its
/// fact's number in [`SymbolChains`], the mechanism the relations' indexes use, so each fact's
/// records come back in the order recorded. One backwards pass builds it, with no per-fact
/// allocation.
#[derive(Debug)]
struct FactChains {
    /// Number of the first fact of each predicate, and then the number of facts: predicate
    /// `p`'s facts are `base[p]..base[p + 1]` (empty for a predicate without records).
    base: Vec<u32>,
    chains: SymbolChains,
}

impl FactChains {
    fn new(
        relations: &[Relation],
        records: impl DoubleEndedIterator<Item = FactRef> + ExactSizeIterator + Clone,
    ) -> FactChains {
        // Only the facts of predicates with records are numbered, so the chains' heads cover
        // those alone (a closure's extra pairs are over a few of its predicates).
        let mut recorded = vec![false; relations.len()];
        for f in records.clone() {
            recorded[f.pred.0 as usize] = true;
        }
        let mut base = Vec::with_capacity(relations.len() + 1);
        let mut total = 0u32;
        for (r, &recorded) in relations.iter().zip(&recorded) {
            base.push(total);
            if recorded {
                total += r.rows.len() as u32;
            }
        }
        base.push(total);
        let keys = records.map(|f| u64::from(base[f.pred.0 as usize] + f.row));
        let chains = SymbolChains::from_keys(keys, total as usize);
        FactChains { base, chains }
    }

    /// The indexes of `f`'s records, in the order recorded; none for a fact the closure does
    /// not hold (a row past its relation would otherwise read a later predicate's chain).
    fn of(&self, f: FactRef) -> impl Iterator<Item = usize> + '_ {
        let p = f.pred.0 as usize;
        let key = match (self.base.get(p), self.base.get(p + 1)) {
            (Some(&lo), Some(&hi)) if f.row < hi - lo => u64::from(lo + f.row),
            _ => u64::MAX,
        };
        self.chains.rows(key).map(|i| i as usize)
    }
}

/// A violation of the ontology found in the closure.
#[derive(Debug, Clone, PartialEq)]
pub enum Inconsistency {
    /// `individual` belongs to two classes declared disjoint.
    Disjoint {
        a: PredId,
        b: PredId,
        individual: Sym,
    },
    /// A functional data property with two values for one subject.
    Functional {
        pred: PredId,
        subject: Sym,
        values: (f64, f64),
    },
}

/// The closure of a set of initial facts under a rule base, with provenance.
///
/// Rendering methods take the [`RuleBase`] the engine ran, which gives predicate and rule
/// names; the closure itself holds only ids and symbols.
#[derive(Debug)]
pub struct Closure {
    level: ProvenanceLevel,
    symbols: Symbols,
    relations: Vec<Relation>,
    /// Rules beyond the first that derive a fact, each pair once.
    extra_rules: Vec<ExtraPair>,
    derivations: DerivationLog,
    /// How the log's premise rows (and the lazy rules' logs') are read.
    premise_preds: PremisePreds,
    inconsistencies: Vec<Inconsistency>,
    by_head: OnceLock<FactChains>,
    extra_by_fact: OnceLock<FactChains>,
    /// Typing rules whose pairs the engine left to the closure
    /// ([`Closure::with_lazy_typing_rules`]), and what each gives, computed on first use.
    lazy: &'static [LazyTypingRule],
    lazy_pairs: Vec<OnceLock<LazyPairs>>,
    /// Where each predicate's lazy rules start in `lazy`, and then its length (empty without
    /// lazy rules): evidence asks for the lazy rules of every event fact.
    lazy_by_head: Vec<u32>,
    /// Where the engine's buffers go when the closure is dropped ([`Closure::with_recycler`]).
    recycler: Option<fn(ClosureStorage)>,
    /// How the engine recorded each rule's bindings ([`Closure::with_binding_sources`]);
    /// empty: all stored.
    binding_sources: &'static [&'static [BindingSource]],
    /// The rules whose first derivations the engine marked [`FROM_HEAD`], sorted by id
    /// ([`Closure::with_premises_from_head`]).
    from_head: &'static [PremiseFromHead],
}

impl Drop for Closure {
    fn drop(&mut self) {
        if let Some(recycle) = self.recycler.take() {
            recycle(self.take_storage());
        }
    }
}

/// A typing rule `P(.. x ..) ⇒ C(x)` whose (fact, rule) pairs, and at `FirstPerRule` first
/// derivations, an engine leaves to the closure below `Full`. They follow from the final rows
/// of `P` and `C` alone, and most are never asked for: evidence reads events and risks, not
/// the ~100 domain and range axioms that type every state. Three kinds
/// (`drkl_ir::analysis::lazy_typing_rule` decides which):
///
/// - a **late** rule of the provenance-only stratum (drkl_ir::typing), over `P`'s derived rows:
///   it derives only facts already known, so the engine does not run it at all;
/// - a rule of a one-pass stratum that concludes one class by such rules alone (the early
///   copies and the typing of asserted facts): the engine runs only its derivations that add a
///   fact ([`LazyRows`] says which rows it reads);
/// - a **copy** `P(x, y) ⇒ Q(y, x)` or `P(x, y) ⇒ Q(x, y)` over its own recursive stratum
///   (a symmetric, inverse or subproperty axiom) that is the stratum's only recursive rule of
///   `Q`: the engine runs only its derivations that add a fact. Most of its derivations
///   re-derive a pair the stratum's other rules found, once per pair.
///
/// The closure records exactly what the engine would have: per rule in stratum order, a pair
/// for each head fact the rule is not yet a rule of, the first such row its derivation. A
/// fact's derivations keep their order too: its first, then the rules of its stratum in order
/// (none of them adds a pair before the one that added the fact), then the late ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LazyTypingRule {
    pub rule: RuleId,
    pub head: PredId,
    pub body: PredId,
    /// The body columns that hold the head's arguments (the second unused for a class).
    pub cols: [u8; 2],
    /// How many arguments the head has: 1 (a class) or 2 (a property).
    pub arity: u8,
    /// How many variables the rule has, and the body column each binds (`Rule::vars` order).
    pub vars: u8,
    pub binds: [u8; 2],
    pub rows: LazyRows,
}

/// The rows of its body a [`LazyTypingRule`]'s plan scans.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LazyRows {
    /// The asserted rows (an early copy of a late rule).
    Asserted,
    /// The derived rows (a late rule).
    Derived,
    /// Every row.
    All,
}

impl LazyTypingRule {
    /// The shape of rule `id` when the closure can compute it: one body atom whose arguments
    /// are distinct variables, and one head atom whose arguments are some of them (a class on
    /// one, or a property on two).
    pub fn of(rb: &RuleBase, id: RuleId, rows: LazyRows) -> Option<LazyTypingRule> {
        let r = rb.rule(id);
        let ([BodyAtom::Atom(b)], [h]) = (&r.body[..], &r.head[..]) else {
            return None;
        };
        if h.args.is_empty() || h.args.len() > 2 {
            return None;
        }
        let mut binds = [0u8; 2];
        if r.vars.len() > 2 || b.args.len() != r.vars.len() {
            return None;
        }
        for (v, bind) in binds.iter_mut().enumerate().take(r.vars.len()) {
            let var = Term::Var(VarId(v as u32));
            let mut cols = b.args.iter().enumerate().filter(|(_, t)| **t == var);
            let (Some((c, _)), None) = (cols.next(), cols.next()) else {
                return None;
            };
            *bind = c as u8;
        }
        let mut cols = [0u8; 2];
        for (slot, arg) in cols.iter_mut().zip(&h.args) {
            let Term::Var(_) = arg else {
                return None;
            };
            *slot = b.args.iter().position(|t| t == arg)? as u8;
        }
        Some(LazyTypingRule {
            rule: id,
            head: h.pred,
            body: b.pred,
            cols,
            arity: h.args.len() as u8,
            vars: r.vars.len() as u8,
            binds,
            rows,
        })
    }

    /// The rows of `body` this rule reads.
    fn range(&self, body: &Relation) -> std::ops::Range<u32> {
        let (asserted, len) = (body.asserted, body.rows.len() as u32);
        match self.rows {
            LazyRows::Asserted => 0..asserted.min(len),
            LazyRows::Derived => asserted.min(len)..len,
            LazyRows::All => 0..len,
        }
    }
}

/// What one [`LazyTypingRule`] adds: the head facts it is a new rule of, and their derivations.
#[derive(Debug, Default)]
struct LazyPairs {
    /// Per row of the head relation: the record in `log` (`FirstPerRule`), `NO_ROW` where
    /// the rule adds nothing, `NO_ROW - 1` for a pair without a record (`RulesPerFact`).
    record: Vec<u32>,
    log: DerivationLog,
}

const PAIR_WITHOUT_RECORD: u32 = NO_ROW - 1;

impl Closure {
    /// Assembles a closure from an engine's storage and runs the consistency checks;
    /// `premise_preds` is the table the engine recorded its premise rows by.
    pub fn from_parts(
        rb: &RuleBase,
        level: ProvenanceLevel,
        symbols: Symbols,
        relations: Vec<Relation>,
        extra_rules: Vec<ExtraPair>,
        derivations: DerivationLog,
        premise_preds: PremisePreds,
    ) -> Closure {
        let mut c = Closure {
            level,
            symbols,
            relations,
            extra_rules,
            derivations,
            premise_preds,
            inconsistencies: Vec::new(),
            by_head: OnceLock::new(),
            extra_by_fact: OnceLock::new(),
            lazy: &[],
            lazy_pairs: Vec::new(),
            lazy_by_head: Vec::new(),
            recycler: None,
            binding_sources: &[],
            from_head: &[],
        };
        c.inconsistencies = c.check(rb);
        c
    }

    /// The engine recorded each derivation's bindings as `sources` says for its rule (indexed
    /// by rule id): only the values its premises' rows do not hold ([`crate::bindings`]).
    /// Without this, every value is taken as stored.
    pub fn with_binding_sources(mut self, sources: &'static [&'static [BindingSource]]) -> Closure {
        self.binding_sources = sources;
        self
    }

    /// The engine marked the first derivations by the rules of `rules` (sorted by id) that
    /// it did not log [`FROM_HEAD`]: the closure finds their premises when asked. Needs the
    /// engine's [`Closure::with_binding_sources`], which read the bindings from the premise.
    pub fn with_premises_from_head(mut self, rules: &'static [PremiseFromHead]) -> Closure {
        debug_assert!(rules.is_sorted_by_key(|r| r.rule), "sorted by rule");
        self.from_head = rules;
        self
    }

    /// The derivation of `f` by its first rule, which the engine marked [`FROM_HEAD`]: the
    /// premise is the body row that `f`'s values give, and every binding is in it.
    fn derivation_from_head(&self, f: FactRef) -> Option<Derivation<'_>> {
        let rule = RuleId(
            *self.relations[f.pred.0 as usize]
                .first_rule
                .get(f.row as usize)?,
        );
        let at = self
            .from_head
            .binary_search_by_key(&rule, |r| r.rule)
            .ok()?;
        let shape = self.from_head[at];
        let head = self.row(f);
        let mut key = [0u64; 2];
        for (k, &c) in key.iter_mut().zip(&shape.cols).take(shape.arity as usize) {
            *k = head[c as usize];
        }
        let row = self.relations[shape.body.0 as usize].find(&key);
        debug_assert!(row.is_some(), "a derived fact's premise is in the closure");
        let premises = Premises::from_head(self.premise_preds.of(rule), row?);
        let sources = self.binding_sources.get(rule.0 as usize).copied();
        debug_assert!(
            sources.is_some_and(|s| s.iter().all(|b| !matches!(b, BindingSource::Stored(_)))),
            "a premise-from-head rule's bindings are all in its premise"
        );
        Some(Derivation {
            head: f,
            rule,
            premises,
            bindings: Bindings::from_premises(&[], sources?, premises, &self.relations),
        })
    }

    /// The engine's `i`-th derivation, its bindings complete.
    fn engine_derivation(&self, i: usize) -> Derivation<'_> {
        let mut d = self.derivations.get(i, &self.premise_preds);
        if let Some(sources) = self.binding_sources.get(d.rule.0 as usize) {
            d.bindings = Bindings::from_premises(
                d.bindings.stored_values(),
                sources,
                d.premises,
                &self.relations,
            );
        }
        d
    }

    /// Leaves the pairs of `lazy` (whose derivations the engine recorded only where they add
    /// a fact) to be computed on first use. Only at `RulesPerFact` and `FirstPerRule`: `Full`
    /// records every derivation as it goes, `Off` none. `lazy` is sorted by head (stably:
    /// each head's rules stay in stratum order), as the generated reasoner lists them.
    pub fn with_lazy_typing_rules(mut self, lazy: &'static [LazyTypingRule]) -> Closure {
        debug_assert!(
            lazy.is_sorted_by_key(|l| l.head),
            "lazy rules sorted by head"
        );
        if matches!(
            self.level,
            ProvenanceLevel::RulesPerFact | ProvenanceLevel::FirstPerRule
        ) {
            self.lazy = lazy;
            self.lazy_pairs = lazy.iter().map(|_| OnceLock::new()).collect();
            let mut at = 0;
            self.lazy_by_head = (0..=self.relations.len())
                .map(|p| {
                    while at < lazy.len() && (lazy[at].head.0 as usize) < p {
                        at += 1;
                    }
                    at as u32
                })
                .collect();
        }
        self
    }

    /// The pairs and derivations lazy rule `i` adds, as its stratum would have recorded them:
    /// over the body's rows in order, a pair for each head fact the rule is not yet a rule of
    /// (neither its first rule, nor an extra pair, nor a pair of an earlier entry of the same
    /// rule: a late rule's early copy), the first such row its derivation.
    fn lazy_pairs(&self, i: usize) -> &LazyPairs {
        self.lazy_pairs[i].get_or_init(|| {
            let l = self.lazy[i];
            let (body, head) = (
                &self.relations[l.body.0 as usize],
                &self.relations[l.head.0 as usize],
            );
            let mut out = LazyPairs {
                record: vec![NO_ROW; head.rows.len()],
                log: DerivationLog::default(),
            };
            let extra = self.extra_chains();
            let copies: Vec<&LazyPairs> = (0..i)
                .filter(|&j| self.lazy[j].rule == l.rule)
                .map(|j| self.lazy_pairs(j))
                .collect();
            for r in l.range(body) {
                let row = body.rows[r as usize];
                let key = match l.arity {
                    1 => [row[l.cols[0] as usize], 0],
                    _ => [row[l.cols[0] as usize], row[l.cols[1] as usize]],
                };
                let Some(h) = head.find(&key) else {
                    continue;
                };
                let known = out.record[h as usize] != NO_ROW
                    || head.first_rule.get(h as usize) == Some(&l.rule.0)
                    || copies.iter().any(|c| c.record[h as usize] != NO_ROW)
                    || extra
                        .of(FactRef {
                            pred: l.head,
                            row: h,
                        })
                        .any(|k| self.extra_rules[k].rule == l.rule);
                if known {
                    continue;
                }
                out.record[h as usize] = if self.level == ProvenanceLevel::FirstPerRule {
                    let bindings = [row[l.binds[0] as usize], row[l.binds[1] as usize]];
                    let at = out.log.len() as u32;
                    debug_assert_eq!(self.premise_preds.of(l.rule), [l.body]);
                    out.log.push(
                        FactRef {
                            pred: l.head,
                            row: h,
                        },
                        l.rule,
                        &[r],
                        &bindings[..l.vars as usize],
                    );
                    at
                } else {
                    PAIR_WITHOUT_RECORD
                };
            }
            out
        })
    }

    /// The lazy rules whose head is `pred`, by index (the list is sorted by head).
    fn lazy_of(&self, pred: PredId) -> std::ops::Range<usize> {
        let p = pred.0 as usize;
        match (self.lazy_by_head.get(p), self.lazy_by_head.get(p + 1)) {
            (Some(&lo), Some(&hi)) => lo as usize..hi as usize,
            _ => 0..0,
        }
    }

    fn extra_chains(&self) -> &FactChains {
        self.extra_by_fact.get_or_init(|| {
            FactChains::new(&self.relations, self.extra_rules.iter().map(|e| e.fact))
        })
    }

    fn check(&self, rb: &RuleBase) -> Vec<Inconsistency> {
        let mut out = Vec::new();
        for &(a, b) in &rb.disjoint_classes {
            let (ra, rbb) = (&self.relations[a.0 as usize], &self.relations[b.0 as usize]);
            // The smaller class's rows looked up in the larger one settle it (an empty class at
            // no cost); only a shared individual needs `a`'s rows in order, for the report.
            let (small, large) = if ra.rows.len() <= rbb.rows.len() {
                (ra, rbb)
            } else {
                (rbb, ra)
            };
            if small.rows.iter().all(|row| large.find(row).is_none()) {
                continue;
            }
            for row in &ra.rows {
                if rbb.find(row).is_some() {
                    out.push(Inconsistency::Disjoint {
                        a,
                        b,
                        individual: row[0] as Sym,
                    });
                }
            }
        }
        // A functional property's subjects are symbols: their first row by symbol, reset
        // after each property, so no hashing.
        let mut first: Vec<u32> = vec![0; self.symbols.len()];
        for &p in &rb.functional {
            let rel = &self.relations[p.0 as usize];
            // Rows found by subject are chained per subject: without a link, no subject has
            // two (one pass over the links, where the check below visits every row twice).
            if let RowIndex::BySubject(chains) = &rel.index {
                if chains.next().len() == rel.rows.len()
                    && chains.next().iter().all(|&n| n == NO_ROW)
                {
                    continue;
                }
            }
            let rows = &rel.rows;
            for (i, row) in rows.iter().enumerate() {
                let s = row[0] as usize;
                if s >= first.len() {
                    first.resize(s + 1, 0);
                }
                match first[s] {
                    0 => first[s] = i as u32 + 1,
                    j => out.push(Inconsistency::Functional {
                        pred: p,
                        subject: row[0] as Sym,
                        values: (raw_num(rows[j as usize - 1][1]), raw_num(row[1])),
                    }),
                }
            }
            for row in rows {
                first[row[0] as usize] = 0;
            }
        }
        out
    }

    pub fn level(&self) -> ProvenanceLevel {
        self.level
    }

    pub fn symbols(&self) -> &Symbols {
        &self.symbols
    }

    pub fn relation(&self, pred: PredId) -> &Relation {
        &self.relations[pred.0 as usize]
    }

    /// Hands the engine's buffers to `recycle` when the closure is dropped, for the engine's
    /// next run to fill instead of allocating, zeroing and freeing its own (the generated
    /// reasoner's `Reasoner::recycle`, which keeps them for the thread's next reasoner).
    pub fn with_recycler(mut self, recycle: fn(ClosureStorage)) -> Closure {
        self.recycler = Some(recycle);
        self
    }

    /// The engine's storage, not recycled: for a caller that wants the buffers itself, or
    /// wants them freed (a benchmark of fresh buffers).
    pub fn into_storage(mut self) -> ClosureStorage {
        self.recycler = None;
        self.take_storage()
    }

    fn take_storage(&mut self) -> ClosureStorage {
        ClosureStorage {
            relations: std::mem::take(&mut self.relations),
            extra_rules: std::mem::take(&mut self.extra_rules),
            derivations: std::mem::take(&mut self.derivations),
        }
    }

    /// Number of facts (asserted and derived).
    pub fn len(&self) -> usize {
        self.relations.iter().map(|r| r.rows.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every fact, predicate by predicate, in insertion order.
    pub fn facts(&self) -> impl Iterator<Item = FactRef> + '_ {
        self.relations.iter().enumerate().flat_map(|(p, r)| {
            (0..r.rows.len() as u32).map(move |row| FactRef {
                pred: PredId(p as u32),
                row,
            })
        })
    }

    /// The facts of one predicate.
    pub fn facts_of(&self, pred: PredId) -> impl Iterator<Item = FactRef> + '_ {
        (0..self.relations[pred.0 as usize].rows.len() as u32).map(move |row| FactRef { pred, row })
    }

    pub fn row(&self, f: FactRef) -> Row {
        self.relations[f.pred.0 as usize].rows[f.row as usize]
    }

    /// Whether the fact was among the initial facts.
    pub fn is_asserted(&self, f: FactRef) -> bool {
        f.row < self.relations[f.pred.0 as usize].asserted
    }

    /// The fact as IR values (individuals by name).
    pub fn fact(&self, rb: &RuleBase, f: FactRef) -> Fact {
        let kind = rb.pred(f.pred).kind;
        let row = self.row(f);
        let args = (0..kind.arity())
            .map(|i| self.decode(column_sort(kind, i), row[i]))
            .collect();
        Fact { pred: f.pred, args }
    }

    pub fn decode(&self, sort: Sort, raw: u64) -> Value {
        match sort {
            Sort::Individual => Value::Ind(self.symbols.name(raw as Sym).to_string()),
            Sort::Number => Value::Num(raw_num(raw)),
        }
    }

    /// `pred(a, b)` as text.
    pub fn fact_text(&self, rb: &RuleBase, f: FactRef) -> String {
        crate::pretty::fact(rb, &self.fact(rb, f))
    }

    /// Looks a named fact up; `None` when it is not in the closure.
    pub fn find(&self, fact: &Fact) -> Option<FactRef> {
        let rel = self.relations.get(fact.pred.0 as usize)?;
        let mut row = [0u64; 2];
        for (i, a) in fact.args.iter().enumerate().take(2) {
            row[i] = match a {
                Value::Ind(n) => self.symbols.get(n)? as u64,
                Value::Num(x) => num_raw(*x),
            };
        }
        rel.find(&row).map(|r| FactRef {
            pred: fact.pred,
            row: r,
        })
    }

    pub fn contains(&self, fact: &Fact) -> bool {
        self.find(fact).is_some()
    }

    /// The rules that derive `f`, sorted; empty for a fact only asserted, and always empty at
    /// [`ProvenanceLevel::Off`].
    pub fn rules_for(&self, f: FactRef) -> Vec<RuleId> {
        self.rules_for_where(f, |_| true)
    }

    /// The rules that derive `f` and that `keep` takes, sorted. A lazy typing rule's pairs
    /// are computed only when `keep` takes the rule, so a caller that wants only event rules
    /// (evidence) never pays for the typing rules' pairs.
    pub fn rules_for_where(&self, f: FactRef, keep: impl Fn(RuleId) -> bool) -> Vec<RuleId> {
        let mut out = Vec::new();
        self.rules_for_where_into(f, keep, &mut out);
        out
    }

    /// [`Closure::rules_for_where`] into `out` (emptied first): for a caller asking about
    /// many facts, one buffer instead of one per fact.
    pub fn rules_for_where_into(
        &self,
        f: FactRef,
        keep: impl Fn(RuleId) -> bool,
        out: &mut Vec<RuleId>,
    ) {
        out.clear();
        let rel = &self.relations[f.pred.0 as usize];
        if let Some(&first) = rel.first_rule.get(f.row as usize) {
            if first != NO_RULE && keep(RuleId(first)) {
                out.push(RuleId(first));
            }
        }
        out.extend(
            self.extra_chains()
                .of(f)
                .map(|i| self.extra_rules[i].rule)
                .filter(|&r| keep(r)),
        );
        for i in self.lazy_of(f.pred) {
            if keep(self.lazy[i].rule)
                && self
                    .lazy_pairs(i)
                    .record
                    .get(f.row as usize)
                    .is_some_and(|&r| r != NO_ROW)
            {
                out.push(self.lazy[i].rule);
            }
        }
        out.sort();
        out.dedup();
    }

    /// Every derivation (at [`ProvenanceLevel::FirstPerRule`] the first of each (fact, rule)
    /// pair; empty below it): the first derivations the engine did not log
    /// ([`PremiseFromHead`]), the engine's in the order found, then the lazy typing rules'
    /// ([`LazyTypingRule`]). Each fact's come in the order its engine found them either way.
    pub fn derivations(&self) -> impl Iterator<Item = Derivation<'_>> + '_ {
        let from_head = self.relations.iter().enumerate().flat_map(move |(p, rel)| {
            let pred = PredId(p as u32);
            rel.first_derivation
                .iter()
                .enumerate()
                .filter(|(_, &d)| d == FROM_HEAD)
                .filter_map(move |(row, _)| {
                    self.derivation_from_head(FactRef {
                        pred,
                        row: row as u32,
                    })
                })
        });
        let lazy = (0..self.lazy.len())
            .flat_map(move |i| self.lazy_pairs(i).log.iter(&self.premise_preds));
        from_head
            .chain((0..self.derivations.len()).map(|i| self.engine_derivation(i)))
            .chain(lazy)
    }

    /// The derivations of `f`, in the order the engine found them (the first is the one that
    /// added the fact, so its premises were all known before it).
    pub fn derivations_of(&self, f: FactRef) -> impl Iterator<Item = Derivation<'_>> + '_ {
        // At `FirstPerRule` a fact has one record per pair: its first derivation's, then its
        // extra pairs', in the order found. At `Full` its records are linked through the log.
        let per_pair = self.level == ProvenanceLevel::FirstPerRule;
        let all = (!per_pair).then(|| {
            let by_head = self.by_head.get_or_init(|| {
                FactChains::new(
                    &self.relations,
                    self.derivations.entries.iter().map(|d| d.head),
                )
            });
            by_head.of(f).map(|i| self.engine_derivation(i))
        });
        let first = per_pair
            .then(|| {
                let rel = self.relations.get(f.pred.0 as usize)?;
                match rel.first_derivation.get(f.row as usize) {
                    Some(&FROM_HEAD) => self.derivation_from_head(f),
                    Some(&r) if r != NO_ROW => Some(self.engine_derivation(r as usize)),
                    _ => None,
                }
            })
            .flatten();
        let extra = per_pair.then(|| {
            self.extra_chains().of(f).filter_map(|k| {
                let r = self.extra_rules[k].record;
                (r != NO_ROW).then(|| self.engine_derivation(r as usize))
            })
        });
        let lazy = self.lazy_of(f.pred).filter_map(move |i| {
            let pairs = self.lazy_pairs(i);
            match pairs.record.get(f.row as usize) {
                Some(&r) if r < PAIR_WITHOUT_RECORD => {
                    Some(pairs.log.get(r as usize, &self.premise_preds))
                }
                _ => None,
            }
        });
        all.into_iter()
            .flatten()
            .chain(first)
            .chain(extra.into_iter().flatten())
            .chain(lazy)
    }

    /// The ontology violations found in the closure.
    pub fn inconsistencies(&self) -> &[Inconsistency] {
        &self.inconsistencies
    }

    pub fn is_consistent(&self) -> bool {
        self.inconsistencies.is_empty()
    }

    /// The risk chain of `f`: every rule along every derivation of `f` and, recursively, of
    /// its derived premises. Needs [`ProvenanceLevel::Full`]; `None` below it.
    pub fn rule_chain(&self, f: FactRef) -> Option<BTreeSet<RuleId>> {
        if self.level < ProvenanceLevel::Full {
            return None;
        }
        let mut rules = BTreeSet::new();
        let mut seen = HashSet::new();
        let mut stack = vec![f];
        while let Some(g) = stack.pop() {
            if !seen.insert(g) {
                continue;
            }
            for d in self.derivations_of(g) {
                rules.insert(d.rule);
                stack.extend(d.premises);
            }
        }
        Some(rules)
    }

    /// A readable derivation tree for `f`: each derived fact shows the derivation that first
    /// added it (with its bindings) and its premises below it; the other rules that also derive
    /// it are listed. Needs [`ProvenanceLevel::FirstPerRule`] (the tree is the same at `Full`);
    /// `None` below it.
    pub fn explain(&self, rb: &RuleBase, f: FactRef) -> Option<DerivationTree> {
        if self.level < ProvenanceLevel::FirstPerRule {
            return None;
        }
        let mut on_path = HashSet::new();
        Some(self.tree(rb, f, &mut on_path))
    }

    fn tree(&self, rb: &RuleBase, f: FactRef, on_path: &mut HashSet<FactRef>) -> DerivationTree {
        let fact = self.fact_text(rb, f);
        let asserted = self.is_asserted(f);
        let mut derivs = self.derivations_of(f);
        let first = derivs.next();
        let also: Vec<String> = {
            let mut v: Vec<String> = derivs
                .map(|d| rb.rule(d.rule).name.clone())
                .filter(|n| first.is_none_or(|d0| &rb.rule(d0.rule).name != n))
                .collect();
            v.sort();
            v.dedup();
            v
        };
        let mut node = DerivationTree {
            fact,
            asserted,
            rule: None,
            bindings: Vec::new(),
            also_by: also,
            premises: Vec::new(),
        };
        if asserted || !on_path.insert(f) {
            return node;
        }
        if let Some(d) = first {
            let rule = rb.rule(d.rule);
            node.rule = Some(rule.name.clone());
            node.bindings = rule
                .vars
                .iter()
                .zip(d.bindings)
                .filter(|(v, _)| !v.synthetic)
                .map(|(v, raw)| {
                    (
                        v.name.clone(),
                        crate::pretty::value(&self.decode(v.sort, raw)),
                    )
                })
                .collect();
            node.premises = d
                .premises
                .iter()
                .map(|p| self.tree(rb, p, on_path))
                .collect();
        }
        on_path.remove(&f);
        node
    }

    /// Every derivation rendered as text (`rule: head ⇐ premise, premise`), sorted: the
    /// engine-independent form the differential tests compare.
    pub fn derivation_texts(&self, rb: &RuleBase) -> Vec<String> {
        let mut out: Vec<String> = self
            .derivations()
            .map(|d| {
                let premises: Vec<String> =
                    d.premises.iter().map(|p| self.fact_text(rb, p)).collect();
                let rule = rb.rule(d.rule);
                let bindings: Vec<String> = rule
                    .vars
                    .iter()
                    .zip(d.bindings)
                    .map(|(v, raw)| {
                        format!(
                            "{}={}",
                            v.name,
                            crate::pretty::value(&self.decode(v.sort, raw))
                        )
                    })
                    .collect();
                format!(
                    "{}: {} ⇐ {} {{{}}}",
                    rule.name,
                    self.fact_text(rb, d.head),
                    premises.join(", "),
                    bindings.join(", ")
                )
            })
            .collect();
        out.sort();
        out
    }

    /// Every fact rendered as text with the rules deriving it, sorted (engine-independent).
    pub fn fact_texts(&self, rb: &RuleBase) -> Vec<String> {
        let mut out: Vec<String> = self
            .facts()
            .map(|f| {
                let rules: Vec<&str> = self
                    .rules_for(f)
                    .iter()
                    .map(|&r| rb.rule(r).name.as_str())
                    .collect();
                let tag = if self.is_asserted(f) { " asserted" } else { "" };
                format!("{}{tag} [{}]", self.fact_text(rb, f), rules.join(", "))
            })
            .collect();
        out.sort();
        out
    }

    /// An inconsistency as text.
    pub fn inconsistency_text(&self, rb: &RuleBase, i: &Inconsistency) -> String {
        match i {
            Inconsistency::Disjoint { a, b, individual } => format!(
                "{} is both {} and {}, which the ontology declares disjoint",
                self.symbols.name(*individual),
                rb.pred(*a).name,
                rb.pred(*b).name
            ),
            Inconsistency::Functional {
                pred,
                subject,
                values,
            } => format!(
                "{} has two values of functional property {}: {} and {}",
                self.symbols.name(*subject),
                rb.pred(*pred).name,
                crate::pretty::num(values.0),
                crate::pretty::num(values.1)
            ),
        }
    }
}

/// A derivation tree (see [`Closure::explain`]); `Display` draws it with box characters.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivationTree {
    pub fact: String,
    pub asserted: bool,
    /// The rule of the derivation shown, `None` for an asserted fact.
    pub rule: Option<String>,
    /// The user-visible variables of that derivation and their values.
    pub bindings: Vec<(String, String)>,
    /// Other rules that derive the same fact.
    pub also_by: Vec<String>,
    pub premises: Vec<DerivationTree>,
}

impl DerivationTree {
    fn line(&self) -> String {
        let mut s = self.fact.clone();
        if self.asserted {
            s.push_str("  [asserted]");
        }
        if let Some(r) = &self.rule {
            s.push_str("  ⇐ ");
            s.push_str(r);
            if !self.bindings.is_empty() {
                let b: Vec<String> = self
                    .bindings
                    .iter()
                    .map(|(k, v)| format!("{k}={v}"))
                    .collect();
                s.push_str(&format!(" {{{}}}", b.join(", ")));
            }
        }
        if !self.asserted && self.rule.is_none() {
            s.push_str("  [shown above]");
        }
        if !self.also_by.is_empty() {
            s.push_str(&format!("  (also by {})", self.also_by.join(", ")));
        }
        s
    }

    fn draw(&self, prefix: &str, out: &mut String) {
        for (i, p) in self.premises.iter().enumerate() {
            let last = i + 1 == self.premises.len();
            out.push_str(prefix);
            out.push_str(if last { "└─ " } else { "├─ " });
            out.push_str(&p.line());
            out.push('\n');
            let deeper = format!("{prefix}{}", if last { "   " } else { "│  " });
            p.draw(&deeper, out);
        }
    }
}

impl fmt::Display for DerivationTree {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut out = self.line();
        out.push('\n');
        self.draw("", &mut out);
        f.write_str(&out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fact(pred: u32, row: u32) -> FactRef {
        FactRef {
            pred: PredId(pred),
            row,
        }
    }

    #[test]
    fn frozen_symbols_are_shared_by_clones_and_keep_their_ids() {
        let mut base = Symbols::default();
        let (a, b) = (base.intern("a"), base.intern("b"));
        let base = base.freeze();
        assert_eq!((base.get("a"), base.get("b")), (Some(a), Some(b)));
        let mut scene = base.clone();
        assert!(scene.shares_prefix(&base));
        let c = scene.intern("c");
        assert_eq!(c, 2);
        assert_eq!(
            scene.intern("a"),
            a,
            "a frozen name is found, not added again"
        );
        assert_eq!((scene.name(a), scene.name(c)), ("a", "c"));
        assert_eq!((scene.len(), base.len()), (3, 2));
        assert_eq!(
            base.get("c"),
            None,
            "the template does not see a clone's names"
        );
        // Freezing again keeps every id; the new table no longer shares the old prefix.
        let refrozen = scene.clone().freeze();
        assert_eq!(
            (refrozen.get("a"), refrozen.get("c"), refrozen.name(c)),
            (Some(a), Some(c), "c")
        );
        assert!(!refrozen.shares_prefix(&base));
        assert!(
            !Symbols::default().shares_prefix(&scene),
            "a table with own names is no template"
        );
    }

    #[test]
    fn reserving_room_keeps_every_name_and_id() {
        // Room reserved before, between and after names: none is lost or renumbered, and
        // the names interned into the reserved room are found.
        let mut base = Symbols::default();
        base.intern("ego");
        let mut own = base.freeze().clone();
        own.intern("car_1");
        own.reserve(100);
        let ids: Vec<Sym> = (0..300)
            .map(|i| own.intern(&format!("car_{i}_at_f_1")))
            .collect();
        own.reserve(0);
        own.reserve(1000);
        assert_eq!(own.get("ego"), Some(0));
        assert_eq!(own.get("car_1"), Some(1));
        for (i, &id) in ids.iter().enumerate() {
            assert_eq!(id, 2 + i as Sym);
            assert_eq!(own.get(&format!("car_{i}_at_f_1")), Some(id));
            assert_eq!(own.name(id), format!("car_{i}_at_f_1"));
        }
        assert_eq!(own.len(), 302);
    }

    #[test]
    fn symbols_find_every_name_through_growth_in_both_tables() {
        // Names that share prefixes and lengths, the empty name and non-ASCII text; the
        // template and a clone's own table each grow many times on the way.
        let names: Vec<String> = (0..3000)
            .map(|i| match i % 4 {
                0 => format!("car_{i}"),
                1 => format!("car_{i}_at_f_{}", i % 5),
                2 => format!("lane_{}", i / 4),
                _ => format!("ß{i}é"),
            })
            .chain([String::new()])
            .collect();
        let (template, scene) = names.split_at(1500);
        let mut base = Symbols::default();
        for (i, n) in template.iter().enumerate() {
            assert_eq!(base.intern(n), i as Sym, "{n}");
        }
        let base = base.freeze();
        let mut own = base.clone();
        for (i, n) in scene.iter().enumerate() {
            assert_eq!(own.intern(n), (1500 + i) as Sym, "{n}");
        }
        for (i, n) in names.iter().enumerate() {
            assert_eq!(own.intern(n), i as Sym, "interned again: {n}");
            assert_eq!(own.get(n), Some(i as Sym), "{n}");
            assert_eq!(own.name(i as Sym), n);
        }
        assert_eq!(own.len(), names.len());
        assert_eq!(base.get(&scene[0]), None);
        assert_eq!(own.get("car_1_at_f_2"), None, "a name never interned");
        let refrozen = own.freeze();
        for (i, n) in names.iter().enumerate() {
            assert_eq!(refrozen.get(n), Some(i as Sym), "{n}");
        }
    }

    #[test]
    fn dense_and_hashed_row_indexes_agree() {
        let mut dense = Relation {
            index: RowIndex::Dense(Vec::new()),
            ..Relation::default()
        };
        let mut hash = Relation::default();
        for x in [7u64, 0, 3, 7, 100, 0] {
            let row = [x, 0];
            assert_eq!(dense.insert(row), hash.insert(row), "{row:?}");
        }
        for x in [0u64, 1, 3, 7, 99, 100, 101, u64::MAX] {
            assert_eq!(dense.find(&[x, 0]), hash.find(&[x, 0]), "{x}");
        }
        assert_eq!(dense.find(&[7, 0]), Some(0));
        assert_eq!(dense.find(&[7, 1]), None, "a class row has 0 in column 1");
    }

    #[test]
    fn by_subject_and_hashed_row_indexes_agree() {
        let mut chains = Relation {
            index: RowIndex::BySubject(SymbolChains::default()),
            ..Relation::default()
        };
        let mut hash = Relation::default();
        // Subject 3 gets two values (an inconsistent functional property), then a repeat.
        let input = [
            [3u64, 10],
            [0, 11],
            [3, 12],
            [9, 10],
            [3, 10],
            [0, 11],
            [3, 12],
        ];
        for row in input {
            assert_eq!(chains.insert(row), hash.insert(row), "{row:?}");
        }
        assert_eq!(chains.rows, hash.rows);
        for a in 0..12u64 {
            for b in 9..14u64 {
                assert_eq!(chains.find(&[a, b]), hash.find(&[a, b]), "{a} {b}");
            }
        }
        assert_eq!(chains.find(&[u64::MAX, 10]), None);
    }

    #[test]
    fn kind_errors_are_the_errors_of_encoding_such_a_fact() {
        let rb = crate::text::parse_rule_base("class Car\nobject near\ndata speed").unwrap();
        let shaped = |kind: PredKind| match kind {
            PredKind::Class => vec![Value::Ind("a".into())],
            PredKind::ObjectProperty => vec![Value::Ind("a".into()), Value::Ind("b".into())],
            PredKind::DataProperty => vec![Value::Ind("a".into()), Value::Num(1.0)],
        };
        let kinds = [
            PredKind::Class,
            PredKind::ObjectProperty,
            PredKind::DataProperty,
        ];
        for p in 0..3 {
            for kind in kinds {
                let mut symbols = Symbols::default();
                let encoded = encode_fact(&rb, &mut symbols, PredId(p), &shaped(kind));
                assert_eq!(
                    kind_error(&rb, PredId(p), kind),
                    encoded.err(),
                    "{p} {kind:?}"
                );
            }
        }
    }

    #[test]
    fn chains_built_in_a_batch_equal_chains_linked_one_by_one() {
        let keys = [3u64, 0, 3, 5, 0, 3, 7, 5];
        let mut linked = SymbolChains::default();
        for (i, &k) in keys.iter().enumerate() {
            linked.link(k, i as u32);
        }
        let batch = SymbolChains::from_keys(keys.iter().copied(), 8);
        for k in 0..9 {
            let rows: Vec<u32> = batch.rows(k).collect();
            assert_eq!(rows, linked.rows(k).collect::<Vec<_>>(), "key {k}");
            let want: Vec<u32> = (0..keys.len() as u32)
                .filter(|&i| keys[i as usize] == k)
                .collect();
            assert_eq!(rows, want, "key {k}");
        }
        // Appending after a batch build keeps the order (the heads' last rows are right).
        let mut batch = batch;
        batch.link(3, keys.len() as u32);
        assert_eq!(batch.rows(3).collect::<Vec<_>>(), [0, 2, 5, 8]);
    }

    #[test]
    fn records_are_found_by_fact_in_the_order_recorded() {
        let rb = crate::text::parse_rule_base("class Car\nobject near").unwrap();
        let relations = || {
            vec![
                Relation {
                    rows: vec![[0, 0], [1, 0], [2, 0]],
                    first_rule: vec![NO_RULE, 5, 5],
                    first_derivation: vec![NO_ROW, 0, 3],
                    ..Relation::default()
                },
                Relation {
                    rows: vec![[0, 1], [1, 2]],
                    first_rule: vec![2, NO_RULE],
                    first_derivation: vec![1, NO_ROW],
                    ..Relation::default()
                },
            ]
        };
        // Heads interleaved, one fact with three derivations, one asserted fact with none.
        let mut log = DerivationLog::default();
        for (f, rule) in [
            (fact(0, 1), 5),
            (fact(1, 0), 2),
            (fact(0, 1), 7),
            (fact(0, 2), 5),
            (fact(1, 0), 3),
            (fact(0, 1), 9),
        ] {
            // Rule 5 has one premise, a `near` fact; the log keeps its row alone.
            let premise_rows: &[u32] = if rule == 5 { &[1] } else { &[] };
            log.push(f, RuleId(rule), premise_rows, &[u64::from(rule)]);
        }
        let mut table: Vec<Box<[PredId]>> = vec![Box::new([]); 10];
        table[5] = Box::new([PredId(1)]);
        let premise_preds = PremisePreds::Shared(table.into());
        // The extra pairs in the order found, each with its record; one derivation per pair,
        // so `FirstPerRule` (which reads the records) and `Full` (which links the log) agree.
        let pair = |f, rule, record| ExtraPair {
            fact: f,
            rule: RuleId(rule),
            record,
        };
        let extra = vec![
            pair(fact(0, 1), 7, 2),
            pair(fact(1, 0), 3, 4),
            pair(fact(0, 1), 9, 5),
        ];
        for level in [ProvenanceLevel::FirstPerRule, ProvenanceLevel::Full] {
            let c = Closure::from_parts(
                &rb,
                level,
                Symbols::default(),
                relations(),
                extra.clone(),
                log.clone(),
                premise_preds.clone(),
            );
            records_by_fact(&c);
            let premises_of = |f| {
                c.derivations_of(f)
                    .map(|d| d.premises.to_vec())
                    .collect::<Vec<_>>()
            };
            assert_eq!(premises_of(fact(0, 2)), [vec![fact(1, 1)]]);
            assert_eq!(premises_of(fact(1, 0)), [vec![], vec![]]);
        }
    }

    fn records_by_fact(c: &Closure) {
        let rules_of = |f| {
            c.derivations_of(f)
                .map(|d| (d.rule.0, d.bindings.to_vec()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            rules_of(fact(0, 1)),
            [(5, vec![5]), (7, vec![7]), (9, vec![9])]
        );
        assert_eq!(rules_of(fact(1, 0)), [(2, vec![2]), (3, vec![3])]);
        assert_eq!(rules_of(fact(0, 2)), [(5, vec![5])]);
        assert_eq!(rules_of(fact(0, 0)), []);
        assert_eq!(rules_of(fact(1, 1)), []);
        assert_eq!(rules_of(fact(1, 7)), [], "a row past the relation");
        assert_eq!(
            rules_of(fact(0, 3)),
            [],
            "a row past the relation, not the next one's"
        );
        assert_eq!(rules_of(fact(5, 0)), [], "a predicate past the rule base");
        let ids = |v: Vec<RuleId>| v.into_iter().map(|r| r.0).collect::<Vec<_>>();
        assert_eq!(ids(c.rules_for(fact(0, 1))), [5, 7, 9]);
        assert_eq!(ids(c.rules_for(fact(1, 0))), [2, 3]);
        assert_eq!(ids(c.rules_for(fact(0, 0))), Vec::<u32>::new());
        assert_eq!(ids(c.rules_for(fact(0, 3))), Vec::<u32>::new());
    }

    /// The premise table of the lazy-rule tests: rules 3, 4 and 7 are `C(x) :- P(x, y)`.
    fn lazy_rules_read_p() -> PremisePreds {
        const P: &[PredId] = &[PredId(1)];
        PremisePreds::Static(&[&[], &[], &[], P, P, &[], &[], P])
    }

    #[test]
    fn late_rule_pairs_skip_what_the_engine_recorded() {
        // `C(x) :- P(x, y)`, late; rule 5 is another rule of C.
        const L: RuleId = RuleId(7);
        static LATE: [LazyTypingRule; 1] = [LazyTypingRule {
            rule: L,
            head: PredId(0),
            body: PredId(1),
            cols: [0, 0],
            arity: 1,
            vars: 2,
            binds: [0, 1],
            rows: LazyRows::Derived,
        }];
        let rb = crate::text::parse_rule_base("class C\nobject P").unwrap();
        let closure = |level| {
            let mut c = Relation::default();
            for x in [1u64, 2, 3] {
                c.insert([x, 0]);
            }
            c.asserted = 3;
            // C(1): first rule L (its early copy); C(2): asserted, no rule; C(3): rule 5.
            c.first_rule = vec![L.0, NO_RULE, 5];
            let mut p = Relation::default();
            for row in [[1u64, 10], [1, 11], [2, 12], [3, 13], [3, 14]] {
                p.insert(row);
            }
            p.asserted = 1;
            p.first_rule = vec![NO_RULE; 5];
            // The early copy's pair with C(3), from an asserted row.
            let extra = vec![ExtraPair {
                fact: fact(0, 2),
                rule: L,
                record: NO_ROW,
            }];
            Closure::from_parts(
                &rb,
                level,
                Symbols::default(),
                vec![c, p],
                extra,
                DerivationLog::default(),
                lazy_rules_read_p(),
            )
            .with_lazy_typing_rules(&LATE)
        };
        let ids = |v: Vec<RuleId>| v.into_iter().map(|r| r.0).collect::<Vec<_>>();
        for level in [ProvenanceLevel::RulesPerFact, ProvenanceLevel::FirstPerRule] {
            let c = closure(level);
            assert_eq!(ids(c.rules_for(fact(0, 0))), [7], "{level:?}");
            assert_eq!(ids(c.rules_for(fact(0, 1))), [7], "{level:?}");
            assert_eq!(ids(c.rules_for(fact(0, 2))), [5, 7], "{level:?}");
        }
        let c = closure(ProvenanceLevel::FirstPerRule);
        let of = |f| {
            c.derivations_of(f)
                .map(|d| (d.rule.0, d.premises.to_vec(), d.bindings.to_vec()))
                .collect::<Vec<_>>()
        };
        assert_eq!(of(fact(0, 1)), [(7, vec![fact(1, 2)], vec![2, 12])]);
        assert_eq!(of(fact(0, 0)), [], "the engine's first rule: no new pair");
        assert_eq!(of(fact(0, 2)), [], "the early copy's pair: no new pair");
        assert_eq!(c.derivations().count(), 1);
        // `Full` and `Off` keep what the engine recorded.
        let full = closure(ProvenanceLevel::Full);
        assert_eq!(ids(full.rules_for(fact(0, 1))), Vec::<u32>::new());
        assert_eq!(full.derivations().count(), 0);
    }

    #[test]
    fn lazy_pairs_of_a_class_stratum_follow_its_rule_order() {
        // `C(x) :- P(x, y)` as rule L (an early copy over asserted rows, and its late copy over
        // derived ones) and rule M over every row, in that stratum order. The engine recorded
        // only the derivations that added a fact: C(2) and C(3) by L, C(4) by M; C(1) is
        // asserted.
        const L: RuleId = RuleId(3);
        const M: RuleId = RuleId(4);
        const fn lazy(rule: RuleId, rows: LazyRows) -> LazyTypingRule {
            LazyTypingRule {
                rule,
                head: PredId(0),
                body: PredId(1),
                cols: [0, 0],
                arity: 1,
                vars: 2,
                binds: [0, 1],
                rows,
            }
        }
        static LAZY: [LazyTypingRule; 3] = [
            lazy(L, LazyRows::Asserted),
            lazy(M, LazyRows::All),
            lazy(L, LazyRows::Derived),
        ];
        let rb = crate::text::parse_rule_base("class C\nobject P").unwrap();
        let closure = |level| {
            let mut c = Relation::default();
            for x in [1u64, 2, 3, 4] {
                c.insert([x, 0]);
            }
            c.asserted = 1;
            c.first_rule = vec![NO_RULE, L.0, L.0, M.0];
            let mut p = Relation::default();
            for row in [[1u64, 10], [2, 11], [3, 12], [1, 13], [4, 14]] {
                p.insert(row);
            }
            p.asserted = 3;
            p.first_rule = vec![NO_RULE; 5];
            Closure::from_parts(
                &rb,
                level,
                Symbols::default(),
                vec![c, p],
                Vec::new(),
                DerivationLog::default(),
                lazy_rules_read_p(),
            )
            .with_lazy_typing_rules(&LAZY)
        };
        let ids = |v: Vec<RuleId>| v.into_iter().map(|r| r.0).collect::<Vec<_>>();
        for level in [ProvenanceLevel::RulesPerFact, ProvenanceLevel::FirstPerRule] {
            let c = closure(level);
            for row in 0..4 {
                assert_eq!(
                    ids(c.rules_for(fact(0, row))),
                    [3, 4],
                    "{level:?}, C row {row}"
                );
            }
        }
        let c = closure(ProvenanceLevel::FirstPerRule);
        let of = |f| {
            c.derivations_of(f)
                .map(|d| (d.rule.0, d.premises.get(0).expect("one premise").row))
                .collect::<Vec<_>>()
        };
        // C(1): both rules on its first row; L's late copy does not repeat L's pair.
        assert_eq!(of(fact(0, 0)), [(3, 0), (4, 0)]);
        assert_eq!(of(fact(0, 1)), [(4, 1)], "L added C(2): only M's pair");
        assert_eq!(of(fact(0, 2)), [(4, 2)]);
        assert_eq!(
            of(fact(0, 3)),
            [(3, 4)],
            "M added C(4); L's pair from a derived row"
        );
        assert_eq!(c.derivations().count(), 5);
    }

    #[test]
    fn row_table_finds_what_it_stores_through_growth_and_collisions() {
        // Small symbol pairs (the common key), both orders of a pair, numbers' bit patterns,
        // and the extremes; a table that starts empty grows many times on the way.
        let mut input: Vec<Row> = (0..64u64)
            .flat_map(|a| (0..64u64).map(move |b| [a, b]))
            .collect();
        input.extend([[u64::MAX, u64::MAX], [u64::MAX, 0], [0, u64::MAX]]);
        input.extend((0..100).map(|i| [7, num_raw(i as f64 * 0.25)]));
        let repeats: Vec<Row> = input.iter().step_by(3).copied().collect();
        let mut t = RowTable::default();
        let mut rows: Vec<Row> = Vec::new();
        let mut reference = std::collections::HashMap::new();
        for row in input.iter().chain(&repeats) {
            let id = rows.len() as u32;
            let expected = match reference.get(row) {
                Some(&old) => Err(old),
                None => {
                    reference.insert(*row, id);
                    Ok(id)
                }
            };
            let got = t.insert(&rows, *row, id);
            assert_eq!(got, expected, "{row:?}");
            if got.is_ok() {
                rows.push(*row);
            }
        }
        assert_eq!(t.len(), reference.len());
        for (row, id) in &reference {
            assert_eq!(t.get(&rows, row), Some(*id), "{row:?}");
        }
        for row in [[64u64, 0], [0, 64], [1, u64::MAX], [8, num_raw(0.25)]] {
            assert_eq!(t.get(&rows, &row), None, "{row:?}");
        }
        assert_eq!(RowTable::default().get(&rows, &[0, 0]), None);
        let mut sized = RowTable::with_capacity(10);
        let mut r = Vec::new();
        assert_eq!(sized.insert(&r, [1, 2], 0), Ok(0));
        r.push([1, 2]);
        assert_eq!(sized.insert(&r, [2, 1], 1), Ok(1));
        r.push([2, 1]);
        assert_eq!(sized.insert(&r, [1, 2], 2), Err(0));
    }

    #[test]
    fn an_emptied_row_table_forgets_every_earlier_row() {
        // Each round empties the table and stores other rows under the ids the last round's
        // rows had, some of them the same rows: nothing from before may be found or take a
        // slot, in any round, growth included, whether the emptyings write the slots or not
        // (a table emptied by epochs would wrap around within the 600).
        let mut t = RowTable::with_capacity(8);
        let mut last: Vec<Row> = Vec::new();
        for round in 0..600u64 {
            t.clear_with_room(if round % 7 == 0 { 40 } else { 8 });
            let live = |t: &RowTable| t.0.slots.iter().filter(|s| !s.is_free()).count();
            assert!(t.is_empty());
            assert_eq!(live(&t), 0, "round {round}: slots of an earlier round live");
            // The first round's rows are never stored again, and most rounds store none.
            let (first, n) = match round {
                0 => (1000, 20),
                r if r % 10 == 0 || r > 250 => (0, r % 30 + 1),
                _ => (0, 0),
            };
            let rows: Vec<Row> = (0..n).map(|i| [i + round % 3 + first, round % 5]).collect();
            let mut stored: Vec<Row> = Vec::new();
            for row in &rows {
                let id = stored.len() as u32;
                assert_eq!(t.insert(&stored, *row, id), Ok(id), "round {round} {row:?}");
                stored.push(*row);
            }
            for (id, row) in stored.iter().enumerate() {
                assert_eq!(t.get(&stored, row), Some(id as u32), "round {round}");
            }
            for row in last.iter().filter(|r| !stored.contains(r)) {
                assert_eq!(t.get(&stored, row), None, "round {round} {row:?}");
            }
            assert_eq!(t.len(), stored.len());
            assert_eq!(live(&t), stored.len(), "round {round}");
            last = stored;
        }
    }
}
