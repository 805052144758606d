//! The `drklc` binary: exit statuses and output (temp paths redacted).

mod support;

use assert_cmd::Command;
use std::path::Path;
use support::{repo, temp_project};

fn drklc() -> Command {
    Command::cargo_bin("drklc").expect("drklc binary")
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

/// Windows editors save UTF-8 with a byte-order mark: it is not text, so such a file checks
/// as without it (before, its first item was "unexpected `\u{FEFF}`"), and `fmt` keeps it. A
/// file in another encoding names its first bad byte's place and the fix.
#[test]
fn check_reads_a_byte_order_mark_and_names_a_file_that_is_not_utf8() {
    let dir = tempfile::tempdir().expect("temp dir");
    let bom = dir.path().join("bom.drkl");
    let text = "\u{FEFF}module a\n\nconst k = 2.0 m source \"a test\"\n";
    std::fs::write(&bom, text).expect("write");
    let out = drklc().arg("check").arg(&bom).output().expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        redact(&out.stderr, dir.path())
    );
    let out = drklc()
        .args(["fmt", "--check"])
        .arg(&bom)
        .output()
        .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "formatted as it stands, mark included"
    );

    let latin1 = dir.path().join("latin1.drkl");
    std::fs::write(&latin1, b"module a\n\n// caf\xe9\n").expect("write");
    let out = drklc().arg("check").arg(&latin1).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    insta::assert_snapshot!(redact(&out.stderr, dir.path()));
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

/// `drklc` with its stdout on /dev/full: the status and stderr.
fn into_full_disk(args: &[&str]) -> (Option<i32>, String) {
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let out = std::process::Command::new(assert_cmd::cargo::cargo_bin("drklc"))
        .args(args)
        .current_dir(repo())
        .stdout(full)
        .output()
        .expect("runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every subcommand that writes stdout reports a failed write as an I/O problem (status 2)
/// instead of panicking (status 101, "failed printing to stdout").
#[test]
fn stdout_on_a_full_disk_is_an_io_error() {
    let starter = repo().join("examples/starter");
    let starter = starter.to_str().expect("utf-8 path");
    let dir = temp_project(&[("copy.drkl", DONE_WHEN)]);
    let broken = dir.path().to_str().expect("utf-8 path");
    let messy = temp_project(&[("a.drkl", "module a\nconst x=1 s source \"s\"\n")]);
    let messy = messy.path().to_str().expect("utf-8 path");
    let commands: &[&[&str]] = &[
        &["fmt", "--check", messy],
        &["explain"],
        &["explain", "E0301"],
        &["stats", starter],
        &["stats", "--format", "json", starter],
        &["test", starter],
        &["graph", starter],
        &["graph", "--strata", starter],
        &["check", "--message-format", "json", broken],
        &["--help"],
    ];
    for args in commands {
        let (status, stderr) = into_full_disk(args);
        assert_eq!(status, Some(2), "{args:?}: {stderr}");
        assert_eq!(
            stderr, "error: <stdout>: cannot write: No space left on device (os error 28)\n",
            "{args:?}"
        );
    }
    let (_, stderr) = into_full_disk(&["explain"]);
    insta::assert_snapshot!(stderr);
}

/// `drklc graph | head -1`: the reader closes the pipe early; the rest of the output is
/// dropped quietly and the status is the command's own.
#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    for args in [&["graph"][..], &["graph", "--strata"], &["explain"]] {
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("drklc"))
            .args(args)
            .current_dir(repo())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .expect("runs");
        // Closed before or while drklc writes: the rule base's graph is larger than a pipe's
        // buffer (64 KiB), so the write fails either way.
        drop(child.stdout.take());
        let out = child.wait_with_output().expect("waits");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
        assert_eq!(stderr, "", "{args:?}");
    }
}

/// Parentheses 500 deep (the limit is 64) used to overflow the stack (status 134) in `check`,
/// `fmt --check` and `test`; now they are an E0002 error at the first pair past the limit.
#[test]
fn nesting_far_past_the_limit_is_an_error_not_a_crash() {
    let open = vec!["(".repeat(50); 10].join("\n        ");
    let close = vec![")".repeat(50); 10].join("\n        ");
    let rules = format!(
        "module deep\n\nconst slow = 2 m/s source \"test\"\n\n/// Deep.\nrisk rule deep_rule\n    \
         type lead_vehicle_braking_risk\n    category vehicle_interaction\n    describe \"{{p}} is slow\"\n\
         {{\n    p: Vehicle\n    ego: EgoVehicle\n    f: CurrentFrame\n    speed(p @ f) <= {open}slow{close}\n\
         }} => poses_risk_to(p, ego)\n"
    );
    let dir = temp_project(&[("deep.drkl", &rules)]);
    let mut outputs = Vec::new();
    for args in [&["check"][..], &["fmt", "--check"], &["test"]] {
        let out = drklc().args(args).arg(dir.path()).output().expect("runs");
        let stderr = redact(&out.stderr, dir.path());
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert_eq!(
            stderr.matches("error[E0002]").count(),
            1,
            "{args:?}: {stderr}"
        );
        outputs.push(format!("$ drklc {}\n{stderr}", args.join(" ")));
    }
    insta::assert_snapshot!(outputs.join("\n"));
}

/// A folder with a `dot` that behaves like Graphviz 2.43 on the full rule base: it writes part
/// of the SVG, prints its errors and fails.
fn failing_dot() -> tempfile::TempDir {
    use std::os::unix::fs::PermissionsExt;
    let bin = tempfile::tempdir().expect("temp dir");
    let script = "#!/bin/sh\n# dot -Tsvg DOT -o SVG\nprintf '<svg partial' > \"$4\"\n\
                  echo 'Error: trouble in init_rank' >&2\n\
                  for i in 1 2 3 4 5 6; do printf '\\t%%0 %s\\n' $i >&2; done\n\
                  echo 'Error: lost p159 p20 edge' >&2\necho 'Error: lost p66 p51 edge' >&2\n\
                  echo 'Error: lost p64 p50 edge' >&2\nexit 1\n";
    let path = bin.path().join("dot");
    std::fs::write(&path, script).expect("write dot");
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    bin
}

/// When Graphviz fails, the DOT stays, no partial SVG is left, and the message says how to draw
/// the graph another way (status 2).
#[test]
fn graph_leaves_no_partial_svg_when_dot_fails() {
    let bin = failing_dot();
    let out_dir = tempfile::tempdir().expect("temp dir");
    let out = drklc()
        .args(["graph", "-o"])
        .arg(out_dir.path().join("g.dot"))
        .arg(repo().join("examples/starter"))
        .env("PATH", bin.path())
        .output()
        .expect("runs");
    let stderr = redact(&out.stderr, out_dir.path());
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    let left: Vec<String> = std::fs::read_dir(out_dir.path())
        .expect("read dir")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["g.dot"], "only the DOT is left");
    let dot = std::fs::read_to_string(out_dir.path().join("g.dot")).expect("DOT");
    assert!(dot.starts_with("digraph drkl_rules {") && dot.ends_with("}\n"));
    insta::assert_snapshot!(stderr);
}

/// `-o` never overwrites the project's own files; `-o NAME.svg` writes NAME.dot beside it.
#[test]
fn graph_output_paths() {
    let dir = temp_project(&[("a.drkl", "module a\n")]);
    let rules = dir.path().join("rules/a.drkl");
    for target in [
        rules.clone(),
        dir.path().join("drkl.toml"),
        dir.path().join("ontology/starter.ofn"),
        dir.path().join("rules/../rules/a.drkl"),
        dir.path().join("rules/new.drkl"),
    ] {
        let before = std::fs::read_dir(dir.path().join("rules"))
            .expect("rules")
            .count();
        let out = drklc()
            .args(["graph", "-o"])
            .arg(&target)
            .arg(dir.path())
            .output()
            .expect("runs");
        let stderr = redact(&out.stderr, dir.path());
        assert_eq!(out.status.code(), Some(2), "{}: {stderr}", target.display());
        assert!(stderr.starts_with("error: `-o [TMP]/"), "{stderr}");
        let after = std::fs::read_dir(dir.path().join("rules"))
            .expect("rules")
            .count();
        assert_eq!(before, after, "nothing written");
    }
    assert_eq!(
        std::fs::read_to_string(&rules).expect("rules"),
        "module a\n"
    );
    let out = drklc()
        .args(["graph", "-o"])
        .arg(&rules)
        .arg(dir.path())
        .output()
        .expect("runs");
    insta::assert_snapshot!(redact(&out.stderr, dir.path()));

    // Without Graphviz on the PATH: the DOT is written, the SVG noted as skipped.
    let empty = tempfile::tempdir().expect("temp dir");
    let out_dir = tempfile::tempdir().expect("temp dir");
    let out = drklc()
        .args(["graph", "-o"])
        .arg(out_dir.path().join("g.svg"))
        .arg(dir.path())
        .env("PATH", empty.path())
        .output()
        .expect("runs");
    let stderr = redact(&out.stderr, out_dir.path());
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.starts_with("wrote [TMP]/g.dot ("), "{stderr}");
    assert!(
        stderr.ends_with("\nnote: Graphviz `dot` is not installed; no SVG written\n"),
        "{stderr}"
    );
    assert!(out_dir.path().join("g.dot").is_file());
}

/// With Graphviz installed (2.43 here), the full rule base draws: its DOT asks for `newrank`,
/// without which `dot` fails with "trouble in init_rank".
#[test]
fn graph_of_the_rule_base_renders_with_graphviz() {
    if std::process::Command::new("dot")
        .arg("-V")
        .output()
        .is_err()
    {
        eprintln!("skipped: Graphviz `dot` is not installed");
        return;
    }
    let out_dir = tempfile::tempdir().expect("temp dir");
    let out = drklc()
        .args(["graph", "-o"])
        .arg(out_dir.path().join("g.svg"))
        .current_dir(repo())
        .output()
        .expect("runs");
    let stderr = redact(&out.stderr, out_dir.path());
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let svg = std::fs::read_to_string(out_dir.path().join("g.svg")).expect("SVG");
    assert!(svg.trim_end().ends_with("</svg>"));
    assert!(out_dir.path().join("g.dot").is_file());
}

/// A folder without rule files or a file that is not one is a usage error (status 2) naming
/// the path, for every command that reads rules; not "checked 0 files; no problems".
#[test]
fn a_path_without_rule_files_is_an_error() {
    let empty = tempfile::tempdir().expect("temp dir");
    let json = empty.path().join("scene.json");
    let mut messages = Vec::new();
    for command in ["check", "test", "build", "fmt", "stats", "graph"] {
        let out = drklc()
            .arg(command)
            .arg(empty.path())
            .output()
            .expect("runs");
        let stderr = redact(&out.stderr, empty.path());
        assert_eq!(out.status.code(), Some(2), "{command}: {stderr}");
        assert!(
            stderr.contains("`[TMP]` holds no .drkl file"),
            "{command}: {stderr}"
        );
        messages.push(format!("$ drklc {command} [TMP]\n{stderr}"));
    }
    std::fs::write(&json, "{}").expect("write");
    let out = drklc().arg("check").arg(&json).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    messages.push(format!(
        "$ drklc check [TMP]/scene.json\n{}",
        redact(&out.stderr, empty.path())
    ));
    // A project whose rule folder is empty.
    let dir = temp_project(&[]);
    let out = drklc().arg("check").arg(dir.path()).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    messages.push(format!(
        "$ drklc check [TMP]\n{}",
        redact(&out.stderr, dir.path())
    ));
    insta::assert_snapshot!(messages.join("\n"));
}

/// A `--filter` that matches no test is a usage error (2), not "0 passed".
#[test]
fn a_test_filter_that_matches_nothing_is_an_error() {
    let out = drklc()
        .args(["test", "--filter", "no_such_test_name"])
        .arg(repo().join("examples/starter"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--filter no_such_test_name: no test's name contains it"),
        "{err}"
    );
    let out = drklc()
        .args(["test", "--filter", "hard_braking"])
        .arg(repo().join("examples/starter"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
}

/// `drklc test --format json|junit`: stdout is the report alone (a warning goes to stderr),
/// the exit status says whether every test passed.
#[test]
fn test_reports_in_json_and_junit_keep_stdout_for_the_report() {
    let rules = r#"module m

event rule hard_braking {
    a: TrafficParticipant
    f: Frame
    acceleration(a @ f) < -4 m/s^2
} => HardBraking(a @ f)

event rule never_fires {
    a: TrafficParticipant
    f: Frame
    acceleration(a @ f) < -4 m/s^2
    acceleration(a @ f) > 0 m/s^2
} => HardBraking(a @ f)

test brakes {
    facts {
        car1: Car
        f0: CurrentFrame
        car1 @ f0 { acceleration = -5 m/s^2 }
    }
    expect HardBraking(car1 @ f0) by hard_braking
}

test does_not_brake {
    facts {
        car2: Car
        f0: CurrentFrame
        car2 @ f0 { acceleration = -1 m/s^2 }
    }
    expect HardBraking(car2 @ f0)
}
"#;
    let dir = temp_project(&[("events.drkl", rules)]);
    let out = drklc()
        .args(["test", "--format", "json"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1), "a test failed");
    let doc: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("stdout is one JSON document");
    assert_eq!(
        (doc["passed"].as_u64(), doc["failed"].as_u64()),
        (Some(1), Some(1))
    );
    assert_eq!(
        doc["tests"][1]["failures"][0]["why_not"][0]["rule"],
        "hard_braking"
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("W0104"),
        "the rule that never fires warns on stderr: {err}"
    );

    // With --message-format json the warning is a JSON line, still on stderr.
    let out = drklc()
        .args(["test", "--format", "json", "--message-format", "json"])
        .arg(dir.path())
        .output()
        .expect("runs");
    serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("one JSON document");
    let err = String::from_utf8_lossy(&out.stderr);
    let line: serde_json::Value =
        serde_json::from_str(err.lines().next().expect("a line")).expect("a JSON line");
    assert_eq!(line["code"], "W0104");

    let out = drklc()
        .args(["test", "--format", "junit"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let xml = String::from_utf8_lossy(&out.stdout);
    assert!(xml.starts_with("<?xml"), "{xml}");
    assert!(
        xml.contains(r#"<testsuites name="drklc test" tests="2" failures="1" errors="0">"#),
        "{xml}"
    );
    assert!(xml.contains(r#"<testcase name="does_not_brake""#), "{xml}");

    let out = drklc()
        .args(["test", "--format", "junit", "--coverage"])
        .arg(dir.path())
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--coverage has no place in JUnit XML"));
}

/// `drklc test --coverage` names what no test provides in the rules' own terms: a data value
/// as the rule writes it (`yaw_rate(a @ f)`), a state as `a @ f`, never the lowering's
/// variables.
#[test]
fn coverage_names_missing_facts_as_the_rules_write_them() {
    let out = drklc()
        .args(["test", "--coverage"])
        .arg(repo().join("examples/starter"))
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("never fired: turning (")
            && text.contains("no test has facts for yaw_rate(a @ f)\n"),
        "{text}"
    );
    assert!(
        text.contains("no test has facts for Lane(l), in_lane(a @ f, l), in_lane(b @ f, l)"),
        "{text}"
    );
    assert!(!text.contains('?'), "no IR variable: {text}");
}
