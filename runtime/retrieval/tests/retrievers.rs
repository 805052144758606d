//! The two baselines on a small hand-made rule base whose expected retrievals can be worked out
//! by hand.

use drkl_ir::*;
use drkl_retrieval::knowval::KnowValParams;
use drkl_retrieval::query::QuerySource;
use drkl_retrieval::{
    evaluate, DriveRegIndex, KnowValIndex, Pool, Retriever, RuleCorpus, SceneQuery, SceneReference,
    SceneRetrieval,
};

fn pred(name: &str, kind: PredKind, label: &str) -> Predicate {
    Predicate {
        name: name.into(),
        iri: format!("{}{}", drkl_vocab_ns(), name),
        kind,
        unit: None,
        label: Some(label.into()),
    }
}

fn drkl_vocab_ns() -> &'static str {
    "https://w3id.org/drkl/drkg#"
}

fn rule(name: &str, kind: RuleKind, body: &[u32], head: u32, doc: &str) -> Rule {
    let x = Term::Var(VarId(0));
    let y = Term::Var(VarId(1));
    let atom = |p: u32, two: bool| Atom {
        pred: PredId(p),
        args: if two {
            vec![x.clone(), y.clone()]
        } else {
            vec![x.clone()]
        },
    };
    Rule {
        name: name.into(),
        kind,
        origin: Origin::Source {
            file: "t.drkl".into(),
            start: 0,
            end: 0,
        },
        vars: vec![
            Var {
                name: "x".into(),
                sort: Sort::Individual,
                synthetic: false,
                unit: None,
            },
            Var {
                name: "y".into(),
                sort: Sort::Individual,
                synthetic: false,
                unit: None,
            },
        ],
        body: body
            .iter()
            .map(|&p| BodyAtom::Atom(atom(p, p >= 100)))
            .collect(),
        head: vec![atom(head, head >= 100)],
        meta: RuleMeta {
            doc: Some(doc.into()),
            ..Default::default()
        },
    }
}

/// Predicates: classes 0..=5, object properties from 100 (index = id − 94 in the vector below).
fn rule_base() -> RuleBase {
    let mut predicates = vec![
        pred("Pedestrian", PredKind::Class, "pedestrian"),
        pred("Crosswalk", PredKind::Class, "crosswalk"),
        pred("Crossing", PredKind::Class, "crossing"),
        pred("Vehicle", PredKind::Class, "vehicle"),
        pred("HardBraking", PredKind::Class, "hard braking"),
        pred("Cyclist", PredKind::Class, "cyclist"),
    ];
    // Pad so that object properties sit at PredId 100+.
    while predicates.len() < 100 {
        let n = predicates.len();
        predicates.push(pred(&format!("Unused{n}"), PredKind::Class, "unused"));
    }
    predicates.push(pred(
        "poses_risk_to",
        PredKind::ObjectProperty,
        "poses risk to",
    ));
    predicates.push(pred(
        "on_crosswalk",
        PredKind::ObjectProperty,
        "on crosswalk",
    ));
    predicates.push(pred(
        "ahead_in_lane",
        PredKind::ObjectProperty,
        "ahead in lane",
    ));
    let mut rules = vec![
        rule(
            "ped_crossing",
            RuleKind::Event,
            &[0, 101],
            2,
            "pedestrian crossing on a crosswalk",
        ),
        rule(
            "ped_risk",
            RuleKind::Risk,
            &[0, 2, 101],
            100,
            "crossing pedestrian on the crosswalk",
        ),
        rule(
            "lead_braking",
            RuleKind::Event,
            &[3, 102],
            4,
            "vehicle ahead braking hard",
        ),
        rule(
            "lead_risk",
            RuleKind::Risk,
            &[3, 4, 102],
            100,
            "vehicle ahead in lane brakes hard",
        ),
        rule(
            "cyclist_risk",
            RuleKind::Risk,
            &[5, 102],
            100,
            "cyclist ahead in lane",
        ),
    ];
    rules.push(rule("axiom:1", RuleKind::Axiom, &[2], 0, ""));
    RuleBase {
        predicates,
        rules,
        ..Default::default()
    }
}

#[test]
fn corpus_skips_axioms_and_bookkeeping() {
    let corpus = RuleCorpus::from_rule_base(&rule_base());
    let ids: Vec<&str> = corpus.docs.iter().map(|d| d.id.as_str()).collect();
    assert_eq!(
        ids,
        [
            "ped_crossing",
            "ped_risk",
            "lead_braking",
            "lead_risk",
            "cyclist_risk"
        ]
    );
    let ped = &corpus.docs[1];
    assert!(ped.is_risk);
    assert!(ped.keywords.contains(&"pedestrian".to_string()));
    assert!(
        !ped.keywords.iter().any(|k| k == "risk"),
        "poses_risk_to is no keyword"
    );
}

#[test]
fn knowval_seeds_on_keywords_and_expands_to_neighbours() {
    let index = KnowValIndex::new(
        RuleCorpus::from_rule_base(&rule_base()),
        KnowValParams::default(),
    );
    let q = SceneQuery::new(&["Pedestrian", "Crosswalk"], "", QuerySource::Vlm);
    // Among risk rules, only ped_risk shares keywords with the query.
    assert_eq!(index.retrieve(&q, 5, Pool::RiskRules), ["ped_risk"]);
    // Among all rules: seeds ped_crossing/ped_risk (both match "pedestrian" and "crosswalk").
    let all = index.retrieve(&q, 5, Pool::AllRules);
    assert_eq!(all[..2].to_vec(), ["ped_crossing", "ped_risk"]);
    assert!(!all.contains(&"lead_risk".to_string()));
    // A vehicle query seeds on the lead rules and expands through shared "ahead in lane"
    // keywords to the cyclist rule.
    let q = SceneQuery::new(&["Vehicle", "ahead_in_lane"], "", QuerySource::Vlm);
    let got = index.retrieve(&q, 3, Pool::RiskRules);
    assert_eq!(got[0], "lead_risk");
    assert!(got.contains(&"cyclist_risk".to_string()), "{got:?}");
    assert!(index.edge_count() >= 2);
}

#[test]
fn drivereg_matches_paragraph_then_rules() {
    let index = DriveRegIndex::new(RuleCorpus::from_rule_base(&rule_base()), Default::default());
    // The pedestrian rules share their vocabulary and form one paragraph.
    assert!(index
        .paragraphs()
        .iter()
        .any(|p| p.contains(&0) && p.contains(&1)));
    let q = SceneQuery::new(&[], "A pedestrian is on the crosswalk.", QuerySource::Vlm);
    assert_eq!(index.retrieve(&q, 1, Pool::AllRules).len(), 1);
    let got = index.retrieve(&q, 5, Pool::RiskRules);
    assert_eq!(got.first().map(String::as_str), Some("ped_risk"));
    // A summary that shares no word with any rule retrieves nothing.
    let q = SceneQuery::new(&[], "Sunny weather.", QuerySource::Vlm);
    assert!(index.retrieve(&q, 5, Pool::AllRules).is_empty());
}

#[test]
fn table_row_over_hand_scenes() {
    let refs = vec![
        SceneReference {
            risk_rules: ["ped_risk".to_string()].into(),
            chain_rules: ["ped_risk".to_string(), "ped_crossing".to_string()].into(),
        },
        SceneReference::default(),
    ];
    let got = vec![
        SceneRetrieval {
            risk_rules: vec!["ped_risk".into(), "cyclist_risk".into()],
            chain_rules: vec!["ped_risk".into()],
        },
        SceneRetrieval {
            risk_rules: vec!["lead_risk".into()],
            chain_rules: vec![],
        },
    ];
    let row = evaluate("hand", &got, &refs);
    // Risk rules: recall 1/1; applicability (1/2 + 0/1) / 2 = 0.25.
    assert_eq!(row.risk_rules.recall, Some(1.0));
    assert_eq!(row.risk_rules.applicability, Some(0.25));
    // Chains: recall 1/2; applicability over the one nonempty retrieval: 1/1.
    assert_eq!(row.risk_chains.recall, Some(0.5));
    assert_eq!(row.risk_chains.applicability, Some(1.0));
}
