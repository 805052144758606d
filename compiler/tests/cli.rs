//! The `drklc` binary: exit statuses and output (temp paths redacted).

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn drklc() -> Command {
    Command::cargo_bin("drklc").expect("drklc binary")
}

/// A project in a temp dir: the starter ontology plus the given rule files.
fn temp_project(rules: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(dir.path().join("ontology")).expect("mkdir");
    std::fs::create_dir_all(dir.path().join("rules")).expect("mkdir");
    std::fs::copy(
        repo().join("examples/starter/ontology/starter.ofn"),
        dir.path().join("ontology/starter.ofn"),
    )
    .expect("copy ontology");
    std::fs::write(
        dir.path().join("drkl.toml"),
        "[project]\nname = \"t\"\nontology = \"ontology\"\nrules = \"rules\"\n",
    )
    .expect("write drkl.toml");
    for (name, text) in rules {
        std::fs::write(dir.path().join("rules").join(name), text).expect("write rule file");
    }
    dir
}

fn redact(text: &[u8], dir: &Path) -> String {
    String::from_utf8_lossy(text).replace(&dir.display().to_string(), "[TMP]")
}

const DONE_WHEN: &str = include_str!("cases/done_when.drkl");

#[test]
fn check_starter_exits_0() {
    let out = drklc()
        .arg("check")
        .arg(repo().join("examples/starter"))
        .output()
        .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("6 rules, 2 tests; no problems"), "{stderr}");
}

#[test]
fn check_done_when_case_gives_three_errors_in_text() {
    let dir = temp_project(&[("copy.drkl", DONE_WHEN)]);
    let out = drklc().arg("check").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let stderr = redact(&out.stderr, dir.path());
    for code in ["error[E0101]", "error[E0301]", "error[E0401]"] {
        assert_eq!(stderr.matches(code).count(), 1, "{code} once in:\n{stderr}");
    }
    assert_eq!(stderr.matches("error[").count(), 3);
    insta::assert_snapshot!(stderr);
}

#[test]
fn check_done_when_case_gives_three_errors_in_json() {
    let dir = temp_project(&[("copy.drkl", DONE_WHEN)]);
    let out = drklc()
        .args(["check", "--message-format", "json"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stderr.is_empty(), "json mode prints nothing else");
    let stdout = redact(&out.stdout, dir.path());
    let records: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("one JSON object per line"))
        .collect();
    let codes: Vec<&str> = records
        .iter()
        .map(|r| r["code"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(codes, ["E0101", "E0301", "E0401"]);
    for r in &records {
        assert!(r["file"]
            .as_str()
            .is_some_and(|f| f.ends_with("rules/copy.drkl")));
        assert!(r["line"].as_u64().is_some() && r["column"].as_u64().is_some());
        assert!(r["start"].as_u64() < r["end"].as_u64());
    }
    insta::assert_snapshot!(stdout);
}

#[test]
fn check_rule_folder_finds_the_project_above() {
    let dir = temp_project(&[("copy.drkl", DONE_WHEN)]);
    let out = drklc()
        .arg("check")
        .arg(dir.path().join("rules"))
        .output()
        .expect("runs");
    // The ontology came from the drkl.toml above: only the three planted errors, no E0101 for
    // every class.
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr)
            .matches("error[")
            .count(),
        3
    );
}

#[test]
fn check_missing_path_exits_2() {
    let out = drklc()
        .args(["check", "/definitely/not/here"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    insta::assert_snapshot!(String::from_utf8_lossy(&out.stderr));
}

#[test]
fn check_bad_project_file_exits_2() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("drkl.toml"), "[project]\nrulez = 3\n").expect("write");
    let out = drklc().arg("check").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let stderr = redact(&out.stderr, dir.path());
    assert!(stderr.contains("is not a valid project file"), "{stderr}");
}

#[test]
fn usage_error_exits_2() {
    let out = drklc().arg("frobnicate").output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn explain_answers_for_every_documented_code() {
    let doc = std::fs::read_to_string(repo().join("docs/language.md")).expect("docs/language.md");
    let codes: Vec<&str> = doc
        .lines()
        .filter_map(|l| l.strip_prefix("| "))
        .filter_map(|l| l.split(' ').next())
        .filter(|c| c.len() == 5 && (c.starts_with('E') || c.starts_with('W')))
        .collect();
    assert!(
        codes.len() >= 25,
        "codes table of docs/language.md: {codes:?}"
    );
    for code in codes {
        let out = drklc().args(["explain", code]).output().expect("runs");
        assert_eq!(out.status.code(), Some(0), "explain {code}");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(text.starts_with(code), "{code}: {text}");
        assert!(
            text.contains("Example:") && text.contains("Fix:"),
            "{code}: {text}"
        );
    }
}

#[test]
fn explain_e0301() {
    let out = drklc().args(["explain", "e301"]).output().expect("runs");
    assert_eq!(out.status.code(), Some(0));
    insta::assert_snapshot!(String::from_utf8_lossy(&out.stdout));
}

#[test]
fn explain_unknown_code_exits_2() {
    let out = drklc().args(["explain", "E9999"]).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn fmt_check_reports_and_fmt_fixes() {
    let dir = temp_project(&[("a.drkl", "module a\nconst x=1 s source \"s\"\n")]);
    let out = drklc()
        .args(["fmt", "--check"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert!(redact(&out.stdout, dir.path()).contains("rules/a.drkl"));
    let out = drklc().arg("fmt").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let text = std::fs::read_to_string(dir.path().join("rules/a.drkl")).expect("read");
    assert_eq!(text, "module a\n\nconst x = 1 s source \"s\"\n");
    let out = drklc()
        .args(["fmt", "--check"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn fmt_leaves_files_with_syntax_errors_alone() {
    let broken = "module a\nevent rule r {\n";
    let dir = temp_project(&[("a.drkl", broken)]);
    let out = drklc().arg("fmt").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("rules/a.drkl")).expect("read"),
        broken
    );
}
