//! Why a rule does not derive a fact: its body matched against a closure condition by
//! condition, starting from the bindings the expected fact gives the rule's head, up to the
//! first condition that no match passes. `drklc test` reports it under a failed
//! `expect ATOM by RULE`, so that a rule author sees *which* condition fails and with what
//! values, rather than only that the fact is missing; `drkl reason --why-not RULE` and
//! `drkl batch --why-not RULE` ask the same of a rule that concludes nothing in a scene,
//! starting from no bindings ([`why_silent`]).
//!
//! Conditions are taken in the order the rule states them, except that a built-in waits until
//! its inputs are bound (DL-safety guarantees some order binds them). Conditions are shown in
//! the rule's own terms: the lowering's state and value variables read back as `a @ f` and
//! `speed(a @ f)`, numbers with the unit of what they are compared with.

use crate::analysis::term_sort;
use crate::builtins;
use crate::closure::{num_raw, raw_num, Closure};
use crate::ir::*;
use crate::pretty;

/// The first condition of a rule that no match passes.
#[derive(Debug, Clone, PartialEq)]
pub struct NearMiss {
    pub rule: String,
    /// How many of the rule's conditions held before it.
    pub held: usize,
    /// The condition, in the rule's terms (`speed(a @ f) < 0.5 m/s`).
    pub condition: String,
    /// What the matches that reached it had there (`speed(car @ f0) is 1 m/s`), at most
    /// [`SHOWN`] and then how many more; for an atom whose predicate has no facts at all,
    /// that alone.
    pub found: Vec<String>,
    /// Whether the matches were cut at [`MOST_CANDIDATES`] on the way (so the condition is
    /// where the first of them stop, not necessarily all).
    pub partial: bool,
}

impl NearMiss {
    /// `of the first 4096 matches` when the matches were cut on the way ([`NearMiss::partial`]).
    pub fn cut_note(&self) -> Option<String> {
        self.partial
            .then(|| format!("of the first {MOST_CANDIDATES} matches"))
    }

    /// One line: ``slow_stop` fails at `speed(a @ f) < 0.5 m/s` (speed(car @ f0) is 1 m/s)`.
    pub fn text(&self) -> String {
        let found = if self.found.is_empty() {
            String::new()
        } else {
            format!(" ({})", self.found.join("; "))
        };
        let partial = self
            .cut_note()
            .map(|note| format!(", {note}"))
            .unwrap_or_default();
        format!(
            "`{}` fails at `{}`{found}{partial}",
            self.rule, self.condition
        )
    }
}

/// The most matches shown for the failing condition.
pub const SHOWN: usize = 3;

/// The most partial matches followed: enough for a test's few facts, and a bound on the work
/// when a condition early in a rule matches widely.
pub const MOST_CANDIDATES: usize = 4096;

/// Why `rule` does not derive `fact` in `closure`: `None` when no head atom of the rule has
/// `fact`'s predicate and values (the rule cannot conclude it at all), or when every
/// condition holds (then the rule does derive it).
pub fn why_not(rb: &RuleBase, closure: &Closure, rule: RuleId, fact: &Fact) -> Option<NearMiss> {
    let r = rb.rule(rule);
    let start = r
        .head
        .iter()
        .find_map(|h| unify(closure, h, fact, vec![None; r.vars.len()]))?;
    first_failure(rb, closure, rule, start)
}

/// Why `rule` concludes nothing in `closure` (`drkl reason --why-not`): the first condition
/// that no match passes, from no bindings at all; `None` when the rule fires.
pub fn why_silent(rb: &RuleBase, closure: &Closure, rule: RuleId) -> Option<NearMiss> {
    first_failure(rb, closure, rule, vec![None; rb.rule(rule).vars.len()])
}

fn first_failure(
    rb: &RuleBase,
    closure: &Closure,
    rule: RuleId,
    start: Binding,
) -> Option<NearMiss> {
    let r = rb.rule(rule);
    let names = Names::new(rb, r);
    let mut candidates = vec![start];
    let mut left: Vec<usize> = (0..r.body.len()).collect();
    let mut held = 0;
    let mut partial = false;
    while !left.is_empty() {
        let at = next_condition(r, &left, &candidates[0]);
        let item = left.remove(at);
        let mut next: Vec<Binding> = Vec::new();
        for b in &candidates {
            next.extend(extend(closure, r, &r.body[item], b));
            if next.len() > MOST_CANDIDATES {
                next.truncate(MOST_CANDIDATES);
                partial = true;
                break;
            }
        }
        if next.is_empty() {
            return Some(NearMiss {
                rule: r.name.clone(),
                held,
                condition: names.condition(&r.body[item]),
                found: names.found(closure, &r.body[item], &candidates),
                partial,
            });
        }
        held += 1;
        candidates = next;
    }
    None
}

/// Raw values of the rule's variables, `None` where not bound yet.
type Binding = Vec<Option<u64>>;

/// The next condition to match, as an index into `left`: the first (in the rule's order) that
/// can be matched with what is bound: a built-in whose inputs are bound, or an atom that
/// shares a bound variable or a constant; else the first atom.
fn next_condition(r: &Rule, left: &[usize], bound: &Binding) -> usize {
    let is_bound = |t: &Term| match t {
        Term::Var(v) => bound[v.0 as usize].is_some(),
        Term::Const(_) => true,
    };
    let ready = |b: &BodyAtom| match b {
        BodyAtom::Atom(a) => a.args.iter().any(is_bound),
        BodyAtom::Builtin(Builtin::Arith { args, .. }) => args.iter().all(is_bound),
        BodyAtom::Builtin(Builtin::Compare { lhs, rhs, .. })
        | BodyAtom::Builtin(Builtin::Different(lhs, rhs))
        | BodyAtom::Builtin(Builtin::Same(lhs, rhs)) => is_bound(lhs) && is_bound(rhs),
    };
    left.iter()
        .position(|&i| ready(&r.body[i]))
        .or_else(|| {
            left.iter()
                .position(|&i| matches!(r.body[i], BodyAtom::Atom(_)))
        })
        .unwrap_or(0)
}

/// A constant's raw value in `closure`; `None` for an individual the closure has never seen
/// (it matches nothing).
fn const_raw(closure: &Closure, v: &Value) -> Option<u64> {
    match v {
        Value::Ind(n) => closure.symbols().get(n).map(|s| s as u64),
        Value::Num(x) => Some(num_raw(*x)),
    }
}

/// `b` with the terms of `atom` set to `fact`'s values, if they agree.
fn unify(closure: &Closure, atom: &Atom, fact: &Fact, b: Binding) -> Option<Binding> {
    if atom.pred != fact.pred {
        return None;
    }
    let row: Vec<u64> = fact
        .args
        .iter()
        .map(|v| const_raw(closure, v))
        .collect::<Option<_>>()?;
    bind_row(closure, atom, &row, b)
}

fn bind_row(closure: &Closure, atom: &Atom, row: &[u64], mut b: Binding) -> Option<Binding> {
    for (t, &raw) in atom.args.iter().zip(row) {
        match t {
            Term::Const(c) => {
                if const_raw(closure, c) != Some(raw) {
                    return None;
                }
            }
            Term::Var(v) => match b[v.0 as usize] {
                Some(x) if x != raw => return None,
                _ => b[v.0 as usize] = Some(raw),
            },
        }
    }
    Some(b)
}

/// Every extension of `b` that passes `item`.
fn extend(closure: &Closure, r: &Rule, item: &BodyAtom, b: &Binding) -> Vec<Binding> {
    let raw = |t: &Term| match t {
        Term::Var(v) => b[v.0 as usize],
        Term::Const(c) => const_raw(closure, c),
    };
    match item {
        BodyAtom::Atom(a) => {
            let rel = closure.relation(a.pred);
            let arity = a.args.len();
            rel.rows
                .iter()
                .filter_map(|row| bind_row(closure, a, &row[..arity], b.clone()))
                .collect()
        }
        BodyAtom::Builtin(Builtin::Compare { op, lhs, rhs, .. }) => {
            let (Some(x), Some(y)) = (raw(lhs), raw(rhs)) else {
                return Vec::new();
            };
            let numeric = term_sort(r, lhs) == Sort::Number && term_sort(r, rhs) == Sort::Number;
            if builtins::compare_raw(*op, numeric, x, y) {
                vec![b.clone()]
            } else {
                Vec::new()
            }
        }
        BodyAtom::Builtin(Builtin::Different(x, y)) => match (raw(x), raw(y)) {
            (Some(x), Some(y)) if x != y => vec![b.clone()],
            _ => Vec::new(),
        },
        BodyAtom::Builtin(Builtin::Same(x, y)) => match (raw(x), raw(y)) {
            (Some(x), Some(y)) if x == y => vec![b.clone()],
            _ => Vec::new(),
        },
        BodyAtom::Builtin(Builtin::Arith { op, out, args }) => {
            let Some(a) = args.first().and_then(raw) else {
                return Vec::new();
            };
            let second = match args.get(1) {
                Some(t) => match raw(t) {
                    Some(x) => raw_num(x),
                    None => return Vec::new(),
                },
                None => 0.0,
            };
            let Some(x) = builtins::arith(*op, raw_num(a), second) else {
                return Vec::new();
            };
            let mut next = b.clone();
            match next[out.0 as usize] {
                Some(have) if have != num_raw(x) => Vec::new(),
                _ => {
                    next[out.0 as usize] = Some(num_raw(x));
                    vec![next]
                }
            }
        }
    }
}

/// What a variable of the lowering stands for in the rule as written.
#[derive(Clone)]
enum Def {
    /// A variable of the rule as written (or one whose definition is not found).
    Written,
    /// The state `entity @ frame` (`has_state(entity, s) ∧ at_frame(s, frame)`).
    State(Term, Term),
    /// A data value `pred(subject)`.
    Value(PredId, Term),
    /// A computed temporary `op(args)`.
    Computed(ArithOp, Vec<Term>),
}

/// How the rule's variables read in its own terms: a state variable of the lowering as
/// `a @ f`, a data value as `speed(a @ f)`, a computed temporary as its expression; with a
/// match's values, `car @ f0` and `speed(car @ f0)`.
/// A condition of `rule`'s body in the rule's terms (`speed(a @ f) < 0.5 m/s`, `in_lane(a @ f,
/// l)`), as near misses and coverage reports show it.
pub fn condition_text(rb: &RuleBase, rule: &Rule, b: &BodyAtom) -> String {
    Names::new(rb, rule).condition(b)
}

struct Names<'a> {
    rb: &'a RuleBase,
    rule: &'a Rule,
    defs: Vec<Def>,
}

/// Nesting beyond which a definition is shown by its variable's name (a guard only: the
/// lowering's definitions do not form cycles).
const DEEPEST: usize = 16;

impl<'a> Names<'a> {
    fn new(rb: &'a RuleBase, r: &'a Rule) -> Names<'a> {
        let has_state = rb.pred_by_name("has_state");
        let at_frame = rb.pred_by_name("at_frame");
        let var = |t: &Term| match t {
            Term::Var(v) => Some(v.0 as usize),
            Term::Const(_) => None,
        };
        let mut entity = vec![None; r.vars.len()];
        let mut frame = vec![None; r.vars.len()];
        let mut defs = vec![Def::Written; r.vars.len()];
        for b in &r.body {
            match b {
                BodyAtom::Atom(a) if a.args.len() == 2 => {
                    let (x, y) = (&a.args[0], &a.args[1]);
                    if Some(a.pred) == has_state {
                        if let Some(s) = var(y) {
                            entity[s] = Some(x.clone());
                        }
                    } else if Some(a.pred) == at_frame {
                        if let Some(s) = var(x) {
                            frame[s] = Some(y.clone());
                        }
                    } else if rb.pred(a.pred).kind == PredKind::DataProperty {
                        if let Some(v) = var(y).filter(|&v| r.vars[v].synthetic) {
                            if matches!(defs[v], Def::Written) {
                                defs[v] = Def::Value(a.pred, x.clone());
                            }
                        }
                    }
                }
                BodyAtom::Builtin(Builtin::Arith { op, out, args })
                    if r.vars[out.0 as usize].synthetic =>
                {
                    defs[out.0 as usize] = Def::Computed(*op, args.clone());
                }
                _ => {}
            }
        }
        for (v, (e, f)) in entity.into_iter().zip(frame).enumerate() {
            if let (Some(e), Some(f)) = (e, f) {
                if r.vars[v].synthetic {
                    defs[v] = Def::State(e, f);
                }
            }
        }
        Names { rb, rule: r, defs }
    }

    /// Variable `v` in the rule's terms; with `values`, its bound individuals by name.
    fn var(&self, v: usize, values: Option<(&Closure, &Binding)>, depth: usize) -> String {
        let var = &self.rule.vars[v];
        let bound = |t: &Term| match (t, values) {
            (Term::Var(w), Some((_, b))) => b[w.0 as usize].is_some(),
            (Term::Const(_), _) => true,
            _ => false,
        };
        if let (Some((closure, b)), Sort::Individual) = (values, var.sort) {
            // A state reads as `car @ f0` once its entity and frame are known, else by name.
            let by_parts = matches!(&self.defs[v], Def::State(e, f) if bound(e) && bound(f));
            if let Some(raw) = b[v].filter(|_| !by_parts) {
                return pretty::value(&closure.decode(Sort::Individual, raw));
            }
        }
        if depth > DEEPEST {
            return var.name.clone();
        }
        let term = |t: &Term| self.term_at(t, values, depth + 1);
        match &self.defs[v] {
            Def::Written => var.name.clone(),
            Def::State(e, f) => format!("{} @ {}", term(e), term(f)),
            Def::Value(p, subject) => format!("{}({})", self.rb.pred(*p).name, term(subject)),
            Def::Computed(op, args) => {
                let args: Vec<String> = args.iter().map(term).collect();
                match (op, args.as_slice()) {
                    (ArithOp::Add, [a, b]) => format!("({a} + {b})"),
                    (ArithOp::Sub, [a, b]) => format!("({a} - {b})"),
                    (ArithOp::Mul, [a, b]) => format!("{a} * {b}"),
                    (ArithOp::Div, [a, b]) => format!("{a} / {b}"),
                    (ArithOp::Neg, [a]) => format!("-{a}"),
                    (op, args) => format!("{}({})", pretty::arith_name(*op), args.join(", ")),
                }
            }
        }
    }

    fn term_at(&self, t: &Term, values: Option<(&Closure, &Binding)>, depth: usize) -> String {
        match t {
            Term::Var(v) => self.var(v.0 as usize, values, depth),
            Term::Const(Value::Num(x)) => Names::number(*x, None),
            Term::Const(c) => pretty::value(c),
        }
    }

    fn term(&self, t: &Term) -> String {
        self.term_at(t, None, 0)
    }

    /// A number as it would be written beside `unit` ([`pretty::short_num`]), the unit after.
    fn number(x: f64, unit: Option<&str>) -> String {
        let s = pretty::short_num(x);
        match unit {
            Some(u) if !u.is_empty() => format!("{s} {u}"),
            _ => s,
        }
    }

    /// The unit of a comparison's sides: that of whichever is a variable with one.
    fn unit_of(&self, terms: &[&Term]) -> Option<&str> {
        terms.iter().find_map(|t| match t {
            Term::Var(v) => self.rule.vars[v.0 as usize].unit.as_deref(),
            Term::Const(_) => None,
        })
    }

    fn side(&self, t: &Term, unit: Option<&str>) -> String {
        match t {
            Term::Const(Value::Num(x)) => Names::number(*x, unit),
            t => self.term(t),
        }
    }

    fn condition(&self, b: &BodyAtom) -> String {
        match b {
            BodyAtom::Atom(a) => {
                // The atom that reads a value the rule writes as `speed(a @ f)`: that value
                // (`speed(a @ f, speed(a @ f))` would say it twice).
                if let [_, Term::Var(v)] = a.args.as_slice() {
                    if matches!(self.defs[v.0 as usize], Def::Value(p, _) if p == a.pred) {
                        return self.var(v.0 as usize, None, 0);
                    }
                }
                let args: Vec<String> = a.args.iter().map(|t| self.term(t)).collect();
                format!("{}({})", self.rb.pred(a.pred).name, args.join(", "))
            }
            BodyAtom::Builtin(Builtin::Compare { op, lhs, rhs, .. }) => {
                let unit = self.unit_of(&[lhs, rhs]);
                format!(
                    "{} {} {}",
                    self.side(lhs, unit),
                    pretty::cmp_op(*op),
                    self.side(rhs, unit)
                )
            }
            BodyAtom::Builtin(Builtin::Different(x, y)) => {
                format!("{} != {}", self.term(x), self.term(y))
            }
            BodyAtom::Builtin(Builtin::Same(x, y)) => {
                format!("{} == {}", self.term(x), self.term(y))
            }
            BodyAtom::Builtin(Builtin::Arith { out, .. }) => {
                format!("{} is a finite number", self.var(out.0 as usize, None, 0))
            }
        }
    }

    /// What the matches that reached the failing condition had there: for a built-in, the
    /// values of its inputs (`speed(car @ f0) is 1 m/s`); for an atom, the atom with its
    /// bound terms filled in, which nothing in the closure matches.
    fn found(&self, closure: &Closure, b: &BodyAtom, candidates: &[Binding]) -> Vec<String> {
        let vars = |terms: &[&Term]| -> Vec<usize> {
            terms
                .iter()
                .filter_map(|t| match t {
                    Term::Var(v) => Some(v.0 as usize),
                    Term::Const(_) => None,
                })
                .collect()
        };
        if let BodyAtom::Atom(a) = b {
            if closure.relation(a.pred).rows.is_empty() {
                return vec![format!(
                    "there are no {} facts at all",
                    self.rb.pred(a.pred).name
                )];
            }
        }
        let mut out: Vec<String> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        let mut more = 0;
        for c in candidates {
            let values = Some((closure, c));
            let line = match b {
                BodyAtom::Atom(a) => {
                    let args: Vec<String> =
                        a.args.iter().map(|t| self.term_at(t, values, 0)).collect();
                    format!("no {}({})", self.rb.pred(a.pred).name, args.join(", "))
                }
                BodyAtom::Builtin(builtin) => {
                    // A computed side has no unit of its own: it takes that of what it is
                    // compared with.
                    let compared = match builtin {
                        Builtin::Compare { lhs, rhs, .. } => self.unit_of(&[lhs, rhs]),
                        _ => None,
                    };
                    let inputs = match builtin {
                        Builtin::Compare { lhs, rhs, .. }
                        | Builtin::Different(lhs, rhs)
                        | Builtin::Same(lhs, rhs) => vars(&[lhs, rhs]),
                        Builtin::Arith { args, .. } => vars(&args.iter().collect::<Vec<_>>()),
                    };
                    let parts: Vec<String> = inputs
                        .into_iter()
                        .filter_map(|v| {
                            let raw = c[v]?;
                            let var = &self.rule.vars[v];
                            let value = match var.sort {
                                Sort::Number => {
                                    Names::number(raw_num(raw), var.unit.as_deref().or(compared))
                                }
                                Sort::Individual => {
                                    pretty::value(&closure.decode(Sort::Individual, raw))
                                }
                            };
                            let name = match var.sort {
                                Sort::Number => self.var(v, values, 0),
                                Sort::Individual => var.name.clone(),
                            };
                            (name != value).then(|| format!("{name} is {value}"))
                        })
                        .collect();
                    parts.join(", ")
                }
            };
            if line.is_empty() || !seen.insert(line.clone()) {
                continue;
            }
            if out.len() < SHOWN {
                out.push(line);
            } else {
                more += 1;
            }
        }
        if more > 0 {
            out.push(format!("{more} more like these"));
        }
        out
    }
}
