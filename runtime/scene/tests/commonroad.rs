//! The CommonRoad importer on every scenario of `../shared/data/commonroad` (skipped, saying
//! so, when the folder is absent) and on small inline documents for its error paths.

use drkl_scene::import::{driving_side_of_benchmark, import_commonroad, CommonRoadOptions};
use drkl_scene::DrivingSide;
use std::path::PathBuf;

fn data_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/commonroad");
    dir.is_dir().then_some(dir)
}

/// The shared scenarios' XML files in name order, or `None` (the skip said) without the data.
fn scenario_files() -> Option<Vec<PathBuf>> {
    let Some(dir) = data_dir() else {
        eprintln!("skipped: ../shared/data/commonroad is absent");
        return None;
    };
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "xml"))
        .collect();
    files.sort();
    Some(files)
}

#[test]
fn imports_every_shared_scenario() {
    let Some(files) = scenario_files() else {
        return;
    };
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

/// How many shared CommonRoad scenarios yield the measured map relations `merges_into`,
/// `yields_to` and the approach sides at unsigned junctions (docs/scene-facts.md §2), scenario
/// by scenario, and that the adapter asserts them as facts.
#[test]
fn shared_scenarios_yield_merge_and_priority_relations() {
    use drkl_scene::adapter::{scene_facts, topology::map_relations, AdapterConfig};
    let Some(files) = scenario_files() else {
        return;
    };
    let mut summary = String::new();
    let (mut with_merges, mut with_yields, mut with_sides, mut asserted) = (0, 0, 0, 0);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let scene = import_commonroad(&text, &name, &CommonRoadOptions::default()).unwrap();
        let rel = map_relations(&scene.map);
        let (m, y) = rel.ids(&scene.map);
        let sides = rel.approaches_from_right_of.len();
        with_merges += usize::from(!m.is_empty());
        with_yields += usize::from(!y.is_empty());
        with_sides += usize::from(sides > 0);
        let facts = scene_facts(&scene, &AdapterConfig::default(), &name).unwrap();
        let n_facts = [
            "merges_into",
            "yields_to",
            "approaches_from_right_of",
            "approaches_from_left_of",
        ]
        .map(|p| facts.with_pred(p).count());
        assert_eq!(
            n_facts[2], n_facts[3],
            "{name}: each approaches_from_right_of pair has its approaches_from_left_of reverse"
        );
        asserted += usize::from(n_facts.iter().any(|&n| n > 0));
        summary.push_str(&format!(
            "{name}: merges_into={m:?} yields_to={y:?} approaches_from_right_of pairs={sides} (asserted within the horizon: {} merges_into, {} yields_to, {} approaches_from_right_of, {} approaches_from_left_of)\n",
            n_facts[0],
            n_facts[1],
            n_facts[2],
            n_facts[3]
        ));
    }
    summary.push_str(&format!(
        "scenarios: {} with merges_into: {with_merges} with yields_to: {with_yields} with approach sides: {with_sides} asserting any: {asserted}\n",
        files.len()
    ));
    insta::assert_snapshot!(summary);
}

/// A hand-made CommonRoad T junction: main road lanelets 1 (west, approach) → 3 (connector)
/// → 5, oncoming 6 → 8 (connector) → 10; side road 2 (approach from the south) → 4
/// (connector) → 10, with a yield sign (205) that its stop line references; and lanelet 11, a
/// right lane beside 5 that ends at x = 60 while 5 goes on to x = 150 (a lane drop).
const TEE: &str = r#"<?xml version="1.0"?>
<commonRoad commonRoadVersion="2020a" timeStepSize="0.1" benchmarkID="TEE-1">
  <lanelet id="1">
    <leftBound><point><x>-100</x><y>0</y></point><point><x>-5</x><y>0</y></point></leftBound>
    <rightBound><point><x>-100</x><y>-3.5</y></point><point><x>-5</x><y>-3.5</y></point></rightBound>
    <successor ref="3"/>
  </lanelet>
  <lanelet id="3">
    <leftBound><point><x>-5</x><y>0</y></point><point><x>5</x><y>0</y></point></leftBound>
    <rightBound><point><x>-5</x><y>-3.5</y></point><point><x>5</x><y>-3.5</y></point></rightBound>
    <predecessor ref="1"/><successor ref="5"/>
  </lanelet>
  <lanelet id="5">
    <leftBound><point><x>5</x><y>0</y></point><point><x>150</x><y>0</y></point></leftBound>
    <rightBound><point><x>5</x><y>-3.5</y></point><point><x>150</x><y>-3.5</y></point></rightBound>
    <predecessor ref="3"/>
    <adjacentRight ref="11" drivingDir="same"/>
  </lanelet>
  <lanelet id="11">
    <leftBound><point><x>5</x><y>-3.5</y></point><point><x>60</x><y>-3.5</y></point></leftBound>
    <rightBound><point><x>5</x><y>-7</y></point><point><x>60</x><y>-7</y></point></rightBound>
    <adjacentLeft ref="5" drivingDir="same"/>
  </lanelet>
  <lanelet id="6">
    <leftBound><point><x>150</x><y>0</y></point><point><x>5</x><y>0</y></point></leftBound>
    <rightBound><point><x>150</x><y>3.5</y></point><point><x>5</x><y>3.5</y></point></rightBound>
    <successor ref="8"/>
  </lanelet>
  <lanelet id="8">
    <leftBound><point><x>5</x><y>0</y></point><point><x>-5</x><y>0</y></point></leftBound>
    <rightBound><point><x>5</x><y>3.5</y></point><point><x>-5</x><y>3.5</y></point></rightBound>
    <predecessor ref="6"/><successor ref="10"/>
  </lanelet>
  <lanelet id="10">
    <leftBound><point><x>-5</x><y>0</y></point><point><x>-100</x><y>0</y></point></leftBound>
    <rightBound><point><x>-5</x><y>3.5</y></point><point><x>-100</x><y>3.5</y></point></rightBound>
    <predecessor ref="8"/><predecessor ref="4"/>
  </lanelet>
  <lanelet id="2">
    <leftBound><point><x>-1.75</x><y>-100</y></point><point><x>-1.75</x><y>-8</y></point></leftBound>
    <rightBound><point><x>1.75</x><y>-100</y></point><point><x>1.75</x><y>-8</y></point></rightBound>
    <successor ref="4"/>
    <stopLine><point><x>-1.75</x><y>-8</y></point><point><x>1.75</x><y>-8</y></point><lineMarking>solid</lineMarking><trafficSignRef ref="200"/></stopLine>
  </lanelet>
  <lanelet id="4">
    <leftBound><point><x>-1.75</x><y>-8</y></point><point><x>-5</x><y>0</y></point></leftBound>
    <rightBound><point><x>1.75</x><y>-8</y></point><point><x>-5</x><y>3.5</y></point></rightBound>
    <predecessor ref="2"/><successor ref="10"/>
  </lanelet>
  <trafficSign id="200">
    <trafficSignElement><trafficSignID>205</trafficSignID></trafficSignElement>
  </trafficSign>
  <intersection id="50">
    <incoming id="51"><incomingLanelet ref="1"/><successorsStraight ref="3"/></incoming>
    <incoming id="52"><incomingLanelet ref="6"/><successorsStraight ref="8"/></incoming>
    <incoming id="53"><incomingLanelet ref="2"/><successorsLeft ref="4"/></incoming>
  </intersection>
  <planningProblem id="9">
    <initialState>
      <position><point><x>0</x><y>-40</y></point></position>
      <orientation><exact>1.5707963</exact></orientation>
      <time><exact>0</exact></time>
      <velocity><exact>8</exact></velocity>
    </initialState>
  </planningProblem>
</commonRoad>"#;

#[test]
fn commonroad_signs_and_lane_ends_give_priority_and_merges() {
    use drkl_scene::adapter::{scene_facts, topology::map_relations, AdapterConfig};
    use drkl_scene::SignKind;
    let scene = import_commonroad(TEE, "tee.xml", &CommonRoadOptions::default()).unwrap();
    // The yield sign, referenced by lanelet 2's stop line only, applies to lanelet 2.
    let sign = &scene.map.traffic_signs[0];
    assert_eq!(
        (sign.kind, sign.lanes.clone()),
        (SignKind::Yield, vec!["2".to_string()])
    );
    let (m, y) = map_relations(&scene.map).ids(&scene.map);
    assert_eq!(m, vec![("11", "5")]);
    assert_eq!(y, vec![("2", "1"), ("2", "6")]);
    let f = scene_facts(&scene, &AdapterConfig::default(), "tee.xml").unwrap();
    assert!(f.has("yields_to", &["lane_2", "lane_1"]));
    assert!(f.has("yields_to", &["lane_2", "lane_6"]));
    assert!(f.has("merges_into", &["lane_11", "lane_5"]));
    assert!(f.has("YieldLine", &["sl_2_stop"]));
    // A priority-road sign (306) on the main road instead: the side road gives way by it.
    let tee = TEE
        .replace(
            "<trafficSignID>205</trafficSignID>",
            "<trafficSignID>306</trafficSignID>",
        )
        .replace(
            r#"<successor ref="3"/>"#,
            r#"<successor ref="3"/><trafficSignRef ref="200"/>"#,
        )
        .replace(
            r#"<lineMarking>solid</lineMarking><trafficSignRef ref="200"/>"#,
            "<lineMarking>solid</lineMarking>",
        );
    let scene = import_commonroad(&tee, "tee.xml", &CommonRoadOptions::default()).unwrap();
    let (_, y) = map_relations(&scene.map).ids(&scene.map);
    // Lanelet 2 (no sign on it now) and lanelet 6 (no priority sign) give way to lanelet 1.
    assert_eq!(y, vec![("6", "1"), ("2", "1")]);
}

/// The benchmark id's country code names the driving side: left for left-hand-traffic
/// countries, none (right by default) for the others.
#[test]
fn the_driving_side_follows_the_benchmark_country() {
    let scene =
        import_commonroad(&tiny("car", "5"), "tiny.xml", &CommonRoadOptions::default()).unwrap();
    assert_eq!(scene.driving_side, None);
    assert_eq!(scene.driving_side(), DrivingSide::Right);
    let uk = tiny("car", "5").replace(
        "benchmarkID=\"TINY-1\"",
        "benchmarkID=\"GBR_London-1_1_T-1\"",
    );
    let scene = import_commonroad(&uk, "tiny.xml", &CommonRoadOptions::default()).unwrap();
    assert_eq!(scene.driving_side, Some(DrivingSide::Left));
    // Without a benchmark id, the file name's country code.
    let none = tiny("car", "5").replace(" benchmarkID=\"TINY-1\"", "");
    let scene = import_commonroad(
        &none,
        "JPN_Tokyo-2_1_T-1.xml",
        &CommonRoadOptions::default(),
    )
    .unwrap();
    assert_eq!(scene.driving_side(), DrivingSide::Left);
    for (id, side) in [
        ("DEU_Muc-1_1_T-1", None),
        ("ZAM_Tjunction-1_97_T-1", None),
        ("USA_US101-5_1_T-1", None),
        ("GBR_M25-1_1_T-1", Some(DrivingSide::Left)),
        ("SGP_OneNorth-1_1_T-1", Some(DrivingSide::Left)),
        ("gbr_lower-1", None),
    ] {
        assert_eq!(driving_side_of_benchmark(id), side, "{id}");
    }
}
