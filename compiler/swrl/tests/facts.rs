//! Scene facts as N-Triples and closures as JSON lines.

mod common;

use drkl_ir::{Fact, PredId, Value};
use drkl_swrl::facts::{closure_to_jsonl, facts_to_ntriples, Assertion, AssertionKind, Object};

fn facts(rb: &drkl_ir::RuleBase) -> Vec<Fact> {
    let p = |n: &str| rb.pred_by_name(n).unwrap();
    let i = |n: &str| Value::Ind(n.into());
    vec![
        Fact {
            pred: p("Car"),
            args: vec![i("car1")],
        },
        Fact {
            pred: p("has_state"),
            args: vec![i("car1"), i("car1@f0")],
        },
        Fact {
            pred: p("speed"),
            args: vec![i("car1@f0"), Value::Num(13.5)],
        },
        Fact {
            pred: p("RiskType"),
            args: vec![i("lead_vehicle_braking_risk")],
        },
    ]
}

#[test]
fn facts_become_n_triples_in_the_scene_namespace() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let nt = facts_to_ntriples(&vocab, &rb, "scene 7", &facts(&rb)).unwrap();
    insta::assert_snapshot!(nt);
    // Every line is a triple; the scene-local state name is percent-encoded.
    assert!(nt.lines().all(|l| l.ends_with(" .")));
    assert!(nt.contains("<https://w3id.org/drkl/scene/scene_7#car1%40f0>"));
    // Ontology individuals keep their ontology IRI.
    assert!(nt.contains("<https://w3id.org/drkl/drkg#lead_vehicle_braking_risk> <http://www.w3.org/1999/02/22-rdf-syntax-ns#type> <https://w3id.org/drkl/drkg#RiskType>"));
    assert!(nt.contains("\"13.5\"^^<http://www.w3.org/2001/XMLSchema#double>"));
    assert!(nt.contains("<http://www.w3.org/2002/07/owl#AllDifferent>"));
}

#[test]
fn closure_lines_are_sorted_unique_json_with_numbers_as_numbers() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let mut f = facts(&rb);
    f.push(f[0].clone());
    let jsonl = closure_to_jsonl(&vocab, &rb, "s1", &f).unwrap();
    let lines: Vec<&str> = jsonl.lines().collect();
    assert_eq!(lines.len(), 4, "the duplicate fact is one line");
    let mut sorted = lines.clone();
    sorted.sort();
    assert_eq!(lines, sorted);
    let parsed: Vec<Assertion> = lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let data = parsed
        .iter()
        .find(|a| a.kind == AssertionKind::Data)
        .unwrap();
    assert_eq!(data.object, Object::Number(13.5));
    assert_eq!(data.predicate, "https://w3id.org/drkl/drkg#speed");
    let class = parsed
        .iter()
        .find(|a| a.subject.ends_with("#car1"))
        .unwrap();
    assert_eq!(
        class.predicate,
        "http://www.w3.org/1999/02/22-rdf-syntax-ns#type"
    );
    assert_eq!(
        class.object,
        Object::Iri("https://w3id.org/drkl/drkg#Car".into())
    );
    assert!(lines[0].starts_with(r#"{"kind":"#));
}

#[test]
fn malformed_facts_are_errors_not_panics() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let speed = rb.pred_by_name("speed").unwrap();
    let bad = [
        Fact {
            pred: PredId(9999),
            args: vec![Value::Ind("x".into())],
        },
        Fact {
            pred: speed,
            args: vec![Value::Ind("x".into())],
        },
        Fact {
            pred: speed,
            args: vec![Value::Ind("x".into()), Value::Num(f64::NAN)],
        },
        Fact {
            pred: speed,
            args: vec![Value::Num(1.0), Value::Num(1.0)],
        },
    ];
    for f in bad {
        let e = facts_to_ntriples(&vocab, &rb, "s", std::slice::from_ref(&f)).unwrap_err();
        assert!(!e.0.is_empty());
        assert!(closure_to_jsonl(&vocab, &rb, "s", &[f]).is_err());
    }
}
