//! Every example scene of `examples/scenes/` runs through the scene adapter and the generated
//! reasoner, and yields the risk types its sidecar `<id>.expect.json` expects and none of those
//! it declares absent (issue 5, "Done when"). The scenes come from
//! `examples/scenes/generate.py`.

use drkl_ir::Value;
use drkl_reasoner::{rule_base, Closure, Engine, ProvenanceLevel, Reasoner};
use drkl_scene::adapter::{scene_facts, AdapterConfig};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/scenes")
}

/// A scene's sidecar.
struct Expectation {
    scene: String,
    rule: String,
    expected: BTreeSet<String>,
    absent: BTreeSet<String>,
}

fn read_expectation(path: &Path) -> Expectation {
    let text = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: cannot read: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("{}: invalid JSON: {e}", path.display()));
    let names = |key: &str| -> BTreeSet<String> {
        v[key]
            .as_array()
            .unwrap_or_else(|| panic!("{}: `{key}` must be a list of risk types", path.display()))
            .iter()
            .map(|x| {
                x.as_str()
                    .unwrap_or_else(|| panic!("{}: `{key}` holds a non-string", path.display()))
                    .to_string()
            })
            .collect()
    };
    let text_of = |key: &str| -> String {
        v[key]
            .as_str()
            .unwrap_or_else(|| panic!("{}: `{key}` must be a string", path.display()))
            .to_string()
    };
    Expectation {
        scene: text_of("scene"),
        rule: text_of("rule"),
        expected: names("expected"),
        absent: names("absent"),
    }
}

/// Every sidecar, sorted by scene id.
fn expectations() -> Vec<(PathBuf, Expectation)> {
    let mut out: Vec<(PathBuf, Expectation)> = std::fs::read_dir(scenes_dir())
        .expect("examples/scenes exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| p.to_string_lossy().ends_with(".expect.json"))
        .map(|p| {
            let e = read_expectation(&p);
            (p, e)
        })
        .collect();
    out.sort_by(|a, b| a.1.scene.cmp(&b.1.scene));
    out
}

/// The closure of one scene: adapter facts through the generated reasoner.
fn reason(scene_path: &Path) -> Closure {
    reason_at(scene_path, ProvenanceLevel::RulesPerFact)
}

fn reason_at(scene_path: &Path, level: ProvenanceLevel) -> Closure {
    let scene = drkl_scene::read_scene(scene_path).unwrap_or_else(|e| panic!("{e}"));
    let facts = scene_facts(
        &scene,
        &AdapterConfig::default(),
        &scene_path.display().to_string(),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let rb = rule_base();
    let (ir_facts, missing) = facts.to_ir(rb);
    assert!(
        missing.is_none(),
        "{}: {}",
        scene_path.display(),
        missing.expect("checked")
    );
    let mut reasoner = Reasoner::new();
    for f in &ir_facts {
        reasoner
            .insert_fact(f)
            .unwrap_or_else(|e| panic!("{}: {e:?}", scene_path.display()));
    }
    reasoner.run(level)
}

/// (risk type, rule) of every derivation of `poses_risk_to(_, ego)`.
fn risks_to_ego(closure: &Closure) -> BTreeSet<(String, String)> {
    let rb = rule_base();
    let pred = rb.pred_by_name("poses_risk_to").expect("poses_risk_to");
    let mut out = BTreeSet::new();
    for f in closure.facts_of(pred) {
        let fact = closure.fact(rb, f);
        if fact.args[1] != Value::Ind("ego".to_string()) {
            continue;
        }
        for r in closure.rules_for(f) {
            let rule = rb.rule(r);
            let ty = rule.meta.risk_type.clone().unwrap_or_default();
            out.insert((ty, rule.name.clone()));
        }
    }
    out
}

fn risk_types() -> BTreeSet<String> {
    rule_base()
        .rules
        .iter()
        .filter_map(|r| r.meta.risk_type.clone())
        .collect()
}

#[test]
fn every_example_yields_its_expected_risks_and_none_declared_absent() {
    let known = risk_types();
    let all = expectations();
    assert!(!all.is_empty(), "no *.expect.json under examples/scenes");
    let mut problems = Vec::new();
    for (sidecar, exp) in &all {
        let scene_path = scenes_dir().join(format!("{}.json", exp.scene));
        for t in exp.expected.iter().chain(&exp.absent) {
            assert!(
                known.contains(t),
                "{}: `{t}` is no risk type of the rule base",
                sidecar.display()
            );
        }
        assert!(
            exp.expected.is_disjoint(&exp.absent),
            "{}: a risk type is both expected and absent",
            sidecar.display()
        );
        let closure = reason(&scene_path);
        assert!(
            closure.is_consistent(),
            "{}: the closure is inconsistent",
            scene_path.display()
        );
        let risks = risks_to_ego(&closure);
        let types: BTreeSet<String> = risks.iter().map(|(t, _)| t.clone()).collect();
        for t in &exp.expected {
            if !types.contains(t) {
                problems.push(format!("{}: expected {t}, derived {types:?}", exp.scene));
            }
        }
        for t in &exp.absent {
            if types.contains(t) {
                problems.push(format!("{}: {t} is declared absent but derived", exp.scene));
            }
        }
        // The rule the scene is built for fires exactly when the scene expects risks.
        let fired = risks.iter().any(|(_, r)| r == &exp.rule);
        if fired == exp.expected.is_empty() {
            problems.push(format!(
                "{}: rule {} {} but the scene expects {:?}",
                exp.scene,
                exp.rule,
                if fired { "fires" } else { "does not fire" },
                exp.expected
            ));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_examples_cover_every_risk_type() {
    let covered: BTreeSet<String> = expectations()
        .into_iter()
        .flat_map(|(_, e)| e.expected)
        .collect();
    let missing: Vec<String> = risk_types().difference(&covered).cloned().collect();
    assert!(
        missing.is_empty(),
        "risk types without an example scene: {missing:?}"
    );
    assert_eq!(risk_types().len(), 27, "the rule base has 27 risk types");
}

#[test]
fn every_risk_rule_has_a_scene_built_for_it() {
    let targeted: BTreeSet<String> = expectations()
        .into_iter()
        .filter(|(_, e)| !e.expected.is_empty())
        .map(|(_, e)| e.rule)
        .collect();
    let missing: Vec<&str> = rule_base()
        .rules
        .iter()
        .filter(|r| r.meta.risk_type.is_some() && !targeted.contains(&r.name))
        .map(|r| r.name.as_str())
        .collect();
    assert!(
        missing.is_empty(),
        "risk rules without an example scene: {missing:?}"
    );
}

#[test]
fn the_paper_case_derives_the_whole_chain() {
    let closure = reason_at(
        &scenes_dir().join("d4_paper_hidden_pedestrian.json"),
        ProvenanceLevel::Full,
    );
    let rb = rule_base();
    let holds = |pred: &str, args: &[&str]| {
        let p = rb.pred_by_name(pred).expect("predicate");
        closure.facts_of(p).any(|f| {
            let fact = closure.fact(rb, f);
            fact.args
                .iter()
                .zip(args)
                .all(|(a, b)| a == &Value::Ind(b.to_string()))
        })
    };
    // braking → no visible cause → unexpected event → hidden cause → risk to the ego.
    assert!(holds("HardBraking", &["car_7_at_f0"]));
    assert!(holds("ClearPathAhead", &["car_7_at_f0"]));
    assert!(holds("NoControlAhead", &["car_7_at_f0"]));
    assert!(holds("UnexplainedBraking", &["car_7_at_f0"]));
    assert!(holds("UnexpectedEvent", &["car_7_at_f0"]));
    assert!(holds("has_hidden_cause", &["car_7_at_f0", "occ_1"]));
    assert!(holds("HiddenAgentInferred", &["occ_1"]));
    assert!(holds("OccludedFromEgo", &["ped_2_at_f0"]));
    let risks = risks_to_ego(&closure);
    assert!(risks.contains(&(
        "inferred_hidden_hazard_risk".to_string(),
        "unexplained_braking_hidden_agent".to_string()
    )));
    // The risk chain behind the conclusion reaches back to the braking event.
    let pred = rb.pred_by_name("poses_risk_to").expect("poses_risk_to");
    let risk = closure
        .facts_of(pred)
        .find(|&f| closure.fact(rb, f).args[0] == Value::Ind("car_7".to_string()))
        .expect("car_7 poses a risk");
    let chain: BTreeSet<String> = closure
        .rule_chain(risk)
        .expect("chain")
        .into_iter()
        .map(|r| rb.rule(r).name.clone())
        .collect();
    for r in [
        "unexplained_braking_hidden_agent",
        "hidden_agent_from_braking",
        "hidden_cause_of_braking",
        "unexplained_hard_braking",
    ] {
        assert!(chain.contains(r), "chain {chain:?} lacks {r}");
    }
}
