//! The OWL/SWRL backend on a small rule base: snapshots of the three emitted files and the
//! round trip through horned-owl.

mod common;

use drkl_owl::write::doc_components;
use drkl_owl::{read_components, Format};
use drkl_swrl::{compile, render_all};

#[test]
fn emits_one_swrl_rule_per_dsl_rule_and_none_for_axioms() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    assert!(rb.rules.len() > 2, "the fixture has axiom rules too");
    let compiled = compile(&vocab, &rb).unwrap();
    let ids: Vec<&str> = compiled.rules.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(ids, vec!["hard_braking", "lead_hard_braking"]);
    let rule_items = compiled
        .doc
        .items
        .iter()
        .filter(|i| matches!(i, drkl_owl::doc::Item::Rule { .. }))
        .count();
    assert_eq!(rule_items, 2);
}

#[test]
fn a_division_is_guarded_against_a_zero_divisor() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let compiled = compile(&vocab, &rb).unwrap();
    let r = &compiled.rules[1];
    let divide = r
        .body
        .iter()
        .position(|b| format!("{:?}", b.atom).contains("swrlb#divide"))
        .unwrap();
    let guard = &r.body[divide - 1];
    assert_eq!(guard.origin, drkl_swrl::lower::AtomOrigin::DivisionGuard);
    assert_eq!(
        format!("{:?}", guard.atom),
        r#"Builtin("http://www.w3.org/2003/11/swrlb#notEqual", [Var("urn:swrl:var#speed_1"), Double(0.0)])"#
    );
}

#[test]
fn every_emitted_file_reads_back_to_the_same_components() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let compiled = compile(&vocab, &rb).unwrap();
    let emitted = render_all(&compiled).unwrap();
    let expected = doc_components(&compiled.doc);
    for (format, text) in [
        (Format::Functional, &emitted.ofn),
        (Format::RdfXml, &emitted.owl),
        (Format::NTriples, &emitted.nt),
    ] {
        let back = read_components(text, format).unwrap_or_else(|e| panic!("{format:?}: {e}"));
        assert_eq!(back, expected, "{format:?}");
    }
}

#[test]
fn snapshots_of_the_emitted_files() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let emitted = drkl_swrl::emit(&vocab, &rb).unwrap();
    insta::assert_snapshot!("drkg.ofn", emitted.ofn);
    insta::assert_snapshot!("drkg.owl", emitted.owl);
    insta::assert_snapshot!("drkg.nt", emitted.nt);
}

#[test]
fn a_rule_the_backend_cannot_express_is_an_error_naming_it() {
    let vocab = common::vocabulary();
    let mut rb = common::rule_base(&vocab);
    let speed = rb.pred_by_name("speed").unwrap();
    let r = &mut rb.rules[0];
    r.body.push(drkl_ir::BodyAtom::Atom(drkl_ir::Atom {
        pred: speed,
        args: vec![
            drkl_ir::Term::Const(drkl_ir::Value::Ind("lead_vehicle_braking_risk".into())),
            drkl_ir::Term::Var(drkl_ir::VarId(0)),
        ],
    }));
    let e = compile(&vocab, &rb).unwrap_err();
    assert_eq!(e.rule, "hard_braking");
    assert!(e.message.contains("must be a variable"), "{e}");
}
