//! The two baselines on a small hand-made rule base whose expected retrievals can be worked out
//! by hand.

use drkl_ir::*;
use drkl_retrieval::drivereg::DriveRegParams;
use drkl_retrieval::knowval::KnowValParams;
use drkl_retrieval::query::QuerySource;
use drkl_retrieval::{
    evaluate, Baselines, DriveRegIndex, KnowValIndex, Method, MethodAt, Pool, Retriever,
    RuleCorpus, SceneQuery, SceneReference, SceneRetrieval,
};
use std::collections::BTreeSet;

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

/// The hand rule base's predicates with other rules.
fn rule_base_with(rules: Vec<Rule>) -> RuleBase {
    RuleBase {
        rules,
        ..rule_base()
    }
}

/// KnowVal seeds over the whole graph. Keywords (by hand): event rule `ped_crossing` =
/// {pedestrian, crosswalk, cross}; risk rule `crossing_risk` = {cross, crosswalk} (Jaccard 2/3,
/// linked); `cyclist_risk` = {cyclist, ahead, lan} (no link). The query "pedestrian" matches only
/// the event rule, which is outside the risk pool: the risk rule is still reached through it.
#[test]
fn knowval_expands_through_nodes_outside_the_pool() {
    let rb = rule_base_with(vec![
        rule(
            "ped_crossing",
            RuleKind::Event,
            &[0, 101],
            2,
            "pedestrian on a crosswalk",
        ),
        rule("crossing_risk", RuleKind::Risk, &[2, 1], 100, "crossing"),
        rule("cyclist_risk", RuleKind::Risk, &[5, 102], 100, "cyclist"),
    ]);
    let corpus = RuleCorpus::from_rule_base(&rb);
    let kw = |i: usize| corpus.docs[i].keywords.clone();
    assert_eq!(kw(0), ["cross", "crosswalk", "pedestrian"]);
    assert_eq!(kw(1), ["cross", "crosswalk"]);
    let index = KnowValIndex::new(corpus, KnowValParams::default());
    assert_eq!(index.edge_count(), 1, "only ped_crossing — crossing_risk");
    let q = SceneQuery::new(&["Pedestrian"], "", QuerySource::Vlm);
    assert_eq!(index.retrieve(&q, 5, Pool::RiskRules), ["crossing_risk"]);
    // Over all rules the seed itself ranks first (its score is not decayed).
    assert_eq!(
        index.retrieve(&q, 5, Pool::AllRules),
        ["ped_crossing", "crossing_risk"]
    );
}

/// Rules with identical text tie on every score; ties go to rule order, on every call and on a
/// rebuilt index.
#[test]
fn ties_are_broken_by_rule_order() {
    let rules = vec![
        rule(
            "lead_risk_b",
            RuleKind::Risk,
            &[3, 4, 102],
            100,
            "vehicle ahead brakes hard",
        ),
        rule(
            "lead_risk_a",
            RuleKind::Risk,
            &[3, 4, 102],
            100,
            "vehicle ahead brakes hard",
        ),
        rule("cyclist_risk", RuleKind::Risk, &[5, 102], 100, "cyclist"),
    ];
    let rb = rule_base_with(rules);
    let q = SceneQuery::new(
        &["Vehicle", "HardBraking"],
        "A vehicle ahead brakes hard.",
        QuerySource::Vlm,
    );
    for _ in 0..3 {
        let kv = KnowValIndex::new(RuleCorpus::from_rule_base(&rb), KnowValParams::default());
        assert_eq!(
            kv.retrieve(&q, 2, Pool::RiskRules),
            ["lead_risk_b", "lead_risk_a"]
        );
        let dr = DriveRegIndex::new(RuleCorpus::from_rule_base(&rb), Default::default());
        assert_eq!(
            dr.retrieve(&q, 2, Pool::RiskRules),
            ["lead_risk_b", "lead_risk_a"]
        );
    }
}

/// DriveReg consults at most `max_paragraphs` paragraphs, and stops once the consulted ones hold
/// k rules: with one paragraph allowed, a summary naming both topics gets rules of one topic only.
#[test]
fn drivereg_paragraph_cap_bounds_the_candidates() {
    let corpus = RuleCorpus::from_rule_base(&rule_base());
    let q = SceneQuery::new(
        &[],
        "A pedestrian is on the crosswalk; a vehicle ahead in lane brakes hard.",
        QuerySource::Vlm,
    );
    let wide = DriveRegIndex::new(corpus.clone(), Default::default());
    let paragraph_of = |index: &DriveRegIndex, id: &str| {
        let i = corpus.docs.iter().position(|d| d.id == id).unwrap();
        index
            .paragraphs()
            .iter()
            .position(|p| p.contains(&i))
            .unwrap()
    };
    let got = wide.retrieve(&q, 5, Pool::AllRules);
    let spanned: BTreeSet<usize> = got.iter().map(|id| paragraph_of(&wide, id)).collect();
    assert!(spanned.len() >= 2, "{got:?} from paragraphs {spanned:?}");

    let narrow = DriveRegIndex::new(
        corpus.clone(),
        DriveRegParams {
            max_paragraphs: 1,
            ..Default::default()
        },
    );
    let got = narrow.retrieve(&q, 5, Pool::AllRules);
    let spanned: BTreeSet<usize> = got.iter().map(|id| paragraph_of(&narrow, id)).collect();
    assert_eq!(spanned.len(), 1, "{got:?}");
    let p = *spanned.iter().next().unwrap();
    assert_eq!(
        got.len(),
        narrow.paragraphs()[p].len(),
        "all of it, no more"
    );
    // k = 1 is satisfied by the best paragraph even with the default cap.
    let one = wide.retrieve(&q, 1, Pool::AllRules);
    assert_eq!(one.len(), 1);
}

#[test]
fn method_names_parse_and_drive_the_same_retrievers() {
    assert_eq!(
        MethodAt::parse("KnowVal@5").unwrap(),
        MethodAt {
            method: Method::KnowVal,
            k: 5
        }
    );
    assert_eq!(
        MethodAt::parse("drivereg@16").unwrap().to_string(),
        "DriveReg@16"
    );
    for bad in ["knowval", "knowval@0", "bm25@5", "drivereg@x"] {
        let e = MethodAt::parse(bad).unwrap_err();
        assert!(e.contains(bad) && e.contains("knowval@5"), "{e}");
    }
    let rb = rule_base();
    let b = Baselines::new(&rb);
    let facts = vec![Fact {
        pred: PredId(0),
        args: vec![Value::Ind("ped_1".into())],
    }];
    let q = SceneQuery::from_facts(&rb, &facts);
    let at = MethodAt::parse("knowval@3").unwrap();
    assert_eq!(
        b.risk_rules_for(at, &rb, &facts),
        b.knowval.retrieve(&q, 3, Pool::RiskRules)
    );
    assert_eq!(b.risk_rules_for(at, &rb, &facts), ["ped_risk"]);
}
