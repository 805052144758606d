//! Analysis of a rule base: the predicate dependency graph, strata (its strongly connected
//! components in topological order), the DL-safety re-check and a join plan per rule.
//!
//! The plans are what both the reference interpreter and the Rust backend execute, so the
//! two engines enumerate exactly the same derivations.

use crate::closure::{LazyRows, LazyTypingRule};
use crate::ir::*;
use crate::typing::{analyse_typing, Typing};
use petgraph::algo::tarjan_scc;
use petgraph::graphmap::DiGraphMap;
use std::collections::BTreeSet;
use std::fmt;

/// Which rows of a relation an atom of a recursive stratum may match in one round of
/// semi-naive evaluation. Rows are append-only, so each is a range of row indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Version {
    /// All rows known when the round started.
    Full,
    /// Rows known before the previous round's new facts (`0..delta_start`).
    Old,
    /// The previous round's new facts (`delta_start..round_start`).
    Delta,
    /// Only the initial (asserted) facts: the early copy of a late typing rule.
    Asserted,
    /// Only the derived facts: a late typing rule in the provenance-only stratum.
    Derived,
}

/// How a scan step finds its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Access {
    /// Every row.
    Scan,
    /// The index on column `0` or `1` (that column is bound).
    Index(usize),
    /// Every column bound: a membership test.
    Lookup,
}

/// An argument of a scanned atom.
#[derive(Debug, Clone, PartialEq)]
pub enum Arg {
    Const(Value),
    /// A variable bound before this argument (earlier step or earlier column).
    Bound(VarId),
    /// The first occurrence of a variable: the row's column binds it.
    Bind(VarId),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Match body atom `body` against `pred`'s rows.
    Scan {
        body: usize,
        pred: PredId,
        version: Version,
        access: Access,
        args: Vec<Arg>,
    },
    /// A comparison, differentFrom or sameAs on bound terms.
    Filter { body: usize },
    /// An arithmetic built-in; `bind` is false when its output variable was already bound
    /// (then it is a test of equality).
    Compute { body: usize, bind: bool },
}

/// One evaluation order of a rule's body.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// In a recursive stratum, the body atom that reads the delta (it comes first).
    pub delta: Option<usize>,
    pub steps: Vec<Step>,
}

/// A rule as evaluated in one stratum: only the head atoms whose predicate is in the stratum.
#[derive(Debug, Clone, PartialEq)]
pub struct StratumRule {
    pub rule: RuleId,
    pub heads: Vec<usize>,
    /// Non-recursive strata, and rules without a body atom of their own stratum: one plan
    /// over `Full` relations. Otherwise one plan per body atom of the stratum (its delta).
    pub plans: Vec<Plan>,
    /// The body atoms a derivation records as its premises, ascending: every atom except
    /// the guards other atoms imply (crate::typing).
    pub premises: Vec<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Stratum {
    pub preds: Vec<PredId>,
    pub recursive: bool,
    /// The last stratum: late typing rules over derived facts. They derive no new fact, so
    /// the engines run it only when provenance is kept.
    pub provenance_only: bool,
    pub rules: Vec<StratumRule>,
}

/// Everything the engines need besides the rule base itself.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Edge `body predicate → head predicate`, weighted with the rules that make it.
    pub graph: DiGraphMap<u32, Vec<RuleId>>,
    /// In evaluation order; only strata that some rule concludes.
    pub strata: Vec<Stratum>,
    /// Per predicate: whether its column 0 / column 1 index is used by some plan.
    pub indexes: Vec<[bool; 2]>,
    /// Individuals named in rules, in first-use order; engines intern them first.
    pub constants: Vec<String>,
    /// Implied guards and late typing rules.
    pub typing: Typing,
}

impl Analysis {
    /// Per rule (by id), the predicates of the premises its derivations record
    /// (`StratumRule::premises`, in body order): the table an engine's log is read by
    /// (`closure::PremisePreds`). A rule in no stratum has none.
    pub fn premise_preds(&self, rb: &RuleBase) -> Vec<Vec<PredId>> {
        self.premises_by_rule(rb)
            .into_iter()
            .zip(&rb.rules)
            .map(|(premises, rule)| {
                premises
                    .iter()
                    .filter_map(|&i| match &rule.body[i] {
                        BodyAtom::Atom(a) => Some(a.pred),
                        _ => None,
                    })
                    .collect()
            })
            .collect()
    }

    /// Per rule (by id), the body atoms its derivations record as premises
    /// (`StratumRule::premises`); none for a rule in no stratum.
    pub fn premises_by_rule(&self, rb: &RuleBase) -> Vec<&[usize]> {
        let mut out: Vec<&[usize]> = vec![&[]; rb.rules.len()];
        for sr in self.strata.iter().flat_map(|s| &s.rules) {
            out[sr.rule.0 as usize] = &sr.premises;
        }
        out
    }
}

/// A rule the engines cannot evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisError {
    pub rule: String,
    pub message: String,
}

impl fmt::Display for AnalysisError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "rule `{}`: {}", self.rule, self.message)
    }
}

impl std::error::Error for AnalysisError {}

/// Analyses `rb`; errors name the rule and what is wrong (unbound variable, wrong arity,
/// a number where an individual goes).
pub fn analyse(rb: &RuleBase) -> Result<Analysis, Vec<AnalysisError>> {
    analyse_with(rb, analyse_typing(rb))
}

/// [`analyse`] without the typing facts of crate::typing: every guard is matched and every
/// typing rule runs in its dependency order. Same closure; the oracle that the typing
/// schedule is tested against.
pub fn analyse_literally(rb: &RuleBase) -> Result<Analysis, Vec<AnalysisError>> {
    analyse_with(rb, Typing::none(rb))
}

fn analyse_with(rb: &RuleBase, typing: Typing) -> Result<Analysis, Vec<AnalysisError>> {
    let mut errors = Vec::new();
    for rule in &rb.rules {
        check_rule(rb, rule, &mut errors);
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let sel = Selectivity::of(rb);
    let graph = scheduling_graph(rb, &typing);
    let mut heads_of: Vec<Vec<(RuleId, usize)>> = vec![Vec::new(); rb.predicates.len()];
    for id in rb.rule_ids() {
        for (h, atom) in rb.rule(id).head.iter().enumerate() {
            heads_of[atom.pred.0 as usize].push((id, h));
        }
    }
    // tarjan_scc yields components in reverse topological order.
    let mut sccs = tarjan_scc(&graph);
    sccs.reverse();
    let mut strata = Vec::new();
    let mut indexes = vec![[false; 2]; rb.predicates.len()];
    let mut note_indexes = |plans: &[Plan]| {
        for p in plans {
            for s in &p.steps {
                if let Step::Scan {
                    pred,
                    access: Access::Index(c),
                    ..
                } = s
                {
                    indexes[pred.0 as usize][*c] = true;
                }
            }
        }
    };
    let premises_of = |id: RuleId| -> Vec<usize> {
        rb.rule(id)
            .body
            .iter()
            .enumerate()
            .filter(|(i, b)| matches!(b, BodyAtom::Atom(_)) && !typing.is_implied(id, *i))
            .map(|(i, _)| i)
            .collect()
    };
    for mut scc in sccs {
        scc.sort();
        if scc.iter().all(|&p| heads_of[p as usize].is_empty()) {
            continue;
        }
        let preds: Vec<PredId> = scc.iter().map(|&p| PredId(p)).collect();
        let recursive = scc.len() > 1 || graph.contains_edge(scc[0], scc[0]);
        let mut rules: Vec<StratumRule> = Vec::new();
        let mut slices: Vec<(RuleId, Vec<usize>)> = Vec::new();
        for &p in &scc {
            for &(r, h) in &heads_of[p as usize] {
                match slices.iter_mut().find(|(id, _)| *id == r) {
                    Some((_, hs)) => hs.push(h),
                    None => slices.push((r, vec![h])),
                }
            }
        }
        slices.sort();
        for (rule_id, mut heads) in slices {
            heads.sort();
            let rule = rb.rule(rule_id);
            let implied = &typing.implied[rule_id.0 as usize];
            let plans = if typing.is_late(rule_id) {
                // The early copy: the asserted facts only, once.
                vec![plan(
                    rule,
                    None,
                    &[],
                    implied,
                    &sel,
                    Some(Version::Asserted),
                )]
            } else {
                let own: Vec<usize> = rule
                    .body
                    .iter()
                    .enumerate()
                    .filter_map(|(i, b)| match b {
                        BodyAtom::Atom(a)
                            if recursive && preds.contains(&a.pred) && !implied.contains(&i) =>
                        {
                            Some(i)
                        }
                        _ => None,
                    })
                    .collect();
                if own.is_empty() {
                    vec![plan(rule, None, &[], implied, &sel, None)]
                } else {
                    own.iter()
                        .map(|&d| plan(rule, Some(d), &own, implied, &sel, None))
                        .collect()
                }
            };
            note_indexes(&plans);
            rules.push(StratumRule {
                rule: rule_id,
                heads,
                plans,
                premises: premises_of(rule_id),
            });
        }
        strata.push(Stratum {
            preds,
            recursive,
            provenance_only: false,
            rules,
        });
    }
    if !typing.late.is_empty() {
        let rules = typing
            .late
            .iter()
            .map(|&id| {
                let plans = vec![plan(
                    rb.rule(id),
                    None,
                    &[],
                    &typing.implied[id.0 as usize],
                    &sel,
                    Some(Version::Derived),
                )];
                note_indexes(&plans);
                StratumRule {
                    rule: id,
                    heads: (0..rb.rule(id).head.len()).collect(),
                    plans,
                    premises: premises_of(id),
                }
            })
            .collect();
        strata.push(Stratum {
            preds: Vec::new(),
            recursive: false,
            provenance_only: true,
            rules,
        });
    }
    Ok(Analysis {
        graph,
        strata,
        indexes,
        constants: constants(rb),
        typing,
    })
}

/// What join plans know about how many rows an atom matches.
struct Selectivity<'a> {
    /// [`sparse_predicates`].
    sparse: Vec<bool>,
    /// Per predicate and column: a value there determines the row (at most one row per key):
    /// the subject of a functional property, the object of an inverse of one.
    keys: Vec<[bool; 2]>,
    /// The rule base's measured sizes ([`RuleBase::row_estimates`]), when it has them: plans
    /// are then ordered by estimated cost ([`cost_based_order`]).
    estimates: Option<&'a [Option<RowEstimate>]>,
}

impl<'a> Selectivity<'a> {
    fn of(rb: &'a RuleBase) -> Self {
        let mut keys = vec![[false; 2]; rb.predicates.len()];
        for &p in rb.functional.iter().chain(&rb.functional_objects) {
            keys[p.0 as usize][0] = true;
        }
        // `p(x, y) :- q(y, x)` (an inverse axiom): p's object determines the row if q's
        // subject does, and the reverse.
        for rule in rb.rules.iter().filter(|r| r.kind == RuleKind::Axiom) {
            let ([BodyAtom::Atom(q)], [p]) = (&rule.body[..], &rule.head[..]) else {
                continue;
            };
            let swapped = q.args.len() == 2
                && p.args.len() == 2
                && q.args[0] == p.args[1]
                && q.args[1] == p.args[0]
                && q.args[0] != q.args[1];
            if swapped {
                let (qp, pp) = (q.pred.0 as usize, p.pred.0 as usize);
                if keys[qp][0] {
                    keys[pp][1] = true;
                }
                if keys[qp][1] {
                    keys[pp][0] = true;
                }
            }
        }
        Selectivity {
            sparse: sparse_predicates(rb),
            keys,
            estimates: (!rb.row_estimates.is_empty()).then_some(&rb.row_estimates[..]),
        }
    }
}

/// Predicates expected to hold few facts: the conclusions of DSL rules (events, relations,
/// risks), and what ontology rules derive only from such conclusions (a superclass of an
/// event, the inverse of a derived relation). The rest are measured scene facts, one or more
/// per state. Join plans start from a sparse atom when nothing is bound yet.
pub fn sparse_predicates(rb: &RuleBase) -> Vec<bool> {
    let mut sparse = vec![false; rb.predicates.len()];
    let mut axiom_derivers: Vec<Vec<RuleId>> = vec![Vec::new(); rb.predicates.len()];
    for id in rb.rule_ids() {
        let rule = rb.rule(id);
        for h in &rule.head {
            if rule.kind == RuleKind::Axiom {
                axiom_derivers[h.pred.0 as usize].push(id);
            } else {
                sparse[h.pred.0 as usize] = true;
            }
        }
    }
    // Least fixpoint: cycles of ontology rules alone (inverse pairs) stay dense.
    loop {
        let mut changed = false;
        for p in 0..sparse.len() {
            if sparse[p] || axiom_derivers[p].is_empty() {
                continue;
            }
            let all_sparse = axiom_derivers[p].iter().all(|&id| {
                rb.rule(id).body.iter().any(|b| match b {
                    BodyAtom::Atom(a) => sparse[a.pred.0 as usize],
                    BodyAtom::Builtin(_) => false,
                })
            });
            if all_sparse {
                sparse[p] = true;
                changed = true;
            }
        }
        if !changed {
            return sparse;
        }
    }
}

/// The dependency graph the strata are cut from: [`dependency_graph`] without the edges of
/// implied guards and late typing rules (crate::typing), which never feed a fact forward.
pub fn scheduling_graph(rb: &RuleBase, typing: &Typing) -> DiGraphMap<u32, Vec<RuleId>> {
    graph_where(rb, |id, i| !typing.is_late(id) && !typing.is_implied(id, i))
}

/// The predicate dependency graph: every predicate is a node; each rule adds an edge from each
/// body predicate to each head predicate.
pub fn dependency_graph(rb: &RuleBase) -> DiGraphMap<u32, Vec<RuleId>> {
    graph_where(rb, |_, _| true)
}

/// The graph over the body atoms `keep(rule, body index)` accepts.
fn graph_where(
    rb: &RuleBase,
    keep: impl Fn(RuleId, usize) -> bool,
) -> DiGraphMap<u32, Vec<RuleId>> {
    let mut g = DiGraphMap::new();
    for i in 0..rb.predicates.len() as u32 {
        g.add_node(i);
    }
    for id in rb.rule_ids() {
        let rule = rb.rule(id);
        for (i, b) in rule.body.iter().enumerate() {
            let BodyAtom::Atom(a) = b else { continue };
            if !keep(id, i) {
                continue;
            }
            for h in &rule.head {
                match g.edge_weight_mut(a.pred.0, h.pred.0) {
                    Some(rules) => {
                        let rules: &mut Vec<RuleId> = rules;
                        if !rules.contains(&id) {
                            rules.push(id);
                        }
                    }
                    None => {
                        g.add_edge(a.pred.0, h.pred.0, vec![id]);
                    }
                }
            }
        }
    }
    g
}

fn constants(rb: &RuleBase) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut add = |t: &Term| {
        if let Term::Const(Value::Ind(n)) = t {
            if !out.contains(n) {
                out.push(n.clone());
            }
        }
    };
    for rule in &rb.rules {
        for b in &rule.body {
            match b {
                BodyAtom::Atom(a) => a.args.iter().for_each(&mut add),
                BodyAtom::Builtin(Builtin::Different(x, y) | Builtin::Same(x, y))
                | BodyAtom::Builtin(Builtin::Compare { lhs: x, rhs: y, .. }) => {
                    add(x);
                    add(y);
                }
                BodyAtom::Builtin(Builtin::Arith { .. }) => {}
            }
        }
        for a in &rule.head {
            a.args.iter().for_each(&mut add);
        }
    }
    out
}

/// The sort of a term in a rule.
pub fn term_sort(rule: &Rule, t: &Term) -> Sort {
    match t {
        Term::Var(v) => rule.vars[v.0 as usize].sort,
        Term::Const(Value::Ind(_)) => Sort::Individual,
        Term::Const(Value::Num(_)) => Sort::Number,
    }
}

fn builtin_inputs(b: &Builtin) -> Vec<&Term> {
    match b {
        Builtin::Compare { lhs, rhs, .. } => vec![lhs, rhs],
        Builtin::Arith { args, .. } => args.iter().collect(),
        Builtin::Different(a, b) | Builtin::Same(a, b) => vec![a, b],
    }
}

fn check_rule(rb: &RuleBase, rule: &Rule, out: &mut Vec<AnalysisError>) {
    let mut errors = Vec::new();
    check_rule_into(rb, rule, &mut errors);
    out.extend(errors);
}

fn check_rule_into(rb: &RuleBase, rule: &Rule, errors: &mut Vec<AnalysisError>) {
    let mut err = |message: String| {
        errors.push(AnalysisError {
            rule: rule.name.clone(),
            message,
        })
    };
    let var_name = |v: VarId| {
        rule.vars
            .get(v.0 as usize)
            .map(|v| v.name.as_str())
            .unwrap_or("?")
    };
    let nvars = rule.vars.len() as u32;
    let check_term = |t: &Term, err: &mut dyn FnMut(String)| {
        if let Term::Var(v) = t {
            if v.0 >= nvars {
                err(format!("variable #{} is not declared in the rule", v.0));
            }
        }
    };
    let check_atom = |a: &Atom, err: &mut dyn FnMut(String)| {
        if a.pred.0 as usize >= rb.predicates.len() {
            err(format!("predicate #{} does not exist", a.pred.0));
            return;
        }
        let p = rb.pred(a.pred);
        if a.args.len() != p.kind.arity() {
            err(format!(
                "`{}` takes {} argument(s), not {}",
                p.name,
                p.kind.arity(),
                a.args.len()
            ));
            return;
        }
        for (i, t) in a.args.iter().enumerate() {
            check_term(t, err);
            if matches!(t, Term::Var(v) if v.0 >= nvars) {
                continue;
            }
            let expected = crate::closure::column_sort(p.kind, i);
            if term_sort(rule, t) != expected {
                err(format!(
                    "argument {} of `{}` must be {:?}",
                    i + 1,
                    p.name,
                    expected
                ));
            }
        }
    };
    for b in &rule.body {
        match b {
            BodyAtom::Atom(a) => check_atom(a, &mut err),
            BodyAtom::Builtin(bi) => {
                for t in builtin_inputs(bi) {
                    check_term(t, &mut err);
                }
                if let Builtin::Arith { op, out, args } = bi {
                    if out.0 >= nvars {
                        err(format!("variable #{} is not declared in the rule", out.0));
                    }
                    if args.len() != op.arity() {
                        err(format!(
                            "built-in {:?} takes {} input(s), not {}",
                            op,
                            op.arity(),
                            args.len()
                        ));
                    }
                }
            }
        }
    }
    for a in &rule.head {
        check_atom(a, &mut err);
    }
    if !errors.is_empty() {
        return;
    }
    // DL-safety: every built-in input and every head variable is bound by a body atom or
    // by an arithmetic built-in whose inputs are bound.
    let mut bound: BTreeSet<VarId> = BTreeSet::new();
    for b in &rule.body {
        if let BodyAtom::Atom(a) = b {
            for t in &a.args {
                if let Term::Var(v) = t {
                    bound.insert(*v);
                }
            }
        }
    }
    let mut pending: Vec<&Builtin> = rule
        .body
        .iter()
        .filter_map(|b| match b {
            BodyAtom::Builtin(bi) => Some(bi),
            _ => None,
        })
        .collect();
    loop {
        let before = pending.len();
        pending.retain(|bi| {
            let ready = builtin_inputs(bi).iter().all(|t| match t {
                Term::Var(v) => bound.contains(v),
                Term::Const(_) => true,
            });
            if ready {
                if let Builtin::Arith { out, .. } = bi {
                    bound.insert(*out);
                }
            }
            !ready
        });
        if pending.len() == before {
            break;
        }
    }
    for bi in pending {
        for t in builtin_inputs(bi) {
            if let Term::Var(v) = t {
                if !bound.contains(v) {
                    errors.push(AnalysisError {
                        rule: rule.name.clone(),
                        message: format!(
                            "built-in input `{}` is bound by no atom of the body (DL-safety)",
                            var_name(*v)
                        ),
                    });
                }
            }
        }
    }
    for a in &rule.head {
        for t in &a.args {
            if let Term::Var(v) = t {
                if !bound.contains(v) {
                    errors.push(AnalysisError {
                        rule: rule.name.clone(),
                        message: format!(
                            "head variable `{}` is bound by no atom of the body (DL-safety)",
                            var_name(*v)
                        ),
                    });
                }
            }
        }
    }
}

/// Orders a rule body greedily: the delta atom first; then, repeatedly, every built-in whose
/// inputs are bound, and the atom that matches fewest rows by what is known: fully bound or
/// bound on a key column (one row at most) first; then the most bound columns; among those,
/// not an atom bound only on the many side of a keyed property (`at_frame(s, f)` with only `f`
/// bound: every state of the frame); then a sparse predicate; then source order. `own` lists
/// the body atoms of the rule's own (recursive) stratum; `implied` the guards to skip;
/// `only`, for a late typing rule's copies, the rows its atom reads.
fn plan(
    rule: &Rule,
    delta: Option<usize>,
    own: &[usize],
    implied: &BTreeSet<usize>,
    sel: &Selectivity,
    only: Option<Version>,
) -> Plan {
    let mut bound: BTreeSet<VarId> = BTreeSet::new();
    let mut steps = Vec::new();
    let mut atoms: Vec<usize> = rule
        .body
        .iter()
        .enumerate()
        .filter_map(|(i, b)| (matches!(b, BodyAtom::Atom(_)) && !implied.contains(&i)).then_some(i))
        .collect();
    let mut builtins: Vec<usize> = rule
        .body
        .iter()
        .enumerate()
        .filter_map(|(i, b)| matches!(b, BodyAtom::Builtin(_)).then_some(i))
        .collect();
    let version = |i: usize| match (delta, only) {
        (_, Some(v)) => v,
        (Some(d), _) if i == d => Version::Delta,
        (Some(d), _) if i < d && own.contains(&i) => Version::Old,
        _ => Version::Full,
    };
    let is_bound = |t: &Term, bound: &BTreeSet<VarId>| match t {
        Term::Const(_) => true,
        Term::Var(v) => bound.contains(v),
    };
    let mut next_atom = delta;
    // With measured sizes, the whole order is chosen up front; otherwise atom by atom below.
    let mut ordered = sel
        .estimates
        .map(|est| cost_based_order(rule, delta, &atoms, est, &sel.keys).into_iter());
    loop {
        if next_atom.is_none() {
            // Built-ins as soon as their inputs are bound: filters prune early.
            loop {
                let ready = builtins.iter().position(|&i| {
                    let BodyAtom::Builtin(b) = &rule.body[i] else {
                        return false;
                    };
                    builtin_inputs(b).iter().all(|t| is_bound(t, &bound))
                });
                let Some(k) = ready else { break };
                let i = builtins.remove(k);
                let BodyAtom::Builtin(b) = &rule.body[i] else {
                    continue;
                };
                match b {
                    Builtin::Arith { out, .. } => {
                        let bind = bound.insert(*out);
                        steps.push(Step::Compute { body: i, bind });
                    }
                    _ => steps.push(Step::Filter { body: i }),
                }
            }
            next_atom = match ordered.as_mut() {
                Some(order) => order.next(),
                None => static_choice(rule, &atoms, &bound, sel),
            };
        }
        let Some(i) = next_atom.take() else { break };
        atoms.retain(|&j| j != i);
        let BodyAtom::Atom(a) = &rule.body[i] else {
            continue;
        };
        let pre: Vec<bool> = a.args.iter().map(|t| is_bound(t, &bound)).collect();
        let access = if pre.iter().all(|&b| b) {
            Access::Lookup
        } else if let Some(c) = pre.iter().position(|&b| b) {
            Access::Index(c)
        } else {
            Access::Scan
        };
        let args = a
            .args
            .iter()
            .map(|t| match t {
                Term::Const(c) => Arg::Const(c.clone()),
                Term::Var(v) => {
                    if bound.insert(*v) {
                        Arg::Bind(*v)
                    } else {
                        Arg::Bound(*v)
                    }
                }
            })
            .collect();
        steps.push(Step::Scan {
            body: i,
            pred: a.pred,
            version: version(i),
            access,
            args,
        });
    }
    Plan { delta, steps }
}

/// The next atom by what is known without statistics ([`plan`]'s static order): one row at
/// most first, then the most bound columns, then not bound only on the many side of a key,
/// then a sparse predicate, then source order.
fn static_choice(
    rule: &Rule,
    atoms: &[usize],
    bound: &BTreeSet<VarId>,
    sel: &Selectivity,
) -> Option<usize> {
    let is_bound = |t: &Term| match t {
        Term::Const(_) => true,
        Term::Var(v) => bound.contains(v),
    };
    atoms.iter().copied().max_by_key(|&i| {
        let BodyAtom::Atom(a) = &rule.body[i] else {
            return (false, 0, false, false, 0);
        };
        let keys = sel.keys[a.pred.0 as usize];
        let at = |c: usize| a.args.get(c).is_some_and(is_bound);
        let n = a.args.iter().filter(|t| is_bound(t)).count();
        let one_row = n == a.args.len() || (0..a.args.len()).any(|c| keys[c] && at(c));
        let many_side = n > 0 && !one_row && (0..a.args.len()).any(|c| keys[c]);
        (
            one_row,
            n,
            !many_side,
            sel.sparse[a.pred.0 as usize],
            usize::MAX - i,
        )
    })
}

/// The join order of a rule's atoms by estimated cost, from measured predicate sizes
/// (`RuleBase::row_estimates`): every left-deep order of the atoms after `delta` (which goes
/// first) is costed by the rows it touches, and the cheapest wins (dynamic programming over
/// sets of placed atoms, as System R orders joins; greedy above [`MAX_EXACT_ATOMS`]).
///
/// An atom matches its predicate's rows divided, for each bound column, by the larger of that
/// column's distinct values and the binding variable's (at most one row behind a key column);
/// built-ins prune as soon as their inputs are bound.
/// Cost is the partial bindings probed plus those produced, summed over the steps. What the
/// static order cannot see and this does: that `has_state(a, s)` with `a` bound gives five
/// states while `in_lane(s, l)` with `l` bound gives every state of the lane, or that a rare
/// `directly_ahead_of` is a better start than the four rows of `next_frame`.
fn cost_based_order(
    rule: &Rule,
    delta: Option<usize>,
    atoms: &[usize],
    est: &[Option<RowEstimate>],
    keys: &[[bool; 2]],
) -> Vec<usize> {
    let rest: Vec<usize> = atoms
        .iter()
        .copied()
        .filter(|&i| Some(i) != delta)
        .collect();
    let max_var = rule
        .body
        .iter()
        .flat_map(body_vars)
        .map(|v| v.0 as usize + 1)
        .max()
        .unwrap_or(0);
    // Variables are tracked in a 128-bit set; a rule with more keeps its source order.
    if rest.is_empty() || max_var > 128 {
        return rest;
    }
    let model = CostModel::new(rule, delta, &rest, est, keys);
    let start_vars = model.close(model.delta_vars);
    let start = Partial {
        cost: 0.0,
        rows: model.delta_rows * model.filters(start_vars),
        vars: start_vars,
        set: 0,
    };
    // Greedy first: the cheapest next atom at each step. Above MAX_EXACT_ATOMS that is the
    // plan; below, its cost bounds the exact search (a prefix dearer than a whole plan
    // cannot lead to a better one, and costs only grow), which skips most sets.
    let mut greedy = Vec::new();
    let mut at = start;
    while greedy.len() < rest.len() {
        let k = (0..rest.len())
            .filter(|k| at.set & (1 << k) == 0)
            .min_by(|&x, &y| model.step(at, x).cost.total_cmp(&model.step(at, y).cost))
            .unwrap_or(0);
        at = model.step(at, k);
        greedy.push(rest[k]);
    }
    if rest.len() > MAX_EXACT_ATOMS {
        return greedy;
    }
    let bound = at.cost;
    // best[set]: the cheapest way to place the atoms of `set` (bit k: `rest[k]`), with the
    // atom placed last and the set before it.
    let full = (1usize << rest.len()) - 1;
    let mut best: Vec<Option<(Partial, usize, usize)>> = vec![None; full + 1];
    best[0] = Some((start, usize::MAX, 0));
    for set in 0..full {
        let Some((at, _, _)) = best[set] else {
            continue;
        };
        for k in 0..rest.len() {
            if set & (1 << k) != 0 {
                continue;
            }
            let p = model.step(at, k);
            if p.cost <= bound && best[p.set].is_none_or(|b| p.cost < b.0.cost) {
                best[p.set] = Some((p, k, set));
            }
        }
    }
    let mut order = Vec::with_capacity(rest.len());
    let mut set = full;
    while set != 0 {
        let Some((_, k, prev)) = best[set] else {
            break;
        };
        order.push(rest[k]);
        set = prev;
    }
    order.reverse();
    // The greedy plan is within the bound, so the full set is always reached; should rounding
    // ever lose it, the greedy plan stands (a plan must never drop an atom).
    if order.len() != rest.len() {
        return greedy;
    }
    order
}

/// What [`cost_based_order`] knows of one rule, prepared once: each atom's variables and
/// measured columns, each built-in's inputs as a variable set. Costing a step is then a few
/// mask tests, which matters: the orders of a 14-atom rule are 16 384 sets.
struct CostModel {
    /// The atoms to place (`rest` of [`cost_based_order`]).
    atoms: Vec<AtomCost>,
    /// The delta atom's variables and rows (none: 0 and 1).
    delta_vars: u128,
    delta_rows: f64,
    /// Per variable: the distinct values of the delta atom's columns that hold it.
    delta_values: Vec<Option<f64>>,
    /// Built-ins: input variables, and an arithmetic one's output.
    arith: Vec<(u128, u128)>,
    filters: Vec<(u128, f64)>,
}

/// One atom for [`CostModel`]: its predicate's rows, and per column the variable it holds
/// (`None`: a constant) and that column's distinct values (`None`: not measured).
struct AtomCost {
    vars: u128,
    rows: Option<f64>,
    columns: Vec<(Option<VarId>, Option<f64>)>,
}

impl CostModel {
    fn new(
        rule: &Rule,
        delta: Option<usize>,
        rest: &[usize],
        est: &[Option<RowEstimate>],
        keys: &[[bool; 2]],
    ) -> Self {
        let bit = |v: VarId| 1u128 << v.0;
        let mask = |terms: &[&Term]| {
            terms.iter().fold(0u128, |m, t| match t {
                Term::Var(v) => m | bit(*v),
                Term::Const(_) => m,
            })
        };
        let atom = |i: usize| -> AtomCost {
            let BodyAtom::Atom(a) = &rule.body[i] else {
                return AtomCost {
                    vars: 0,
                    rows: Some(1.0),
                    columns: Vec::new(),
                };
            };
            let e = est.get(a.pred.0 as usize).copied().flatten();
            let columns = a
                .args
                .iter()
                .take(2)
                .enumerate()
                .map(|(c, t)| {
                    let values = e.map(|e| {
                        if keys[a.pred.0 as usize][c] {
                            e.rows.max(1.0)
                        } else {
                            e.distinct[c].max(1.0)
                        }
                    });
                    let var = match t {
                        Term::Var(v) => Some(*v),
                        Term::Const(_) => None,
                    };
                    (var, values)
                })
                .collect();
            let terms: Vec<&Term> = a.args.iter().collect();
            AtomCost {
                vars: mask(&terms),
                rows: e.map(|e| e.rows),
                columns,
            }
        };
        let atoms: Vec<AtomCost> = rest.iter().map(|&i| atom(i)).collect();
        let (delta_vars, delta_rows, mut delta_values) = match delta {
            Some(d) => {
                let a = atom(d);
                let mut values = vec![None; 128];
                for &(v, n) in &a.columns {
                    if let (Some(v), Some(n)) = (v, n) {
                        let slot: &mut Option<f64> = &mut values[v.0 as usize];
                        *slot = Some(slot.map_or(n, |m| m.min(n)));
                    }
                }
                (a.vars, a.rows.map_or(0.5, |r| r.max(0.5)), values)
            }
            None => (0, 1.0, Vec::new()),
        };
        delta_values.resize(128, None);
        let mut arith = Vec::new();
        let mut filters = Vec::new();
        for b in &rule.body {
            if let BodyAtom::Builtin(bi) = b {
                let inputs = mask(&builtin_inputs(bi));
                match bi {
                    Builtin::Arith { out, .. } => arith.push((inputs, bit(*out))),
                    _ => filters.push((inputs, filter_selectivity(bi))),
                }
            }
        }
        CostModel {
            atoms,
            delta_vars,
            delta_rows,
            delta_values,
            arith,
            filters,
        }
    }

    /// `vars` with every arithmetic result its inputs allow.
    fn close(&self, mut vars: u128) -> u128 {
        loop {
            let before = vars;
            for &(inputs, out) in &self.arith {
                if inputs & !vars == 0 {
                    vars |= out;
                }
            }
            if vars == before {
                return vars;
            }
        }
    }

    /// The combined selectivity of the filters whose inputs `vars` binds.
    fn filters(&self, vars: u128) -> f64 {
        self.filters
            .iter()
            .filter(|(inputs, _)| inputs & !vars == 0)
            .map(|(_, s)| s)
            .product()
    }

    /// How many values a bound variable can have: the fewest of any placed atom's column that
    /// holds it (its values lie among those).
    fn values_of(&self, v: VarId, set: usize) -> Option<f64> {
        let mut best = self.delta_values[v.0 as usize];
        for (k, a) in self.atoms.iter().enumerate() {
            if set & (1 << k) == 0 {
                continue;
            }
            for &(var, n) in &a.columns {
                if let (true, Some(n)) = (var == Some(v), n) {
                    best = Some(best.map_or(n, |m| m.min(n)));
                }
            }
        }
        best
    }

    /// The rows atom `k` matches after `from`: its rows, divided for each bound column by the
    /// larger of that column's distinct values and the binding variable's (the textbook join
    /// selectivity 1 / max(V(R, a), V(S, a))).
    fn fanout(&self, k: usize, from: &Partial) -> f64 {
        let a = &self.atoms[k];
        let Some(rows) = a.rows else {
            // Unmeasured: no scene had any; assume it is rare.
            return 0.5;
        };
        let mut n = rows.max(0.5);
        for &(var, d) in &a.columns {
            let d = d.unwrap_or(1.0);
            match var {
                None => n /= d,
                Some(v) if from.vars & (1u128 << v.0) != 0 => {
                    n /= d.max(self.values_of(v, from.set).unwrap_or(d));
                }
                Some(_) => {}
            }
        }
        n
    }

    /// `from` with atom `k` placed next.
    fn step(&self, from: Partial, k: usize) -> Partial {
        let vars = self.close(from.vars | self.atoms[k].vars);
        let newly = self.filters(vars) / self.filters(from.vars).max(f64::MIN_POSITIVE);
        let rows = from.rows * self.fanout(k, &from) * newly;
        Partial {
            cost: from.cost + from.rows + rows,
            rows,
            vars,
            set: from.set | (1 << k),
        }
    }
}

/// A left-deep prefix of a plan, as [`cost_based_order`] costs it: the cost so far, the
/// bindings it leaves, and the variables they bind.
#[derive(Debug, Clone, Copy)]
struct Partial {
    cost: f64,
    rows: f64,
    vars: u128,
    /// The atoms placed after the delta (bit k: the k-th).
    set: usize,
}

/// Above this many atoms after the delta, [`cost_based_order`] is greedy (2^n sets).
const MAX_EXACT_ATOMS: usize = 14;

/// How many bindings a filter keeps: half for a range comparison (the DRKG compares two
/// measurements, which rarely prunes harder; the textbook third planned 1 % more work on the
/// bench scenes), a tenth for equality, nearly all for an inequality.
fn filter_selectivity(b: &Builtin) -> f64 {
    match b {
        Builtin::Compare { op, .. } => match op {
            CmpOp::Lt | CmpOp::Le | CmpOp::Gt | CmpOp::Ge => 0.5,
            CmpOp::Eq => 0.1,
            CmpOp::Ne => 0.9,
        },
        Builtin::Arith { .. } => 1.0,
        Builtin::Different(..) => 0.9,
        Builtin::Same(..) => 0.1,
    }
}

/// The variables a body atom or built-in mentions (an arithmetic result included).
fn body_vars(b: &BodyAtom) -> impl Iterator<Item = VarId> + '_ {
    let (terms, out): (Vec<&Term>, Option<VarId>) = match b {
        BodyAtom::Atom(a) => (a.args.iter().collect(), None),
        BodyAtom::Builtin(bi) => (
            builtin_inputs(bi),
            match bi {
                Builtin::Arith { out, .. } => Some(*out),
                _ => None,
            },
        ),
    };
    terms
        .into_iter()
        .filter_map(|t| match t {
            Term::Var(v) => Some(*v),
            Term::Const(_) => None,
        })
        .chain(out)
}

/// The strata as text, for snapshots and `drklc graph --strata`.
pub fn strata_text(rb: &RuleBase, an: &Analysis) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for (i, s) in an.strata.iter().enumerate() {
        let preds: Vec<&str> = s.preds.iter().map(|p| rb.pred(*p).name.as_str()).collect();
        let _ = writeln!(
            out,
            "stratum {i} ({}): {}",
            if s.provenance_only {
                "provenance only"
            } else if s.recursive {
                "recursive"
            } else {
                "non-recursive"
            },
            preds.join(", ")
        );
        for sr in &s.rules {
            let rule = rb.rule(sr.rule);
            let _ = writeln!(out, "  rule {}", rule.name);
            for p in &sr.plans {
                let steps: Vec<String> = p.steps.iter().map(|st| step_text(rb, rule, st)).collect();
                let _ = writeln!(out, "    plan: {}", steps.join(" ; "));
            }
        }
    }
    let idx: Vec<String> = an
        .indexes
        .iter()
        .enumerate()
        .filter(|(_, ix)| ix[0] || ix[1])
        .map(|(p, ix)| {
            let cols: Vec<&str> = [(ix[0], "0"), (ix[1], "1")]
                .iter()
                .filter(|x| x.0)
                .map(|x| x.1)
                .collect();
            format!("{}[{}]", rb.predicates[p].name, cols.join(","))
        })
        .collect();
    let _ = writeln!(out, "indexes: {}", idx.join(" "));
    out
}

fn step_text(rb: &RuleBase, rule: &Rule, st: &Step) -> String {
    match st {
        Step::Scan {
            body,
            version,
            access,
            ..
        } => {
            let BodyAtom::Atom(a) = &rule.body[*body] else {
                return String::new();
            };
            let v = match version {
                Version::Full => "",
                Version::Old => "old ",
                Version::Delta => "Δ ",
                Version::Asserted => "asserted ",
                Version::Derived => "derived ",
            };
            let acc = match access {
                Access::Scan => "scan".to_string(),
                Access::Index(c) => format!("idx{c}"),
                Access::Lookup => "lookup".to_string(),
            };
            format!("{v}{} [{acc}]", crate::pretty::atom(rb, rule, a))
        }
        Step::Filter { body } | Step::Compute { body, .. } => {
            crate::pretty::body_atom(rb, rule, &rule.body[*body])
        }
    }
}

/// A copy `P(x, y) ⇒ Q(..)` of recursive stratum `s` over the stratum's own facts, when the
/// closure can compute its pairs: it must be the only rule of `Q` that reads the stratum. The
/// others run once, in the first round, before any rule that reads the stratum (the
/// generated loop's order), so each fact of `Q` has their pairs before this rule's, which is
/// where the closure puts the pairs it computes. (With two such rules of one head, which
/// comes first for a fact would depend on the rounds.)
fn lazy_copy_rule(
    rb: &RuleBase,
    s: &Stratum,
    sr: &StratumRule,
    rows: LazyRows,
) -> Option<LazyTypingRule> {
    let reads_stratum = |r: RuleId| {
        rb.rule(r)
            .body
            .iter()
            .any(|b| matches!(b, BodyAtom::Atom(a) if s.preds.contains(&a.pred)))
    };
    let rule = rb.rule(sr.rule);
    let [head] = rule.head.as_slice() else {
        return None;
    };
    if head.args.len() != 2 || !reads_stratum(sr.rule) {
        return None;
    }
    let alone = s.rules.iter().all(|o| {
        o.rule == sr.rule
            || !rb.rule(o.rule).head.iter().any(|h| h.pred == head.pred)
            || !reads_stratum(o.rule)
    });
    if !alone {
        return None;
    }
    LazyTypingRule::of(rb, sr.rule, rows)
}

/// Rule `sr` of stratum `s` when the closure computes its pairs below `Full`
/// ([`LazyTypingRule`]): a late rule of the provenance-only stratum, a rule of a one-pass
/// stratum of one class whose every rule has the lazy shape, or a copy over a recursive
/// stratum (`lazy_copy_rule`). The last two conditions keep each fact's derivations in
/// order: no rule the engine runs records a pair after the closure's would have been. A
/// scheduling decision, so it lives here; the closure only computes.
pub fn lazy_typing_rule(rb: &RuleBase, s: &Stratum, sr: &StratumRule) -> Option<LazyTypingRule> {
    let rows = |sr: &StratumRule| match sr.plans.as_slice() {
        [plan] => match plan.steps.as_slice() {
            [Step::Scan { version, .. }] => Some(match version {
                Version::Asserted => LazyRows::Asserted,
                Version::Derived => LazyRows::Derived,
                _ => LazyRows::All,
            }),
            _ => None,
        },
        _ => None,
    };
    if s.provenance_only {
        return LazyTypingRule::of(rb, sr.rule, rows(sr)?);
    }
    if s.recursive {
        return lazy_copy_rule(rb, s, sr, rows(sr)?);
    }
    let one_class = matches!(s.preds.as_slice(), [c] if rb.pred(*c).kind == PredKind::Class);
    let all_lazy = || {
        s.rules.iter().all(|other| {
            rows(other).is_some_and(|r| LazyTypingRule::of(rb, other.rule, r).is_some())
        })
    };
    if s.recursive || !one_class || !all_lazy() {
        return None;
    }
    LazyTypingRule::of(rb, sr.rule, rows(sr)?)
}

/// The rules among those that conclude lazy copy rule `copy`'s body (`Q ⇒ P` makes `P`; they
/// make `Q`) that are copies `P ⇒ Q` which `copy` maps back to the same row of `P`: the other
/// direction of an inverse or an equivalence, or a symmetric rule itself. A row of `Q` that
/// one of them derived is the copy of a row of `P` that is there, so `copy` adds nothing from
/// it. Below `Full` the engine skips the rows they added the round before
/// ([`skippable_sources`]); when every source of `Q` is one, a copy scans only `Q`'s asserted
/// rows.
fn copies_undone_by(rb: &RuleBase, copy: &LazyTypingRule) -> Vec<RuleId> {
    if copy.arity != 2 {
        return Vec::new();
    }
    rb.rule_ids()
        .filter(|&r| rb.rule(r).head.iter().any(|h| h.pred == copy.body))
        .filter(|&r| maps_back(rb, copy, r))
        .collect()
}

/// The rules of recursive stratum `s` whose rows lazy copy rule `copy` (`Q ⇒ P`) may pass
/// over: every row such a rule adds to `Q` in a round has its image under `copy` in `P` by
/// the next round, when `copy` reads it, so below `Full` `copy` would add and record nothing
/// from it. Two kinds, in stratum order:
/// - a copy `P ⇒ Q` that `copy` maps back (`copies_undone_by`);
/// - a rule of the stratum run once (no body atom in the stratum) such that a rule of the
///   stratum run once that concludes `P` fires wherever it does, with the head bound to the
///   image (`symmetry::body_maps_into`; atoms of two mutually inverse properties of earlier
///   strata are compared in one orientation). It may be the rule itself: the DRKG's
///   `same_lane` derives each row's mirror; `left_adjacent_lane` and `right_adjacent_lane`
///   derive each other's inverse rows; the plain copies of `in_left_adjacent_lane` and
///   `in_right_adjacent_lane` into `in_adjacent_lane` each other's mirrors.
pub fn skippable_sources(rb: &RuleBase, s: &Stratum, copy: &LazyTypingRule) -> Vec<RuleId> {
    if copy.arity != 2 {
        return Vec::new();
    }
    let undone = copies_undone_by(rb, copy);
    let in_stratum = |p: PredId| s.preds.contains(&p);
    // A rule of the stratum run once, with one head over two variables.
    let once = |r: RuleId| -> Option<(PredId, VarId, VarId)> {
        let rule = rb.rule(r);
        if rule
            .body
            .iter()
            .any(|b| matches!(b, BodyAtom::Atom(a) if in_stratum(a.pred)))
        {
            return None;
        }
        match rule.head.as_slice() {
            [h] => match h.args.as_slice() {
                [Term::Var(x), Term::Var(y)] => Some((h.pred, *x, *y)),
                _ => None,
            },
            _ => None,
        }
    };
    // Properties of earlier strata that are each other's inverse (a one-atom swap each way
    // is a rule, so their facts mirror each other by now): each pair's atoms are compared
    // written as the one of the lower id.
    let swaps: BTreeSet<(PredId, PredId)> = rb
        .rule_ids()
        .filter_map(|r| LazyTypingRule::of(rb, r, LazyRows::All))
        .filter(|l| l.arity == 2 && l.cols == [1, 0] && l.body != l.head)
        .map(|l| (l.body, l.head))
        .collect();
    let mut partner: Vec<Option<PredId>> = vec![None; rb.predicates.len()];
    for &(p, q) in &swaps {
        if !in_stratum(p) && !in_stratum(q) && swaps.contains(&(q, p)) {
            partner[p.0 as usize] = Some(q);
        }
    }
    let canon = |a: &Atom| match (partner[a.pred.0 as usize], a.args.as_slice()) {
        (Some(q), [u, v]) if q < a.pred => Atom {
            pred: q,
            args: vec![v.clone(), u.clone()],
        },
        _ => a.clone(),
    };
    s.rules
        .iter()
        .map(|sr| sr.rule)
        .filter(|&r| {
            if undone.contains(&r) {
                return true;
            }
            let Some((head, x, y)) = once(r) else {
                return false;
            };
            if head != copy.body || r == copy.rule {
                return false;
            }
            // `copy` makes [h[cols[0]], h[cols[1]]] of the head row h = (x, y): some rule run
            // once makes that row wherever `r` fires.
            let h = [x, y];
            let image = (h[copy.cols[0] as usize], h[copy.cols[1] as usize]);
            s.rules.iter().any(|other| {
                once(other.rule).is_some_and(|(head2, x2, y2)| {
                    head2 == copy.head
                        && crate::symmetry::body_maps_into(
                            rb.rule(other.rule),
                            rb.rule(r),
                            &[(x2, image.0), (y2, image.1)],
                            &canon,
                        )
                })
            })
        })
        .collect()
}

/// Whether rule `r` is a one-atom copy from `copy`'s head to its body that `copy` undoes.
fn maps_back(rb: &RuleBase, copy: &LazyTypingRule, r: RuleId) -> bool {
    let Some(back) = LazyTypingRule::of(rb, r, LazyRows::All) else {
        return false;
    };
    // `back` makes Q-row q from P-row p by q[i] = p[back.cols[i]]; `copy` makes P-row
    // [q[copy.cols[0]], q[copy.cols[1]]] from it, which must be p again.
    back.body == copy.head
        && back.head == copy.body
        && back.arity == 2
        && back.cols[copy.cols[0] as usize] == 0
        && back.cols[copy.cols[1] as usize] == 1
}
