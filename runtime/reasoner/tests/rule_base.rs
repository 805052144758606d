//! The reasoner generated from the real rule base (rules-src/ + ontology/) against the
//! reference interpreter, on the fact sets of every `test` block of that rule base.

use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_reasoner::{rule_base, rule_tests, Reasoner};

#[test]
fn generated_reasoner_equals_interpreter_on_every_rule_base_test() {
    let rb = rule_base();
    assert!(
        !rule_tests().is_empty(),
        "the compiled rule base carries its tests"
    );
    assert!(rb.tests.is_empty(), "the tests are kept apart (rule_tests)");
    let an = drkl_ir::analysis::analyse(rb).expect("the rule base analyses");
    let mut derived = 0;
    for test in rule_tests() {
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
        derived > rule_tests().len(),
        "the tests derive facts ({derived})"
    );
}

#[test]
fn every_positive_expectation_holds_in_the_generated_closure() {
    for test in rule_tests() {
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

/// Every fact with the sorted names of the rules that derive it.
fn facts_with_rules(c: &drkl_ir::closure::Closure, rb: &drkl_ir::RuleBase) -> Vec<String> {
    let mut out: Vec<String> = c
        .facts()
        .map(|f| {
            let mut rules: Vec<&str> = c
                .rules_for(f)
                .into_iter()
                .map(|r| rb.rule(r).name.as_str())
                .collect();
            rules.sort();
            format!("{} <- {}", c.fact_text(rb, f), rules.join(", "))
        })
        .collect();
    out.sort();
    out
}

/// The typing schedule (implied guards skipped, late typing rules last; drkl_ir::typing)
/// against the rules as written: same closure and the same rules behind every fact, on every
/// test block and on synthetic scenes. Initial facts of derived predicates (which the early
/// copies of late rules exist for) are in the test blocks and the merged scenes.
#[test]
fn typing_schedule_changes_neither_closure_nor_rules_per_fact() {
    let rb = rule_base();
    let literal = drkl_ir::analysis::analyse_literally(rb).expect("the rule base analyses");
    let typed = drkl_ir::analysis::analyse(rb).expect("the rule base analyses");
    assert!(
        !typed.typing.late.is_empty() && typed.typing.implied.iter().any(|s| !s.is_empty()),
        "the rule base has implied guards and late typing rules"
    );
    assert!(
        typed
            .strata
            .iter()
            .filter(|s| s.recursive)
            .map(|s| s.preds.len())
            .max()
            < literal
                .strata
                .iter()
                .filter(|s| s.recursive)
                .map(|s| s.preds.len())
                .max(),
        "the typing schedule splits the largest recursive stratum"
    );
    let mut scenes: Vec<Vec<drkl_ir::Fact>> =
        rule_tests().iter().map(|t| t.facts.clone()).collect();
    // All test facts at once: derived predicates asserted next to the rules that derive them.
    scenes.push(rule_tests().iter().flat_map(|t| t.facts.clone()).collect());
    for seed in 1..4 {
        scenes.push(drkl_reasoner::synthetic::scene(rb, 8, 5, seed).facts);
    }
    for (i, facts) in scenes.iter().enumerate() {
        let mut want = Interpreter::with_analysis(rb, std::borrow::Cow::Borrowed(&literal));
        let mut got = Reasoner::new();
        for f in facts {
            want.insert_fact(f).unwrap();
            got.insert_fact(f).unwrap();
        }
        let (want, got) = (
            want.run(ProvenanceLevel::RulesPerFact),
            got.run(ProvenanceLevel::RulesPerFact),
        );
        assert_eq!(
            facts_with_rules(&got, rb),
            facts_with_rules(&want, rb),
            "scene {i}"
        );
    }
}

/// The embedded rule base names its sources relative to the project (`rules-src/…`), so the
/// generated code is the same wherever the checkout lies.
#[test]
fn embedded_sources_are_relative_to_the_project() {
    let files: Vec<String> = rule_base()
        .rules
        .iter()
        .map(|r| r.origin.clone())
        .chain(rule_tests().iter().map(|t| t.origin.clone()))
        .map(|o| match o {
            drkl_ir::Origin::Source { file, .. } | drkl_ir::Origin::Ontology { file, .. } => file,
        })
        .collect();
    assert!(
        files.iter().any(|f| f.starts_with("rules-src/")),
        "{files:?}"
    );
    assert!(
        files.iter().any(|f| f.starts_with("ontology/")),
        "{files:?}"
    );
    for f in &files {
        assert!(!std::path::Path::new(f).is_absolute(), "{f}");
    }
}
