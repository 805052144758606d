//! Bad scene input gets one clear error per problem, naming the file, the field path and
//! the problem. Each case starts from a valid scene and breaks one thing.

use drkl_scene::{parse_scene, SceneError};
use serde_json::{json, Value};

const MINIMAL: &str = include_str!("fixtures/minimal.json");

fn minimal() -> Value {
    serde_json::from_str(MINIMAL).unwrap()
}

fn error_of(v: &Value) -> String {
    let text = serde_json::to_string_pretty(v).unwrap();
    match parse_scene(&text, "scene.json") {
        Ok(_) => panic!("the scene was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_minimal_scene_is_valid_and_round_trips() {
    let scene = parse_scene(MINIMAL, "minimal.json").unwrap();
    assert_eq!(scene.agents.len(), 1);
    assert_eq!(scene.current_index(), Some(2));
    let again = parse_scene(&drkl_scene::to_json(&scene), "again.json").unwrap();
    assert_eq!(scene, again);
}

/// A byte-order mark before the JSON is ignored (RFC 8259 §8.1 allows it; Windows editors
/// write one), and an error after it keeps its line and column.
#[test]
fn a_byte_order_mark_is_ignored() {
    let marked = format!("\u{FEFF}{MINIMAL}");
    let scene = parse_scene(&marked, "marked.json").unwrap();
    assert_eq!(scene, parse_scene(MINIMAL, "minimal.json").unwrap());
    let plain = "{\n  \"version\": 1,\n  oops\n}";
    let broken = format!("\u{FEFF}{plain}");
    let (a, b) = (
        parse_scene(&broken, "s.json").unwrap_err().to_string(),
        parse_scene(plain, "s.json").unwrap_err().to_string(),
    );
    assert_eq!(a, b);
    assert!(a.contains("line 3, column 3"), "{a}");
}

#[test]
fn malformed_json_names_line_and_column() {
    let err = parse_scene("{\n  \"version\": 1,\n  \"id\": \"x\",,\n}", "bad.json").unwrap_err();
    assert!(matches!(err, SceneError::Json { line: 3, .. }), "{err}");
    insta::assert_snapshot!(err.to_string());
}

#[test]
fn nan_literal_is_malformed_json() {
    let text = MINIMAL.replace("\"t\": 0.5", "\"t\": NaN");
    insta::assert_snapshot!(parse_scene(&text, "nan.json").unwrap_err().to_string());
}

#[test]
fn overflowing_number_is_reported_with_its_path() {
    let text = MINIMAL.replace("\"velocity\": [8.0, 0.0]", "\"velocity\": [8e999, 0.0]");
    let err = parse_scene(&text, "inf.json").unwrap_err().to_string();
    assert!(err.contains("agents[0].states[0].velocity"), "{err}");
    insta::assert_snapshot!(err);
}

#[test]
fn non_finite_values_built_in_memory_are_rejected() {
    let mut scene = parse_scene(MINIMAL, "m.json").unwrap();
    scene.agents[0].states[1].velocity[0] = f64::NAN;
    scene.ego.states[0].heading = f64::INFINITY;
    let err = drkl_scene::check(scene, "imported.json").unwrap_err();
    insta::assert_snapshot!(err.to_string());
}

/// Finite but implausible magnitudes are damage: the adapter would overflow on them (a
/// centreline point at 1e300 made a lane's length inf and a route position NaN).
#[test]
fn implausible_magnitudes_are_rejected_with_their_limit() {
    let mut scene = parse_scene(MINIMAL, "m.json").unwrap();
    scene.agents[0].states[1].velocity[0] = 1e300;
    scene.ego.states[0].position[1] = -4e9;
    scene.map.lanes[0].centerline[1][0] = 1e300;
    scene.map.lanes[0].width = 1e5;
    // At the limits, and a UTM-sized coordinate, are fine.
    scene.agents[0].states[0].position[0] = 4.2e6;
    scene.agents[0].states[0].velocity[1] = -1e3;
    // Frames closer than the adapter can differentiate over.
    scene.frames[1].t = scene.frames[0].t + 1e-9;
    let err = drkl_scene::check(scene, "damaged.json").unwrap_err();
    insta::assert_snapshot!(err.to_string());
}

#[test]
fn unknown_category_lists_the_accepted_ones() {
    let mut v = minimal();
    v["agents"][0]["category"] = json!("spaceship");
    let err = error_of(&v);
    assert!(err.contains("agents[0].category"), "{err}");
    insta::assert_snapshot!(err);
}

#[test]
fn timestamps_out_of_order() {
    let mut v = minimal();
    v["frames"][2]["t"] = json!(0.25);
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn duplicate_agent_ids() {
    let mut v = minimal();
    let copy = v["agents"][0].clone();
    v["agents"].as_array_mut().unwrap().push(copy);
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn duplicate_frame_and_lane_ids() {
    let mut v = minimal();
    v["frames"][1]["id"] = json!(0);
    v["map"]["lanes"][1]["id"] = json!("l1");
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn missing_current_frame() {
    let mut v = minimal();
    v["current_frame"] = json!(9);
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn ego_without_a_state_at_the_current_frame() {
    let mut v = minimal();
    v["ego"]["states"].as_array_mut().unwrap().pop();
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn missing_required_field() {
    let mut v = minimal();
    v["ego"].as_object_mut().unwrap().remove("size");
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn unknown_field_is_rejected() {
    let mut v = minimal();
    v["agents"][0]["colour"] = json!("red");
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn dangling_references_and_bad_geometry() {
    let mut v = minimal();
    v["map"]["lanes"][0]["successors"] = json!(["nowhere"]);
    v["map"]["lanes"][0]["width"] = json!(0.0);
    v["map"]["lanes"][1]["centerline"] = json!([[0.0, 0.0]]);
    v["map"]["traffic_lights"][0]["states"][0]["frame"] = json!(5);
    v["agents"][0]["states"][0]["frame"] = json!(3);
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn unsupported_version() {
    let mut v = minimal();
    v["version"] = json!(3);
    insta::assert_snapshot!(error_of(&v));
}

/// Version 1 scenes stay valid and are right-hand traffic; version 2 states `driving_side`.
#[test]
fn driving_side_is_a_version_2_field() {
    let v1 = parse_scene(&minimal().to_string(), "v1.json").unwrap();
    assert_eq!(v1.driving_side, None);
    assert_eq!(v1.driving_side(), drkl_scene::DrivingSide::Right);
    for (version, side, want) in [
        (2, None, drkl_scene::DrivingSide::Right),
        (2, Some("right"), drkl_scene::DrivingSide::Right),
        (2, Some("left"), drkl_scene::DrivingSide::Left),
    ] {
        let mut v = minimal();
        v["version"] = json!(version);
        if let Some(side) = side {
            v["driving_side"] = json!(side);
        }
        let s = parse_scene(&v.to_string(), "v2.json").unwrap();
        assert_eq!(s.driving_side(), want);
        // Written back as it was read.
        let back: Value = serde_json::from_str(&drkl_scene::to_json(&s)).unwrap();
        assert_eq!(back.get("driving_side").and_then(Value::as_str), side);
    }
}

#[test]
fn driving_side_in_a_version_1_scene() {
    let mut v = minimal();
    v["driving_side"] = json!("left");
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn unknown_driving_side_lists_the_accepted_ones() {
    let mut v = minimal();
    v["version"] = json!(2);
    v["driving_side"] = json!("centre");
    insta::assert_snapshot!(error_of(&v));
}

#[test]
fn reading_a_missing_file_names_it() {
    let err = drkl_scene::read_scene(std::path::Path::new("/nonexistent/scene.json")).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("/nonexistent/scene.json: cannot read"),
        "{err}"
    );
}

#[test]
fn the_checked_in_json_schema_is_current() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/scene.schema.json");
    let current = drkl_scene::json_schema();
    if std::env::var_os("DRKL_UPDATE_SCHEMA").is_some() {
        std::fs::write(path, &current).unwrap();
    }
    let on_disk = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        on_disk == current,
        "docs/scene.schema.json is stale: run `DRKL_UPDATE_SCHEMA=1 cargo test -p drkl-scene --test validation`"
    );
}
