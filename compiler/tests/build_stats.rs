//! `drklc build` and `drklc stats` on a copy of the starter rule base, and `drklc stats` on
//! a rule of its own.

mod support;

use assert_cmd::Command;
use drkl_owl::{read_components, Format};
use std::path::Path;
use support::{repo, temp_project};

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read dir") {
        let e = e.expect("entry");
        let target = to.join(e.file_name());
        if e.file_type().expect("file type").is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).expect("copy");
        }
    }
}

fn starter_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    for part in ["drkl.toml", "ontology", "rules"] {
        let from = repo().join("examples/starter").join(part);
        if from.is_dir() {
            copy_dir(&from, &dir.path().join(part));
        } else {
            std::fs::copy(&from, dir.path().join(part)).expect("copy drkl.toml");
        }
    }
    dir
}

#[test]
fn build_writes_the_three_owl_files_and_the_descriptions() {
    let dir = starter_copy();
    let out = dir.path().join("out");
    let assert = Command::cargo_bin("drklc")
        .expect("drklc binary")
        .arg("build")
        .arg(dir.path())
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("SWRL rules"), "{stderr}");

    let read = |name: &str, format| {
        let text = std::fs::read_to_string(out.join(name)).expect(name);
        read_components(&text, format).unwrap_or_else(|e| panic!("{name}: {e}"))
    };
    let ofn = read("drkg.ofn", Format::Functional);
    for (name, format) in [("drkg.owl", Format::RdfXml), ("drkg.nt", Format::NTriples)] {
        let other = read(name, format);
        let missing: Vec<&String> = ofn.iter().filter(|c| !other.contains(c)).collect();
        let extra: Vec<&String> = other.iter().filter(|c| !ofn.contains(c)).collect();
        assert!(
            missing.is_empty() && extra.is_empty(),
            "{name}: missing {missing:#?}, extra {extra:#?}"
        );
    }
    let rules = ofn.iter().filter(|c| c.starts_with("DLSafeRule(")).count();
    assert!(
        rules >= 5,
        "the starter has at least five DSL rules, found {rules}"
    );

    let json =
        std::fs::read_to_string(dir.path().join("descriptions/rules.json")).expect("rules.json");
    let descriptions: serde_json::Value = serde_json::from_str(&json).expect("valid JSON");
    assert_eq!(descriptions.as_array().map(|a| a.len()), Some(rules));
    assert!(dir.path().join("descriptions/rules.md").exists());
}

#[test]
fn build_refuses_a_rule_base_with_errors_and_writes_nothing() {
    let dir = starter_copy();
    std::fs::write(
        dir.path().join("rules/broken.drkl"),
        "module broken\n\nevent rule broken {\n    a: NoSuchClass\n} => NoSuchClass(a)\n",
    )
    .expect("write");
    let out = dir.path().join("out");
    Command::cargo_bin("drklc")
        .expect("drklc binary")
        .arg("build")
        .arg(dir.path())
        .arg("--out")
        .arg(&out)
        .assert()
        .code(1);
    assert!(!out.exists());
}

/// `drklc stats --format json` of the project in `dir`, which must succeed.
fn stats_json(dir: &Path) -> serde_json::Value {
    let out = Command::cargo_bin("drklc")
        .expect("drklc binary")
        .args(["stats", "--format", "json"])
        .arg(dir)
        .assert()
        .success();
    serde_json::from_slice(&out.get_output().stdout).expect("one JSON object")
}

#[test]
fn stats_json_has_the_table_iv_shape() {
    let dir = starter_copy();
    let v = stats_json(dir.path());
    let risk_rules = v["risk_rules"].as_u64().expect("risk_rules");
    assert!(v["total_rules"].as_u64().expect("total_rules") >= risk_rules);
    let cats = v["categories"].as_array().expect("categories");
    let sum: u64 = cats
        .iter()
        .map(|c| c["rules"].as_u64().expect("rules"))
        .sum();
    assert_eq!(sum, risk_rules);
    for c in cats {
        for k in ["vars", "atoms"] {
            let (min, max) = (c[k]["min"].as_u64().unwrap(), c[k]["max"].as_u64().unwrap());
            let mean = c[k]["mean"].as_f64().unwrap();
            assert!(min as f64 <= mean && mean <= max as f64, "{c}");
        }
        assert!(c["name"].is_string() && c["types"].as_u64().is_some());
    }
}

/// The starter ontology and one risk rule that divides by a `max`.
const MAX_HEADWAY_RULE: &str = r#"module closing

/// Time headway under which the rule fires.
const short_thw = 2 s source "test"

/// The headway to the lead at the larger of the two speeds is short.
risk rule short_headway
    type lead_vehicle_braking_risk
    category vehicle_interaction
    describe "{lead} ahead of {ego} at headway {thw}"
{
    ego: EgoVehicle
    lead: Vehicle
    now: CurrentFrame
    ahead_in_lane(lead @ now, ego @ now)
    let thw = gap_to_lead(ego @ now) / max(speed(ego @ now), speed(lead @ now))
    thw < short_thw
} => poses_risk_to(lead, ego)
"#;

fn max_headway_project() -> tempfile::TempDir {
    temp_project(&[("closing.drkl", MAX_HEADWAY_RULE)])
}

/// Table IV counts the rule as written. Atoms: EgoVehicle, Vehicle, ahead_in_lane, gap_to_lead,
/// two speeds, max, divide, lessThan (CurrentFrame, has_state and at_frame place things in
/// time). Vars: ego, lead, now, two states, gap, two speeds, the max and thw. The SWRL form
/// has nine atoms and nine variables more for the max's exact encoding, and a division guard.
#[test]
fn stats_count_a_max_as_one_atom_and_no_division_guard() {
    let dir = max_headway_project();
    let v = stats_json(dir.path());
    assert_eq!(
        v["categories"],
        serde_json::json!([{"name": "vehicle_interaction", "types": 1, "rules": 1,
            "vars": {"mean": 10.0, "min": 10, "max": 10},
            "atoms": {"mean": 9.0, "min": 9, "max": 9}}])
    );
    let text = Command::cargo_bin("drklc")
        .expect("drklc binary")
        .arg("stats")
        .arg(dir.path())
        .assert()
        .success();
    let text = String::from_utf8_lossy(&text.get_output().stdout).into_owned();
    assert!(
        text.ends_with(
            "Counted as written: a min or max is one atom and adds no variable (its SWRL \
             encoding: ten atoms, nine variables more).\n"
        ),
        "{text}"
    );
}

/// `drklc stats --help` says what the table counts.
#[test]
fn stats_help_defines_the_counts() {
    let help = Command::cargo_bin("drklc")
        .expect("drklc binary")
        .args(["stats", "--help"])
        .assert()
        .success();
    let help = String::from_utf8_lossy(&help.get_output().stdout).into_owned();
    for part in ["as written", "ten swrlb atoms", "`divisor != 0` guard"] {
        assert!(help.contains(part), "{part:?} missing from:\n{help}");
    }
}
