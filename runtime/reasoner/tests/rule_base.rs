//! The reasoner generated from the real rule base (rules-src/ + ontology/) against the
//! reference interpreter, on the fact sets of every `test` block of that rule base.

use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_reasoner::{rule_base, Reasoner};

#[test]
fn generated_reasoner_equals_interpreter_on_every_rule_base_test() {
    let rb = rule_base();
    assert!(
        !rb.tests.is_empty(),
        "the compiled rule base carries its tests"
    );
    let an = drkl_ir::analysis::analyse(rb).expect("the rule base analyses");
    let mut derived = 0;
    for test in &rb.tests {
        let mut it = Interpreter::with_analysis(rb, std::borrow::Cow::Borrowed(&an));
        let mut gen = Reasoner::new();
        for f in &test.facts {
            it.insert_fact(f).expect("test facts fit");
            gen.insert_fact(f).expect("test facts fit");
        }
        let (want, got) = (
            it.run(ProvenanceLevel::Full),
            gen.run(ProvenanceLevel::Full),
        );
        assert_eq!(
            got.fact_texts(rb),
            want.fact_texts(rb),
            "closures differ on test {}",
            test.name
        );
        assert_eq!(
            got.derivation_texts(rb),
            want.derivation_texts(rb),
            "derivations differ on test {}",
            test.name
        );
        derived += got.facts().filter(|&f| !got.is_asserted(f)).count();
    }
    assert!(
        derived > rb.tests.len(),
        "the tests derive facts ({derived})"
    );
}

#[test]
fn every_positive_expectation_holds_in_the_generated_closure() {
    let rb = rule_base();
    for test in &rb.tests {
        let mut gen = Reasoner::new();
        for f in &test.facts {
            gen.insert_fact(f).unwrap();
        }
        let c = gen.run(ProvenanceLevel::RulesPerFact);
        for e in test.expects.iter().filter(|e| !e.negated) {
            let f = c.find(&e.fact);
            assert!(f.is_some(), "{}: expected {}", test.name, e.text);
            if let Some(rule) = e.by {
                assert!(
                    c.rules_for(f.unwrap()).contains(&rule),
                    "{}: {} not by the named rule",
                    test.name,
                    e.text
                );
            }
        }
    }
}

#[test]
fn synthetic_scenes_follow_the_contract_and_both_engines_agree() {
    let rb = rule_base();
    let scene = drkl_reasoner::synthetic::scene(rb, 6, 3, 11);
    assert!(
        scene.skipped.is_empty(),
        "scene-facts names missing from the ontology: {:?}",
        scene.skipped
    );
    let mut it = Interpreter::new(rb).unwrap();
    let mut gen = Reasoner::new();
    for f in &scene.facts {
        it.insert_fact(f).unwrap();
        gen.insert_fact(f).unwrap();
    }
    let (want, got) = (
        it.run(ProvenanceLevel::RulesPerFact),
        gen.run(ProvenanceLevel::RulesPerFact),
    );
    assert_eq!(got.fact_texts(rb), want.fact_texts(rb));
    assert!(got.is_consistent(), "{:?}", got.inconsistencies());
    // Rows encoded against a prepared symbol table give the same closure.
    let mut symbols = Reasoner::symbols_template();
    let rows = scene.encode(rb, &mut symbols);
    let mut raw = Reasoner::with_symbols(symbols).unwrap();
    for (p, row) in rows {
        raw.insert_row(p, row);
    }
    assert_eq!(
        raw.run(ProvenanceLevel::RulesPerFact).fact_texts(rb),
        want.fact_texts(rb)
    );
    assert!(
        Reasoner::with_symbols(drkl_ir::closure::Symbols::default()).is_err()
            || drkl_reasoner::CONSTANTS.is_empty()
    );
}
