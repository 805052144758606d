//! The structured-perception query: classes, relations and the current frame's motion states,
//! never states of past frames or measured numbers as such.

use drkl_ir::*;
use drkl_retrieval::query::QuerySource;
use drkl_retrieval::SceneQuery;

fn rule_base() -> RuleBase {
    let p = |name: &str, kind: PredKind, label: Option<&str>| Predicate {
        name: name.into(),
        iri: format!("https://w3id.org/drkl/drkg#{name}"),
        kind,
        unit: None,
        label: label.map(str::to_string),
    };
    RuleBase {
        predicates: vec![
            p("Frame", PredKind::Class, None),
            p("CurrentFrame", PredKind::Class, None),
            p(
                "RightHandTrafficFrame",
                PredKind::Class,
                Some("right-hand traffic frame"),
            ),
            p("Car", PredKind::Class, Some("car")),
            p("Pedestrian", PredKind::Class, Some("pedestrian")),
            p("has_state", PredKind::ObjectProperty, None),
            p("at_frame", PredKind::ObjectProperty, None),
            p("acceleration", PredKind::DataProperty, None),
            p("speed", PredKind::DataProperty, None),
            p("distance_to_crosswalk", PredKind::DataProperty, None),
            p("ahead_of", PredKind::ObjectProperty, Some("ahead of")),
            p("LaneWidthPoint", PredKind::Class, Some("lane width point")),
            p("CurvaturePoint", PredKind::Class, Some("curvature point")),
            p(
                "look_ahead_point_of",
                PredKind::ObjectProperty,
                Some("look-ahead point of"),
            ),
            p("point_lane_width", PredKind::DataProperty, None),
        ],
        ..Default::default()
    }
}

fn fact(rb: &RuleBase, pred: &str, args: &[Value]) -> Fact {
    Fact {
        pred: rb.pred_by_name(pred).unwrap(),
        args: args.to_vec(),
    }
}

fn ind(s: &str) -> Value {
    Value::Ind(s.into())
}

/// car_1 brakes at −5 m/s² now and was stopped one frame ago; ego is 12 m from a crosswalk;
/// ped_2 walks at 1.2 m/s (nothing to say).
fn facts(rb: &RuleBase) -> Vec<Fact> {
    let mut f = vec![
        fact(rb, "Frame", &[ind("f0")]),
        fact(rb, "CurrentFrame", &[ind("f0")]),
        fact(rb, "Frame", &[ind("f_1")]),
        fact(rb, "Car", &[ind("car_1")]),
        fact(rb, "Pedestrian", &[ind("ped_2")]),
    ];
    for (entity, state, frame) in [
        ("car_1", "car_1_at_f0", "f0"),
        ("car_1", "car_1_at_f_1", "f_1"),
        ("ego", "ego_at_f0", "f0"),
        ("ped_2", "ped_2_at_f0", "f0"),
    ] {
        f.push(fact(rb, "has_state", &[ind(entity), ind(state)]));
        f.push(fact(rb, "at_frame", &[ind(state), ind(frame)]));
    }
    f.push(fact(
        rb,
        "acceleration",
        &[ind("car_1_at_f0"), Value::Num(-5.0)],
    ));
    f.push(fact(rb, "speed", &[ind("car_1_at_f0"), Value::Num(8.0)]));
    f.push(fact(rb, "speed", &[ind("car_1_at_f_1"), Value::Num(0.0)]));
    f.push(fact(rb, "speed", &[ind("ego_at_f0"), Value::Num(10.0)]));
    f.push(fact(
        rb,
        "distance_to_crosswalk",
        &[ind("ego_at_f0"), Value::Num(12.0)],
    ));
    f.push(fact(rb, "speed", &[ind("ped_2_at_f0"), Value::Num(1.2)]));
    f.push(fact(
        rb,
        "ahead_of",
        &[ind("car_1_at_f0"), ind("ego_at_f0")],
    ));
    f
}

#[test]
fn query_names_current_motion_states_only() {
    let rb = rule_base();
    let q = SceneQuery::from_facts(&rb, &facts(&rb));
    assert_eq!(q.source, QuerySource::StructuredPerception);
    assert_eq!(
        q.keywords,
        [
            "ahead",
            "approach",
            "brak",
            "car",
            "crosswalk",
            "hard",
            "pedestrian"
        ]
    );
    assert!(
        !q.keywords.iter().any(|k| k == "stopp"),
        "a past frame's state"
    );
    assert_eq!(
        q.summary,
        "The scene contains 1 × car, 1 × pedestrian. Observed relations: ahead of. \
         Motion: car is braking hard; the ego vehicle is approaching a crosswalk."
    );
}

#[test]
fn a_scene_without_motion_says_nothing_of_it() {
    let rb = rule_base();
    let f: Vec<Fact> = facts(&rb)
        .into_iter()
        .filter(|f| rb.pred(f.pred).kind != PredKind::DataProperty)
        .collect();
    let q = SceneQuery::from_facts(&rb, &f);
    assert!(!q.summary.contains("Motion"), "{}", q.summary);
    assert_eq!(q.keywords, ["ahead", "car", "pedestrian"]);
}

#[test]
fn a_vlm_description_becomes_a_query() {
    let q = SceneQuery::from_vlm_answer(
        "keywords: Pedestrian, crosswalk, braking car\nSummary: A car brakes\nbefore a crosswalk.\n",
    )
    .unwrap();
    assert_eq!(q.source, QuerySource::Vlm);
    assert_eq!(q.keywords, ["brak", "car", "crosswalk", "pedestrian"]);
    assert_eq!(q.summary, "A car brakes before a crosswalk.");
    let e = SceneQuery::from_vlm_answer("SUMMARY: only prose").unwrap_err();
    assert!(e.contains("KEYWORDS:"), "{e}");
    let e = SceneQuery::from_vlm_answer("KEYWORDS: car\nSUMMARY:").unwrap_err();
    assert!(e.contains("SUMMARY:"), "{e}");
}

/// The driving side's class is on every frame: scene context, not content, so it adds no
/// keyword (`right`, `hand`) that would match every rule about a side of the road.
#[test]
fn the_driving_side_is_not_scene_content() {
    let rb = rule_base();
    let plain = SceneQuery::from_facts(&rb, &facts(&rb));
    let mut with_side = facts(&rb);
    for f in ["f0", "f_1"] {
        with_side.push(fact(&rb, "RightHandTrafficFrame", &[ind(f)]));
    }
    let sided = SceneQuery::from_facts(&rb, &with_side);
    assert_eq!(sided.keywords, plain.keywords);
    assert_eq!(sided.summary, plain.summary);
}

/// The look-ahead points carry one measurement each (every vehicle state has one for its own
/// lane): structure, like `has_state`, so they add no keyword and no sentence.
#[test]
fn measurement_carriers_are_not_scene_content() {
    let rb = rule_base();
    let plain = SceneQuery::from_facts(&rb, &facts(&rb));
    let mut with_points = facts(&rb);
    for (point, class, state) in [
        ("car_1_at_f0_width_1", "LaneWidthPoint", "car_1_at_f0"),
        ("ego_at_f0_width_1", "LaneWidthPoint", "ego_at_f0"),
        ("ego_at_f0_curve_1", "CurvaturePoint", "ego_at_f0"),
    ] {
        with_points.push(fact(&rb, class, &[ind(point)]));
        with_points.push(fact(&rb, "look_ahead_point_of", &[ind(point), ind(state)]));
        with_points.push(fact(
            &rb,
            "point_lane_width",
            &[ind(point), Value::Num(3.5)],
        ));
    }
    let q = SceneQuery::from_facts(&rb, &with_points);
    assert_eq!(q.keywords, plain.keywords);
    assert_eq!(q.summary, plain.summary);
}
