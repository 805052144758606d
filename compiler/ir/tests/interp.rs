//! The reference interpreter against a naive fixpoint written independently here, plus the
//! built-in semantics, inconsistency reports, derivation chains and trees.

use drkl_ir::analysis::{analyse, strata_text};
use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::text::{parse_facts, parse_rule_base};
use drkl_ir::*;
use std::collections::BTreeSet;

const RULES: &str = "
class Vehicle Car Fast Slow Risky Ego Pedestrian
object near precedes next_frame state_of has_state ahead
data speed gap ratio
rule car_is_vehicle: Car(?x) => Vehicle(?x)
rule next_precedes: next_frame(?a, ?b) => precedes(?a, ?b)
rule precedes_transitive: precedes(?a, ?b), precedes(?b, ?c) => precedes(?a, ?c)
rule near_symmetric: near(?a, ?b) => near(?b, ?a)
rule inverse1: has_state(?x, ?s) => state_of(?s, ?x)
rule inverse2: state_of(?s, ?x) => has_state(?x, ?s)
rule fast: Vehicle(?x), speed(?x, ?v), ?v > 10.0 => Fast(?x)
rule headway: Vehicle(?x), gap(?x, ?g), speed(?x, ?v), ?t = div(?g, ?v), ?t < 2.0 => Risky(?x)
rule ratio: speed(?x, ?v), gap(?x, ?g), ?r = div(?v, ?g), ?q = round(?r) => ratio(?x, ?q)
rule ahead_chain: ahead(?a, ?b), ahead(?b, ?c), different(?a, ?c) => ahead(?a, ?c)
rule risky_near: Risky(?x), near(?x, ?y), Ego(?y) => Slow(?y), ahead(?x, ?y)
disjoint Fast Slow
functional ratio
";

fn rb() -> RuleBase {
    parse_rule_base(RULES).expect("fixture parses")
}

fn close(rb: &RuleBase, facts: &str, level: ProvenanceLevel) -> drkl_ir::closure::Closure {
    let mut it = Interpreter::new(rb).expect("rules analyse");
    for f in parse_facts(rb, facts).expect("facts parse") {
        it.insert_fact(&f).expect("fact fits");
    }
    it.run(level)
}

/// Naive fixpoint: every rule over every combination of facts until nothing changes, then
/// every instantiation over the final facts is a derivation. No plans, no indexes.
fn naive(rb: &RuleBase, facts: &[Fact]) -> (BTreeSet<String>, BTreeSet<String>) {
    let mut known: Vec<Fact> = Vec::new();
    let text = |f: &Fact| pretty::fact(rb, f);
    let mut seen: BTreeSet<String> = BTreeSet::new();
    for f in facts {
        if seen.insert(text(f)) {
            known.push(f.clone());
        }
    }
    loop {
        let mut new = Vec::new();
        for rule in &rb.rules {
            for (_, binds) in instantiations(rule, &known) {
                for h in &rule.head {
                    let f = ground(h, &binds);
                    if !seen.contains(&text(&f)) && !new.iter().any(|g: &Fact| text(g) == text(&f))
                    {
                        new.push(f);
                    }
                }
            }
        }
        if new.is_empty() {
            break;
        }
        for f in new {
            seen.insert(text(&f));
            known.push(f);
        }
    }
    let mut derivs = BTreeSet::new();
    for rule in &rb.rules {
        for (prem, binds) in instantiations(rule, &known) {
            for h in &rule.head {
                let premises: Vec<String> = prem.iter().map(|f| text(f)).collect();
                let b: Vec<String> = rule
                    .vars
                    .iter()
                    .zip(&binds)
                    .map(|(v, x)| format!("{}={}", v.name, pretty::value(x.as_ref().unwrap())))
                    .collect();
                derivs.insert(format!(
                    "{}: {} ⇐ {} {{{}}}",
                    rule.name,
                    text(&ground(h, &binds)),
                    premises.join(", "),
                    b.join(", ")
                ));
            }
        }
    }
    (seen, derivs)
}

fn ground(a: &Atom, binds: &[Option<Value>]) -> Fact {
    let args = a
        .args
        .iter()
        .map(|t| match t {
            Term::Var(v) => binds[v.0 as usize].clone().unwrap(),
            Term::Const(c) => c.clone(),
        })
        .collect();
    Fact { pred: a.pred, args }
}

fn val(t: &Term, binds: &[Option<Value>]) -> Option<Value> {
    match t {
        Term::Var(v) => binds[v.0 as usize].clone(),
        Term::Const(c) => Some(c.clone()),
    }
}

fn num(v: &Value) -> f64 {
    match v {
        Value::Num(x) => *x,
        Value::Ind(_) => f64::NAN,
    }
}

/// All (premises, bindings) satisfying the body, atoms in source order, built-ins checked
/// once every atom is matched (arithmetic first, in order).
fn instantiations<'a>(rule: &Rule, known: &'a [Fact]) -> Vec<(Vec<&'a Fact>, Vec<Option<Value>>)> {
    let atoms: Vec<&Atom> = rule
        .body
        .iter()
        .filter_map(|b| {
            if let BodyAtom::Atom(a) = b {
                Some(a)
            } else {
                None
            }
        })
        .collect();
    let mut out = Vec::new();
    let mut binds = vec![None; rule.vars.len()];
    let mut prem = Vec::new();
    fn go<'a>(
        rule: &Rule,
        atoms: &[&Atom],
        known: &'a [Fact],
        i: usize,
        binds: &mut Vec<Option<Value>>,
        prem: &mut Vec<&'a Fact>,
        out: &mut Vec<(Vec<&'a Fact>, Vec<Option<Value>>)>,
    ) {
        if i == atoms.len() {
            let mut b = binds.clone();
            for item in &rule.body {
                let BodyAtom::Builtin(bi) = item else {
                    continue;
                };
                let ok = match bi {
                    Builtin::Arith { op, out, args } => {
                        let a = num(&val(&args[0], &b).unwrap());
                        let c = args
                            .get(1)
                            .map(|t| num(&val(t, &b).unwrap()))
                            .unwrap_or(0.0);
                        let r = match op {
                            ArithOp::Add => Some(a + c),
                            ArithOp::Sub => Some(a - c),
                            ArithOp::Mul => Some(a * c),
                            ArithOp::Div => (c != 0.0).then(|| a / c),
                            ArithOp::Abs => Some(a.abs()),
                            ArithOp::Neg => Some(-a),
                            ArithOp::Pow => Some(a.powi(c as i32)),
                            ArithOp::Round => Some((a + 0.5).floor()),
                            ArithOp::Floor => Some(a.floor()),
                            ArithOp::Ceil => Some(a.ceil()),
                            // Exact, and failing where the SWRL encoding overflows.
                            ArithOp::Min => ((a - c).abs() <= f64::MAX / 2.0).then(|| a.min(c)),
                            ArithOp::Max => ((a - c).abs() <= f64::MAX / 2.0).then(|| a.max(c)),
                        };
                        match r.filter(|x| x.is_finite()) {
                            Some(x) => {
                                b[out.0 as usize] =
                                    Some(Value::Num(if x == 0.0 { 0.0 } else { x }));
                                true
                            }
                            None => false,
                        }
                    }
                    _ => true,
                };
                if !ok {
                    return;
                }
            }
            for item in &rule.body {
                let BodyAtom::Builtin(bi) = item else {
                    continue;
                };
                let ok = match bi {
                    Builtin::Compare { op, lhs, rhs, .. } => {
                        let (l, r) = (val(lhs, &b).unwrap(), val(rhs, &b).unwrap());
                        match (&l, &r) {
                            (Value::Num(x), Value::Num(y)) => match op {
                                CmpOp::Lt => x < y,
                                CmpOp::Le => x <= y,
                                CmpOp::Gt => x > y,
                                CmpOp::Ge => x >= y,
                                CmpOp::Eq => x == y,
                                CmpOp::Ne => x != y,
                            },
                            _ => match op {
                                CmpOp::Eq => l == r,
                                CmpOp::Ne => l != r,
                                _ => false,
                            },
                        }
                    }
                    Builtin::Different(x, y) => val(x, &b) != val(y, &b),
                    Builtin::Same(x, y) => val(x, &b) == val(y, &b),
                    Builtin::Arith { .. } => true,
                };
                if !ok {
                    return;
                }
            }
            out.push((prem.clone(), b));
            return;
        }
        let a = atoms[i];
        for f in known.iter().filter(|f| f.pred == a.pred) {
            let saved = binds.clone();
            let mut ok = true;
            for (t, v) in a.args.iter().zip(&f.args) {
                match t {
                    Term::Const(c) => ok &= c == v,
                    Term::Var(x) => match &binds[x.0 as usize] {
                        Some(b) => ok &= b == v,
                        None => binds[x.0 as usize] = Some(v.clone()),
                    },
                }
            }
            if ok {
                prem.push(f);
                go(rule, atoms, known, i + 1, binds, prem, out);
                prem.pop();
            }
            *binds = saved;
        }
    }
    go(rule, &atoms, known, 0, &mut binds, &mut prem, &mut out);
    out
}

/// A small deterministic generator (xorshift), so the cases are seeded and reproducible.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

fn random_facts(seed: u64) -> String {
    let mut r = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(1));
    let n = 2 + r.below(6);
    let mut s = String::new();
    let ind = |i: u64| format!("e{i}");
    for _ in 0..(3 + r.below(3 * n)) {
        let (a, b) = (ind(r.below(n)), ind(r.below(n)));
        let num = [0.0, 0.5, 1.0, 2.5, -2.5, 4.0, 12.0, 20.0][r.below(8) as usize];
        let f = match r.below(11) {
            0 => format!("Car({a})"),
            1 => format!("Ego({a})"),
            2 => format!("next_frame({a}, {b})"),
            3 => format!("near({a}, {b})"),
            4 => format!("has_state({a}, {b})"),
            5 => format!("state_of({a}, {b})"),
            6 => format!("speed({a}, {num})"),
            7 => format!("gap({a}, {num})"),
            8 => format!("ahead({a}, {b})"),
            9 => format!("Vehicle({a})"),
            _ => format!("precedes({a}, {b})"),
        };
        s.push_str(&f);
        s.push('\n');
    }
    s
}

#[test]
fn agrees_with_a_naive_fixpoint_on_seeded_fact_sets() {
    let rb = rb();
    for seed in 0..150 {
        let src = random_facts(seed);
        let facts = parse_facts(&rb, &src).unwrap();
        let (want_facts, want_derivs) = naive(&rb, &facts);
        let c = close(&rb, &src, ProvenanceLevel::Full);
        let got_facts: BTreeSet<String> = c.facts().map(|f| c.fact_text(&rb, f)).collect();
        assert_eq!(
            got_facts, want_facts,
            "facts differ for seed {seed}:\n{src}"
        );
        let got: Vec<String> = c.derivation_texts(&rb);
        let got_set: BTreeSet<String> = got.iter().cloned().collect();
        assert_eq!(
            got.len(),
            got_set.len(),
            "a derivation was recorded twice, seed {seed}"
        );
        assert_eq!(
            got_set, want_derivs,
            "derivations differ for seed {seed}:\n{src}"
        );
        // The three provenance levels compute the same facts; rules per fact agree with Full.
        let r = close(&rb, &src, ProvenanceLevel::RulesPerFact);
        let o = close(&rb, &src, ProvenanceLevel::Off);
        assert_eq!(r.fact_texts(&rb), c.fact_texts(&rb));
        assert_eq!(o.len(), c.len());
    }
}

#[test]
fn division_by_zero_fails_the_rule_only() {
    let rb = rb();
    let c = close(
        &rb,
        "Car(a). gap(a, 10.0). speed(a, 0.0). Car(b). gap(b, 5.0). speed(b, 5.0)",
        ProvenanceLevel::Full,
    );
    let risky = |x: &str| {
        c.contains(&Fact {
            pred: rb.pred_by_name("Risky").unwrap(),
            args: vec![Value::Ind(x.into())],
        })
    };
    assert!(!risky("a"), "10 / 0 must not satisfy the rule");
    assert!(risky("b"), "5 / 5 = 1 < 2");
    let ratio = rb.pred_by_name("ratio").unwrap();
    // 0 / 10 = 0 → round 0; 5 / 5 = 1 → 1.
    assert!(c.contains(&Fact {
        pred: ratio,
        args: vec![Value::Ind("a".into()), Value::Num(0.0)]
    }));
    assert!(c.contains(&Fact {
        pred: ratio,
        args: vec![Value::Ind("b".into()), Value::Num(1.0)]
    }));
}

#[test]
fn builtins_round_half_up_and_fail_on_non_finite_results() {
    use drkl_ir::builtins::arith;
    assert_eq!(arith(ArithOp::Round, 2.5, 0.0), Some(3.0));
    assert_eq!(arith(ArithOp::Round, -2.5, 0.0), Some(-2.0));
    assert_eq!(arith(ArithOp::Div, 1.0, 0.0), None);
    assert_eq!(arith(ArithOp::Div, 0.0, 0.0), None);
    assert_eq!(arith(ArithOp::Mul, 1e308, 10.0), None);
    assert_eq!(arith(ArithOp::Pow, 2.0, 10.0), Some(1024.0));
    assert_eq!(arith(ArithOp::Pow, 4.0, 0.5), Some(2.0));
    assert_eq!(arith(ArithOp::Floor, -1.5, 0.0), Some(-2.0));
    assert_eq!(arith(ArithOp::Ceil, -1.5, 0.0), Some(-1.0));
    assert_eq!(arith(ArithOp::Neg, 3.0, 0.0), Some(-3.0));
    assert_eq!(arith(ArithOp::Abs, -3.0, 0.0), Some(3.0));
    assert_eq!(arith(ArithOp::Max, 0.1, 0.2), Some(0.2));
    assert_eq!(arith(ArithOp::Min, 0.1, 0.2), Some(0.1));
    assert_eq!(arith(ArithOp::Max, -3.0, -3.0), Some(-3.0));
    assert_eq!(arith(ArithOp::Min, 1e16, 1.0), Some(1.0));
    assert_eq!(arith(ArithOp::Max, f64::MAX, -f64::MAX), None);
    let span = drkl_ir::builtins::MIN_MAX_SPAN;
    assert_eq!(arith(ArithOp::Min, span, 0.0), Some(0.0));
    assert_eq!(arith(ArithOp::Min, f64::MAX, 0.0), None);
}

#[test]
fn reports_disjoint_classes_and_functional_clashes() {
    let rb = rb();
    // e is Fast (speed 12 > 10) and, being Ego near a risky vehicle, Slow: Fast ⊓ Slow.
    // ratio(r, …): 4/2 = 2 and, from the second gap, 4/0.5 = 8: two values of a functional property.
    let c = close(
        &rb,
        "Car(e). Ego(e). speed(e, 12.0). Car(r). gap(r, 2.0). gap(r, 0.5). speed(r, 4.0). near(r, e)",
        ProvenanceLevel::Off,
    );
    let texts: Vec<String> = c
        .inconsistencies()
        .iter()
        .map(|i| c.inconsistency_text(&rb, i))
        .collect();
    insta::assert_debug_snapshot!(texts);
    assert!(!c.is_consistent());
}

#[test]
fn rule_chain_and_derivation_tree() {
    let rb = rb();
    let c = close(
        &rb,
        "Car(r). gap(r, 2.0). speed(r, 4.0). near(e, r). Ego(e)",
        ProvenanceLevel::Full,
    );
    let ahead = rb.pred_by_name("ahead").unwrap();
    let f = c
        .find(&Fact {
            pred: ahead,
            args: vec![Value::Ind("r".into()), Value::Ind("e".into())],
        })
        .expect("derived");
    let chain: Vec<&str> = c
        .rule_chain(f)
        .unwrap()
        .iter()
        .map(|&r| rb.rule(r).name.as_str())
        .collect();
    assert_eq!(
        chain,
        ["car_is_vehicle", "near_symmetric", "headway", "risky_near"]
    );
    insta::assert_snapshot!(c.explain(&rb, f).unwrap().to_string());
    // Below Full there is no chain to give.
    let r = close(
        &rb,
        "Car(r). gap(r, 2.0). speed(r, 4.0). near(e, r). Ego(e)",
        ProvenanceLevel::RulesPerFact,
    );
    let f = r
        .find(&Fact {
            pred: ahead,
            args: vec![Value::Ind("r".into()), Value::Ind("e".into())],
        })
        .unwrap();
    assert!(r.rule_chain(f).is_none());
    assert_eq!(r.rules_for(f), vec![rb.rule_by_name("risky_near").unwrap()]);
}

#[test]
fn strata_and_join_plans() {
    let rb = rb();
    let an = analyse(&rb).unwrap();
    insta::assert_snapshot!(strata_text(&rb, &an));
}

#[test]
fn rejects_unsafe_rules_naming_the_variable() {
    let rb = parse_rule_base(
        "class A B\ndata speed\nrule bad_head: A(?x) => B(?y)\nrule bad_builtin: A(?x), ?w > 3.0 => B(?x)",
    )
    .unwrap();
    let errs: Vec<String> = analyse(&rb)
        .unwrap_err()
        .iter()
        .map(|e| e.to_string())
        .collect();
    assert_eq!(
        errs,
        [
            "rule `bad_head`: head variable `y` is bound by no atom of the body (DL-safety)",
            "rule `bad_builtin`: built-in input `w` is bound by no atom of the body (DL-safety)"
        ]
    );
}

#[test]
fn name_based_insertion_checks_sorts() {
    let rb = rb();
    let mut it = Interpreter::new(&rb).unwrap();
    let err = it
        .insert_named("speed", &[Value::Num(1.0), Value::Num(2.0)])
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "argument 1 of `speed` must be an individual (a name)"
    );
    let err = it.insert_named("nope", &[]).unwrap_err();
    assert!(err.to_string().contains("unknown predicate `nope`"));
    let err = it
        .insert_named("speed", &[Value::Ind("a".into()), Value::Num(f64::NAN)])
        .unwrap_err();
    assert!(err.to_string().contains("not a finite number"));
    it.insert_named("Car", &[Value::Ind("a".into())]).unwrap();
    let c = it.run(ProvenanceLevel::Off);
    assert!(c.contains(&Fact {
        pred: rb.pred_by_name("Vehicle").unwrap(),
        args: vec![Value::Ind("a".into())]
    }));
}

/// Join plans use the keys of functional properties: after `at(?s, ?f)`, `near(?s, ?t)` (a few
/// rows per state) comes before `at(?t, ?f)` with only the frame bound (every state of the
/// frame), which then is a lookup; an inverse of a functional property is keyed by its object.
#[test]
fn plans_prefer_key_lookups_over_the_many_side_of_a_functional_property() {
    let rb = parse_rule_base(
        "class Close
object at near owner owns
functional at
functional owner
axiom owns_inverse: owner(?s, ?e) => owns(?e, ?s)
rule close: at(?s, ?f), at(?t, ?f), near(?s, ?t), owns(?e, ?t) => Close(?e)",
    )
    .unwrap();
    let an = analyse(&rb).unwrap();
    let text = strata_text(&rb, &an);
    let plan = text
        .lines()
        .find(|l| l.contains("plan: at(?s, ?f)"))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        plan.contains(
            "at(?s, ?f) [scan] ; near(?s, ?t) [idx0] ; at(?t, ?f) [lookup] ; owns(?e, ?t) [idx1]"
        ),
        "{plan}"
    );
    // The closure is the same as ever.
    let facts = "at(s1, f). at(s2, f). at(s3, f). near(s1, s2). owner(s2, e2). owner(s3, e3)";
    let c = close(&rb, facts, ProvenanceLevel::Full);
    let close_facts: Vec<String> = c
        .fact_texts(&rb)
        .into_iter()
        .filter(|f| f.starts_with("Close"))
        .collect();
    assert_eq!(close_facts, ["Close(e2) [close]"]);
}

#[test]
fn a_copy_passes_over_the_rows_of_the_copies_it_undoes() {
    use drkl_ir::analysis::{analyse, skippable_sources};
    use drkl_ir::closure::{LazyRows, LazyTypingRule};
    let rb = parse_rule_base(
        "class C
object ahead behind near left right beside
axiom ahead_behind: ahead(?a, ?b) => behind(?b, ?a)
axiom behind_ahead: behind(?a, ?b) => ahead(?b, ?a)
axiom near_symmetric: near(?a, ?b) => near(?b, ?a)
axiom left_right: left(?a, ?b) => right(?b, ?a)
axiom right_left: right(?a, ?b) => left(?b, ?a)
axiom beside_right: beside(?a, ?b) => right(?a, ?b)
axiom left_same: left(?a, ?b) => beside(?a, ?b)",
    )
    .unwrap();
    let an = analyse(&rb).unwrap();
    let skips = |name: &str| -> Vec<String> {
        let id = rb.rule_by_name(name).unwrap();
        let s = an
            .strata
            .iter()
            .find(|s| s.rules.iter().any(|r| r.rule == id))
            .unwrap();
        let copy = LazyTypingRule::of(&rb, id, LazyRows::All).unwrap();
        skippable_sources(&rb, s, &copy)
            .into_iter()
            .map(|r| rb.rule(r).name.clone())
            .collect()
    };
    // Each direction of an inverse passes over the rows of the other.
    assert_eq!(skips("ahead_behind"), ["behind_ahead"]);
    assert_eq!(skips("behind_ahead"), ["ahead_behind"]);
    // A symmetric property's copy passes over its own rows (the mirrors of rows there).
    assert_eq!(skips("near_symmetric"), ["near_symmetric"]);
    // `right` has a second source (`beside`, read in the stratum): only `left_right`'s rows.
    assert_eq!(skips("right_left"), ["left_right"]);
    assert_eq!(skips("left_right"), ["right_left"]);
    // `beside` comes from `left`, which `beside_right` does not map back.
    assert!(skips("beside_right").is_empty());
}

#[test]
fn premise_from_head_rules_are_those_whose_derivation_the_head_fixes() {
    use drkl_ir::closure::PremiseFromHead;
    let rb = parse_rule_base(
        "class C D
object p q
data v w
axiom sub: C(?x) => D(?x)
axiom inverse: p(?a, ?b) => q(?b, ?a)
axiom subdata: v(?x, ?n) => w(?x, ?n)
axiom domain: p(?a, ?b) => C(?a)
axiom reflexive: p(?a, ?a) => C(?a)
axiom constant: p(?a, c1) => C(?a)
axiom repeated: p(?a, ?b) => q(?a, ?a)
rule two: C(?x), D(?x) => q(?x, ?x)
rule filtered: v(?x, ?n), ?n > 1.0 => C(?x)",
    )
    .unwrap();
    let shape = |name: &str| {
        let id = rb.rule_by_name(name).unwrap();
        PremiseFromHead::of(&rb, id, &[0]).map(|s| (rb.pred(s.body).name.clone(), s.arity, s.cols))
    };
    assert_eq!(shape("sub"), Some(("C".into(), 1, [0, 0])));
    // The body's columns in the head's order: `p(a, b)` from `q(b, a)`.
    assert_eq!(shape("inverse"), Some(("p".into(), 2, [1, 0])));
    assert_eq!(shape("subdata"), Some(("v".into(), 2, [0, 1])));
    // Many body rows give one head fact, or the body holds more than the head tells.
    assert_eq!(shape("domain"), None);
    assert_eq!(shape("reflexive"), None);
    assert_eq!(shape("constant"), None);
    assert_eq!(shape("repeated"), None);
    assert_eq!(shape("two"), None);
    assert_eq!(shape("filtered"), None);
    // Only where the one atom is what a derivation records.
    let sub = rb.rule_by_name("sub").unwrap();
    assert_eq!(PremiseFromHead::of(&rb, sub, &[]), None);
}

/// The join keeps its place on a stack of its own, not the thread's: a rule of 1500 atoms runs
/// on a 256 KiB thread (it recursed once per atom, and needed megabytes).
#[test]
fn a_rule_of_thousands_of_atoms_runs_on_a_small_stack() {
    const N: usize = 1500;
    let body: Vec<String> = (0..N)
        .map(|i| format!("next(?a{i}, ?a{})", i + 1))
        .collect();
    let rules = format!(
        "object next far\nrule long: {} => far(?a0, ?a{N})\n",
        body.join(", ")
    );
    let facts: Vec<String> = (0..N + 1)
        .map(|i| format!("next(f{i}, f{})", i + 1))
        .collect();
    let facts = facts.join(". ");
    let closure = std::thread::Builder::new()
        .stack_size(256 << 10)
        .spawn(move || {
            let rb = parse_rule_base(&rules).expect("parses");
            let closure = close(&rb, &facts, ProvenanceLevel::Full);
            let texts = closure.facts().map(|f| closure.fact_text(&rb, f));
            texts.filter(|t| t.starts_with("far(")).collect::<Vec<_>>()
        })
        .expect("spawns")
        .join()
        .expect("no overflow");
    // A chain of N + 1 links holds two paths of N links.
    assert_eq!(
        closure,
        [format!("far(f0, f{N})"), format!("far(f1, f{})", N + 1)]
    );
}
