//! Analysis of a rule base: the predicate dependency graph, strata (its strongly connected
//! components in topological order), the DL-safety re-check and a join plan per rule.
//!
//! The plans are what both the reference interpreter and the Rust backend execute, so the
//! two engines enumerate exactly the same derivations.

use crate::ir::*;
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
}

#[derive(Debug, Clone, PartialEq)]
pub struct Stratum {
    pub preds: Vec<PredId>,
    pub recursive: bool,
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
    let mut errors = Vec::new();
    for rule in &rb.rules {
        check_rule(rb, rule, &mut errors);
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let graph = dependency_graph(rb);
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
            let own: Vec<usize> = rule
                .body
                .iter()
                .enumerate()
                .filter_map(|(i, b)| match b {
                    BodyAtom::Atom(a) if recursive && preds.contains(&a.pred) => Some(i),
                    _ => None,
                })
                .collect();
            let plans = if own.is_empty() {
                vec![plan(rule, None, &[])]
            } else {
                own.iter().map(|&d| plan(rule, Some(d), &own)).collect()
            };
            for p in &plans {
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
            rules.push(StratumRule {
                rule: rule_id,
                heads,
                plans,
            });
        }
        strata.push(Stratum {
            preds,
            recursive,
            rules,
        });
    }
    Ok(Analysis {
        graph,
        strata,
        indexes,
        constants: constants(rb),
    })
}

/// The predicate dependency graph: every predicate is a node; each rule adds an edge from each
/// body predicate to each head predicate.
pub fn dependency_graph(rb: &RuleBase) -> DiGraphMap<u32, Vec<RuleId>> {
    let mut g = DiGraphMap::new();
    for i in 0..rb.predicates.len() as u32 {
        g.add_node(i);
    }
    for id in rb.rule_ids() {
        let rule = rb.rule(id);
        for b in &rule.body {
            let BodyAtom::Atom(a) = b else { continue };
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
/// inputs are bound, and the atom with the most bound columns (fully bound first, ties in
/// source order). `own` lists the body atoms of the rule's own (recursive) stratum.
fn plan(rule: &Rule, delta: Option<usize>, own: &[usize]) -> Plan {
    let mut bound: BTreeSet<VarId> = BTreeSet::new();
    let mut steps = Vec::new();
    let mut atoms: Vec<usize> = rule
        .body
        .iter()
        .enumerate()
        .filter_map(|(i, b)| matches!(b, BodyAtom::Atom(_)).then_some(i))
        .collect();
    let mut builtins: Vec<usize> = rule
        .body
        .iter()
        .enumerate()
        .filter_map(|(i, b)| matches!(b, BodyAtom::Builtin(_)).then_some(i))
        .collect();
    let version = |i: usize| match delta {
        Some(d) if i == d => Version::Delta,
        Some(d) if i < d && own.contains(&i) => Version::Old,
        _ => Version::Full,
    };
    let is_bound = |t: &Term, bound: &BTreeSet<VarId>| match t {
        Term::Const(_) => true,
        Term::Var(v) => bound.contains(v),
    };
    let mut next_atom = delta;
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
            next_atom = atoms.iter().copied().max_by_key(|&i| {
                let BodyAtom::Atom(a) = &rule.body[i] else {
                    return (false, 0, 0);
                };
                let n = a.args.iter().filter(|t| is_bound(t, &bound)).count();
                (n == a.args.len(), n, usize::MAX - i)
            });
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

/// The strata as text, for snapshots and `drklc graph --strata`.
pub fn strata_text(rb: &RuleBase, an: &Analysis) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for (i, s) in an.strata.iter().enumerate() {
        let preds: Vec<&str> = s.preds.iter().map(|p| rb.pred(*p).name.as_str()).collect();
        let _ = writeln!(
            out,
            "stratum {i} ({}): {}",
            if s.recursive {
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
