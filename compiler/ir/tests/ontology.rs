//! Lowering of the ontology's OWL 2 RL axioms to IR rules.

use drkl_ir::ontology::lower_axioms;
use drkl_ir::{pretty, PredKind, RuleBase, RuleKind};
use drkl_vocab::*;

fn info(name: &str) -> TermInfo {
    TermInfo {
        iri: format!("{DRKG_NS}{name}"),
        name: name.to_string(),
        module: "scene".into(),
        loc: SourceLoc {
            file: "ontology/scene.ofn".into(),
            start: 0,
            end: 0,
        },
        ..Default::default()
    }
}

fn class(v: &mut Vocabulary, name: &str, parents: &[&str]) {
    v.classes.insert(
        name.into(),
        Class {
            info: info(name),
            parents: parents.iter().map(|s| s.to_string()).collect(),
        },
    );
}

fn sample() -> Vocabulary {
    let mut v = Vocabulary::default();
    class(&mut v, "Vehicle", &[]);
    class(&mut v, "Car", &["Vehicle"]);
    class(&mut v, "Pedestrian", &[]);
    class(&mut v, "State", &[]);
    v.object_properties.insert(
        "has_state".into(),
        ObjectProperty {
            info: info("has_state"),
            range: vec!["State".into()],
            inverse_of: Some("state_of".into()),
            ..Default::default()
        },
    );
    v.object_properties.insert(
        "precedes".into(),
        ObjectProperty {
            info: info("precedes"),
            transitive: true,
            ..Default::default()
        },
    );
    v.object_properties.insert(
        "next_frame".into(),
        ObjectProperty {
            info: info("next_frame"),
            parents: vec!["precedes".into()],
            ..Default::default()
        },
    );
    v.object_properties.insert(
        "near".into(),
        ObjectProperty {
            info: info("near"),
            symmetric: true,
            ..Default::default()
        },
    );
    v.data_properties.insert(
        "speed".into(),
        DataProperty {
            info: info("speed"),
            domain: vec!["State".into()],
            unit: Some("m/s".into()),
            functional: true,
            ..Default::default()
        },
    );
    v.data_properties.insert(
        "longitudinal_speed".into(),
        DataProperty {
            info: info("longitudinal_speed"),
            parents: vec!["speed".into()],
            ..Default::default()
        },
    );
    v.axioms = vec![
        // Stated both as an axiom and as a parent: one rule.
        Axiom::SubClassOf {
            sub: "Car".into(),
            sup: "Vehicle".into(),
        },
        Axiom::EquivalentClasses(vec!["Vehicle".into(), "Automobile".into()]),
        Axiom::DisjointClasses(vec!["Vehicle".into(), "Pedestrian".into()]),
        Axiom::PropertyChain {
            chain: vec!["has_state".into(), "in_lane".into()],
            sup: "occupies".into(),
        },
        Axiom::ObjectPropertyDomain {
            property: "has_state".into(),
            class: "Entity".into(),
        },
        // `speed` is a data property: a message, no rule.
        Axiom::TransitiveObjectProperty("speed".into()),
        Axiom::FunctionalObjectProperty("has_state".into()),
    ];
    v.unsupported.push(UnsupportedAxiom {
        text: "SubClassOf(:Car ObjectUnionOf(:A :B))".into(),
        loc: SourceLoc {
            file: "ontology/scene.ofn".into(),
            start: 10,
            end: 40,
        },
    });
    v
}

#[test]
fn lowers_every_supported_axiom_kind() {
    let vocab = sample();
    let mut rb = RuleBase::from_vocabulary(&vocab);
    let messages = lower_axioms(&vocab, &mut rb);
    assert!(rb.rules.iter().all(|r| r.kind == RuleKind::Axiom));
    insta::assert_snapshot!(pretty::rule_base(&rb));
    insta::assert_debug_snapshot!(messages);
}

#[test]
fn from_vocabulary_fixes_pred_ids_and_kinds() {
    let vocab = sample();
    let rb = RuleBase::from_vocabulary(&vocab);
    let names: Vec<&str> = rb.predicates.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Car",
            "Pedestrian",
            "State",
            "Vehicle",
            "has_state",
            "near",
            "next_frame",
            "precedes",
            "longitudinal_speed",
            "speed"
        ]
    );
    let speed = rb.pred_by_name("speed").unwrap();
    assert_eq!(rb.pred(speed).kind, PredKind::DataProperty);
    assert_eq!(rb.pred(speed).unit.as_deref(), Some("m/s"));
    // Lowering never renumbers what the front end already interned.
    let mut lowered = rb.clone();
    lower_axioms(&vocab, &mut lowered);
    assert_eq!(
        &lowered.predicates[..rb.predicates.len()],
        &rb.predicates[..]
    );
}

#[test]
fn lowering_twice_adds_no_duplicate_checks() {
    let vocab = sample();
    let mut rb = RuleBase::from_vocabulary(&vocab);
    lower_axioms(&vocab, &mut rb);
    let disjoint = rb.disjoint_classes.len();
    let functional = rb.functional.len();
    lower_axioms(&vocab, &mut rb);
    assert_eq!(rb.disjoint_classes.len(), disjoint);
    assert_eq!(rb.functional.len(), functional);
}
