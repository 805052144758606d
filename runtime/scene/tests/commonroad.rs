//! The CommonRoad importer on every scenario of `../shared/data/commonroad` (skipped, saying
//! so, when the folder is absent) and on small inline documents for its error paths.

use drkl_scene::import::{import_commonroad, CommonRoadOptions};
use std::path::PathBuf;

fn data_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/commonroad");
    dir.is_dir().then_some(dir)
}

#[test]
fn imports_every_shared_scenario() {
    let Some(dir) = data_dir() else {
        eprintln!("skipped: ../shared/data/commonroad is absent");
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 11,
        "expected the eleven scenarios, found {}",
        files.len()
    );
    let mut summary = String::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let scene = import_commonroad(&text, &name, &CommonRoadOptions::default())
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(!scene.map.lanes.is_empty(), "{name}: no lanes");
        let cur = scene.current_index().unwrap();
        summary.push_str(&format!(
            "{name}: id={} frames={} current={} (t={:.1}) ego_states={} future={} agents={} lanes={} crosswalks={} intersections={} signs={} speed_limits={}\n",
            scene.id,
            scene.frames.len(),
            scene.current_frame,
            scene.frames[cur].t,
            scene.ego.states.len(),
            scene.ego.future.len(),
            scene.agents.len(),
            scene.map.lanes.len(),
            scene.map.crosswalks.len(),
            scene.map.intersections.len(),
            scene.map.traffic_signs.len(),
            scene.map.lanes.iter().filter(|l| l.speed_limit.is_some()).count(),
        ));
    }
    insta::assert_snapshot!(summary);
}

#[test]
fn the_cut_in_ego_is_the_planning_problem_obstacle() {
    let Some(dir) = data_dir() else {
        eprintln!("skipped: ../shared/data/commonroad is absent");
        return;
    };
    let text = std::fs::read_to_string(dir.join("OSC_CutIn-1_2_T-1.xml")).unwrap();
    let scene = import_commonroad(
        &text,
        "cutin.xml",
        &CommonRoadOptions {
            current_step: Some(50),
            ego_id: None,
        },
    )
    .unwrap();
    // Obstacle 3 is the ego: it is not an agent, and its track gives history and future.
    assert!(scene.agents.iter().all(|a| a.id != 3));
    assert_eq!(scene.agents.len(), 1);
    assert_eq!(scene.current_frame, 50);
    assert_eq!(scene.ego.states.last().unwrap().frame, 50);
    assert!(scene.ego.future.len() > 10);
    assert!((scene.ego.future[0].t - 5.1).abs() < 1e-9);
}

const TINY: &str = r#"<?xml version="1.0"?>
<commonRoad commonRoadVersion="2020a" timeStepSize="0.1" benchmarkID="TINY-1">
  <lanelet id="1">
    <leftBound><point><x>0</x><y>2</y></point><point><x>100</x><y>2</y></point></leftBound>
    <rightBound><point><x>0</x><y>-2</y></point><point><x>100</x><y>-2</y></point></rightBound>
    <laneletType>urban</laneletType>
  </lanelet>
  <dynamicObstacle id="5">
    <type>TYPE</type>
    <shape><rectangle><length>4</length><width>2</width></rectangle></shape>
    <initialState>
      <position><point><x>20</x><y>0</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>VEL</exact></velocity>
    </initialState>
  </dynamicObstacle>
  <planningProblem id="9">
    <initialState>
      <position><point><x>0</x><y>0</y></point></position>
      <orientation><exact>0</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>10</exact></velocity>
    </initialState>
  </planningProblem>
</commonRoad>"#;

fn tiny(ty: &str, vel: &str) -> String {
    TINY.replace("TYPE", ty).replace("VEL", vel)
}

#[test]
fn a_planning_problem_without_track_is_a_one_state_ego() {
    let scene =
        import_commonroad(&tiny("car", "5"), "tiny.xml", &CommonRoadOptions::default()).unwrap();
    assert_eq!(scene.current_frame, 0);
    assert_eq!(scene.ego.states.len(), 1);
    assert_eq!(scene.agents[0].id, 5);
    assert_eq!(scene.agents[0].states[0].velocity, [5.0, 0.0]);
    let lane = &scene.map.lanes[0];
    assert_eq!(lane.centerline.first(), Some(&[0.0, 0.0]));
    assert!((lane.width - 4.0).abs() < 1e-9);
}

#[test]
fn xml_errors_name_the_file_and_place() {
    let cases = [
        (
            "malformed",
            "<commonRoad><lanelet></commonRoad>".to_string(),
        ),
        ("not_commonroad", "<osm/>".to_string()),
        ("unknown_type", tiny("spaceship", "5")),
        ("bad_number", tiny("car", "fast")),
        ("infinite", tiny("car", "inf")),
    ];
    let mut out = String::new();
    for (name, text) in cases {
        let err = import_commonroad(&text, &format!("{name}.xml"), &CommonRoadOptions::default())
            .unwrap_err();
        out.push_str(&format!("{err}\n"));
    }
    insta::assert_snapshot!(out);
}
