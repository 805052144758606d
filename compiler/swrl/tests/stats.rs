//! Table IV on the small rule base.

mod common;

use drkl_swrl::compile;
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
