//! Whether a rule's body is symmetric in two of its variables: some renaming of the variables
//! that swaps them maps the body onto itself, atom for atom. Then every match of the body has
//! a mirror match with the two values swapped, so a rule concluding `P(x, y)` also concludes
//! `P(y, x)` in the same pass (the DRKG's `same_lane` over two states of one lane). The
//! scheduler uses it to skip the symmetric axiom's probes over such rows
//! (`analysis::skippable_sources`).
//!
//! The test is syntactic: built-ins must map onto built-ins of the same form (with the
//! arguments of `!=`, `==`, `+` and `*` in either order), so `abs(a - b)` and `abs(b - a)` do
//! not match. A body it rejects is only a missed shortcut.

use crate::ir::*;

/// Whether a renaming of `rule`'s variables with `x ↦ y` and `y ↦ x` maps its body onto
/// itself (a bijection of its atoms).
pub fn body_swaps_onto_itself(rule: &Rule, x: VarId, y: VarId) -> bool {
    if x == y {
        return false;
    }
    let mut m = Matching {
        to: vec![None; rule.vars.len()],
        from: vec![None; rule.vars.len()],
        used: vec![false; rule.body.len()],
    };
    if !m.bind(x, y) || !m.bind(y, x) {
        return false;
    }
    m.extend(&rule.body, 0)
}

/// A partial renaming of variables (`to[v]`, its inverse `from`) and the body items already
/// taken as images.
struct Matching {
    to: Vec<Option<VarId>>,
    from: Vec<Option<VarId>>,
    used: Vec<bool>,
}

impl Matching {
    /// Maps `v` to `w`, unless that contradicts the renaming so far.
    fn bind(&mut self, v: VarId, w: VarId) -> bool {
        let (vi, wi) = (v.0 as usize, w.0 as usize);
        match (self.to[vi], self.from[wi]) {
            (Some(t), _) => t == w,
            (None, Some(_)) => false,
            (None, None) => {
                self.to[vi] = Some(w);
                self.from[wi] = Some(v);
                true
            }
        }
    }

    /// Finds an image for every body item from `i` on, by trying each unused item of the
    /// same shape in turn (bodies are a dozen items, of a few shapes).
    fn extend(&mut self, body: &[BodyAtom], i: usize) -> bool {
        let Some(item) = body.get(i) else {
            return true;
        };
        for j in 0..body.len() {
            if self.used[j] {
                continue;
            }
            let saved = (self.to.clone(), self.from.clone());
            self.used[j] = true;
            if self.items(item, &body[j]) && self.extend(body, i + 1) {
                return true;
            }
            self.used[j] = false;
            (self.to, self.from) = saved;
        }
        false
    }

    /// Whether `a` maps onto `b`, extending the renaming (possibly partly, on failure: the
    /// caller restores it).
    fn items(&mut self, a: &BodyAtom, b: &BodyAtom) -> bool {
        match (a, b) {
            (BodyAtom::Atom(a), BodyAtom::Atom(b)) => {
                a.pred == b.pred
                    && a.args.len() == b.args.len()
                    && a.args.iter().zip(&b.args).all(|(s, t)| self.terms(s, t))
            }
            (BodyAtom::Builtin(a), BodyAtom::Builtin(b)) => self.builtins(a, b),
            _ => false,
        }
    }

    fn builtins(&mut self, a: &Builtin, b: &Builtin) -> bool {
        match (a, b) {
            (
                Builtin::Compare { op, lhs, rhs },
                Builtin::Compare {
                    op: op2,
                    lhs: lhs2,
                    rhs: rhs2,
                },
            ) if op == op2 => {
                let symmetric = matches!(op, CmpOp::Eq | CmpOp::Ne);
                self.pair((lhs, rhs), (lhs2, rhs2), symmetric)
            }
            (Builtin::Different(a1, a2), Builtin::Different(b1, b2))
            | (Builtin::Same(a1, a2), Builtin::Same(b1, b2)) => self.pair((a1, a2), (b1, b2), true),
            (
                Builtin::Arith { op, out, args },
                Builtin::Arith {
                    op: op2,
                    out: out2,
                    args: args2,
                },
            ) if op == op2 && args.len() == args2.len() => {
                if !self.bind(*out, *out2) {
                    return false;
                }
                match (args.as_slice(), args2.as_slice()) {
                    ([a1, a2], [b1, b2]) => self.pair(
                        (a1, a2),
                        (b1, b2),
                        matches!(op, ArithOp::Add | ArithOp::Mul),
                    ),
                    _ => args.iter().zip(args2).all(|(s, t)| self.terms(s, t)),
                }
            }
            _ => false,
        }
    }

    /// Whether `(a1, a2)` maps onto `(b1, b2)`, or onto `(b2, b1)` when the order does not
    /// matter.
    fn pair(&mut self, (a1, a2): (&Term, &Term), (b1, b2): (&Term, &Term), either: bool) -> bool {
        let saved = (self.to.clone(), self.from.clone());
        if self.terms(a1, b1) && self.terms(a2, b2) {
            return true;
        }
        (self.to, self.from) = saved;
        either && self.terms(a1, b2) && self.terms(a2, b1)
    }

    fn terms(&mut self, a: &Term, b: &Term) -> bool {
        match (a, b) {
            (Term::Var(v), Term::Var(w)) => self.bind(*v, *w),
            (Term::Const(c), Term::Const(d)) => c == d,
            _ => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::text::parse_rule_base;

    fn swaps(rules: &str, rule: &str) -> bool {
        let rb = parse_rule_base(rules).expect("fixture parses");
        let r = rb.rules.iter().find(|r| r.name == rule).expect("the rule");
        let [head] = r.head.as_slice() else {
            panic!("one head")
        };
        let (Term::Var(x), Term::Var(y)) = (&head.args[0], &head.args[1]) else {
            panic!("variables")
        };
        body_swaps_onto_itself(r, *x, *y)
    }

    const RULES: &str = "\
class Lane
object in_lane at_frame same left_of near
data s
rule same_lane: in_lane(?a, ?l), at_frame(?a, ?f), in_lane(?b, ?l), at_frame(?b, ?f), different(?a, ?b) => same(?a, ?b)
rule left: in_lane(?a, ?l), in_lane(?b, ?m), left_of(?l, ?m) => same(?a, ?b)
rule gap: s(?a, ?x), s(?b, ?y), ?d = sub(?x, ?y), ?d < 2 => near(?a, ?b)
rule sum: s(?a, ?x), s(?b, ?y), ?d = add(?x, ?y), ?d < 2 => near(?a, ?b)
rule typed: in_lane(?a, ?l), Lane(?l), in_lane(?b, ?l) => same(?a, ?b)
";

    #[test]
    fn a_body_with_the_two_states_in_mirror_places_swaps() {
        assert!(swaps(RULES, "same_lane"));
        assert!(swaps(RULES, "typed"));
        // `+` takes its arguments in either order.
        assert!(swaps(RULES, "sum"));
    }

    #[test]
    fn an_ordered_body_does_not() {
        // The lanes are ordered by `left_of`.
        assert!(!swaps(RULES, "left"));
        // `x - y` is not `y - x`.
        assert!(!swaps(RULES, "gap"));
    }
}
