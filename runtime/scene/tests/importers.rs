//! The highway-env and nuReasoning importers on small fixtures (the highway-env log was
//! written by tools/highway_env/export.py --steps 8 --seed 3 --vehicles 6).

use drkl_scene::adapter::{scene_facts, AdapterConfig};
use drkl_scene::import::{
    driving_side_of_location, import_highway_env, import_nureasoning, override_driving_side,
    StepOptions,
};
use drkl_scene::{DrivingSide, LightColor, RouteCommand, Turn};

const HIGHWAY: &str = include_str!("fixtures/highway.jsonl");
const CLIP: &str = include_str!("fixtures/nureasoning_clip.json");

#[test]
fn highway_env_log_to_scenes_with_history_and_future() {
    let scenes = import_highway_env(HIGHWAY, "highway.jsonl", &StepOptions::default()).unwrap();
    assert_eq!(scenes.len(), 1);
    let s = &scenes[0];
    assert_eq!(s.current_frame, 4, "2 s of history at 0.5 s steps");
    assert_eq!(s.frames.len(), 5);
    assert_eq!(s.ego.states.len(), 5);
    assert_eq!(s.ego.future.len(), 4);
    assert!(s.agents.len() >= 5);
    // The ego drives in +x; lanes are to the right of lane 0 (y decreases).
    assert!(s.ego.states[0].velocity[0] > 0.0);
    let l1 = s.lane("0-1-1").unwrap();
    assert_eq!(l1.left.as_ref().unwrap().lane, "0-1-0");
    assert!(l1.centerline[0][1] < 0.0);
    let facts = scene_facts(s, &AdapterConfig::default(), "h").unwrap();
    assert!(facts.with_pred("in_lane").any(
        |f| matches!(&f.args[0], drkl_scene::adapter::facts::Arg::Ind(x) if x == "ego_at_f0")
    ));
    let every = import_highway_env(
        HIGHWAY,
        "highway.jsonl",
        &StepOptions {
            at: None,
            every: Some(2),
        },
    )
    .unwrap();
    assert_eq!(
        every.iter().map(|s| s.current_frame).collect::<Vec<_>>(),
        [4, 6, 8]
    );
    assert_eq!(every[0].id, "highway-0004");
}

#[test]
fn highway_env_errors() {
    let cases = [
        ("empty", String::new()),
        ("not_a_log", "{\"format\": \"other\", \"version\": 1, \"env\": \"x\", \"seed\": 0, \"dt\": 0.5, \"lanes\": []}".to_string()),
        ("bad_step", HIGHWAY.replacen("\"step\": 3,", "\"step\": \"three\",", 1)),
        ("missing_step", format!("{}\n", HIGHWAY.lines().next().unwrap())),
    ];
    let mut out = String::new();
    for (name, text) in cases {
        let e = import_highway_env(&text, &format!("{name}.jsonl"), &StepOptions::default())
            .unwrap_err();
        out.push_str(&format!("{e}\n"));
    }
    let at = import_highway_env(
        HIGHWAY,
        "h.jsonl",
        &StepOptions {
            at: Some(99),
            every: None,
        },
    )
    .unwrap_err();
    out.push_str(&format!("{at}\n"));
    insta::assert_snapshot!(out);
}

#[test]
fn nureasoning_clip_to_scene() {
    let scenes = import_nureasoning(CLIP, "clip.json", &StepOptions::default()).unwrap();
    assert_eq!(scenes.len(), 1);
    let s = &scenes[0];
    assert_eq!(s.id, "clip0001-004");
    assert_eq!(s.current_frame, 4);
    assert_eq!(s.frames.len(), 5);
    assert_eq!(s.ego.future.len(), 2);
    assert_eq!(s.route.as_ref().unwrap().command, RouteCommand::TurnLeft);
    // Tracks keep stable ids across frames; the pedestrian is missing from two frames.
    let lead = s.agents.iter().find(|a| a.states.len() == 5).unwrap();
    assert_eq!(lead.size.length, 4.5);
    // Topology found geometrically: lane 11 continues into the left-turn connector 21.
    let l11 = s.lane("l11").unwrap();
    assert_eq!(l11.successors, ["c21"]);
    assert_eq!(l11.left.as_ref().unwrap().lane, "l12");
    assert!((l11.width - 3.5).abs() < 1e-9);
    let c21 = s.lane("c21").unwrap();
    assert_eq!(
        (c21.intersection.as_deref(), c21.turn),
        (Some("i5"), Some(Turn::Left))
    );
    assert_eq!(s.map.stop_lines.len(), 1);
    assert_eq!(s.map.stop_lines[0].lane, "l11");
    let tl = &s.map.traffic_lights[0];
    assert_eq!(tl.lanes, ["c21"]);
    assert_eq!(
        tl.states.iter().find(|x| x.frame == 4).unwrap().state,
        LightColor::Red
    );
    // Ego velocity is given in the ego frame; with yaw 0 it is the world velocity.
    assert_eq!(s.ego.states.last().unwrap().velocity, [7.0, 0.0]);
    let facts = scene_facts(s, &AdapterConfig::default(), "clip").unwrap();
    assert!(facts.has("directly_ahead_of", &["veh_1_at_f0", "ego_at_f0"]));
    assert!(facts.has("route_command", &["ego_at_f0", "turn_left"]));
}

#[test]
fn nureasoning_errors() {
    let mut out = String::new();
    let cases = [
        ("truncated", CLIP[..200].to_string()),
        (
            "bad_category",
            CLIP.replacen("\"category\": \"pedestrian\"", "\"category\": \"ufo\"", 1),
        ),
        (
            "no_yaw",
            CLIP.replacen(
                "\"yaw\": 0 }, \"velocity\": { \"vx\": 8",
                "\"pitch\": 0 }, \"velocity\": { \"vx\": 8",
                1,
            ),
        ),
    ];
    for (name, text) in cases {
        let e = import_nureasoning(&text, &format!("{name}.json"), &StepOptions::default())
            .unwrap_err();
        out.push_str(&format!("{e}\n"));
    }
    insta::assert_snapshot!(out);
}

/// The clip location names the driving side: Las Vegas keeps right, Singapore left.
#[test]
fn nureasoning_driving_side_from_the_clip_location() {
    let scenes = import_nureasoning(CLIP, "clip.json", &StepOptions::default()).unwrap();
    assert_eq!(scenes[0].driving_side, Some(DrivingSide::Right));
    assert_eq!(scenes[0].version, 2);
    let sg = CLIP.replace("us-nv-las-vegas-strip", "sg-one-north");
    let scenes = import_nureasoning(&sg, "clip.json", &StepOptions::default()).unwrap();
    assert_eq!(scenes[0].driving_side(), DrivingSide::Left);
    let f = scene_facts(&scenes[0], &AdapterConfig::default(), "clip.json").unwrap();
    assert!(f.has("LeftHandTrafficFrame", &["f0"]));
    assert!(!f.has("RightHandTrafficFrame", &["f0"]));
    for (location, side) in [
        ("us-ma-boston", Some(DrivingSide::Right)),
        ("us-pa-pittsburgh-hazelwood", Some(DrivingSide::Right)),
        ("sg-one-north", Some(DrivingSide::Left)),
        ("Singapore", Some(DrivingSide::Left)),
        ("somewhere", None),
    ] {
        assert_eq!(driving_side_of_location(location), side, "{location}");
    }
}

/// highway-env is right-hand traffic (the default, not stated); the override states a side.
#[test]
fn the_driving_side_override() {
    let mut scenes = import_highway_env(HIGHWAY, "highway.jsonl", &StepOptions::default()).unwrap();
    assert_eq!(scenes[0].driving_side, None);
    assert_eq!(scenes[0].driving_side(), DrivingSide::Right);
    override_driving_side(&mut scenes, DrivingSide::Left);
    assert!(scenes
        .iter()
        .all(|s| s.driving_side() == DrivingSide::Left && s.version == 2));
    assert_eq!("left".parse::<DrivingSide>(), Ok(DrivingSide::Left));
    assert!("centre".parse::<DrivingSide>().is_err());
}
