//! W0104: a rule whose comparisons of one value with constants no number satisfies together
//! (`speed(a @ f) < 3 m/s` and `speed(a @ f) > 5 m/s`), so it can never fire. The usual cause
//! is a comparison turned round or a threshold mistyped; `drklc test` would only show it as a
//! rule that never fires, if a test happens to cover it.
//!
//! A value is a data property of a term (`speed(a @ f)`) or a `let` (read through to what it
//! names, so `let v = speed(a @ f)` and `speed(a @ f) > 5 m/s` compare one value); the other
//! side must be a number (a literal or an inlined constant). `!=` is left out: it never empties
//! an interval of reals on its own.

use super::{BodyItem, Expr, Hir, LocalKind, Rule, Term, UnaryFn};
use crate::diagnostics::{Code, Diagnostic};
use crate::syntax::ast::CmpOp;
use drkl_vocab::Vocabulary;

/// One end of an interval: the bound and whether it is included.
type End = Option<(f64, bool)>;

/// The numbers a value may take after the comparisons so far.
#[derive(Debug, Clone, Copy)]
struct Interval {
    lo: End,
    hi: End,
}

impl Interval {
    const ALL: Interval = Interval { lo: None, hi: None };

    fn of(op: CmpOp, x: f64) -> Option<Interval> {
        Some(match op {
            CmpOp::Lt => Interval {
                lo: None,
                hi: Some((x, false)),
            },
            CmpOp::Le => Interval {
                lo: None,
                hi: Some((x, true)),
            },
            CmpOp::Gt => Interval {
                lo: Some((x, false)),
                hi: None,
            },
            CmpOp::Ge => Interval {
                lo: Some((x, true)),
                hi: None,
            },
            CmpOp::Eq => Interval {
                lo: Some((x, true)),
                hi: Some((x, true)),
            },
            CmpOp::Ne => return None,
        })
    }

    fn meet(self, o: Interval) -> Interval {
        let lo = match (self.lo, o.lo) {
            (Some(a), Some(b)) => Some(if a.0 > b.0 || (a.0 == b.0 && !a.1) {
                a
            } else {
                b
            }),
            (a, b) => a.or(b),
        };
        let hi = match (self.hi, o.hi) {
            (Some(a), Some(b)) => Some(if a.0 < b.0 || (a.0 == b.0 && !a.1) {
                a
            } else {
                b
            }),
            (a, b) => a.or(b),
        };
        Interval { lo, hi }
    }

    fn is_empty(self) -> bool {
        match (self.lo, self.hi) {
            (Some((lo, lo_in)), Some((hi, hi_in))) => lo > hi || (lo == hi && !(lo_in && hi_in)),
            _ => false,
        }
    }
}

/// `op` with its sides swapped: `3 < x` is `x > 3`.
fn flipped(op: CmpOp) -> CmpOp {
    match op {
        CmpOp::Lt => CmpOp::Gt,
        CmpOp::Le => CmpOp::Ge,
        CmpOp::Gt => CmpOp::Lt,
        CmpOp::Ge => CmpOp::Le,
        other => other,
    }
}

fn number(e: &Expr) -> Option<f64> {
    match e {
        Expr::Number(x) => Some(*x),
        Expr::Unary {
            op: UnaryFn::Neg,
            arg,
        } => number(arg).map(|x| -x),
        _ => None,
    }
}

/// Reports every rule of `hir` whose comparisons cannot hold together.
pub fn check(vocab: &Vocabulary, hir: &Hir, diags: &mut Vec<Diagnostic>) {
    for rule in &hir.rules {
        if let Some(d) = contradiction(vocab, rule) {
            diags.push(d);
        }
    }
}

/// What a `let` names, read through (a guard stops at a chain deeper than the rule).
fn resolved<'r>(rule: &'r Rule, e: &'r Expr) -> &'r Expr {
    let mut e = e;
    for _ in 0..rule.locals.len() {
        let Expr::Local(l) = e else { break };
        let bound = rule.body.iter().find_map(|b| match b {
            BodyItem::Let { local, value } if local == l => Some(value),
            _ => None,
        });
        match bound {
            Some(v) => e = v,
            None => break,
        }
    }
    e
}

fn contradiction(vocab: &Vocabulary, rule: &Rule) -> Option<Diagnostic> {
    // Per value: the interval so far and the comparisons that made it, as written.
    let mut values: Vec<(&Expr, Interval, Vec<String>)> = Vec::new();
    for item in &rule.body {
        let BodyItem::Compare { op, lhs, rhs } = item else {
            continue;
        };
        let (value, op, x) = match (number(lhs), number(rhs)) {
            (None, Some(x)) => (lhs, *op, x),
            (Some(x), None) => (rhs, flipped(*op), x),
            _ => continue,
        };
        // A `let` of a data property is that property's value; a `let` of anything else is
        // a value of its own.
        let key = match (resolved(rule, value), value) {
            (data @ Expr::Data { .. }, _) => data,
            (_, local @ Expr::Local(_)) => local,
            _ => continue,
        };
        let Some(interval) = Interval::of(op, x) else {
            continue;
        };
        let text = format!(
            "{} {} {}",
            expr_text(rule, value),
            op.as_str(),
            number_text(vocab, rule, key, x)
        );
        let at = match values.iter().position(|(k, _, _)| *k == key) {
            Some(at) => at,
            None => {
                values.push((key, Interval::ALL, Vec::new()));
                values.len() - 1
            }
        };
        let (_, so_far, texts) = &mut values[at];
        *so_far = so_far.meet(interval);
        texts.push(text);
        if so_far.is_empty() {
            let conditions: Vec<String> = texts.iter().map(|t| format!("`{t}`")).collect();
            return Some(
                Diagnostic::new(
                    Code::W0104,
                    format!(
                        "rule `{}` can never fire: no value of `{}` meets {}",
                        rule.name,
                        expr_text(rule, key),
                        conditions.join(" and ")
                    ),
                )
                .at(rule.file, rule.name_span, "never fires")
                .with_help(
                    "check the comparisons for one turned round (`<` for `>`) or a mistyped \
                     threshold",
                ),
            );
        }
    }
    None
}

/// A threshold in the canonical unit of the value it bounds (numbers are SI in the HIR).
fn number_text(vocab: &Vocabulary, rule: &Rule, key: &Expr, x: f64) -> String {
    let unit = match key {
        Expr::Data { prop, .. } => vocab.data_properties.get(prop).and_then(|p| p.unit.clone()),
        Expr::Local(l) => match &rule.locals[l.0 as usize].kind {
            LocalKind::Number { dim } => Some(dim.to_string()),
            LocalKind::Entity { .. } => None,
        },
        _ => None,
    };
    let s = drkl_ir::pretty::short_num(x);
    match unit.filter(|u| !u.is_empty()) {
        Some(u) => format!("{s} {u}"),
        None => s,
    }
}

fn term_text(rule: &Rule, t: &Term) -> String {
    let local = |l: &super::LocalId| rule.locals[l.0 as usize].name.clone();
    match t {
        Term::Local(l) => local(l),
        Term::State { entity, frame } => format!("{} @ {}", local(entity), local(frame)),
        Term::Individual(n) => n.clone(),
        Term::Number(x) => x.to_string(),
    }
}

/// A value as the rule writes it: a `let` by its name, a data property as `speed(a @ f)`.
fn expr_text(rule: &Rule, e: &Expr) -> String {
    match e {
        Expr::Local(l) => rule.locals[l.0 as usize].name.clone(),
        Expr::Data { prop, subject } => format!("{prop}({})", term_text(rule, subject)),
        _ => "the value".to_string(),
    }
}
