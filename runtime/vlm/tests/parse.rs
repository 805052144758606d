//! The strict four-level parser: accepted answers and every kind of rejection.

use drkl_vlm::{instructions, parse_answer, Decision, FourLevelAnswer, LatAction, LonAction};
use std::fmt::Write as _;

const GOOD: &str = "SCENE:
Urban intersection, ego waiting to turn left.
EVENTS:
- vehicle 4 approaches from the opposite direction
- pedestrian 9 stands at the crosswalk
RISKS:
- vehicle 4 -> ego: oncoming traffic with priority
DECISION:
Wait for vehicle 4 to pass,
then turn.
<lon:stop> <lat:keep_lane> <plan>
";

#[test]
fn a_well_formed_answer_parses_into_its_four_levels() {
    let answer = parse_answer(GOOD).unwrap();
    assert_eq!(
        answer,
        FourLevelAnswer {
            scene: "Urban intersection, ego waiting to turn left.".to_string(),
            events: vec![
                "vehicle 4 approaches from the opposite direction".to_string(),
                "pedestrian 9 stands at the crosswalk".to_string()
            ],
            risks: vec!["vehicle 4 -> ego: oncoming traffic with priority".to_string()],
            decision: Decision {
                rationale: "Wait for vehicle 4 to pass,\nthen turn.".to_string(),
                lon: LonAction::Stop,
                lat: LatAction::KeepLane,
            },
        }
    );
}

#[test]
fn the_canonical_text_parses_back_to_the_same_answer() {
    for lon in LonAction::ALL {
        for lat in LatAction::ALL {
            let answer = FourLevelAnswer {
                scene: "A road.".to_string(),
                events: vec![],
                risks: vec!["a risk".to_string()],
                decision: Decision {
                    rationale: "Because.".to_string(),
                    lon,
                    lat,
                },
            };
            assert_eq!(parse_answer(&answer.to_text()).unwrap(), answer);
        }
    }
}

#[test]
fn blank_lines_indentation_and_glued_tokens_are_accepted() {
    let text = "\n  SCENE:\n\n A road. \nEVENTS:\n - none\nRISKS:\n-none\n\nDECISION:\nGo.\n<lon:accelerate><lat:nudge_right><plan>  \n\n";
    let answer = parse_answer(text).unwrap();
    assert!(answer.events.is_empty() && answer.risks.is_empty());
    assert_eq!(answer.decision.lon, LonAction::Accelerate);
    assert_eq!(answer.decision.lat, LatAction::NudgeRight);
}

#[test]
fn rejections_name_line_field_expectation_and_finding() {
    let cases: &[(&str, String)] = &[
        ("empty answer", String::new()),
        (
            "prose before the first header",
            format!("Sure! Here is my answer.\n{GOOD}"),
        ),
        ("markdown header", GOOD.replace("EVENTS:", "**Events:**")),
        ("sections out of order", GOOD.replace("EVENTS:", "RISKS:")),
        (
            "empty scene",
            GOOD.replace("Urban intersection, ego waiting to turn left.\n", ""),
        ),
        (
            "list item without a dash",
            GOOD.replace("- pedestrian 9", "pedestrian 9"),
        ),
        (
            "empty list",
            GOOD.replace("- vehicle 4 -> ego: oncoming traffic with priority\n", ""),
        ),
        (
            "none beside other items",
            GOOD.replace("- pedestrian 9 stands at the crosswalk", "- none"),
        ),
        (
            "missing decision section",
            GOOD[..GOOD.find("DECISION:").unwrap()].to_string(),
        ),
        (
            "missing decision tokens",
            GOOD.replace("<lon:stop> <lat:keep_lane> <plan>\n", ""),
        ),
        (
            "no rationale",
            GOOD.replace("Wait for vehicle 4 to pass,\nthen turn.\n", ""),
        ),
        (
            "unknown longitudinal action",
            GOOD.replace("<lon:stop>", "<lon:brake>"),
        ),
        (
            "unknown lateral action",
            GOOD.replace("<lat:keep_lane>", "<lat:swerve>"),
        ),
        (
            "tokens in the wrong order",
            GOOD.replace("<lon:stop> <lat:keep_lane>", "<lat:keep_lane> <lon:stop>"),
        ),
        ("missing plan token", GOOD.replace(" <plan>", "")),
        ("wrong plan token", GOOD.replace("<plan>", "<PLAN>")),
        (
            "text after the plan token",
            GOOD.replace("<plan>", "<plan> done"),
        ),
        ("a fourth token", GOOD.replace("<plan>", "<plan> <plan>")),
        (
            "a header after the decision",
            format!("{GOOD}SCENE:\nagain\n"),
        ),
    ];
    let mut report = String::new();
    for (name, text) in cases {
        let err = parse_answer(text).expect_err(name);
        let _ = writeln!(report, "{name}:\n  {err}");
    }
    insta::assert_snapshot!(report);
}

#[test]
fn the_instruction_text_lists_every_token() {
    let text = instructions();
    for lon in LonAction::ALL {
        assert!(text.contains(&lon.token()), "{}", lon.token());
    }
    for lat in LatAction::ALL {
        assert!(text.contains(&lat.token()), "{}", lat.token());
    }
    insta::assert_snapshot!(text);
}
