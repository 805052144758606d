//! Table IV on the small rule base, and what it counts of the atoms and variables the
//! lowering adds: the rules are counted as written.

mod common;

use drkl_ir::{ArithOp, BodyAtom, Builtin, CmpOp, Rule, RuleBase, Sort, Term, Value, Var, VarId};
use drkl_swrl::compile;
use drkl_swrl::lower::AtomOrigin;
use drkl_swrl::stats::{render_table, rule_base_stats, rule_variables, semantic_atoms};

#[test]
fn counts_variables_and_semantic_atoms_of_risk_rules() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    // ego, lead, now, two states, gap, speed, thw.
    assert_eq!(rule_variables(risk).len(), 8);
    // 15 body atoms less CurrentFrame(now), 2 has_state, 2 at_frame and the division guard.
    assert_eq!(risk.body.len(), 15);
    assert_eq!(semantic_atoms(&vocab, risk), 9);

    let stats = rule_base_stats(&vocab, &compiled.rules);
    let json = serde_json::to_value(&stats).unwrap();
    assert_eq!(
        json,
        serde_json::json!({
            "total_rules": 2, "risk_rules": 1, "risk_types": 1,
            "categories": [{"name": "vehicle_interaction", "types": 1, "rules": 1,
                "vars": {"mean": 8.0, "min": 8, "max": 8},
                "atoms": {"mean": 9.0, "min": 9, "max": 9}}]
        })
    );
    insta::assert_snapshot!(render_table(&vocab, &compiled.rules, &stats));
}

/// The small rule base's risk rule (`thw = gap / speed`), to edit, and the position of its
/// division.
fn risk_rule(rb: &mut RuleBase) -> (&mut Rule, usize) {
    let rule = rb
        .rules
        .iter_mut()
        .find(|r| r.name == "lead_hard_braking")
        .expect("the fixture's risk rule");
    let divide = rule
        .body
        .iter()
        .position(|b| {
            matches!(
                b,
                BodyAtom::Builtin(Builtin::Arith {
                    op: ArithOp::Div,
                    ..
                })
            )
        })
        .expect("the risk rule divides");
    (rule, divide)
}

fn var_named(rule: &Rule, name: &str) -> VarId {
    let i = rule.vars.iter().position(|v| v.name == name).expect(name);
    VarId(i as u32)
}

/// `speed != 0` as the rule states it.
fn speed_not_zero(rule: &Rule) -> BodyAtom {
    BodyAtom::Builtin(Builtin::Compare {
        op: CmpOp::Ne,
        lhs: Term::Var(var_named(rule, "speed#1")),
        rhs: Term::Const(Value::Num(0.0)),
        division_guard: false,
    })
}

/// `speed != 0`, the guard the front end puts before a division by `speed`, marked as such.
fn speed_guard(rule: &Rule) -> BodyAtom {
    BodyAtom::Builtin(Builtin::division_guard(Term::Var(var_named(
        rule, "speed#1",
    ))))
}

#[test]
fn a_max_is_one_atom_with_no_variables_of_its_own() {
    let vocab = common::vocabulary();
    let mut rb = common::rule_base(&vocab);
    let (rule, divide) = risk_rule(&mut rb);
    // let m = max(gap, speed), m > 0
    rule.vars.push(Var {
        name: "m".into(),
        sort: Sort::Number,
        synthetic: false,
        unit: Some("m".into()),
    });
    let m = VarId(rule.vars.len() as u32 - 1);
    let inputs = ["gap_to_lead#1", "speed#1"].map(|n| Term::Var(var_named(rule, n)));
    rule.body.splice(
        divide..divide,
        [
            BodyAtom::Builtin(Builtin::Arith {
                op: ArithOp::Max,
                out: m,
                args: inputs.to_vec(),
            }),
            BodyAtom::Builtin(Builtin::Compare {
                op: CmpOp::Gt,
                lhs: Term::Var(m),
                rhs: Term::Const(Value::Num(0.0)),
                division_guard: false,
            }),
        ],
    );
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    // The SWRL form: the 15 atoms, the max's ten and the comparison; 8 + 1 + 9 variables.
    assert_eq!(risk.body.len(), 26);
    let encoding: Vec<AtomOrigin> = risk
        .body
        .iter()
        .map(|b| b.origin)
        .filter(|o| matches!(o, AtomOrigin::MinMax { .. }))
        .collect();
    assert_eq!(encoding.len(), 10);
    assert_eq!(encoding[0], AtomOrigin::MinMax { first: true });
    assert_eq!(risk.encoding_vars.len(), 9);
    assert!(
        risk.encoding_vars.iter().all(|v| v.contains("#m_")),
        "{:?}",
        risk.encoding_vars
    );
    // As written: the 9 atoms, max and m > 0; the 8 variables and m.
    assert_eq!(semantic_atoms(&vocab, risk), 11);
    let vars = rule_variables(risk);
    assert_eq!(vars.len(), 9);
    assert!(vars.iter().any(|v| v.ends_with("#m")), "{vars:?}");
}

#[test]
fn the_front_ends_division_guard_is_marked_and_not_counted() {
    let vocab = common::vocabulary();
    let backend_guarded = compile(&vocab, &common::rule_base(&vocab)).unwrap();
    let mut rb = common::rule_base(&vocab);
    let (rule, divide) = risk_rule(&mut rb);
    let guard = speed_guard(rule);
    rule.body.insert(divide, guard);
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    // The same SWRL rule as when the backend adds the guard, marked the same.
    assert_eq!(risk.body, backend_guarded.rules[1].body);
    let guards: Vec<usize> = (0..risk.body.len())
        .filter(|&i| risk.body[i].origin == AtomOrigin::DivisionGuard)
        .collect();
    assert_eq!(guards.len(), 1);
    assert!(format!("{:?}", risk.body[guards[0]].atom).contains("swrlb#notEqual"));
    assert_eq!(semantic_atoms(&vocab, risk), 9);
}

#[test]
fn a_comparison_the_rule_states_counts_where_it_makes_the_guard_needless() {
    let vocab = common::vocabulary();
    let mut rb = common::rule_base(&vocab);
    let (rule, _) = risk_rule(&mut rb);
    // speed != 0 last, not right before the division.
    let stated = speed_not_zero(rule);
    rule.body.push(stated);
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    // The backend adds no guard of its own, and the stated comparison is an atom of the rule.
    assert_eq!(risk.body.len(), 15);
    assert!(risk.body.iter().all(|b| b.origin == AtomOrigin::Written));
    assert_eq!(semantic_atoms(&vocab, risk), 10);
}

#[test]
fn the_guard_is_known_by_its_mark_not_by_its_place() {
    let vocab = common::vocabulary();
    let backend_guarded = compile(&vocab, &common::rule_base(&vocab)).unwrap();
    // The marked guard first in the body, far from the division: still the guard.
    let mut rb = common::rule_base(&vocab);
    let (rule, _) = risk_rule(&mut rb);
    let guard = speed_guard(rule);
    rule.body.insert(0, guard);
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    assert_eq!(risk.body.len(), backend_guarded.rules[1].body.len());
    assert_eq!(risk.body[0].origin, AtomOrigin::DivisionGuard);
    assert_eq!(semantic_atoms(&vocab, risk), 9);

    // A comparison the rule states right before the division: an atom of the rule.
    let mut rb = common::rule_base(&vocab);
    let (rule, divide) = risk_rule(&mut rb);
    let stated = speed_not_zero(rule);
    rule.body.insert(divide, stated);
    let compiled = compile(&vocab, &rb).unwrap();
    let risk = &compiled.rules[1];
    assert_eq!(risk.body, {
        let mut written = backend_guarded.rules[1].body.clone();
        for b in &mut written {
            if b.origin == AtomOrigin::DivisionGuard {
                b.origin = AtomOrigin::Written;
            }
        }
        written
    });
    assert_eq!(semantic_atoms(&vocab, risk), 10);
}
