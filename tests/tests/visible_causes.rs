//! The visible-cause check never contradicts itself: no state of any bundled scene is both
//! `ExplainedBehaviour` (it has a visible cause) and an unexpected event of unexplained
//! behaviour (`UnexplainedBraking`, `UnexplainedStop`, `UnexplainedSwerve`,
//! `CollectiveAvoidance`). Horn rules have no negation, so `rules-src/causes.drkl` builds the
//! "no visible cause" events (`ClearPathAhead`, `NoControlAhead`) as the complements of its
//! visible-cause rules' conditions; this test holds them to it over every example scene, the
//! scene adapter's fixtures, a few synthetic busy roads and (where `../shared/data` exists) the
//! CommonRoad scenarios. `SuddenAppearance`, the one `UnexpectedEvent` that is about being seen
//! rather than behaving, may sit beside an explained braking of the same state.

use drkl_ir::Value;
use drkl_reasoner::{rule_base, Closure, Engine, ProvenanceLevel, Reasoner};
use drkl_scene::adapter::{scene_facts, AdapterConfig};
use drkl_scene::import::{import_commonroad, CommonRoadOptions};
use drkl_scene::Scene;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn closure_of(scene: &Scene, name: &str) -> Closure {
    let facts =
        scene_facts(scene, &AdapterConfig::default(), name).unwrap_or_else(|e| panic!("{e}"));
    let rb = rule_base();
    let (ir_facts, missing) = facts.to_ir(rb);
    assert!(missing.is_none(), "{name}: {}", missing.expect("checked"));
    let mut reasoner = Reasoner::new();
    for f in &ir_facts {
        reasoner
            .insert_fact(f)
            .unwrap_or_else(|e| panic!("{name}: {e:?}"));
    }
    reasoner.run(ProvenanceLevel::RulesPerFact)
}

/// The individuals of class `class` in `closure`.
fn members(closure: &Closure, class: &str) -> BTreeSet<String> {
    let rb = rule_base();
    let pred = rb
        .pred_by_name(class)
        .unwrap_or_else(|| panic!("`{class}` is no predicate of the rule base"));
    closure
        .facts_of(pred)
        .filter_map(|f| match &closure.fact(rb, f).args[0] {
            Value::Ind(i) => Some(i.clone()),
            _ => None,
        })
        .collect()
}

/// The states of `closure` that are explained and also unexpected: "`state`: `class`".
fn contradictions(closure: &Closure) -> Vec<String> {
    let explained = members(closure, "ExplainedBehaviour");
    let mut out = Vec::new();
    for class in [
        "UnexplainedBraking",
        "UnexplainedStop",
        "UnexplainedSwerve",
        "CollectiveAvoidance",
    ] {
        for s in members(closure, class).intersection(&explained) {
            out.push(format!("{s}: ExplainedBehaviour and {class}"));
        }
    }
    let sudden = members(closure, "SuddenAppearance");
    for s in members(closure, "UnexpectedEvent").intersection(&explained) {
        if !sudden.contains(s) && !out.iter().any(|o| o.starts_with(&format!("{s}:"))) {
            out.push(format!("{s}: ExplainedBehaviour and UnexpectedEvent"));
        }
    }
    out
}

/// Every scene to check, by name: the example scenes, the adapter's JSON fixtures, synthetic
/// busy roads, and the shared CommonRoad scenarios where they exist.
fn scenes() -> Vec<(String, Scene)> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("examples/scenes"))
        .expect("examples/scenes exists")
        .map(|e| e.expect("directory entry").path())
        .filter(|p| {
            let name = p.to_string_lossy();
            name.ends_with(".json") && !name.ends_with(".expect.json")
        })
        .collect();
    paths.sort();
    paths.push(root().join("runtime/scene/tests/fixtures/minimal.json"));
    let mut out: Vec<(String, Scene)> = paths
        .iter()
        .map(|p| {
            let scene = drkl_scene::read_scene(p).unwrap_or_else(|e| panic!("{e}"));
            (p.display().to_string(), scene)
        })
        .collect();
    for seed in 0..6 {
        out.push((
            format!("synthetic busy road {seed}"),
            drkl_scene::synthetic::busy_road(seed, 24),
        ));
    }
    let cr = root().join("../shared/data/commonroad");
    if cr.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(&cr)
            .expect("readable")
            .map(|e| e.expect("directory entry").path())
            .filter(|p| p.extension().is_some_and(|e| e == "xml"))
            .collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).expect("readable");
            let name = f.file_name().expect("file").to_string_lossy().into_owned();
            let scene = import_commonroad(&text, &name, &CommonRoadOptions::default())
                .unwrap_or_else(|e| panic!("{e}"));
            out.push((name, scene));
        }
    } else {
        eprintln!("CommonRoad scenarios skipped: ../shared/data/commonroad is absent");
    }
    out
}

#[test]
fn no_state_is_both_explained_and_unexplained() {
    let mut problems = Vec::new();
    let all = scenes();
    assert!(all.len() > 40, "only {} scenes found", all.len());
    for (name, scene) in &all {
        for p in contradictions(&closure_of(scene, name)) {
            problems.push(format!("{name}: {p}"));
        }
    }
    assert!(
        problems.is_empty(),
        "states with a visible cause that are also unexpected:\n{}",
        problems.join("\n")
    );
}

/// The review case: the fixture's car_7 brakes hard (-4 m/s² at 6 m/s) 22 m before a red light.
/// It would stop 4.5 m on, far short of the line, so the light does not explain the braking:
/// it is unexplained, and not explained.
#[test]
fn hard_braking_far_short_of_a_red_light_is_unexplained_only() {
    let path = root().join("runtime/scene/tests/fixtures/minimal.json");
    let scene = drkl_scene::read_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let closure = closure_of(&scene, "minimal.json");
    let has = |class: &str| members(&closure, class).contains("car_7_at_f0");
    assert!(has("RedLightAhead"));
    assert!(has("HardBraking"));
    assert!(has("NoControlAhead"));
    assert!(has("UnexplainedBraking"));
    assert!(!has("ExplainedBehaviour"));
}

/// The same car braking gently enough to be stopping for the red line (at 6 m/s, -2 m/s² stops
/// 9 m on; twice that reaches 17 m, 5 m before the line 22 m ahead) is explained by the light,
/// and not unexplained.
#[test]
fn braking_to_stop_at_a_red_light_is_explained_only() {
    let path = root().join("runtime/scene/tests/fixtures/minimal.json");
    let text = std::fs::read_to_string(&path).expect("readable");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v["agents"][0]["states"][1]["acceleration"] = serde_json::json!([-2.0, 0.0]);
    let dir = std::env::temp_dir().join(format!("drkl-visible-causes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let edited = dir.join("minimal_soft_braking.json");
    std::fs::write(&edited, v.to_string()).expect("writable");
    let scene = drkl_scene::read_scene(&edited).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    let closure = closure_of(&scene, "minimal_soft_braking.json");
    let has = |class: &str| members(&closure, class).contains("car_7_at_f0");
    assert!(has("Braking"));
    assert!(has("ExplainedBehaviour"));
    assert!(!has("NoControlAhead"));
    assert!(!has("UnexplainedBraking"));
    assert!(contradictions(&closure).is_empty());
}
