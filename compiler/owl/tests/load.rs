//! Loading OWL 2 functional syntax into a Vocabulary.

use drkl_owl::load_ontology_files;
use drkl_vocab::{Axiom, Datatype};

const MINI: &str = include_str!("fixtures/mini.ofn");

fn load(text: &str) -> (drkl_vocab::Vocabulary, Vec<drkl_owl::LoadError>) {
    load_ontology_files(&[("ontology/mini.ofn".to_string(), text.to_string())])
}

#[test]
fn reads_terms_hierarchy_and_characteristics() {
    let (v, errors) = load(MINI);
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(v.modules["mini"], "https://w3id.org/drkl/drkg/mini");
    assert_eq!(v.prefixes["xsd"], "http://www.w3.org/2001/XMLSchema#");

    let car = &v.classes["Car"];
    assert_eq!(car.info.iri, "https://w3id.org/drkl/drkg#Car");
    assert_eq!(car.info.label.as_deref(), Some("car"));
    assert_eq!(car.info.comment.as_deref(), Some("A passenger car."));
    assert_eq!(car.parents, vec!["Vehicle", "Automobile"]);
    assert!(v.is_subclass("Car", "TrafficParticipant"));

    let hs = &v.object_properties["has_state"];
    assert_eq!(hs.domain, vec!["TrafficParticipant"]);
    assert_eq!(hs.range, vec!["State"]);
    assert!(v.object_properties["near"].symmetric);
    assert_eq!(v.object_properties["near"].parents, vec!["close_to"]);
    assert!(v.object_properties["precedes"].transitive);
    assert_eq!(
        v.object_properties["precedes"].inverse_of.as_deref(),
        Some("follows")
    );
    assert_eq!(
        v.object_properties["follows"].inverse_of.as_deref(),
        Some("precedes")
    );

    let speed = &v.data_properties["speed"];
    assert_eq!(speed.unit.as_deref(), Some("m/s"));
    assert_eq!(speed.range, Some(Datatype::Double));
    assert_eq!(speed.domain, vec!["State"]);
    assert!(speed.functional);
    assert_eq!(speed.info.label.as_deref(), Some("speed"));

    let risk = &v.individuals["lead_vehicle_braking_risk"];
    assert_eq!(risk.types, vec!["RiskType"]);
    assert_eq!(risk.info.label.as_deref(), Some("lead vehicle braking"));
    assert_eq!(risk.annotations["severity"], "high");
}

#[test]
fn keeps_axioms_in_declaration_order() {
    let (v, _) = load(MINI);
    let expected = vec![
        Axiom::SubClassOf {
            sub: "Vehicle".into(),
            sup: "TrafficParticipant".into(),
        },
        Axiom::SubClassOf {
            sub: "Car".into(),
            sup: "Vehicle".into(),
        },
        Axiom::EquivalentClasses(vec!["Car".into(), "Automobile".into()]),
        Axiom::DisjointClasses(vec!["Vehicle".into(), "Pedestrian".into()]),
        Axiom::ObjectPropertyDomain {
            property: "has_state".into(),
            class: "TrafficParticipant".into(),
        },
        Axiom::ObjectPropertyRange {
            property: "has_state".into(),
            class: "State".into(),
        },
        Axiom::ObjectPropertyDomain {
            property: "poses_risk_to".into(),
            class: "TrafficParticipant".into(),
        },
        Axiom::ObjectPropertyRange {
            property: "poses_risk_to".into(),
            class: "TrafficParticipant".into(),
        },
        Axiom::SymmetricObjectProperty("near".into()),
        Axiom::TransitiveObjectProperty("precedes".into()),
        Axiom::InverseObjectProperties("precedes".into(), "follows".into()),
        Axiom::SubObjectPropertyOf {
            sub: "near".into(),
            sup: "close_to".into(),
        },
        Axiom::PropertyChain {
            chain: vec!["near".into(), "near".into()],
            sup: "close_to".into(),
        },
        Axiom::FunctionalDataProperty("speed".into()),
        Axiom::DataPropertyDomain {
            property: "speed".into(),
            class: "State".into(),
        },
    ];
    assert_eq!(v.axioms, expected);
}

#[test]
fn locates_declarations_and_unsupported_axioms() {
    let (v, _) = load(MINI);
    let loc = &v.classes["Car"].info.loc;
    assert_eq!(loc.file, "ontology/mini.ofn");
    assert_eq!(&MINI[loc.start..loc.end], "Declaration(Class(:Car))");
    let loc = &v.data_properties["speed"].info.loc;
    assert_eq!(
        &MINI[loc.start..loc.end],
        "Declaration(DataProperty(:speed))"
    );

    assert_eq!(v.unsupported.len(), 1, "{:?}", v.unsupported);
    let u = &v.unsupported[0];
    assert_eq!(
        u.text,
        "SubClassOf(:Car ObjectSomeValuesFrom(:has_state :State))"
    );
    assert_eq!(&MINI[u.loc.start..u.loc.end], u.text);
}

/// A byte-order mark (Windows editors save UTF-8 with one) is not text: the module loads as
/// without it, and locations stay offsets into the text as given (before, the first `Prefix`
/// was not recognised and the whole file failed).
#[test]
fn a_byte_order_mark_is_not_text() {
    let marked = format!("\u{FEFF}{MINI}");
    let (v, errors) = load(&marked);
    assert!(errors.is_empty(), "{errors:?}");
    let (plain, _) = load(MINI);
    assert_eq!(v.axioms, plain.axioms);
    assert_eq!(v.prefixes, plain.prefixes);
    assert_eq!(v.modules, plain.modules);
    let loc = &v.classes["Car"].info.loc;
    assert_eq!(loc.start, plain.classes["Car"].info.loc.start + 3);
    assert_eq!(&marked[loc.start..loc.end], "Declaration(Class(:Car))");
}

/// The parser reports a byte; where that byte starts a multi-byte character the error's
/// range is the whole character, so it can be sliced and rendered (found by fuzzing).
#[test]
fn a_parse_error_at_a_multi_byte_character_covers_the_character() {
    let at = |bad: &str| {
        let broken = MINI.replace("SubClassOf(:Car :Vehicle)", bad);
        let (_, errors) = load(&broken);
        assert_eq!(errors.len(), 1, "{bad}: {errors:?}");
        let e = &errors[0];
        assert!(
            broken.is_char_boundary(e.start) && broken.is_char_boundary(e.end),
            "{bad}: {e:?}"
        );
        broken[e.start..e.end].to_string()
    };
    assert_eq!(at("SubClassOf(:Car \u{1F697})"), "\u{1F697}");
    at("SubClassOf(:Car :Vehicle é)");
    at("SubClassOf(é:Car :Vehicle)");
}

#[test]
fn a_parse_error_names_the_axiom_and_the_rest_still_loads() {
    let broken = MINI.replace(
        "SubClassOf(:Car :Vehicle)",
        "SubClassOf(:Car :Vehicle :Extra 12)",
    );
    let (v, errors) = load(&broken);
    assert_eq!(errors.len(), 1, "{errors:?}");
    let e = &errors[0];
    assert_eq!(e.file, "ontology/mini.ofn");
    let item_start = broken.find("SubClassOf(:Car :Vehicle :Extra").unwrap();
    assert!(e.start >= item_start && e.end <= item_start + 36, "{e:?}");
    assert!(
        e.message.starts_with("cannot parse this axiom"),
        "{}",
        e.message
    );
    insta::assert_snapshot!(format!(
        "{}:{}..{}: {}\n{}",
        e.file,
        e.start,
        e.end,
        e.message,
        &broken[e.start..e.end]
    ));
    assert!(v.classes.contains_key("Pedestrian"));
    assert!(v.is_subclass("Vehicle", "TrafficParticipant"));
}

#[test]
fn an_unbalanced_file_is_one_error_at_the_open_parenthesis() {
    let broken = "Prefix(:=<https://w3id.org/drkl/drkg#>)\nOntology(<x>\n  Declaration(Class(:A)\n";
    let (v, errors) = load(broken);
    assert_eq!(errors.len(), 1);
    assert!(errors[0].message.contains("never closed"));
    assert!(v.classes.is_empty());
}

#[test]
fn terms_from_several_files_merge_and_keep_their_module() {
    let a = "Prefix(:=<https://w3id.org/drkl/drkg#>)\nOntology(<https://w3id.org/drkl/drkg/a>\n  Declaration(Class(:Vehicle))\n  SubClassOf(:Car :Vehicle)\n)\n";
    let b = "Prefix(:=<https://w3id.org/drkl/drkg#>)\nOntology(<https://w3id.org/drkl/drkg/b>\n  Declaration(Class(:Car))\n)\n";
    let (v, errors) =
        load_ontology_files(&[("a.ofn".into(), a.into()), ("dir/b.ofn".into(), b.into())]);
    assert!(errors.is_empty());
    assert_eq!(v.classes["Car"].info.module, "b");
    assert_eq!(v.classes["Car"].parents, vec!["Vehicle"]);
    assert_eq!(v.modules.len(), 2);
}
