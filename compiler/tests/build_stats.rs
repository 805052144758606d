//! `drklc build` and `drklc stats` on a copy of the starter rule base.

use assert_cmd::Command;
use drkl_owl::{read_components, Format};
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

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

#[test]
fn stats_json_has_the_table_iv_shape() {
    let dir = starter_copy();
    let assert = Command::cargo_bin("drklc")
        .expect("drklc binary")
        .args(["stats", "--format", "json"])
        .arg(dir.path())
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_slice(&assert.get_output().stdout).expect("one JSON object");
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
