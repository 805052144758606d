//! Whether every match of one rule's body gives a match of another's (or of its own) with
//! some variables fixed: a renaming of the first rule's variables that maps each of its body
//! items onto an item of the second's (a homomorphism, as in conjunctive-query containment).
//! Then the first rule fires wherever the second does, with its head's variables bound as the
//! renaming says. The scheduler uses it to know that a rule derives each row's mirror in the
//! same pass (the DRKG's `same_lane` over two states of one lane, or `left_adjacent_lane` and
//! `right_adjacent_lane` over two neighbour lanes), so that a symmetric or inverse axiom need
//! not probe for it (`analysis::skippable_sources`).
//!
//! The test is syntactic. Atoms are compared in a normal form the caller gives (an inverse
//! property's atom written as its partner's); built-ins must map onto built-ins of the same
//! form, with the arguments of `!=`, `==`, `+`, `*`, `min` and `max` in either order, so `abs(a - b)` and
//! `abs(b - a)` do not match. A body it rejects is only a missed shortcut.

use crate::ir::*;

/// Whether a renaming of `from`'s variables that sends each `(v, w)` of `fixed` to `w` maps
/// every body item of `from` onto a body item of `into`, atoms compared after `canon`.
pub fn body_maps_into(
    from: &Rule,
    into: &Rule,
    fixed: &[(VarId, VarId)],
    canon: &dyn Fn(&Atom) -> Atom,
) -> bool {
    let norm = |r: &Rule| -> Vec<BodyAtom> {
        r.body
            .iter()
            .map(|b| match b {
                BodyAtom::Atom(a) => BodyAtom::Atom(canon(a)),
                other => other.clone(),
            })
            .collect()
    };
    let (from_body, into_body) = (norm(from), norm(into));
    let mut m = Matching {
        to: vec![None; from.vars.len()],
    };
    for &(v, w) in fixed {
        if !m.bind(v, w) {
            return false;
        }
    }
    m.extend(&from_body, &into_body, 0)
}

/// A partial renaming of the first rule's variables into the second's.
struct Matching {
    to: Vec<Option<VarId>>,
}

impl Matching {
    /// Maps `v` to `w`, unless `v` is mapped elsewhere already.
    fn bind(&mut self, v: VarId, w: VarId) -> bool {
        let t = &mut self.to[v.0 as usize];
        match t {
            Some(t) => *t == w,
            None => {
                *t = Some(w);
                true
            }
        }
    }

    /// Finds an image for every item of `from` from `i` on, by trying each item of `into` in
    /// turn (bodies are a dozen items, of a few shapes).
    fn extend(&mut self, from: &[BodyAtom], into: &[BodyAtom], i: usize) -> bool {
        let Some(item) = from.get(i) else {
            return true;
        };
        for target in into {
            let saved = self.to.clone();
            if self.items(item, target) && self.extend(from, into, i + 1) {
                return true;
            }
            self.to = saved;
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
                Builtin::Compare { op, lhs, rhs, .. },
                Builtin::Compare {
                    op: op2,
                    lhs: lhs2,
                    rhs: rhs2,
                    ..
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
                        matches!(
                            op,
                            ArithOp::Add | ArithOp::Mul | ArithOp::Min | ArithOp::Max
                        ),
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
        let saved = self.to.clone();
        if self.terms(a1, b1) && self.terms(a2, b2) {
            return true;
        }
        self.to = saved;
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
        // Each match has a mirror match with the two swapped.
        x != y && body_maps_into(r, r, &[(*x, *y), (*y, *x)], &|a| a.clone())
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
    fn a_mirror_rule_of_inverse_atoms_maps_into_the_other() {
        let rb = parse_rule_base(
            "object in_lane left_nb right_nb in_left in_right
rule l: in_lane(?a, ?la), in_lane(?b, ?lb), left_nb(?lb, ?la) => in_left(?a, ?b)
rule r: in_lane(?a, ?la), in_lane(?b, ?lb), right_nb(?lb, ?la) => in_right(?a, ?b)",
        )
        .unwrap();
        let (l, r) = (&rb.rules[0], &rb.rules[1]);
        let var = |rule: &Rule, name: &str| {
            VarId(rule.vars.iter().position(|v| v.name == name).unwrap() as u32)
        };
        let (right_nb, left_nb) = (
            rb.pred_by_name("right_nb").unwrap(),
            rb.pred_by_name("left_nb").unwrap(),
        );
        // right_nb(u, v) written as left_nb(v, u).
        let canon = |a: &Atom| {
            if a.pred == right_nb {
                Atom {
                    pred: left_nb,
                    args: vec![a.args[1].clone(), a.args[0].clone()],
                }
            } else {
                a.clone()
            }
        };
        // Every in_left(a, b) comes with in_right(b, a).
        let fixed = [(var(r, "a"), var(l, "b")), (var(r, "b"), var(l, "a"))];
        assert!(body_maps_into(r, l, &fixed, &canon));
        // Not with in_right(a, b), nor without the inverse's normal form.
        let same = [(var(r, "a"), var(l, "a")), (var(r, "b"), var(l, "b"))];
        assert!(!body_maps_into(r, l, &same, &canon));
        assert!(!body_maps_into(r, l, &fixed, &|a| a.clone()));
    }

    #[test]
    fn an_ordered_body_does_not() {
        // The lanes are ordered by `left_of`.
        assert!(!swaps(RULES, "left"));
        // `x - y` is not `y - x`.
        assert!(!swaps(RULES, "gap"));
    }
}
