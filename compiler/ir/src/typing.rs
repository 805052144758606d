//! What the ontology's typing axioms already guarantee, used to schedule the rules better.
//!
//! Almost every DSL rule declares its variables' classes (`a: SceneEntity`), and almost every
//! derived property has a domain and range. Taken literally these make one huge recursive
//! stratum: a derived `poses_risk_to(x, y)` re-derives `TrafficParticipant(y)` through the
//! range axiom, every rule guarded by `TrafficParticipant(..)` then depends on every risk rule,
//! and the strata collapse into one fixpoint over ~100 predicates. Two facts about the closure
//! undo this without changing it:
//!
//! 1. **Implied guards.** A class atom `C(v)` of a rule body is implied when another atom of
//!    the body already entails it through *kept* typing axioms (a domain or range of a property
//!    atom on `v`, or a subclass of another class atom on `v`). The closure is closed under
//!    those axioms, so the rule fires on exactly the same bindings without the guard; the plans
//!    skip it and it is not a premise of the rule's derivations.
//! 2. **Provenance-only typing rules.** An ontology typing rule `P(.. x ..) ⇒ C(x)` (domain,
//!    range, subclass) is *late* when every rule that derives `P` already has `C` on that
//!    argument by point 1's test. On derived `P` facts it then only re-derives known facts, so
//!    it runs in a last stratum for the provenance it adds (and not at all with provenance off).
//!    On the initial `P` facts it may say something new, so an "early" copy reads only the
//!    asserted rows, in `C`'s stratum, and needs nothing from `P`'s stratum.
//!
//! Soundness: let K be the typing rules that are not late. Both points use only K to prove
//! entailment, and the fixpoint the strata compute is closed under K, so every late rule's
//! conclusion on a derived fact is already in it (the set of late rules is shrunk until that
//! holds for each with K fixed). ARCHITECTURE §2's least fixpoint is unchanged; only the
//! evaluation order and the premises recorded for implied guards differ.

use crate::ir::*;
use std::collections::{BTreeMap, BTreeSet};

/// The scheduling facts the analysis uses.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Typing {
    /// Per rule (by index): the body atoms that other atoms of the body imply.
    pub implied: Vec<BTreeSet<usize>>,
    /// Typing rules that derive nothing new from derived facts (point 2), ascending.
    pub late: BTreeSet<RuleId>,
}

impl Typing {
    /// No implied guard and no late rule: the rules as written.
    pub fn none(rb: &RuleBase) -> Self {
        Typing {
            implied: vec![BTreeSet::new(); rb.rules.len()],
            late: BTreeSet::new(),
        }
    }

    pub fn is_implied(&self, rule: RuleId, body: usize) -> bool {
        self.implied
            .get(rule.0 as usize)
            .is_some_and(|s| s.contains(&body))
    }

    pub fn is_late(&self, rule: RuleId) -> bool {
        self.late.contains(&rule)
    }
}

/// An ontology rule `P(args) ⇒ C(args[pos])`: one body atom, one class in the head.
#[derive(Debug, Clone, Copy)]
struct TypingRule {
    rule: RuleId,
    body_pred: PredId,
    pos: usize,
    class: PredId,
}

/// An ontology rule `Q(x, y) ⇒ P(..)` with both head arguments taken from the body
/// (subproperty, inverse, symmetric): facts of `Q` are facts of `P` with columns `map`.
#[derive(Debug, Clone, Copy)]
struct PropertyRule {
    from: PredId,
    to: PredId,
    /// For each head column, the body column it copies.
    map: [usize; 2],
}

fn typing_rule(id: RuleId, r: &Rule) -> Option<TypingRule> {
    if r.kind != RuleKind::Axiom || r.body.len() != 1 || r.head.len() != 1 {
        return None;
    }
    let BodyAtom::Atom(b) = &r.body[0] else {
        return None;
    };
    let h = &r.head[0];
    let [Term::Var(v)] = h.args.as_slice() else {
        return None;
    };
    let pos = b.args.iter().position(|t| t == &Term::Var(*v))?;
    Some(TypingRule {
        rule: id,
        body_pred: b.pred,
        pos,
        class: h.pred,
    })
}

fn property_rule(r: &Rule) -> Option<PropertyRule> {
    if r.kind != RuleKind::Axiom || r.body.len() != 1 || r.head.len() != 1 {
        return None;
    }
    let BodyAtom::Atom(b) = &r.body[0] else {
        return None;
    };
    let h = &r.head[0];
    if b.args.len() != 2 || h.args.len() != 2 {
        return None;
    }
    let col = |t: &Term| match t {
        Term::Var(_) => b.args.iter().position(|a| a == t),
        Term::Const(_) => None,
    };
    Some(PropertyRule {
        from: b.pred,
        to: h.pred,
        map: [col(&h.args[0])?, col(&h.args[1])?],
    })
}

/// The entailment test of point 1, over the typing rules in `kept`.
struct Entailment {
    /// Class → its direct superclasses.
    supers: BTreeMap<PredId, BTreeSet<PredId>>,
    /// (predicate, column) → classes its values get.
    column_classes: BTreeMap<(PredId, usize), BTreeSet<PredId>>,
}

impl Entailment {
    fn new(
        typing_rules: &[TypingRule],
        property_rules: &[PropertyRule],
        kept: &dyn Fn(RuleId) -> bool,
        rb: &RuleBase,
    ) -> Self {
        let mut supers: BTreeMap<PredId, BTreeSet<PredId>> = BTreeMap::new();
        let mut direct: BTreeMap<(PredId, usize), BTreeSet<PredId>> = BTreeMap::new();
        for t in typing_rules.iter().filter(|t| kept(t.rule)) {
            if rb.pred(t.body_pred).kind == PredKind::Class {
                supers.entry(t.body_pred).or_default().insert(t.class);
            } else {
                direct
                    .entry((t.body_pred, t.pos))
                    .or_default()
                    .insert(t.class);
            }
        }
        // A column of Q is a column of every P that Q's facts are copied into; to a fixpoint,
        // since property rules chain (subproperty of an inverse...).
        let mut column_classes = direct.clone();
        loop {
            let mut changed = false;
            for p in property_rules {
                for (head_col, &body_col) in p.map.iter().enumerate() {
                    let add: Vec<PredId> = column_classes
                        .get(&(p.to, head_col))
                        .map(|s| s.iter().copied().collect())
                        .unwrap_or_default();
                    let entry = column_classes.entry((p.from, body_col)).or_default();
                    for c in add {
                        changed |= entry.insert(c);
                    }
                }
            }
            if !changed {
                break;
            }
        }
        Entailment {
            supers,
            column_classes,
        }
    }

    /// `classes` and all their superclasses.
    fn upward(&self, classes: impl IntoIterator<Item = PredId>) -> BTreeSet<PredId> {
        let mut out = BTreeSet::new();
        let mut todo: Vec<PredId> = classes.into_iter().collect();
        while let Some(c) = todo.pop() {
            if out.insert(c) {
                if let Some(s) = self.supers.get(&c) {
                    todo.extend(s.iter().copied());
                }
            }
        }
        out
    }

    /// The classes the closure gives variable `v` whenever the atoms of `body` (except those
    /// in `skip`) hold.
    fn classes_of(&self, body: &[BodyAtom], skip: &BTreeSet<usize>, v: VarId) -> BTreeSet<PredId> {
        let mut seeds = Vec::new();
        for (i, b) in body.iter().enumerate() {
            let BodyAtom::Atom(a) = b else { continue };
            if skip.contains(&i) {
                continue;
            }
            for (col, t) in a.args.iter().enumerate() {
                if t != &Term::Var(v) {
                    continue;
                }
                if a.args.len() == 1 {
                    seeds.push(a.pred);
                } else if let Some(cs) = self.column_classes.get(&(a.pred, col)) {
                    seeds.extend(cs.iter().copied());
                }
            }
        }
        self.upward(seeds)
    }
}

/// Computes both points for `rb`.
pub fn analyse_typing(rb: &RuleBase) -> Typing {
    let ids: Vec<RuleId> = rb.rule_ids().collect();
    let typing_rules: Vec<TypingRule> = ids
        .iter()
        .filter_map(|&id| typing_rule(id, rb.rule(id)))
        .collect();
    let property_rules: Vec<PropertyRule> = ids
        .iter()
        .filter_map(|&id| property_rule(rb.rule(id)))
        .collect();
    let mut derivers: BTreeMap<PredId, Vec<(RuleId, usize)>> = BTreeMap::new();
    for &id in &ids {
        for (h, a) in rb.rule(id).head.iter().enumerate() {
            derivers.entry(a.pred).or_default().push((id, h));
        }
    }
    // Whether every derivation of `t.body_pred` gives its column `t.pos` the class `t.class`.
    let redundant = |t: &TypingRule, ent: &Entailment| {
        let Some(ds) = derivers.get(&t.body_pred) else {
            return false;
        };
        ds.iter().all(|&(d, h)| {
            let rule = rb.rule(d);
            match &rule.head[h].args[t.pos] {
                Term::Var(v) => ent
                    .classes_of(&rule.body, &BTreeSet::new(), *v)
                    .contains(&t.class),
                Term::Const(_) => false,
            }
        })
    };
    // Grown one rule at a time, each time re-proving every member with only the rules that
    // stay kept, so that no rule is proven by itself or by another late rule. Domain and
    // range rules first: they are what ties derived relations back to the entity classes.
    let mut order: Vec<&TypingRule> = typing_rules
        .iter()
        .filter(|t| derivers.contains_key(&t.body_pred))
        .collect();
    order.sort_by_key(|t| (rb.pred(t.body_pred).kind == PredKind::Class, t.rule));
    let mut late: BTreeSet<RuleId> = BTreeSet::new();
    for t in order {
        let mut trial = late.clone();
        trial.insert(t.rule);
        let ent = Entailment::new(&typing_rules, &property_rules, &|r| !trial.contains(&r), rb);
        let proven = typing_rules
            .iter()
            .filter(|u| trial.contains(&u.rule))
            .all(|u| redundant(u, &ent));
        if proven {
            late = trial;
        }
    }
    let ent = Entailment::new(&typing_rules, &property_rules, &|r| !late.contains(&r), rb);
    let implied = ids
        .iter()
        .map(|&id| {
            let rule = rb.rule(id);
            let mut skip = BTreeSet::new();
            if rule.kind == RuleKind::Axiom {
                return skip;
            }
            for (i, b) in rule.body.iter().enumerate() {
                let BodyAtom::Atom(a) = b else { continue };
                let [Term::Var(v)] = a.args.as_slice() else {
                    continue;
                };
                let mut others = skip.clone();
                others.insert(i);
                if ent.classes_of(&rule.body, &others, *v).contains(&a.pred) {
                    skip.insert(i);
                }
            }
            skip
        })
        .collect();
    Typing { implied, late }
}
