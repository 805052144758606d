//! The adapter's output: initial facts F_s, written to a [`FactSink`]. Two sinks: the
//! name-based [`SceneFacts`] (for inspection, N-Triples and the IR facts of any rule base), and
//! [`EngineFacts`], which encodes each fact straight into a reasoning engine's rows (the
//! per-scene path: no owned names per fact).

use drkl_ir::closure::{kind_error, num_raw, Engine, FactError};
use drkl_ir::{Fact, PredId, PredKind, RuleBase, Value};
use rustc_hash::FxHashMap;
use std::cell::Cell;
use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

/// An individual as a sink knows it, from [`FactSink::individual`]: facts take handles, so a
/// name is interned once however many facts mention it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Ind(u64);

/// What names an individual in a fact: a name, interned by the sink at each use, or a
/// [`Named`], interned at its first.
pub trait Individual: Copy {
    fn name(&self) -> &str;
    fn handle<S: FactSink + ?Sized>(self, sink: &mut S) -> Ind;
    /// The name as a shared string, for the names kept for evidence.
    fn shared(&self) -> Arc<str> {
        Arc::from(self.name())
    }
}

impl Individual for &str {
    fn name(&self) -> &str {
        self
    }
    fn handle<S: FactSink + ?Sized>(self, sink: &mut S) -> Ind {
        sink.individual(self)
    }
}

impl Individual for &String {
    fn name(&self) -> &str {
        self
    }
    fn handle<S: FactSink + ?Sized>(self, sink: &mut S) -> Ind {
        sink.individual(self)
    }
}

/// A name that keeps its handle after the first fact that mentions it: the adapter's
/// entities, states, lanes and frames, each named in dozens of facts. One adapter run writes
/// to one sink, so the handle it keeps is always that sink's. The name is shared: the names
/// kept for evidence ([`SceneNames`]) and the events that mention a state hold the same string
/// rather than a copy each.
#[derive(Debug, Clone, PartialEq)]
pub struct Named {
    name: Arc<str>,
    handle: Cell<Option<Ind>>,
}

impl Named {
    pub fn new(name: &str) -> Self {
        Named {
            name: Arc::from(name),
            handle: Cell::new(None),
        }
    }

    pub fn as_str(&self) -> &str {
        &self.name
    }
}

impl std::ops::Deref for Named {
    type Target = str;
    fn deref(&self) -> &str {
        &self.name
    }
}

impl std::fmt::Display for Named {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name)
    }
}

impl Individual for &Named {
    fn name(&self) -> &str {
        &self.name
    }
    fn shared(&self) -> Arc<str> {
        self.name.clone()
    }
    fn handle<S: FactSink + ?Sized>(self, sink: &mut S) -> Ind {
        match self.handle.get() {
            Some(h) => h,
            None => {
                let h = sink.individual(&self.name);
                self.handle.set(Some(h));
                h
            }
        }
    }
}

/// Where the adapter writes what it asserts. Predicate names are the ontology's local names;
/// numbers are finite SI values (the adapter never passes anything else).
pub trait FactSink {
    /// The handle of the individual `name`: the same handle for the same name.
    fn individual(&mut self, name: &str) -> Ind;
    /// `class(ind)`.
    fn class_fact(&mut self, class: &'static str, ind: Ind);
    /// `prop(s, o)` between two individuals.
    fn object_fact(&mut self, prop: &'static str, s: Ind, o: Ind);
    /// `prop(s, x)` with a number.
    fn data_fact(&mut self, prop: &'static str, s: Ind, x: f64);
    /// Where the names evidence needs are recorded.
    fn names(&mut self) -> &mut SceneNames;
    /// The first data fact whose number was not finite, `(predicate, value)`: left out, and
    /// reported by [`super::scene_facts_into`] (a broken contract, never a silent loss).
    fn not_finite(&self) -> Option<(&'static str, f64)>;

    /// `class(ind)`.
    #[inline(always)]
    fn class(&mut self, class: &'static str, ind: impl Individual) {
        let i = ind.handle(self);
        self.class_fact(class, i);
    }
    /// `prop(s, o)` between two individuals.
    #[inline(always)]
    fn object(&mut self, prop: &'static str, s: impl Individual, o: impl Individual) {
        let (s, o) = (s.handle(self), o.handle(self));
        self.object_fact(prop, s, o);
    }
    /// `prop(s, x)` with a number.
    #[inline(always)]
    fn data(&mut self, prop: &'static str, s: impl Individual, x: f64) {
        let s = s.handle(self);
        self.data_fact(prop, s, x);
    }
    /// The display name of an entity individual (`car_12` → `car 12`), for descriptions.
    fn display(&mut self, entity: &str, name: String) {
        self.names().display.insert(entity.to_string(), name);
    }
    /// Asserts `has_state(entity, state)` and `at_frame(state, frame)`, and records them.
    fn state_of(
        &mut self,
        entity: impl Individual,
        state: impl Individual,
        frame: impl Individual,
    ) {
        self.object("has_state", entity, state);
        self.object("at_frame", state, frame);
        self.names()
            .states
            .insert(state.shared(), (entity.shared(), frame.shared()));
    }
    /// The current frame's individual.
    fn current_frame(&mut self, frame: &str) {
        self.names().current_frame = frame.to_string();
    }
}

/// How evidence names individuals, as the adapter knows them (hashed: only looked up, never
/// listed in order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SceneNames {
    /// Entity → display name.
    pub display: FxHashMap<String, String>,
    /// State → (entity, frame), shared with the adapter's [`Named`] individuals.
    pub states: FxHashMap<Arc<str>, (Arc<str>, Arc<str>)>,
    pub current_frame: String,
}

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
    /// Display names, the entity and frame of each state, the current frame.
    pub names: SceneNames,
    /// The names behind [`Ind`] handles, and each name's handle.
    individual_names: Vec<String>,
    individuals: FxHashMap<String, u32>,
    /// The first data fact whose number was not finite (a broken contract), if any.
    not_finite: Option<(&'static str, f64)>,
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

impl FactSink for SceneFacts {
    fn individual(&mut self, name: &str) -> Ind {
        if let Some(&i) = self.individuals.get(name) {
            return Ind(i as u64);
        }
        let i = self.individual_names.len() as u32;
        self.individual_names.push(name.to_string());
        self.individuals.insert(name.to_string(), i);
        Ind(i as u64)
    }

    fn class_fact(&mut self, class: &'static str, ind: Ind) {
        let ind = self.ind_arg(ind);
        self.facts.push(SceneFact {
            pred: class,
            args: vec![ind],
        });
    }

    fn object_fact(&mut self, prop: &'static str, s: Ind, o: Ind) {
        let args = vec![self.ind_arg(s), self.ind_arg(o)];
        self.facts.push(SceneFact { pred: prop, args });
    }

    /// A data value. A non-finite number breaks the contract (validation bounds the scene's
    /// numbers so that none arises): it is not asserted but kept for [`FactSink::not_finite`].
    fn data_fact(&mut self, prop: &'static str, s: Ind, x: f64) {
        if x.is_finite() {
            let args = vec![self.ind_arg(s), Arg::Num(x)];
            self.facts.push(SceneFact { pred: prop, args });
        } else {
            self.not_finite.get_or_insert((prop, x));
        }
    }

    fn not_finite(&self) -> Option<(&'static str, f64)> {
        self.not_finite
    }

    fn names(&mut self) -> &mut SceneNames {
        &mut self.names
    }
}

impl SceneFacts {
    fn ind_arg(&self, ind: Ind) -> Arg {
        Arg::Ind(self.individual_names[ind.0 as usize].clone())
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

/// A predicate as the sink resolved it against the engine's rule base.
#[derive(Debug, Clone, Copy)]
enum Resolved {
    Pred(PredId),
    /// The rule base lacks the name: left out, reported.
    Missing,
    /// The rule base has it with another kind: refused, reported as an error.
    Refused,
}

/// A sink that encodes every fact into rows of a reasoning engine (its symbol table interns
/// the names), checking each predicate's kind once. Facts over predicates the rule base lacks
/// are left out and named by [`EngineFacts::finish`], as [`SceneFacts::to_ir`] does.
pub struct EngineFacts<'e, E: Engine> {
    engine: &'e mut E,
    /// By the name's address: the adapter passes string literals, so hashing the pointer
    /// finds a predicate without hashing its name (equal names at two addresses only cost a
    /// second entry).
    preds: FxHashMap<(usize, usize), Resolved>,
    /// A direct-mapped cache in front of `preds`: a scene asserts thousands of facts over a
    /// hundred predicates, and a slot compare is a fraction of a map lookup.
    recent: Box<[((usize, usize), Resolved); RECENT_SLOTS]>,
    missing: BTreeSet<&'static str>,
    refused: Option<FactError>,
    not_finite: Option<(&'static str, f64)>,
    names: SceneNames,
}

/// Slots of [`EngineFacts`]'s predicate cache (a power of two).
const RECENT_SLOTS: usize = 256;

impl<'e, E: Engine> EngineFacts<'e, E> {
    pub fn new(engine: &'e mut E) -> Self {
        EngineFacts {
            engine,
            preds: FxHashMap::default(),
            recent: Box::new([((0, 0), Resolved::Missing); RECENT_SLOTS]),
            missing: BTreeSet::new(),
            refused: None,
            not_finite: None,
            names: SceneNames::default(),
        }
    }

    /// The names for evidence and the predicates left out; an error when the rule base has a
    /// predicate of the contract with another kind (class / object / data property).
    pub fn finish(self) -> Result<(SceneNames, Option<UnknownPredicates>), FactError> {
        match self.refused {
            Some(e) => Err(e),
            None => Ok((
                self.names,
                (!self.missing.is_empty()).then_some(UnknownPredicates(self.missing)),
            )),
        }
    }

    /// A predicate from the slot its name's address hashes to; the rest is out of line, so
    /// that the per-fact path stays a few instructions.
    #[inline]
    fn resolve(&mut self, name: &'static str, kind: PredKind) -> Option<PredId> {
        let key = (name.as_ptr() as usize, name.len());
        // The slot: the top bits of the address after a multiplicative hash.
        let slot = ((key.0 as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            >> (64 - RECENT_SLOTS.ilog2())) as usize;
        match self.recent[slot] {
            (k, Resolved::Pred(id)) if k == key => Some(id),
            _ => self.resolve_slow(name, key, slot, kind),
        }
    }

    #[cold]
    #[inline(never)]
    fn resolve_slow(
        &mut self,
        name: &'static str,
        key: (usize, usize),
        slot: usize,
        kind: PredKind,
    ) -> Option<PredId> {
        let resolved = match self.recent[slot] {
            (k, r) if k == key => r,
            _ => {
                let r = self.resolve_by_map(name, key, kind);
                self.recent[slot] = (key, r);
                r
            }
        };
        match resolved {
            Resolved::Pred(id) => Some(id),
            Resolved::Missing => {
                self.missing.insert(name);
                None
            }
            Resolved::Refused => None,
        }
    }

    /// [`EngineFacts::resolve`] through the map of every name seen, and the rule base for a
    /// new one.
    fn resolve_by_map(
        &mut self,
        name: &'static str,
        key: (usize, usize),
        kind: PredKind,
    ) -> Resolved {
        match self.preds.get(&key) {
            Some(&r) => r,
            None => {
                let r = match self.engine.pred_by_name(name) {
                    None => Resolved::Missing,
                    Some(id) => match kind_error(self.engine.rule_base(), id, kind) {
                        None => Resolved::Pred(id),
                        Some(e) => {
                            self.refused.get_or_insert(e);
                            Resolved::Refused
                        }
                    },
                };
                self.preds.insert(key, r);
                r
            }
        }
    }
}

impl<E: Engine> FactSink for EngineFacts<'_, E> {
    fn individual(&mut self, name: &str) -> Ind {
        Ind(self.engine.intern(name) as u64)
    }

    fn class_fact(&mut self, class: &'static str, ind: Ind) {
        if let Some(p) = self.resolve(class, PredKind::Class) {
            self.engine.insert_row(p, [ind.0, 0]);
        }
    }

    fn object_fact(&mut self, prop: &'static str, s: Ind, o: Ind) {
        if let Some(p) = self.resolve(prop, PredKind::ObjectProperty) {
            self.engine.insert_row(p, [s.0, o.0]);
        }
    }

    fn data_fact(&mut self, prop: &'static str, s: Ind, x: f64) {
        if !x.is_finite() {
            // A broken contract: kept for `not_finite`, never a silently missing fact.
            self.not_finite.get_or_insert((prop, x));
            return;
        }
        if let Some(p) = self.resolve(prop, PredKind::DataProperty) {
            self.engine.insert_row(p, [s.0, num_raw(x)]);
        }
    }

    fn names(&mut self) -> &mut SceneNames {
        &mut self.names
    }

    fn not_finite(&self) -> Option<(&'static str, f64)> {
        self.not_finite
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_named_individual_and_its_name_give_the_same_facts() {
        let state = Named::new("car_1_at_f0");
        let mut by_handle = SceneFacts::default();
        by_handle.class("State", &state);
        by_handle.data("speed", &state, 3.0);
        by_handle.object("at_frame", &state, "f0");
        let mut by_name = SceneFacts::default();
        by_name.class("State", "car_1_at_f0");
        by_name.data("speed", "car_1_at_f0", 3.0);
        by_name.object("at_frame", "car_1_at_f0", "f0");
        assert_eq!(by_handle.facts, by_name.facts);
        assert_eq!(
            by_handle.facts[2].args,
            vec![Arg::Ind("car_1_at_f0".into()), Arg::Ind("f0".into())]
        );
        // One handle per name, however it is named.
        assert_eq!(by_name.individual("f0"), by_name.individual("f0"));
        assert_ne!(by_name.individual("f0"), by_name.individual("f_1"));
        assert_eq!(by_handle.individual_names.len(), 2);
    }

    /// A number that is not finite is a broken contract: both sinks leave the fact out and
    /// keep the first for `scene_facts_into` to report, rather than lose it silently.
    #[test]
    fn a_number_that_is_not_finite_is_reported_by_both_sinks() {
        let mut facts = SceneFacts::default();
        facts.data("speed", "car_1_at_f0", 3.0);
        facts.data("route_s", "car_1_at_f0", f64::NAN);
        facts.data("speed", "car_2_at_f0", f64::INFINITY);
        assert_eq!(facts.facts.len(), 1);
        let (pred, value) = facts.not_finite().expect("reported");
        assert_eq!(pred, "route_s");
        assert!(value.is_nan());

        let rb = drkl_ir::text::parse_rule_base("data speed route_s").unwrap();
        let mut engine = drkl_ir::interp::Interpreter::new(&rb).unwrap();
        let mut sink = EngineFacts::new(&mut engine);
        sink.data("speed", "car_1_at_f0", 3.0);
        sink.data("route_s", "car_1_at_f0", f64::NEG_INFINITY);
        sink.data("speed", "car_2_at_f0", f64::NAN);
        assert_eq!(sink.not_finite(), Some(("route_s", f64::NEG_INFINITY)));
        // The finite fact went in; nothing else is refused.
        assert!(sink.finish().is_ok());
        let closure = engine.run(drkl_ir::closure::ProvenanceLevel::Off);
        assert_eq!(closure.len(), 1);
        // What `scene_facts_into` makes of a sink's report.
        insta::assert_snapshot!(crate::SceneError::NotFinite {
            file: "scene.json".into(),
            pred: pred.into(),
            value,
        }
        .to_string());
    }
}
