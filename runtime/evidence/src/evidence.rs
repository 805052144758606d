//! Evidence extraction: closure → Z_s = ⟨events E_s, {(poses_risk_to(e_i, e_j), rule r)}⟩.
//!
//! Events are the classes that event rules conclude about the current frame's states (and
//! about non-state individuals such as occluded regions); risks are one entry per risk
//! relation and per risk rule deriving it, with the rule's risk type, category, its
//! description rendered with that derivation's bindings, and the chain of rules behind it.

use crate::naming::Naming;
use drkl_ir::bindings::Bindings;
use drkl_ir::closure::{Closure, FactRef, Sym};
use drkl_ir::{PredKind, RuleBase, RuleId, RuleKind, TemplatePart, Value};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// The evidence format's version.
pub const EVIDENCE_VERSION: u32 = 1;

/// The risk relation's predicate name.
pub const RISK_PREDICATE: &str = "poses_risk_to";

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evidence {
    pub version: u32,
    pub scene: String,
    pub events: Vec<Event>,
    pub risks: Vec<Risk>,
}

/// A recognised event: an event class on an entity's state (or on another individual).
///
/// Its strings are shared (`Arc<str>`): a scene has hundreds of events, and they repeat a few
/// class names, entities and rule names, which a copy per event made most of evidence's
/// allocations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// The event class (`HardBraking`).
    pub event: Arc<str>,
    /// Its words (`hard braking`).
    pub label: Arc<str>,
    /// The individual it is about (`car_7_at_f0`, `occ_1`).
    pub individual: Arc<str>,
    /// The entity, for a state (`car_7`); otherwise the individual.
    pub entity: Arc<str>,
    /// The entity's display name (`car 7`).
    pub entity_name: Arc<str>,
    /// The frame of a state (`f0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame: Option<Arc<str>>,
    /// The event rules that conclude it (shared by the events that the same rules conclude).
    pub rules: Arc<[Arc<str>]>,
}

/// One (risk relation, rule) pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Risk {
    pub source: String,
    pub target: String,
    pub source_name: String,
    pub target_name: String,
    pub rule: String,
    pub risk_type: String,
    pub category: String,
    /// The rule's description template rendered with this derivation's bindings.
    pub description: String,
    /// The DSL rules along the derivation (premises first, the risk rule last).
    pub chain: Vec<String>,
}

/// What to extract.
#[derive(Debug, Clone, Default)]
pub struct ExtractOptions {
    /// Events on history frames too (by default only the current frame's).
    pub all_frames: bool,
}

/// What the events of every scene name, for one rule base: the classes event rules conclude
/// (the only classes an event can be of) with their names and labels, and the event rules'
/// names. [`extract_with`] takes it made once (the pipeline keeps one per rule base), where
/// every extraction made it again.
#[derive(Debug, Clone)]
pub struct EventVocabulary {
    /// By predicate id.
    classes: Vec<EventClass>,
    rule_names: FxHashMap<RuleId, Arc<str>>,
    /// Each event rule's name as a list of one, which most events share: looked up by the
    /// rule where a scene's own table of lists hashed the list.
    single_rules: FxHashMap<RuleId, Arc<[Arc<str>]>>,
}

#[derive(Debug, Clone)]
struct EventClass {
    pred: drkl_ir::PredId,
    name: Arc<str>,
    label: Arc<str>,
    /// The rank of `name` among the classes' names, for sorting events.
    rank: u32,
}

impl EventVocabulary {
    pub fn new(rb: &RuleBase) -> Self {
        let mut preds: Vec<drkl_ir::PredId> = rb
            .rules
            .iter()
            .filter(|r| r.kind == RuleKind::Event)
            .flat_map(|r| r.head.iter().map(|a| a.pred))
            .filter(|&p| rb.pred(p).kind == PredKind::Class)
            .collect();
        preds.sort();
        preds.dedup();
        let mut by_name: Vec<&str> = preds.iter().map(|&p| rb.pred(p).name.as_str()).collect();
        by_name.sort_unstable();
        let classes = preds
            .into_iter()
            .map(|pred| {
                let p = rb.pred(pred);
                let label = p.label.clone().unwrap_or_else(|| words(&p.name));
                EventClass {
                    pred,
                    name: Arc::from(p.name.as_str()),
                    label: Arc::from(label),
                    // Predicate names are distinct, so the position is the rank.
                    rank: by_name.partition_point(|n| *n < p.name.as_str()) as u32,
                }
            })
            .collect();
        let rule_names: FxHashMap<RuleId, Arc<str>> = rb
            .rule_ids()
            .filter(|&r| rb.rule(r).kind == RuleKind::Event)
            .map(|r| (r, Arc::from(rb.rule(r).name.as_str())))
            .collect();
        let single_rules = rule_names
            .iter()
            .map(|(&r, name)| (r, Arc::from([name.clone()])))
            .collect();
        EventVocabulary {
            classes,
            rule_names,
            single_rules,
        }
    }
}

/// Extracts Z_s from a closure computed with `ProvenanceLevel::FirstPerRule` or `Full` (the
/// same evidence: descriptions and chains read the first derivation of each (fact, rule)
/// pair; at lower levels they fall back to placeholder names).
pub fn extract(
    rb: &RuleBase,
    closure: &Closure,
    naming: &Naming,
    scene_id: &str,
    opts: &ExtractOptions,
) -> Evidence {
    extract_with(
        &EventVocabulary::new(rb),
        rb,
        closure,
        naming,
        scene_id,
        opts,
    )
}

/// [`extract`] with the rule base's [`EventVocabulary`] made already.
pub fn extract_with(
    vocab: &EventVocabulary,
    rb: &RuleBase,
    closure: &Closure,
    naming: &Naming,
    scene_id: &str,
    opts: &ExtractOptions,
) -> Evidence {
    Evidence {
        version: EVIDENCE_VERSION,
        scene: scene_id.to_string(),
        events: events(vocab, rb, closure, naming, opts),
        risks: risks(rb, closure, naming),
    }
}

fn events(
    vocab: &EventVocabulary,
    rb: &RuleBase,
    closure: &Closure,
    naming: &Naming,
    opts: &ExtractOptions,
) -> Vec<Event> {
    // What events share, made once: the names of each list of several rules (a list of one
    // is the vocabulary's), the entities and frames (by the address of their shared names,
    // each with a slot, for the display name and the sort) and the names of individuals that
    // are not states.
    let mut rule_lists: FxHashMap<Vec<RuleId>, Arc<[Arc<str>]>> = FxHashMap::default();
    let mut entities = TextSlots::default();
    let mut entity_names: Vec<Arc<str>> = Vec::new();
    let mut frames = TextSlots::default();
    let mut individuals: FxHashMap<Sym, Arc<str>> = FxHashMap::default();
    // Each state's names by its symbol, and whether its frame is shown: one name lookup per
    // state, where looking up each event fact's individual by name cost one per fact.
    let symbols = closure.symbols();
    let mut states = Vec::new();
    let mut state_by_symbol = vec![NOT_A_STATE; symbols.len()];
    for (s, e, frame) in naming.states() {
        if let Some(sym) = symbols.get(s) {
            state_by_symbol[sym as usize] = states.len() as u32;
            let shown = opts.all_frames || **frame == *naming.current_frame;
            states.push(((s, e, frame), shown));
        }
    }
    let mut out = Vec::with_capacity(EVENTS_SEEN.load(Ordering::Relaxed));
    // Per event: its entity's slot, 1 + its frame's slot (0: none), its class's rank.
    let mut sort_slots: Vec<(u32, u32, u32)> = Vec::with_capacity(out.capacity());
    let mut rules = Vec::new();
    for class in &vocab.classes {
        for f in closure.facts_of(class.pred) {
            // A class row's one column is an individual's symbol (most event facts are on
            // history frames and are skipped).
            let sym = closure.row(f)[0] as Sym;
            let state = match state_by_symbol.get(sym as usize) {
                Some(&i) if i != NOT_A_STATE => {
                    let (names, shown) = states[i as usize];
                    if !shown {
                        continue;
                    }
                    Some(names)
                }
                _ => None,
            };
            closure.rules_for_where_into(f, |r| rb.rule(r).kind == RuleKind::Event, &mut rules);
            if rules.is_empty() {
                continue;
            }
            let (individual, entity, frame) = match state {
                Some((s, e, f)) => (s.clone(), e.clone(), Some(f)),
                None => {
                    let ind = individuals
                        .entry(sym)
                        .or_insert_with(|| Arc::from(symbols.name(sym)))
                        .clone();
                    (ind.clone(), ind, None)
                }
            };
            let (entity_slot, new) = entities.slot(&entity);
            if new {
                entity_names.push(Arc::from(naming.display(&entity)));
            }
            let frame_slot = frame.map_or(0, |f| 1 + frames.slot(f).0);
            let rule_names = match rules.as_slice() {
                [one] => vocab.single_rules.get(one).cloned(),
                _ => rule_lists.get(rules.as_slice()).cloned(),
            };
            let rule_names = rule_names.unwrap_or_else(|| {
                let names: Arc<[Arc<str>]> = rules
                    .iter()
                    .map(|r| match vocab.rule_names.get(r) {
                        Some(name) => name.clone(),
                        None => Arc::from(rb.rule(*r).name.as_str()),
                    })
                    .collect();
                if rules.len() > 1 {
                    rule_lists.insert(rules.clone(), names.clone());
                }
                names
            });
            sort_slots.push((entity_slot, frame_slot, class.rank));
            out.push(Event {
                event: class.name.clone(),
                label: class.label.clone(),
                entity_name: entity_names[entity_slot as usize].clone(),
                individual,
                entity,
                frame: frame.cloned(),
                rules: rule_names,
            });
        }
    }
    // Sorted by the ranks of their texts: a scene's ~260 events name some 30 entities, a few
    // frames and event classes, so ranking those few texts and sorting integers beats the
    // ~2 000 string comparisons of sorting the events by text (and the same order: equal
    // texts rank the same). Each event's ranks and index are one integer, so the sort
    // compares integers and is stable; then each event is swapped into place once, where
    // sorting the events themselves would move a dozen words about at every step.
    let (entity_ranks, frame_ranks) = (entities.ranks(), frames.ranks());
    let mut keys: Vec<u128> = sort_slots
        .iter()
        .enumerate()
        .map(|(i, &(entity, frame, class))| {
            // No frame first.
            let frame = if frame == 0 {
                0
            } else {
                1 + u128::from(frame_ranks[frame as usize - 1])
            };
            u128::from(entity_ranks[entity as usize]) << 96
                | frame << 64
                | u128::from(class) << 32
                | i as u128
        })
        .collect();
    keys.sort_unstable();
    permute(&mut out, keys.into_iter().map(|k| k as u32).collect());
    EVENTS_SEEN.fetch_max(out.len(), Ordering::Relaxed);
    out
}

/// Distinct shared strings, each given a slot by its address the first time it is seen,
/// and the ranks of their texts by slot: equal texts rank the same whichever `Arc` holds
/// them. A few dozen strings per scene (entities, frames), looked up once per event.
#[derive(Default)]
struct TextSlots {
    by_address: FxHashMap<*const u8, u32>,
    /// By slot (holding each string keeps its address its own).
    texts: Vec<Arc<str>>,
}

impl TextSlots {
    /// The slot of `s`, and whether it is new.
    fn slot(&mut self, s: &Arc<str>) -> (u32, bool) {
        let next = self.texts.len() as u32;
        let slot = *self
            .by_address
            .entry(Arc::as_ptr(s).cast::<u8>())
            .or_insert(next);
        if slot == next {
            self.texts.push(s.clone());
        }
        (slot, slot == next)
    }

    /// The rank of each slot's text among all of theirs.
    fn ranks(&self) -> Vec<u32> {
        let mut by_text: Vec<(&str, u32)> = self
            .texts
            .iter()
            .enumerate()
            .map(|(i, t)| (&**t, i as u32))
            .collect();
        by_text.sort_unstable();
        let mut ranks = vec![0; self.texts.len()];
        let mut rank = 0;
        for (i, &(text, slot)) in by_text.iter().enumerate() {
            if i > 0 && by_text[i - 1].0 != text {
                rank += 1;
            }
            ranks[slot as usize] = rank;
        }
        ranks
    }
}

/// Puts `items[order[i]]` at `i` for every `i`, in place by swaps (`order` is a permutation):
/// an item already moved away is followed to where it went.
fn permute<T>(items: &mut [T], mut order: Vec<u32>) {
    debug_assert_eq!(items.len(), order.len());
    for i in 0..items.len() {
        let mut from = order[i];
        while (from as usize) < i {
            from = order[from as usize];
        }
        order[i] = from;
        items.swap(i, from as usize);
    }
}

/// The most events any scene had in this process: the next scene's list is made with that
/// room, as it grew through a dozen doublings of ~120-byte events otherwise. A hint only.
static EVENTS_SEEN: AtomicUsize = AtomicUsize::new(0);

/// No state: a symbol the adapter did not name as a state.
const NOT_A_STATE: u32 = u32::MAX;

fn risks(rb: &RuleBase, closure: &Closure, naming: &Naming) -> Vec<Risk> {
    let Some(pred) = rb.pred_by_name(RISK_PREDICATE) else {
        return vec![];
    };
    let mut out = Vec::new();
    for f in closure.facts_of(pred) {
        let fact = closure.fact(rb, f);
        let (Value::Ind(source), Value::Ind(target)) = (&fact.args[0], &fact.args[1]) else {
            continue;
        };
        for r in closure.rules_for(f) {
            let rule = rb.rule(r);
            if rule.kind != RuleKind::Risk {
                continue;
            }
            let derivation = closure.derivations_of(f).find(|d| d.rule == r);
            let description = match (&rule.meta.describe, derivation) {
                (Some(parts), Some(d)) => {
                    render_template(rb, closure, naming, r, parts, Some(d.bindings))
                }
                (Some(parts), None) => render_template(rb, closure, naming, r, parts, None),
                (None, _) => rule.meta.doc.clone().unwrap_or_default(),
            };
            let mut chain = Vec::new();
            if let Some(d) = derivation {
                let mut seen = BTreeSet::from([f]);
                for p in d.premises {
                    chain_of(closure, p, &mut seen, &mut chain);
                }
            }
            chain.push(r);
            let mut once = BTreeSet::new();
            chain.retain(|c| once.insert(*c));
            out.push(Risk {
                source: source.clone(),
                target: target.clone(),
                source_name: naming.display(source),
                target_name: naming.display(target),
                rule: rule.name.clone(),
                risk_type: rule.meta.risk_type.clone().unwrap_or_default(),
                category: rule.meta.category.clone().unwrap_or_default(),
                description,
                chain: chain
                    .into_iter()
                    .filter(|&c| rb.rule(c).kind != RuleKind::Axiom)
                    .map(|c| rb.rule(c).name.clone())
                    .collect(),
            });
        }
    }
    out.sort_by(|a, b| (&a.source, &a.target, &a.rule).cmp(&(&b.source, &b.target, &b.rule)));
    out
}

/// The rules behind a fact along the derivation that first added it (premises before
/// conclusions). Following only first derivations keeps the chain to the reasons the fact
/// holds, not every other way the ontology re-derives a premise (a domain axiom of
/// `poses_risk_to` would otherwise pull every risk rule into every chain).
fn chain_of(closure: &Closure, f: FactRef, seen: &mut BTreeSet<FactRef>, out: &mut Vec<RuleId>) {
    if !seen.insert(f) || closure.is_asserted(f) {
        return;
    }
    if let Some(d) = closure.derivations_of(f).next() {
        for p in d.premises {
            chain_of(closure, p, seen, out);
        }
        out.push(d.rule);
    }
}

/// Renders a description template: an entity by its display name, a state by its entity's,
/// a number with two decimals and its unit. Without bindings a placeholder shows its name.
pub fn render_template(
    rb: &RuleBase,
    closure: &Closure,
    naming: &Naming,
    rule: RuleId,
    parts: &[TemplatePart],
    bindings: Option<Bindings<'_>>,
) -> String {
    let r = rb.rule(rule);
    let mut s = String::new();
    for part in parts {
        match part {
            TemplatePart::Text(t) => s.push_str(t),
            TemplatePart::Var(v) => {
                let var = &r.vars[v.0 as usize];
                let raw = bindings.and_then(|b| b.get(v.0 as usize));
                match raw.map(|x| closure.decode(var.sort, x)) {
                    Some(Value::Ind(name)) => {
                        let entity = naming.state(&name).map_or(name.as_str(), |(e, _)| e);
                        s.push_str(&naming.display(entity));
                    }
                    Some(Value::Num(x)) => {
                        s.push_str(&format!("{x:.2}"));
                        if let Some(u) = &var.unit {
                            s.push(' ');
                            s.push_str(u);
                        }
                    }
                    None => {
                        s.push_str(&format!("{{{}}}", var.name));
                    }
                }
            }
        }
    }
    s
}

/// `HardBraking` → `hard braking` (one definition for descriptions and evidence).
pub use drkl_ir::names::words_of as words;

/// The chain's facts as a set, for callers that need the fact of a risk entry.
pub fn risk_fact(rb: &RuleBase, closure: &Closure, risk: &Risk) -> Option<FactRef> {
    let pred = rb.pred_by_name(RISK_PREDICATE)?;
    closure.find(&drkl_ir::Fact {
        pred,
        args: vec![
            Value::Ind(risk.source.clone()),
            Value::Ind(risk.target.clone()),
        ],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_texts_rank_the_same_whichever_string_holds_them() {
        let (b1, b2): (Arc<str>, Arc<str>) = (Arc::from("car_2"), Arc::from("car_2"));
        let (a, c): (Arc<str>, Arc<str>) = (Arc::from("car_10"), Arc::from("ped_1"));
        let mut slots = TextSlots::default();
        let seen: Vec<(u32, bool)> = [&b1, &c, &a, &b2, &b1]
            .into_iter()
            .map(|s| slots.slot(s))
            .collect();
        // A slot per string (by address), new the first time only.
        assert_eq!(
            seen,
            [(0, true), (1, true), (2, true), (3, true), (0, false)]
        );
        // By text: "car_10" < "car_2" < "ped_1"; both "car_2" strings share a rank.
        assert_eq!(slots.ranks(), [1, 2, 0, 1]);
    }

    #[test]
    fn permuting_in_place_puts_each_item_where_the_order_says() {
        // Every permutation of five items, and some longer ones with long cycles.
        let mut orders: Vec<Vec<u32>> = Vec::new();
        let mut perm: Vec<u32> = (0..5).collect();
        heap_permutations(&mut perm, 5, &mut orders);
        assert_eq!(orders.len(), 120);
        for n in [0u32, 1, 7, 64] {
            orders.push((0..n).map(|i| (i * 5 + 3) % n.max(1)).collect());
            orders.push((0..n).rev().collect());
        }
        for order in orders {
            let items: Vec<String> = (0..order.len()).map(|i| format!("e{i}")).collect();
            let want: Vec<String> = order.iter().map(|&i| items[i as usize].clone()).collect();
            let mut got = items.clone();
            permute(&mut got, order.clone());
            assert_eq!(got, want, "order {order:?}");
        }
    }

    fn heap_permutations(a: &mut Vec<u32>, k: usize, out: &mut Vec<Vec<u32>>) {
        if k <= 1 {
            out.push(a.clone());
            return;
        }
        for i in 0..k {
            heap_permutations(a, k - 1, out);
            a.swap(if k.is_multiple_of(2) { i } else { 0 }, k - 1);
        }
    }
}
