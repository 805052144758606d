//! The visible-cause check is a partition. It never contradicts itself: no state of any bundled
//! scene is both `ExplainedBehaviour` (it has a visible cause) and an unexpected event of
//! unexplained behaviour (`UnexplainedBraking`, `UnexplainedStop`, `UnexplainedSwerve`,
//! `CollectiveAvoidance`). And it never stays silent: every measured vehicle state the ego sees
//! that meets an unexplained_* rule's trigger is one or the other. Horn rules have no negation,
//! so `rules-src/causes.drkl` builds the "no visible cause" events (`ClearPathAhead`,
//! `NoControlAhead`) as the exact complements of its visible-cause rules' conditions; this test
//! holds them to it over every example scene, the scene adapter's fixtures, a few synthetic busy
//! roads and (where `../shared/data` exists) the CommonRoad scenarios. `SuddenAppearance`, the
//! one `UnexpectedEvent` that is about being seen rather than behaving, may sit beside an
//! explained braking of the same state.

use drkl_ir::Value;
use drkl_reasoner::{rule_base, Closure, Engine, ProvenanceLevel, Reasoner};
use drkl_scene::adapter::{scene_facts, AdapterConfig};
use drkl_scene::import::{import_commonroad, CommonRoadOptions};
use drkl_scene::Scene;
use std::collections::{BTreeMap, BTreeSet};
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

/// The binary facts of predicate `pred` in `closure` whose subject is an individual:
/// (subject, object).
fn pairs(closure: &Closure, pred: &str) -> Vec<(String, Value)> {
    let rb = rule_base();
    let p = rb
        .pred_by_name(pred)
        .unwrap_or_else(|| panic!("`{pred}` is no predicate of the rule base"));
    closure
        .facts_of(p)
        .filter_map(|f| match &closure.fact(rb, f).args[..] {
            [Value::Ind(s), o] => Some((s.clone(), o.clone())),
            _ => None,
        })
        .collect()
}

/// The object property `pred` of `closure`: (subject, object) pairs of individuals.
fn links(closure: &Closure, pred: &str) -> BTreeSet<(String, String)> {
    pairs(closure, pred)
        .into_iter()
        .filter_map(|(s, o)| match o {
            Value::Ind(o) => Some((s, o)),
            Value::Num(_) => None,
        })
        .collect()
}

/// The measurements the visible-cause rules and their complements read of a vehicle state: its
/// reach and stopping distance (speed, acceleration) and the lead, VRU and controlling-stop-line
/// look-ahead. A state missing one gets neither side by design (docs/rule-base.md, Causes).
const MEASUREMENTS: [&str; 5] = [
    "speed",
    "acceleration",
    "free_distance_ahead",
    "visible_vru_distance_ahead",
    "distance_to_controlling_stop_line",
];

/// rules-src/longitudinal.drkl's `curb_distance`: `unexplained_stop` asks for a stop at least
/// this far from the kerb-side road edge.
const CURB_DISTANCE: f64 = 0.5;

/// What [`undecided`] found in one closure: per trigger, how many states it checked, and the
/// states it left undecided.
struct Partition {
    checked: BTreeMap<&'static str, usize>,
    undecided: Vec<String>,
}

/// The states of `closure` that meet an unexplained_* rule's trigger (its conditions but the
/// visible-cause complements) and have every measurement the rules read; of those, the ones that
/// are neither explained nor unexplained: "`state`: `trigger` but neither ExplainedBehaviour
/// nor `unexplained`".
fn undecided(closure: &Closure) -> Partition {
    let vehicles = members(closure, "Vehicle");
    let entity_of: BTreeMap<String, String> = links(closure, "has_state")
        .into_iter()
        .map(|(e, s)| (s, e))
        .collect();
    let frame_of: BTreeMap<String, String> = links(closure, "at_frame").into_iter().collect();
    let precedes = links(closure, "precedes");
    let mut candidates: BTreeSet<String> = members(closure, "VisibleFromEgo")
        .into_iter()
        .filter(|s| entity_of.get(s).is_some_and(|e| vehicles.contains(e)))
        .collect();
    for m in MEASUREMENTS {
        candidates = &candidates & &members(closure, m);
    }
    // unexplained_stop's other conditions: in a lane, away from the kerb, and moving at an
    // earlier frame (`precedes(p, f)`, `Moving(v @ p)`).
    let in_lane: BTreeSet<String> = links(closure, "in_lane").into_iter().map(|p| p.0).collect();
    let away_from_kerb: BTreeSet<String> = pairs(closure, "distance_to_kerb_side_road_edge")
        .into_iter()
        .filter(|(_, d)| matches!(d, Value::Num(d) if *d >= CURB_DISTANCE))
        .map(|p| p.0)
        .collect();
    let moving = members(closure, "Moving");
    let moved_before = |s: &String| {
        let (Some(e), Some(f)) = (entity_of.get(s), frame_of.get(s)) else {
            return false;
        };
        moving.iter().any(|m| {
            entity_of.get(m) == Some(e)
                && frame_of
                    .get(m)
                    .is_some_and(|p| precedes.contains(&(p.clone(), f.clone())))
        })
    };
    let stopped: BTreeSet<String> = members(closure, "Stopped")
        .into_iter()
        .filter(|s| in_lane.contains(s) && away_from_kerb.contains(s) && moved_before(s))
        .collect();
    let braking = &members(closure, "HardBraking") | &members(closure, "SuddenStop");
    let explained = members(closure, "ExplainedBehaviour");
    let mut out = Partition {
        checked: BTreeMap::new(),
        undecided: Vec::new(),
    };
    for (trigger, states, unexplained) in [
        ("HardBraking or SuddenStop", braking, "UnexplainedBraking"),
        (
            "a stop in a lane away from the kerb",
            stopped,
            "UnexplainedStop",
        ),
        (
            "Swerving",
            members(closure, "Swerving"),
            "UnexplainedSwerve",
        ),
    ] {
        let decided = &explained | &members(closure, unexplained);
        let triggered = &states & &candidates;
        *out.checked.entry(trigger).or_default() += triggered.len();
        for s in triggered.difference(&decided) {
            out.undecided.push(format!(
                "{s}: {trigger} but neither ExplainedBehaviour nor {unexplained}"
            ));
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

/// The other half of the partition: every vehicle state the ego sees that brakes hard, stops
/// suddenly, stops in a lane away from the kerb after moving, or swerves, and has the
/// measurements the rules read, is `ExplainedBehaviour` or the unexplained event of its
/// behaviour. Neither would leave the prompt silent on why the vehicle does what it does.
#[test]
fn every_triggered_state_is_explained_or_unexplained() {
    let mut problems = Vec::new();
    let mut checked: BTreeMap<&str, usize> = BTreeMap::new();
    for (name, scene) in &scenes() {
        let partition = undecided(&closure_of(scene, name));
        for (trigger, n) in partition.checked {
            *checked.entry(trigger).or_default() += n;
        }
        for p in partition.undecided {
            problems.push(format!("{name}: {p}"));
        }
    }
    eprintln!("triggered states checked: {checked:?}");
    // The check holds something to its word: the bundled scenes have states of each trigger.
    for (trigger, n) in &checked {
        assert!(*n > 0, "no state of the scenes meets the trigger {trigger}");
    }
    assert!(
        problems.is_empty(),
        "states whose behaviour the visible-cause check leaves undecided:\n{}",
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

/// The fixture with car_7 10 m further on, braking as hard 12 m before the line (it would stop
/// 4.5 m on; twice that reaches to within 5 m of the line), and the line's light showing
/// `colour` at the current frame.
fn hard_braking_near_the_line(colour: &str) -> Closure {
    let path = root().join("runtime/scene/tests/fixtures/minimal.json");
    let text = std::fs::read_to_string(&path).expect("readable");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    v["agents"][0]["states"][0]["position"] = serde_json::json!([40.0, 0.0]);
    v["agents"][0]["states"][1]["position"] = serde_json::json!([44.0, 0.0]);
    v["map"]["traffic_lights"][0]["states"][0]["state"] = serde_json::json!(colour);
    let name = format!("minimal_hard_braking_at_{colour}.json");
    let scene = drkl_scene::parse_scene(&v.to_string(), &name).unwrap_or_else(|e| panic!("{e}"));
    closure_of(&scene, &name)
}

/// The canonical unexplained braking: braking hard with a clear path just before a line whose
/// light shows green. The green line controls nothing (the adapter gives car_7 no controlling
/// line), so the braking is unexplained, as the paper's chain needs; not explained.
#[test]
fn hard_braking_just_before_a_green_light_is_unexplained_only() {
    let closure = hard_braking_near_the_line("green");
    let has = |class: &str| members(&closure, class).contains("car_7_at_f0");
    assert!(has("GreenLightAhead"));
    assert!(has("HardBraking"));
    assert!(has("ClearPathAhead"));
    assert!(has("NoControlAhead"));
    assert!(has("UnexplainedBraking"));
    assert!(!has("ExplainedBehaviour"));
    assert!(contradictions(&closure).is_empty());
}

/// The near miss: the same braking before the same line showing red is explained by the line
/// and its light, and not unexplained.
#[test]
fn hard_braking_just_before_a_red_light_is_explained_only() {
    let closure = hard_braking_near_the_line("red");
    let has = |class: &str| members(&closure, class).contains("car_7_at_f0");
    assert!(has("RedLightAhead"));
    assert!(has("HardBraking"));
    assert!(has("ExplainedBehaviour"));
    assert!(!has("NoControlAhead"));
    assert!(!has("UnexplainedBraking"));
    let causes = links(&closure, "has_visible_cause");
    assert!(causes.contains(&("car_7_at_f0".into(), "sl_s1".into())));
    assert!(causes.contains(&("car_7_at_f0".into(), "tl_tl1_at_f0".into())));
    assert!(contradictions(&closure).is_empty());
}
