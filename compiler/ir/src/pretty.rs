//! Plain-text rendering of IR rules and facts, for snapshots, messages and `drklc` output.
//!
//! Rules render in a Datalog-like form: `Car(?x) ∧ speed(?x, ?v) ∧ ?v > 3 ⇒ Fast(?x)`.

use crate::ir::*;
use std::fmt::Write;

/// Renders a value: individuals by name, numbers in Rust's shortest round-trip form.
pub fn value(v: &Value) -> String {
    match v {
        Value::Ind(n) => n.clone(),
        Value::Num(x) => num(*x),
    }
}

/// A number as the shortest text that reads back as the same f64.
pub fn num(x: f64) -> String {
    if x.is_finite() && x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x}")
    }
}

/// A number for people: at most three decimals, without trailing zeros (`30`, `0.278`,
/// `-4.5`), `-0` as `0`. Messages show thresholds and measured values this way.
pub fn short_num(x: f64) -> String {
    let mut s = format!("{x:.3}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

pub fn term(rule: &Rule, t: &Term) -> String {
    match t {
        Term::Var(v) => format!("?{}", rule.vars[v.0 as usize].name),
        Term::Const(c) => value(c),
    }
}

pub fn atom(rb: &RuleBase, rule: &Rule, a: &Atom) -> String {
    let args: Vec<String> = a.args.iter().map(|t| term(rule, t)).collect();
    format!("{}({})", rb.pred(a.pred).name, args.join(", "))
}

pub fn cmp_op(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Lt => "<",
        CmpOp::Le => "<=",
        CmpOp::Gt => ">",
        CmpOp::Ge => ">=",
        CmpOp::Eq => "==",
        CmpOp::Ne => "!=",
    }
}

pub fn arith_name(op: ArithOp) -> &'static str {
    match op {
        ArithOp::Add => "add",
        ArithOp::Sub => "sub",
        ArithOp::Mul => "mul",
        ArithOp::Div => "div",
        ArithOp::Abs => "abs",
        ArithOp::Neg => "neg",
        ArithOp::Pow => "pow",
        ArithOp::Round => "round",
        ArithOp::Floor => "floor",
        ArithOp::Ceil => "ceil",
        ArithOp::Min => "min",
        ArithOp::Max => "max",
    }
}

pub fn builtin(rule: &Rule, b: &Builtin) -> String {
    match b {
        Builtin::Compare { op, lhs, rhs, .. } => {
            format!("{} {} {}", term(rule, lhs), cmp_op(*op), term(rule, rhs))
        }
        Builtin::Arith { op, out, args } => {
            let args: Vec<String> = args.iter().map(|t| term(rule, t)).collect();
            format!(
                "?{} = {}({})",
                rule.vars[out.0 as usize].name,
                arith_name(*op),
                args.join(", ")
            )
        }
        Builtin::Different(a, b) => format!("differentFrom({}, {})", term(rule, a), term(rule, b)),
        Builtin::Same(a, b) => format!("sameAs({}, {})", term(rule, a), term(rule, b)),
    }
}

pub fn body_atom(rb: &RuleBase, rule: &Rule, b: &BodyAtom) -> String {
    match b {
        BodyAtom::Atom(a) => atom(rb, rule, a),
        BodyAtom::Builtin(b) => builtin(rule, b),
    }
}

/// `body ⇒ head` on one line.
pub fn rule(rb: &RuleBase, rule: &Rule) -> String {
    let body: Vec<String> = rule.body.iter().map(|b| body_atom(rb, rule, b)).collect();
    let head: Vec<String> = rule.head.iter().map(|a| atom(rb, rule, a)).collect();
    format!("{} ⇒ {}", body.join(" ∧ "), head.join(" ∧ "))
}

pub fn fact(rb: &RuleBase, f: &Fact) -> String {
    let args: Vec<String> = f.args.iter().map(value).collect();
    format!("{}({})", rb.pred(f.pred).name, args.join(", "))
}

/// The whole rule base: predicates, rules (with kind and name), disjointness, functional
/// properties and tests, one per line, for snapshots.
pub fn rule_base(rb: &RuleBase) -> String {
    let mut out = String::new();
    out.push_str("predicates:\n");
    for (i, p) in rb.predicates.iter().enumerate() {
        let unit = p
            .unit
            .as_deref()
            .map(|u| format!(" [{u}]"))
            .unwrap_or_default();
        let _ = writeln!(out, "  p{i} {} {:?}{unit}", p.name, p.kind);
    }
    out.push_str("rules:\n");
    for (i, r) in rb.rules.iter().enumerate() {
        let _ = writeln!(out, "  r{i} {:?} {}: {}", r.kind, r.name, rule(rb, r));
    }
    if !rb.disjoint_classes.is_empty() {
        out.push_str("disjoint:\n");
        for (a, b) in &rb.disjoint_classes {
            let _ = writeln!(out, "  {} ⊓ {}", rb.pred(*a).name, rb.pred(*b).name);
        }
    }
    if !rb.functional.is_empty() {
        out.push_str("functional:\n");
        for p in &rb.functional {
            let _ = writeln!(out, "  {}", rb.pred(*p).name);
        }
    }
    if !rb.tests.is_empty() {
        out.push_str("tests:\n");
        for t in &rb.tests {
            let _ = writeln!(out, "  {} ({} facts)", t.name, t.facts.len());
            for e in &t.expects {
                let _ = writeln!(out, "    expect {}", e.text);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::short_num;

    #[test]
    fn short_numbers_keep_at_most_three_decimals_and_no_trailing_zeros() {
        assert_eq!(short_num(30.0), "30");
        assert_eq!(short_num(100.0), "100");
        assert_eq!(short_num(10.0 / 36.0), "0.278");
        assert_eq!(short_num(-4.5), "-4.5");
        assert_eq!(short_num(-0.0001), "0");
        assert_eq!(short_num(1e9), "1000000000");
    }
}
