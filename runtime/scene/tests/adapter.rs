//! The scene adapter g on small hand-built scenes whose facts can be checked by hand
//! (docs/scene-facts.md), plus a snapshot of everything it asserts for one scene.

use drkl_scene::adapter::facts::{Arg, SceneFacts};
use drkl_scene::adapter::{scene_facts, AdapterConfig};
use drkl_scene::{parse_scene, Scene};
use serde_json::json;

const MINIMAL: &str = include_str!("fixtures/minimal.json");

fn facts_of(scene: &Scene) -> SceneFacts {
    scene_facts(scene, &AdapterConfig::default(), "test.json").unwrap()
}

fn minimal() -> Scene {
    parse_scene(MINIMAL, "minimal.json").unwrap()
}

fn close(f: &SceneFacts, pred: &str, subject: &str, want: f64) {
    let got = f
        .value(pred, subject)
        .unwrap_or_else(|| panic!("no {pred}({subject})"));
    assert!(
        (got - want).abs() < 1e-6,
        "{pred}({subject}) = {got}, expected {want}"
    );
}

/// The look-ahead points of class `class` of `state` (docs/scene-facts.md §3), each as
/// (`point_distance`, the value of `value`), nearest first.
fn points(f: &SceneFacts, class: &str, value: &str, state: &str) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = f
        .with_pred("look_ahead_point_of")
        .filter_map(|x| match &x.args[..] {
            [Arg::Ind(p), Arg::Ind(s)] if s == state && f.has(class, &[p]) => Some((
                f.value("point_distance", p)
                    .expect("a point has its distance"),
                f.value(value, p).expect("a point has its value"),
            )),
            _ => None,
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

trait HasObjectOf {
    /// Whether some fact of `pred` has `object` as its second argument.
    fn has_object_of(&self, pred: &str, object: &str) -> bool;
}

impl HasObjectOf for SceneFacts {
    fn has_object_of(&self, pred: &str, object: &str) -> bool {
        self.with_pred(pred)
            .any(|x| matches!(&x.args[..], [_, Arg::Ind(o)] if o == object))
    }
}

#[test]
fn entities_frames_and_states() {
    let f = facts_of(&minimal());
    assert!(f.has("EgoVehicle", &["ego"]));
    assert!(f.has("Car", &["car_7"]));
    assert!(f.has("CurrentFrame", &["f0"]));
    // Frames at t = 1.0, 0.5, 0.0 → f0, f_1, f_2; the two older history slots are missing.
    assert!(f.has("next_frame", &["f_1", "f0"]) && f.has("next_frame", &["f_2", "f_1"]));
    close(&f, "time_offset", "f_2", -1.0);
    assert!(f.value("time_offset", "f_3").is_none());
    assert!(f.has("has_state", &["car_7", "car_7_at_f0"]));
    assert!(f.has("at_frame", &["car_7_at_f_1", "f_1"]));
    // car 7 is not observed at t = 0.
    assert!(!f.facts.iter().any(|x| x
        .args
        .iter()
        .any(|a| matches!(a, Arg::Ind(s) if s == "car_7_at_f_2"))));
    assert_eq!(
        f.names.display.get("car_7").map(String::as_str),
        Some("car 7")
    );
}

#[test]
fn kinematics_with_measured_and_finite_difference_acceleration() {
    let f = facts_of(&minimal());
    close(&f, "speed", "car_7_at_f0", 6.0);
    close(&f, "acceleration", "car_7_at_f0", -4.0); // measured
    close(&f, "acceleration", "car_7_at_f_1", -4.0); // forward difference (6 - 8) / 0.5
    close(&f, "acceleration", "ego_at_f0", 0.0);
    close(&f, "longitudinal_velocity", "ego_at_f0", 10.0);
    close(&f, "position_x", "car_7_at_f0", 34.0);
    close(&f, "route_s", "ego_at_f0", 60.0); // the route line starts at x = -50
    close(&f, "route_d", "ego_at_f0", 0.0);
}

#[test]
fn lanes_relations_and_look_ahead() {
    let f = facts_of(&minimal());
    assert!(f.has("Lane", &["lane_l1"]));
    assert!(f.has("left_neighbour_lane", &["lane_l1", "lane_l2"]));
    close(&f, "speed_limit", "lane_l1", 13.9);
    close(&f, "lane_width", "lane_l2", 3.5);
    assert!(f.has("in_lane", &["ego_at_f0", "lane_l1"]));
    assert!(f.has("in_lane", &["car_7_at_f0", "lane_l1"]));
    assert!(f.has("ahead_of", &["car_7_at_f0", "ego_at_f0"]));
    assert!(!f.has("ahead_of", &["ego_at_f0", "car_7_at_f0"]));
    assert!(f.has("directly_ahead_of", &["car_7_at_f0", "ego_at_f0"]));
    close(
        &f,
        "gap_to_lead",
        "ego_at_f0",
        34.0 - 10.0 - (4.5 + 4.0) / 2.0,
    );
    close(&f, "free_distance_ahead", "ego_at_f0", 19.75);
    // Nothing ahead of car 7: the cap.
    close(&f, "free_distance_ahead", "car_7_at_f0", 150.0);
    assert!(f.value("gap_to_lead", "car_7_at_f0").is_none());
    // Stop line at x = 58, crosswalk from x = 60; the ego's front is at x = 12.25.
    close(&f, "distance_to_stop_line", "ego_at_f0", 58.0 - 12.25);
    assert!(f.has("next_stop_line", &["ego_at_f0", "sl_s1"]));
    close(&f, "distance_to_crosswalk", "ego_at_f0", 60.0 - 12.25);
    assert!(f.has("crosses_lane", &["cw_c1", "lane_l1"]));
    assert!(f.has("SignalStopLine", &["sl_s1"]));
    assert!(f.has("controlled_by_signal", &["sl_s1", "tl_tl1"]));
    assert!(f.has("light_colour", &["tl_tl1_at_f0", "red"]));
    assert!(!f
        .facts
        .iter()
        .any(|x| x.pred == "light_colour"
            && matches!(&x.args[0], Arg::Ind(s) if s == "tl_tl1_at_f_1")));
    close(
        &f,
        "distance_to_left_lane_boundary",
        "ego_at_f0",
        1.75 - 0.9,
    );
    close(
        &f,
        "distance_to_left_road_edge",
        "ego_at_f0",
        1.75 - 0.9 + 3.5,
    );
    close(&f, "distance_to_right_road_edge", "ego_at_f0", 1.75 - 0.9);
    // A straight route: no curvature point. One lane width point, the own lane's, at 0 m.
    assert!(points(&f, "CurvaturePoint", "point_curvature", "ego_at_f0").is_empty());
    assert_eq!(
        points(&f, "LaneWidthPoint", "point_lane_width", "ego_at_f0"),
        vec![(0.0, 3.5)]
    );
    // Both lanes end at x = 150 without successor: a dead end, 150 − 12.25 m ahead.
    close(&f, "distance_to_dead_end", "ego_at_f0", 150.0 - 12.25);
    close(&f, "distance_to_lane_end", "ego_at_f0", 150.0 - 12.25);
    assert!(f.has("route_command", &["ego_at_f0", "follow_lane"]));
    assert!(f.has("VisibleFromEgo", &["car_7_at_f0"]));
}

/// A bus ahead in the left lane hides a pedestrian behind it; a car ahead in the ego lane is
/// visible. The bus casts a shadow that covers the pedestrian.
fn occluded_scene() -> Scene {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["agents"] = json!([
        { "id": 3, "category": "bus", "size": { "length": 12.0, "width": 2.5, "height": 3.2 },
          "states": [ { "frame": 2, "position": [25.0, 3.5], "heading": 0.0, "velocity": [0.0, 0.0] } ] },
        { "id": 4, "category": "pedestrian", "size": { "length": 0.6, "width": 0.6 },
          "states": [ { "frame": 2, "position": [40.0, 5.5], "heading": -1.55, "velocity": [0.0, -1.4] } ] },
        { "id": 5, "category": "car", "size": { "length": 4.0, "width": 1.8 },
          "states": [ { "frame": 2, "position": [60.0, 0.0], "heading": 0.0, "velocity": [10.0, 0.0] } ] }
    ]);
    serde_json::from_value(v).unwrap()
}

#[test]
fn visibility_and_occluded_regions() {
    let f = facts_of(&occluded_scene());
    assert!(f.has("OccludedFromEgo", &["ped_4_at_f0"]));
    assert!(f.has("VisibleFromEgo", &["bus_3_at_f0"]));
    assert!(f.has("VisibleFromEgo", &["car_5_at_f0"]));
    assert!(f.has("OccludedRegion", &["occ_1"]));
    assert!(f.has("occluded_by", &["occ_1", "bus_3"]));
    assert!(f.has("in_region", &["ped_4_at_f0", "occ_1"]));
    assert!(f.has("covers", &["occ_1", "lane_l2"]));
    let s_min = f.value("region_s_min", "occ_1").unwrap();
    // The shadow starts at the bus's near corners (x = 19, i.e. route_s = 69).
    assert!((s_min - 69.0).abs() < 0.5, "{s_min}");
    // The crosswalk spans x = 60..64; the pedestrian's footprint (heading -1.55 rad, not
    // quite south) ends just beyond x = 40.3.
    let d = f
        .value("distance_to_nearest_crosswalk", "ped_4_at_f0")
        .unwrap();
    assert!((d - (60.0 - 40.3)).abs() < 0.02, "{d}");
    assert!(f
        .value("distance_to_nearest_crosswalk", "car_5_at_f0")
        .is_none());
    // The pedestrian's predicted path (heading south, 6 s at 1.4 m/s) crosses the ego's.
    assert!(f.has("PathConflict", &["conflict_1"]));
    assert!(f.has("conflict_subject", &["conflict_1", "ped_4_at_f0"]));
    assert!(f.has("conflict_object", &["conflict_1", "ego_at_f0"]));
    let d = f
        .value("object_distance_to_conflict", "conflict_1")
        .unwrap();
    assert!((d - (40.0 - 12.25)).abs() < 0.5, "{d}");
    // The occluded pedestrian does not shorten the free distance; the visible car does.
    close(
        &f,
        "free_distance_ahead",
        "ego_at_f0",
        60.0 - 10.0 - (4.5 + 4.0) / 2.0,
    );
}

/// A queue of three stopped cars in the ego lane, the two behind its tail hidden from the ego:
/// `free_distance_ahead` counts only what the ego sees, `clear_distance_ahead` every entity
/// ahead along the lane (docs/scene-facts.md §3).
#[test]
fn clear_distance_ahead_counts_what_the_ego_cannot_see() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let stopped_car = |id: u64, x: f64| {
        json!({ "id": id, "category": "car", "size": { "length": 4.0, "width": 1.8 },
                "states": [ { "frame": 2, "position": [x, 0.0], "heading": 0.0, "velocity": [0.0, 0.0] } ] })
    };
    v["agents"] = json!([
        stopped_car(1, 30.0),
        stopped_car(2, 37.0),
        stopped_car(3, 44.0)
    ]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    assert!(f.has("VisibleFromEgo", &["car_1_at_f0"]));
    assert!(f.has("OccludedFromEgo", &["car_2_at_f0"]));
    assert!(f.has("OccludedFromEgo", &["car_3_at_f0"]));
    // The ego: its lead is visible, both measures agree with the lead gap.
    close(
        &f,
        "gap_to_lead",
        "ego_at_f0",
        30.0 - 10.0 - (4.5 + 4.0) / 2.0,
    );
    close(&f, "clear_distance_ahead", "ego_at_f0", 15.75);
    close(&f, "free_distance_ahead", "ego_at_f0", 15.75);
    // Cars 1 and 2: the car 3 m ahead is hidden from the ego, so nothing visible ahead...
    close(&f, "free_distance_ahead", "car_2_at_f0", 150.0);
    // ...but the lane is not clear: the queue goes on.
    close(&f, "clear_distance_ahead", "car_1_at_f0", 3.0);
    close(&f, "clear_distance_ahead", "car_2_at_f0", 3.0);
    // The head of the queue: nothing ahead within the horizon, the cap.
    close(&f, "clear_distance_ahead", "car_3_at_f0", 150.0);
    assert!(f.value("gap_to_lead", "car_3_at_f0").is_none());
}

/// `visible_vru_distance_ahead` (docs/scene-facts.md §3): the route_s difference to the nearest
/// pedestrian or cyclist the ego sees ahead within the 2 m near-path band (|Δd| − W/2 < 2 m),
/// crossing or not, the cap when there is none: the measure behind the unexplained_* rules'
/// ruling out of visible_cause_vru_near_path.
#[test]
fn visible_vru_distance_ahead_measures_the_nearest_visible_vru_beside_the_path() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let ped = |id: u64, x: f64, y: f64| {
        json!({ "id": id, "category": "pedestrian", "size": { "length": 0.6, "width": 0.6 },
                "states": [ { "frame": 2, "position": [x, y], "heading": 1.57, "velocity": [0.0, 1.4] } ] })
    };
    // The ego (width 1.8 m) at x = 10: ped 1 beside its lane 2.5 m off its centre line
    // (2.5 − 0.9 = 1.6 m < 2 m) 22 m ahead; ped 2 nearer but 3.5 m off (2.6 m, outside the
    // band); ped 3 behind it.
    v["agents"] = json!([ped(1, 32.0, 2.5), ped(2, 20.0, 3.5), ped(3, 0.0, 1.0)]);
    let f = facts_of(&serde_json::from_value(v.clone()).unwrap());
    for p in ["ped_1_at_f0", "ped_2_at_f0", "ped_3_at_f0"] {
        assert!(f.has("VisibleFromEgo", &[p]), "{p} visible");
    }
    close(&f, "visible_vru_distance_ahead", "ego_at_f0", 22.0);
    // Pedestrians get no look-ahead measurements.
    assert!(f
        .value("visible_vru_distance_ahead", "ped_1_at_f0")
        .is_none());
    // Only ped 2 and ped 3: nothing in the band ahead, the cap.
    v["agents"] = json!([ped(2, 20.0, 3.5), ped(3, 0.0, 1.0)]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    close(&f, "visible_vru_distance_ahead", "ego_at_f0", 150.0);
}

/// A pedestrian the ego cannot see does not count: one on the lane just beyond a stopped car
/// ahead of the ego, hidden behind it, is in the band of both vehicles, and both get the cap;
/// another one beside the lane further on, in sight, is measured for both.
#[test]
fn visible_vru_distance_ahead_ignores_hidden_vrus() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let car = json!({ "id": 1, "category": "car", "size": { "length": 4.0, "width": 1.8 },
        "states": [ { "frame": 2, "position": [30.0, 0.0], "heading": 0.0, "velocity": [0.0, 0.0] } ] });
    let ped = |id: u64, x: f64, y: f64| {
        json!({ "id": id, "category": "pedestrian", "size": { "length": 0.6, "width": 0.6 },
                "states": [ { "frame": 2, "position": [x, y], "heading": 1.57, "velocity": [0.0, 1.4] } ] })
    };
    v["agents"] = json!([car.clone(), ped(2, 33.0, 0.2)]);
    let f = facts_of(&serde_json::from_value(v.clone()).unwrap());
    assert!(f.has("VisibleFromEgo", &["car_1_at_f0"]));
    assert!(f.has("OccludedFromEgo", &["ped_2_at_f0"]));
    close(&f, "visible_vru_distance_ahead", "ego_at_f0", 150.0);
    close(&f, "visible_vru_distance_ahead", "car_1_at_f0", 150.0);
    v["agents"] = json!([car, ped(2, 33.0, 0.2), ped(3, 50.0, 2.6)]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    assert!(f.has("VisibleFromEgo", &["ped_3_at_f0"]));
    close(&f, "visible_vru_distance_ahead", "ego_at_f0", 40.0);
    close(&f, "visible_vru_distance_ahead", "car_1_at_f0", 20.0);
}

#[test]
fn the_adapter_never_asserts_events_or_risks() {
    let f = facts_of(&occluded_scene());
    for banned in [
        "HardBraking",
        "Crossing",
        "UnexplainedBraking",
        "poses_risk_to",
        "same_lane_as",
        "lead_of",
    ] {
        assert!(f.with_pred(banned).next().is_none(), "asserted {banned}");
    }
    // One value per subject for every data property (the functional guarantee).
    let mut seen = std::collections::HashSet::new();
    for x in &f.facts {
        if let [Arg::Ind(s), Arg::Num(n)] = &x.args[..] {
            assert!(n.is_finite());
            assert!(
                seen.insert((x.pred, s.clone())),
                "two values for {}({s})",
                x.pred
            );
        }
    }
}

/// Every category has its class: an animal is `Animal` (a traffic participant in the
/// ontology), named `animal_<id>`; the route command `stop` has its individual.
#[test]
fn animals_and_the_stop_command_are_mapped() {
    let mut s = minimal();
    s.agents[0].category = drkl_scene::Category::Animal;
    s.route.as_mut().unwrap().command = drkl_scene::RouteCommand::Stop;
    let f = facts_of(&s);
    assert!(f.has("Animal", &["animal_7"]));
    assert!(f.has("has_state", &["animal_7", "animal_7_at_f0"]));
    assert!(f.has("route_command", &["ego_at_f0", "stop"]));
}

#[test]
fn history_length_is_configurable() {
    let cfg = AdapterConfig {
        history: 1,
        ..Default::default()
    };
    let f = scene_facts(&minimal(), &cfg, "t.json").unwrap();
    assert!(f.has("Frame", &["f_1"]));
    assert!(!f.has("Frame", &["f_2"]));
}

#[test]
fn all_facts_of_the_occluded_scene() {
    let f = facts_of(&occluded_scene());
    let text: String = f
        .facts
        .iter()
        .map(|x| {
            let args: Vec<String> = x
                .args
                .iter()
                .map(|a| match a {
                    Arg::Ind(s) => s.clone(),
                    Arg::Num(n) => format!("{n:.3}"),
                })
                .collect();
            format!("{}({})\n", x.pred, args.join(", "))
        })
        .collect();
    insta::assert_snapshot!(text);
}

/// Pairwise `ahead_of` / `left_of`: always with the ego; between others only inside the
/// interaction neighbourhood (docs/scene-facts.md §4). The ego drives at 10 m/s, so the
/// longitudinal bound is max(50 m, 4 s × the pair's faster speed).
fn neighbourhood_scene(far_left_lane: bool) -> Scene {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let car = |id: u64, x: f64, y: f64, speed: f64| {
        json!({ "id": id, "category": "car", "size": { "length": 4.0, "width": 1.8 },
                "states": [ { "frame": 2, "position": [x, y], "heading": 0.0, "velocity": [speed, 0.0] } ] })
    };
    v["agents"] = json!([
        car(1, 20.0, 0.0, 5.0),
        car(2, 100.0, 0.0, 5.0),
        car(3, 80.0, 3.5, 15.0),
        { "id": 4, "category": "pedestrian", "size": { "length": 0.6, "width": 0.6 },
          "states": [ { "frame": 2, "position": [30.0, 14.0], "heading": 0.0, "velocity": [0.0, 0.0] } ] },
        car(5, 30.0, 20.0, 5.0),
    ]);
    if far_left_lane {
        // A lane the map calls l2's left neighbour, 16.5 m away in the route frame.
        v["map"]["lanes"][1]["left"] = json!({ "lane": "l3", "same_direction": true });
        v["map"]["lanes"].as_array_mut().unwrap().push(
            json!({ "id": "l3", "centerline": [[-50.0, 20.0], [150.0, 20.0]], "width": 3.5,
                          "right": { "lane": "l2", "same_direction": true } }),
        );
    }
    serde_json::from_value(v).unwrap()
}

#[test]
fn pairwise_relations_stay_inside_the_interaction_neighbourhood() {
    let f = facts_of(&neighbourhood_scene(false));
    // With the ego: always, however far.
    assert!(f.has("ahead_of", &["car_2_at_f0", "ego_at_f0"]));
    assert!(f.has("left_of", &["ped_4_at_f0", "ego_at_f0"]));
    assert!(f.has("left_of", &["car_5_at_f0", "ego_at_f0"]));
    // Cars 1 and 2, both at 5 m/s: a 76 m gap is beyond max(50 m, 4 s × 10 m/s).
    assert!(!f.has("ahead_of", &["car_2_at_f0", "car_1_at_f0"]));
    // Car 3 at 15 m/s: 56 m from car 1 is inside 4 s × 15 m/s; 16 m from car 2 inside 50 m.
    assert!(f.has("ahead_of", &["car_3_at_f0", "car_1_at_f0"]));
    assert!(f.has("left_of", &["car_3_at_f0", "car_1_at_f0"]));
    assert!(f.has("ahead_of", &["car_2_at_f0", "car_3_at_f0"]));
    // The pedestrian 12.8 m to the side of car 1 (lateral bound 7.5 m), off every lane.
    assert!(!f.has("left_of", &["ped_4_at_f0", "car_1_at_f0"]));
    assert!(!f.has("ahead_of", &["ped_4_at_f0", "car_1_at_f0"]));
    // Car 5, 14.7 m to the side of car 3 (lateral bound 7.5 m), in no lane of this map.
    assert!(!f.has("left_of", &["car_5_at_f0", "car_3_at_f0"]));
    // The lead is measured whatever the neighbourhood.
    assert!(f.has("directly_ahead_of", &["car_2_at_f0", "car_1_at_f0"]));

    // When the map makes car 5's lane the neighbour of car 3's, the pair is related.
    let f = facts_of(&neighbourhood_scene(true));
    assert!(f.has("in_lane", &["car_5_at_f0", "lane_l3"]));
    assert!(f.has("left_of", &["car_5_at_f0", "car_3_at_f0"]));
    assert!(!f.has("left_of", &["ped_4_at_f0", "car_1_at_f0"]));
}

/// The ego's lane l1 ends at x = 100 beside l2, which goes on to x = 150: a lane drop
/// (docs/scene-facts.md §2), which the map does not state.
#[test]
fn a_lane_drop_is_measured_from_the_map() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["map"]["lanes"][0]["centerline"] = json!([[-50.0, 0.0], [100.0, 0.0]]);
    let scene: Scene = serde_json::from_value(v).unwrap();
    let f = facts_of(&scene);
    assert!(f.has("merges_into", &["lane_l1", "lane_l2"]));
    assert!(!f.has("merges_into", &["lane_l2", "lane_l1"]));
    // The ego's front is at x = 12.25.
    close(&f, "distance_to_lane_end", "ego_at_f0", 100.0 - 12.25);
    // The dropped lane ends without successor: a dead end too.
    close(&f, "distance_to_dead_end", "ego_at_f0", 100.0 - 12.25);
    // Lanes that end together (the minimal map's two lanes at x = 150) do not merge.
    assert!(f.with_pred("merges_into").count() == 1);
    assert!(!facts_of(&minimal()).has("merges_into", &["lane_l1", "lane_l2"]));
}

/// The minimal scene with no agents and the ego alone at (x, -40) driving north at 8 m/s, for
/// the junction maps below.
fn junction_approach(x: f64) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["ego"]["states"] = json!([
        { "frame": 2, "position": [x, -40.0], "heading": std::f64::consts::FRAC_PI_2, "velocity": [0.0, 8.0] }
    ]);
    v["agents"] = json!([]);
    v
}

/// A 3.5 m lane of a junction map, in the scene format's JSON; `x` is the intersection it
/// belongs to, if any.
fn lane(
    id: &str,
    pts: serde_json::Value,
    pred: &[&str],
    succ: &[&str],
    x: Option<&str>,
) -> serde_json::Value {
    let mut l = json!({ "id": id, "centerline": pts, "width": 3.5,
                        "predecessors": pred, "successors": succ });
    if let Some(x) = x {
        l["intersection"] = json!(x);
    }
    l
}

/// A T junction: the ego comes up the side road `s`, which has a yield sign, towards the
/// main road (`w` from the west, `e` from the east); the map states no priority.
fn tee_scene(side_sign: &str) -> Scene {
    let mut v = junction_approach(0.0);
    v["map"] = json!({
        "lanes": [
            lane("w", json!([[-100.0, -1.75], [-5.0, -1.75]]), &[], &["we"], None),
            lane("e", json!([[100.0, 1.75], [5.0, 1.75]]), &[], &["ew"], None),
            lane("s", json!([[1.75, -100.0], [1.75, -5.0]]), &[], &["sl"], None),
            lane("we", json!([[-5.0, -1.75], [5.0, -1.75]]), &["w"], &["out_e"], Some("x")),
            lane("ew", json!([[5.0, 1.75], [-5.0, 1.75]]), &["e"], &["out_w"], Some("x")),
            lane("sl", json!([[1.75, -5.0], [-5.0, 1.75]]), &["s"], &["out_w"], Some("x")),
            lane("out_e", json!([[5.0, -1.75], [100.0, -1.75]]), &["we"], &[], None),
            lane("out_w", json!([[-5.0, 1.75], [-100.0, 1.75]]), &["ew", "sl"], &[], None),
        ],
        "intersections": [ { "id": "x", "lanes": ["we", "ew", "sl"] } ],
        "traffic_signs": [ { "id": "t1", "kind": side_sign, "lanes": ["s"] } ]
    });
    v["route"] = json!({ "command": "turn_left", "lanes": ["s", "sl", "out_w"] });
    serde_json::from_value(v).unwrap()
}

#[test]
fn priority_is_measured_from_yield_and_stop_signs() {
    for sign in ["yield", "stop"] {
        let f = facts_of(&tee_scene(sign));
        assert!(f.has("yields_to", &["lane_s", "lane_w"]), "{sign}");
        assert!(f.has("yields_to", &["lane_s", "lane_e"]), "{sign}");
        assert_eq!(f.with_pred("yields_to").count(), 2, "{sign}");
        // The connectors converging on out_w are conflicts, not a merge.
        assert_eq!(f.with_pred("merges_into").count(), 0);
    }
    let f = facts_of(&tee_scene("speed_limit"));
    assert_eq!(f.with_pred("yields_to").count(), 0);
}

/// A four-way junction of two-lane roads: the ego comes up from the south (`s`) towards `w`
/// (from the west), `e` (from the east) and `n` (from the north), each going straight on;
/// `signs` and `lights` are the map's, on the approaches.
fn crossroads_scene(signs: serde_json::Value, lights: serde_json::Value) -> Scene {
    let mut v = junction_approach(1.75);
    v["map"] = json!({
        "lanes": [
            lane("s", json!([[1.75, -100.0], [1.75, -5.0]]), &[], &["sn"], None),
            lane("n", json!([[-1.75, 100.0], [-1.75, 5.0]]), &[], &["ns"], None),
            lane("w", json!([[-100.0, -1.75], [-5.0, -1.75]]), &[], &["we"], None),
            lane("e", json!([[100.0, 1.75], [5.0, 1.75]]), &[], &["ew"], None),
            lane("sn", json!([[1.75, -5.0], [1.75, 5.0]]), &["s"], &["out_n"], Some("x")),
            lane("ns", json!([[-1.75, 5.0], [-1.75, -5.0]]), &["n"], &["out_s"], Some("x")),
            lane("we", json!([[-5.0, -1.75], [5.0, -1.75]]), &["w"], &["out_e"], Some("x")),
            lane("ew", json!([[5.0, 1.75], [-5.0, 1.75]]), &["e"], &["out_w"], Some("x")),
            lane("out_n", json!([[1.75, 5.0], [1.75, 100.0]]), &["sn"], &[], None),
            lane("out_s", json!([[-1.75, -5.0], [-1.75, -100.0]]), &["ns"], &[], None),
            lane("out_e", json!([[5.0, -1.75], [100.0, -1.75]]), &["we"], &[], None),
            lane("out_w", json!([[-5.0, 1.75], [-100.0, 1.75]]), &["ew"], &[], None),
        ],
        "intersections": [ { "id": "x", "lanes": ["sn", "ns", "we", "ew"] } ],
        "traffic_signs": signs,
        "traffic_lights": lights
    });
    v["route"] = json!({ "command": "go_straight", "lanes": ["s", "sn", "out_n"] });
    serde_json::from_value(v).unwrap()
}

#[test]
fn approach_sides_are_measured_at_an_unsigned_junction() {
    let f = facts_of(&crossroads_scene(json!([]), json!([])));
    // Seen from each approach, the one from its right drives leftwards across it.
    for (right, of) in [("e", "s"), ("s", "w"), ("w", "n"), ("n", "e")] {
        let (r, o) = (format!("lane_{right}"), format!("lane_{of}"));
        assert!(f.has("approaches_from_right_of", &[&r, &o]), "{right} {of}");
        assert!(f.has("approaches_from_left_of", &[&o, &r]), "{of} {right}");
    }
    assert_eq!(f.with_pred("approaches_from_right_of").count(), 4);
    assert_eq!(f.with_pred("approaches_from_left_of").count(), 4);
    // Opposite approaches (s and n, w and e) enter from no side; nothing gives way by the map.
    assert!(!f.has("approaches_from_right_of", &["lane_n", "lane_s"]));
    assert!(!f.has("approaches_from_left_of", &["lane_n", "lane_s"]));
    assert_eq!(f.with_pred("yields_to").count(), 0);
}

#[test]
fn approach_sides_are_not_asserted_at_a_signed_or_lit_junction() {
    let yield_sign = json!([ { "id": "t1", "kind": "yield", "lanes": ["s"] } ]);
    let f = facts_of(&crossroads_scene(yield_sign, json!([])));
    assert_eq!(f.with_pred("approaches_from_right_of").count(), 0);
    assert_eq!(f.with_pred("approaches_from_left_of").count(), 0);
    // The sign gives the priority instead.
    assert!(f.has("yields_to", &["lane_s", "lane_w"]));
    let priority = json!([ { "id": "t1", "kind": "priority_road", "lanes": ["w", "e"] } ]);
    let f = facts_of(&crossroads_scene(priority, json!([])));
    assert_eq!(f.with_pred("approaches_from_right_of").count(), 0);
    let light = json!([ { "id": "tl1", "position": [3.5, -5.0], "lanes": ["s"] } ]);
    let f = facts_of(&crossroads_scene(json!([]), light));
    assert_eq!(f.with_pred("approaches_from_right_of").count(), 0);
    assert_eq!(f.with_pred("yields_to").count(), 0);
}

/// A bus stopped at the curb (in a bus bay) beside lane l1, outside every lane polygon, 14 m
/// before the crosswalk and 12 m before l1's stop line (both measured along l1).
fn curb_bus(y: f64, heading: f64) -> Scene {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["agents"] = json!([
        { "id": 3, "category": "bus", "size": { "length": 12.0, "width": 2.5, "height": 3.2 },
          "states": [ { "frame": 2, "position": [40.0, y], "heading": heading, "velocity": [0.0, 0.0] } ] }
    ]);
    serde_json::from_value(v).unwrap()
}

#[test]
fn a_vehicle_beside_a_lane_gets_its_map_distances_along_it() {
    // The centre 1.75 m outside l1's edge (OFF_LANE_TOLERANCE is 3 m).
    let f = facts_of(&curb_bus(-3.5, 0.0));
    assert!(!f
        .facts
        .iter()
        .any(|x| x.pred == "in_lane" && matches!(&x.args[0], Arg::Ind(s) if s == "bus_3_at_f0")));
    close(&f, "distance_to_crosswalk", "bus_3_at_f0", 60.0 - 46.0);
    assert!(f.has("next_crosswalk", &["bus_3_at_f0", "cw_c1"]));
    close(&f, "distance_to_stop_line", "bus_3_at_f0", 58.0 - 46.0);
    assert!(f.has("next_stop_line", &["bus_3_at_f0", "sl_s1"]));
    close(&f, "distance_to_intersection", "bus_3_at_f0", 150.0);
    // Not the traffic or the shape of a lane it is not in.
    for p in [
        "free_distance_ahead",
        "clear_distance_ahead",
        "visible_vru_distance_ahead",
        "gap_to_lead",
        "distance_to_lane_end",
        "distance_to_dead_end",
    ] {
        assert!(f.value(p, "bus_3_at_f0").is_none(), "{p}");
    }
    assert!(!f.has_object_of("look_ahead_point_of", "bus_3_at_f0"));
    // Just inside and just beyond the tolerance: 2.9 m and 3.1 m outside the edge.
    let f = facts_of(&curb_bus(-1.75 - 2.9, 0.0));
    close(&f, "distance_to_crosswalk", "bus_3_at_f0", 14.0);
    let f = facts_of(&curb_bus(-1.75 - 3.1, 0.0));
    assert!(f.value("distance_to_crosswalk", "bus_3_at_f0").is_none());
    // Facing the other way, no lane of its direction is beside it.
    let f = facts_of(&curb_bus(-3.5, std::f64::consts::PI));
    assert!(f.value("distance_to_stop_line", "bus_3_at_f0").is_none());
    // A bus in the lane keeps every look-ahead fact.
    let f = facts_of(&curb_bus(0.0, 0.0));
    close(&f, "distance_to_crosswalk", "bus_3_at_f0", 14.0);
    assert!(f.value("free_distance_ahead", "bus_3_at_f0").is_some());
    close(&f, "visible_vru_distance_ahead", "bus_3_at_f0", 150.0);
    assert_eq!(
        points(&f, "LaneWidthPoint", "point_lane_width", "bus_3_at_f0"),
        vec![(0.0, 3.5)]
    );
}

/// `v` (a scene as JSON) mirrored across the world x axis: every y, heading and lateral
/// component negated, left and right swapped (lane neighbours and boundaries, turns, route
/// commands). The mirror of a right-hand scene is the same traffic in left-hand traffic.
fn mirrored(v: &serde_json::Value) -> serde_json::Value {
    use serde_json::Value;
    fn point(p: &mut Value) {
        if let Some(y) = p.get(1).and_then(Value::as_f64) {
            p[1] = json!(-y);
        }
    }
    fn walk(v: &mut Value) {
        match v {
            Value::Object(m) => {
                for key in ["position", "velocity", "acceleration"] {
                    if let Some(p) = m.get_mut(key) {
                        point(p);
                    }
                }
                if let Some(h) = m.get("heading").and_then(Value::as_f64) {
                    m.insert("heading".into(), json!(-h));
                }
                for key in [
                    "centerline",
                    "left_boundary",
                    "right_boundary",
                    "polygon",
                    "points",
                ] {
                    if let Some(Value::Array(ps)) = m.get_mut(key) {
                        ps.iter_mut().for_each(point);
                    }
                }
                for (a, b) in [("left", "right"), ("left_boundary", "right_boundary")] {
                    let (x, y) = (m.remove(a), m.remove(b));
                    if let Some(x) = x {
                        m.insert(b.into(), x);
                    }
                    if let Some(y) = y {
                        m.insert(a.into(), y);
                    }
                }
                for key in ["turn", "command"] {
                    if let Some(Value::String(s)) = m.get_mut(key) {
                        let swapped = if s.contains("left") {
                            s.replace("left", "right")
                        } else {
                            s.replace("right", "left")
                        };
                        *s = swapped;
                    }
                }
                for (k, x) in m.iter_mut() {
                    if !["position", "velocity", "acceleration"].contains(&k.as_str()) {
                        walk(x);
                    }
                }
            }
            Value::Array(xs) => xs.iter_mut().for_each(walk),
            _ => {}
        }
    }
    let mut m = v.clone();
    walk(&mut m);
    m["version"] = json!(2);
    m["driving_side"] = json!("left");
    m
}

fn occluded_json() -> serde_json::Value {
    serde_json::to_value(occluded_scene()).unwrap()
}

/// Every frame carries the scene's driving side; a scene that states none (version 1) is
/// right-hand traffic, whose kerb side is the right.
#[test]
fn right_hand_traffic_is_the_default_and_the_kerb_is_on_the_right() {
    let f = facts_of(&occluded_scene());
    for frame in ["f0", "f_1", "f_2"] {
        assert!(f.has("RightHandTrafficFrame", &[frame]));
        assert!(!f.has("LeftHandTrafficFrame", &[frame]));
    }
    for x in f
        .facts
        .iter()
        .filter(|x| x.pred == "distance_to_right_road_edge")
    {
        let Arg::Ind(s) = &x.args[0] else { panic!() };
        let Arg::Num(right) = x.args[1] else { panic!() };
        close(&f, "distance_to_kerb_side_road_edge", s, right);
        let left = f.value("distance_to_left_road_edge", s).unwrap();
        close(&f, "distance_to_offside_road_edge", s, left);
    }
    // The pedestrian walks to the right (towards the kerb): negative offside velocity.
    close(&f, "lateral_velocity", "ped_4_at_f0", -1.4);
    close(&f, "offside_lateral_velocity", "ped_4_at_f0", -1.4);
    // The bus is in the left lane: the ego is on its kerb side, the bus on the ego's offside.
    assert!(f.has("left_of", &["bus_3_at_f0", "ego_at_f0"]));
    assert!(f.has("kerb_side_of", &["ego_at_f0", "bus_3_at_f0"]));
    assert!(!f.has("kerb_side_of", &["bus_3_at_f0", "ego_at_f0"]));
    // Measured for the pairs of left_of with the ego's state, and only those.
    let with_ego = |x: &&drkl_scene::adapter::facts::SceneFact| {
        x.args
            .iter()
            .any(|a| matches!(a, Arg::Ind(s) if s.starts_with("ego_at_")))
    };
    let kerb = f.with_pred("kerb_side_of").filter(with_ego).count();
    assert!(kerb > 0);
    assert_eq!(f.with_pred("kerb_side_of").count(), kerb);
    assert_eq!(f.with_pred("left_of").filter(with_ego).count(), kerb);
    assert!(
        f.with_pred("left_of").count() > kerb,
        "the scene has pairs without the ego"
    );
}

/// The mirror image of a right-hand scene in left-hand traffic measures the same kerb-side
/// and offside facts, while the left/right geometry swaps.
#[test]
fn a_mirrored_left_hand_scene_measures_the_same_side_relative_facts() {
    let right = facts_of(&occluded_scene());
    let mirror: Scene = serde_json::from_value(mirrored(&occluded_json())).unwrap();
    assert_eq!(mirror.driving_side(), drkl_scene::DrivingSide::Left);
    let left = facts_of(&drkl_scene::check(mirror, "mirror.json").unwrap());
    for frame in ["f0", "f_1", "f_2"] {
        assert!(left.has("LeftHandTrafficFrame", &[frame]));
        assert!(!left.has("RightHandTrafficFrame", &[frame]));
    }
    let mut compared = 0;
    for x in &right.facts {
        let [Arg::Ind(s), Arg::Num(n)] = &x.args[..] else {
            continue;
        };
        let (pred, want) = match x.pred {
            // Side-relative: the same in the mirror.
            "distance_to_kerb_side_road_edge"
            | "distance_to_offside_road_edge"
            | "offside_lateral_velocity"
            | "speed"
            | "route_s"
            | "gap_to_lead"
            | "free_distance_ahead" => (x.pred, *n),
            // Geometry: swapped or negated.
            "distance_to_right_road_edge" => ("distance_to_left_road_edge", *n),
            "distance_to_left_road_edge" => ("distance_to_right_road_edge", *n),
            "distance_to_right_lane_boundary" => ("distance_to_left_lane_boundary", *n),
            "lateral_velocity" | "route_d" | "lane_offset" => (x.pred, -n),
            _ => continue,
        };
        close(&left, pred, s, want);
        compared += 1;
    }
    assert!(compared > 40, "compared {compared} values");
    // kerb_side_of is the same set of pairs; left_of turns round.
    let pairs = |f: &SceneFacts, pred: &str| -> std::collections::BTreeSet<(String, String)> {
        f.with_pred(pred)
            .map(|x| match &x.args[..] {
                [Arg::Ind(a), Arg::Ind(b)] => (a.clone(), b.clone()),
                _ => panic!(),
            })
            .collect()
    };
    assert!(!pairs(&right, "kerb_side_of").is_empty());
    assert_eq!(pairs(&right, "kerb_side_of"), pairs(&left, "kerb_side_of"));
    let turned: std::collections::BTreeSet<_> = pairs(&right, "left_of")
        .into_iter()
        .map(|(a, b)| (b, a))
        .collect();
    assert_eq!(turned, pairs(&left, "left_of"));
    // In the mirror the bus is in the right lane, and still the ego is on its kerb side.
    assert!(left.has("left_of", &["ego_at_f0", "bus_3_at_f0"]));
    assert!(left.has("kerb_side_of", &["ego_at_f0", "bus_3_at_f0"]));
    close(&left, "lateral_velocity", "ped_4_at_f0", 1.4);
    close(&left, "offside_lateral_velocity", "ped_4_at_f0", -1.4);
}

/// `nearest_visible_ahead_of` names what `free_distance_ahead` measures to (docs/scene-facts.md
/// §4): behind a stopped car the ego sees, a second car hidden behind it and, just beside the
/// ego's line of sight past the first car, a cone further along the lane. The second car is
/// directly ahead of the first; the cone is the nearest visible entity ahead of it.
#[test]
fn nearest_visible_ahead_of_skips_what_the_ego_cannot_see() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let standing = |id: u64, category: &str, x: f64, y: f64, size: f64| {
        json!({ "id": id, "category": category, "size": { "length": size, "width": size.min(1.8) },
                "states": [ { "frame": 2, "position": [x, y], "heading": 0.0, "velocity": [0.0, 0.0] } ] })
    };
    v["agents"] = json!([
        standing(1, "car", 30.0, 0.0, 4.0),
        standing(2, "car", 37.0, 0.0, 4.0),
        standing(3, "traffic_cone", 40.0, 1.6, 0.4)
    ]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    assert!(f.has("VisibleFromEgo", &["car_1_at_f0"]));
    assert!(f.has("OccludedFromEgo", &["car_2_at_f0"]));
    assert!(f.has("VisibleFromEgo", &["obst_3_at_f0"]));
    assert!(f.has("directly_ahead_of", &["car_2_at_f0", "car_1_at_f0"]));
    assert!(f.has("nearest_visible_ahead_of", &["obst_3_at_f0", "car_1_at_f0"]));
    assert!(!f.has("nearest_visible_ahead_of", &["car_2_at_f0", "car_1_at_f0"]));
    close(
        &f,
        "free_distance_ahead",
        "car_1_at_f0",
        40.0 - 30.0 - (4.0 + 0.4) / 2.0,
    );
    // The ego's lead is visible: both relations name it.
    assert!(f.has("directly_ahead_of", &["car_1_at_f0", "ego_at_f0"]));
    assert!(f.has("nearest_visible_ahead_of", &["car_1_at_f0", "ego_at_f0"]));
    // The hidden car has the cone ahead too, whatever the ego sees of the car itself; the cone,
    // an obstacle, gets no look-ahead.
    assert!(f.has("nearest_visible_ahead_of", &["obst_3_at_f0", "car_2_at_f0"]));
    assert_eq!(f.with_pred("nearest_visible_ahead_of").count(), 3);
}

/// The minimal scene with the light of its one stop line (s1, on l1 at x = 58) showing `colours`
/// at the current frame, one light per colour, each controlling l1.
fn minimal_with_lights(colours: &[&str]) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["map"]["traffic_lights"] = colours
        .iter()
        .enumerate()
        .map(|(i, c)| json!({ "id": format!("tl{}", i + 1), "lanes": ["l1"], "states": [ { "frame": 2, "state": c } ] }))
        .collect();
    v
}

/// `next_controlling_stop_line` and `distance_to_controlling_stop_line` (docs/scene-facts.md §3,
/// §4): a signal line all of whose lights show green does not control, frame by frame. At the
/// current frame the light shows green: the ego heads for the line but no line controls it (the
/// cap); at the history frames the light has no state, and an unknown light controls.
#[test]
fn a_green_only_signal_line_does_not_control() {
    let f = facts_of(&serde_json::from_value(minimal_with_lights(&["green"])).unwrap());
    assert!(f.has("next_stop_line", &["ego_at_f0", "sl_s1"]));
    close(&f, "distance_to_stop_line", "ego_at_f0", 58.0 - 12.25);
    assert!(!f.has("next_controlling_stop_line", &["ego_at_f0", "sl_s1"]));
    close(&f, "distance_to_controlling_stop_line", "ego_at_f0", 150.0);
    close(
        &f,
        "distance_to_controlling_stop_line",
        "car_7_at_f0",
        150.0,
    );
    // One frame earlier the ego's front is 5 m back and the light's state unknown.
    assert!(f.has("next_controlling_stop_line", &["ego_at_f_1", "sl_s1"]));
    close(
        &f,
        "distance_to_controlling_stop_line",
        "ego_at_f_1",
        58.0 - 7.25,
    );
    assert!(f.has("next_controlling_stop_line", &["car_7_at_f_1", "sl_s1"]));
}

/// Every other signal line controls: a red, yellow or unknown light, or lights of different
/// colours on one line (green and red). The controlling line is then the next line itself, at
/// the same distance.
#[test]
fn a_signal_line_with_any_light_not_green_controls() {
    for colours in [
        &["red"][..],
        &["yellow"],
        &["unknown"],
        &["off"],
        &["green", "red"],
        &["red", "green"],
        &["green", "green", "yellow"],
    ] {
        let f = facts_of(&serde_json::from_value(minimal_with_lights(colours)).unwrap());
        assert!(
            f.has("next_controlling_stop_line", &["ego_at_f0", "sl_s1"]),
            "{colours:?}"
        );
        close(
            &f,
            "distance_to_controlling_stop_line",
            "ego_at_f0",
            58.0 - 12.25,
        );
        close(
            &f,
            "distance_to_controlling_stop_line",
            "car_7_at_f0",
            58.0 - 36.0,
        );
    }
    // Two lights, both green: the line does not control.
    let f = facts_of(&serde_json::from_value(minimal_with_lights(&["green", "green"])).unwrap());
    assert!(!f.has("next_controlling_stop_line", &["ego_at_f0", "sl_s1"]));
    close(&f, "distance_to_controlling_stop_line", "ego_at_f0", 150.0);
}

/// Past a green-only signal line the look-ahead goes on to the next line that controls: l1 ends
/// at x = 70 in l3, whose plain stop line s2 (no sign, no light) at x = 90 controls car 7
/// (front at x = 36) though its next stop line is the green s1. With no light at all, s1 is a
/// plain line and controls.
#[test]
fn the_controlling_line_lies_past_a_green_one() {
    let with_lights = |lights: serde_json::Value| {
        let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
        v["map"]["lanes"][0]["centerline"] = json!([[-50.0, 0.0], [70.0, 0.0]]);
        v["map"]["lanes"][0]["successors"] = json!(["l3"]);
        v["map"]["lanes"].as_array_mut().unwrap().push(
            json!({ "id": "l3", "centerline": [[70.0, 0.0], [150.0, 0.0]], "width": 3.5,
                          "predecessors": ["l1"] }),
        );
        v["map"]["stop_lines"]
            .as_array_mut()
            .unwrap()
            .push(json!({ "id": "s2", "lane": "l3", "points": [[90.0, -1.75], [90.0, 1.75]] }));
        v["map"]["traffic_lights"] = lights;
        facts_of(&serde_json::from_value(v).unwrap())
    };
    let f = with_lights(
        json!([ { "id": "tl1", "lanes": ["l1"], "states": [ { "frame": 2, "state": "green" } ] } ]),
    );
    assert!(f.has("SignalStopLine", &["sl_s1"]));
    assert!(f.has("StopLine", &["sl_s2"]));
    assert!(f.has("next_stop_line", &["car_7_at_f0", "sl_s1"]));
    close(&f, "distance_to_stop_line", "car_7_at_f0", 58.0 - 36.0);
    assert!(f.has("next_controlling_stop_line", &["car_7_at_f0", "sl_s2"]));
    assert!(!f.has("next_controlling_stop_line", &["car_7_at_f0", "sl_s1"]));
    close(
        &f,
        "distance_to_controlling_stop_line",
        "car_7_at_f0",
        90.0 - 36.0,
    );
    let f = with_lights(json!([]));
    assert!(f.has("StopLine", &["sl_s1"]));
    assert!(!f.has("SignalStopLine", &["sl_s1"]));
    assert!(f.has("next_controlling_stop_line", &["car_7_at_f0", "sl_s1"]));
    close(
        &f,
        "distance_to_controlling_stop_line",
        "car_7_at_f0",
        58.0 - 36.0,
    );
}

/// The ego's lane l1 bends gently at x = 30 and more sharply at x = 60, then straight, then
/// back by as much as at x = 60 (at x = 120). The curvature of a vertex is its turn over the
/// mean length of its two segments (`Polyline::curvatures`).
#[test]
fn every_curve_sharper_than_the_nearer_ones_is_a_point() {
    let pts: [[f64; 2]; 6] = [
        [-50.0, 0.0],
        [30.0, 0.0],
        [60.0, 3.0],
        [90.0, 12.0],
        [120.0, 21.0],
        [150.0, 24.0],
    ];
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["map"]["lanes"][0]["centerline"] = json!(pts);
    v["map"]["lanes"].as_array_mut().unwrap().truncate(1);
    v["map"]["lanes"][0].as_object_mut().unwrap().remove("left");
    for k in ["crosswalks", "stop_lines", "traffic_lights"] {
        v["map"][k] = json!([]);
    }
    let f = facts_of(&serde_json::from_value(v).unwrap());
    let seg = |i: usize| {
        let (a, b) = (pts[i], pts[i + 1]);
        (b[0] - a[0]).hypot(b[1] - a[1])
    };
    let dir = |i: usize| (pts[i + 1][1] - pts[i][1]).atan2(pts[i + 1][0] - pts[i][0]);
    let kappa = |i: usize| (dir(i) - dir(i - 1)).abs() / ((seg(i - 1) + seg(i)) / 2.0);
    // The ego's centre is at x = 10, 20 m before the first bend.
    let got = points(&f, "CurvaturePoint", "point_curvature", "ego_at_f0");
    let want = [(20.0, kappa(1)), (20.0 + seg(1), kappa(2))];
    assert_eq!(got.len(), 2, "{got:?}");
    for ((gd, gk), (wd, wk)) in got.iter().zip(want) {
        assert!((gd - wd).abs() < 1e-6 && (gk - wk).abs() < 1e-9, "{got:?}");
    }
    // The nearer, gentler bend is listed though a sharper one lies beyond it; the straight
    // vertex at x = 90 and the bend at x = 120, no sharper than the one at x = 60, are not.
    assert!(kappa(1) < kappa(2) && (kappa(4) - kappa(2)).abs() < 1e-12);
    // Car 7 at x = 34 is past the first bend: its first point is the second bend.
    let car = points(&f, "CurvaturePoint", "point_curvature", "car_7_at_f0");
    assert_eq!(car.len(), 1, "{car:?}");
    assert!((car[0].1 - kappa(2)).abs() < 1e-9);
}

/// The ego's route runs over four lanes, 3.5, 3.0, 3.2 and 2.6 m wide, starting at
/// x = −50, 40, 80 and 120.
#[test]
fn every_lane_narrower_than_the_nearer_ones_is_a_point() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    let lane = |id: &str, x0: f64, x1: f64, w: f64, pred: &[&str], succ: &[&str]| {
        json!({ "id": id, "centerline": [[x0, 0.0], [x1, 0.0]], "width": w,
                "predecessors": pred, "successors": succ })
    };
    v["map"]["lanes"] = json!([
        lane("l1", -50.0, 40.0, 3.5, &[], &["l1b"]),
        lane("l1b", 40.0, 80.0, 3.0, &["l1"], &["l1c"]),
        lane("l1c", 80.0, 120.0, 3.2, &["l1b"], &["l1d"]),
        lane("l1d", 120.0, 400.0, 2.6, &["l1c"], &[]),
    ]);
    for k in ["crosswalks", "stop_lines", "traffic_lights"] {
        v["map"][k] = json!([]);
    }
    v["route"]["lanes"] = json!(["l1", "l1b", "l1c", "l1d"]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    // Distances from the ego's centre at x = 10; l1c (3.2 m) is wider than l1b before it.
    let got = points(&f, "LaneWidthPoint", "point_lane_width", "ego_at_f0");
    let want = [(0.0, 3.5), (30.0, 3.0), (110.0, 2.6)];
    assert_eq!(got.len(), want.len(), "{got:?}");
    for ((gd, gw), (wd, ww)) in got.iter().zip(want) {
        assert!((gd - wd).abs() < 1e-6 && (gw - ww).abs() < 1e-9, "{got:?}");
    }
    // Straight joins are no curves; l1d goes on past the horizon: no dead end.
    assert!(points(&f, "CurvaturePoint", "point_curvature", "ego_at_f0").is_empty());
    close(&f, "distance_to_dead_end", "ego_at_f0", 150.0);
}

/// An on-ramp: the ego's lane `ramp` joins the main lane `main` at x = 60, both continuing
/// onto `on`, which goes on past the horizon. The ramp ends (it merges) but has a successor.
#[test]
fn a_merging_lane_with_a_successor_is_no_dead_end() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["ego"]["states"] = json!([
        { "frame": 2, "position": [10.0, -3.5], "heading": 0.0, "velocity": [10.0, 0.0] }
    ]);
    v["agents"] = json!([]);
    v["map"] = json!({
        "lanes": [
            { "id": "main", "centerline": [[-50.0, 0.0], [60.0, 0.0]], "width": 3.5,
              "successors": ["on"] },
            { "id": "ramp", "centerline": [[-50.0, -3.5], [20.0, -3.5], [60.0, 0.0]], "width": 3.5,
              "successors": ["on"] },
            { "id": "on", "centerline": [[60.0, 0.0], [400.0, 0.0]], "width": 3.5,
              "predecessors": ["main", "ramp"] }
        ]
    });
    v["route"] = json!({ "command": "follow_lane", "lanes": ["ramp", "on"] });
    let f = facts_of(&serde_json::from_value(v).unwrap());
    assert!(f.has("merges_into", &["lane_ramp", "lane_main"]));
    assert!(f.has("in_lane", &["ego_at_f0", "lane_ramp"]));
    let d_end = f.value("distance_to_lane_end", "ego_at_f0").unwrap();
    assert!(d_end < 60.0, "{d_end}");
    close(&f, "distance_to_dead_end", "ego_at_f0", 150.0);
}

/// Two traffic lights control lane l1 (a primary and a repeater head): its stop line is
/// controlled by both, as its controlling-stop-line measure reads both.
#[test]
fn a_stop_line_is_controlled_by_every_light_of_its_lane() {
    let mut v: serde_json::Value = serde_json::from_str(MINIMAL).unwrap();
    v["map"]["traffic_lights"] = json!([
        { "id": "tl1", "lanes": ["l1"], "states": [ { "frame": 2, "state": "green" } ] },
        { "id": "tl2", "lanes": ["l2"], "states": [ { "frame": 2, "state": "red" } ] },
        { "id": "tl3", "lanes": ["l1", "l2"], "states": [ { "frame": 2, "state": "red" } ] }
    ]);
    let f = facts_of(&serde_json::from_value(v).unwrap());
    assert!(f.has("SignalStopLine", &["sl_s1"]));
    assert!(f.has("controlled_by_signal", &["sl_s1", "tl_tl1"]));
    assert!(f.has("controlled_by_signal", &["sl_s1", "tl_tl3"]));
    assert!(!f.has("controlled_by_signal", &["sl_s1", "tl_tl2"]));
    assert_eq!(f.with_pred("controlled_by_signal").count(), 2);
    // Not all green: the line controls.
    assert!(f.has("next_controlling_stop_line", &["ego_at_f0", "sl_s1"]));
}
