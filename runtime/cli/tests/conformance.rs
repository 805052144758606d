//! `drkl conformance`: the cases it writes are the runtime's own facts and closures (the same
//! bytes as `drkl facts` and `drkl closure`), bad input writes nothing, the harness's verdict is
//! the command's exit status (against a stand-in harness), and, where Pellet is installed
//! (tools/conformance/setup.sh), a real check of a bundled scene passes.

mod support;

use std::path::{Path, PathBuf};
use support::{drkl_cmd, drkl_ok, fails, root, run, stderr_of_failure, succeeds};

fn scene(name: &str) -> PathBuf {
    root().join("examples/scenes").join(name)
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `drkl conformance --cases-only -o OUT ARGS…`, which must succeed.
#[track_caller]
fn write_cases(out: &Path, args: &[&str]) {
    let mut all = vec!["conformance", "--cases-only", "-o", path(out)];
    all.extend_from_slice(args);
    drkl_ok(&all);
}

/// `drkl conformance --cases-only -o OUT ARGS…`, which must fail with status 1 (bad input); its
/// error output.
#[track_caller]
fn cases_error(out: &Path, args: &[&str]) -> String {
    let mut all = vec!["conformance", "--cases-only", "-o", path(out)];
    all.extend_from_slice(args);
    stderr_of_failure(&all)
}

const A: &str = "a1_lead_stopped_at_red.json";
const B: &str = "a3_slower_truck_ahead.json";

#[test]
fn cases_hold_the_runtimes_own_facts_and_closure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("conf");
    let (a, b) = (scene(A), scene(B));
    write_cases(&out, &[path(&a), path(&b)]);
    for f in ["drkg.owl", "drkg.nt", "drkg.ofn"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let heads: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("heads.json")).unwrap()).unwrap();
    assert!(heads.as_object().is_some_and(|h| !h.is_empty()));

    for (file, name) in [
        (&a, "scene-a1_lead_stopped_at_red"),
        (&b, "scene-a3_slower_truck_ahead"),
    ] {
        let case = out.join("cases").join(name);
        let facts = run(&["facts", path(file)]);
        let closure = run(&["closure", path(file), "--format", "json"]);
        assert_eq!(std::fs::read(case.join("facts.nt")).unwrap(), facts.stdout);
        assert_eq!(
            std::fs::read(case.join("closure.jsonl")).unwrap(),
            closure.stdout
        );
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(case.join("case.json")).unwrap())
                .unwrap();
        let id = drkl_scene::read_scene(file).unwrap().id;
        assert_eq!(meta["scene"], id.as_str());
        assert_eq!(
            meta["namespace"],
            format!("https://w3id.org/drkl/scene/{id}#").as_str()
        );
        assert_eq!(meta["consistent"], true);
        let lines = String::from_utf8(closure.stdout).unwrap().lines().count();
        assert!(meta["closure_facts"].as_u64().unwrap() as usize >= lines);
        // Every closure assertion has its rules on record (an asserted one an empty list).
        let derivations: serde_json::Map<String, serde_json::Value> =
            serde_json::from_str(&std::fs::read_to_string(case.join("derivations.json")).unwrap())
                .unwrap();
        assert_eq!(derivations.len(), lines);
    }

    // Adding one scene's cases keeps the cases already there.
    let c = scene("b2_cyclist_ahead_in_lane.json");
    write_cases(&out, &[path(&c)]);
    let mut cases: Vec<String> = std::fs::read_dir(out.join("cases"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    cases.sort();
    assert_eq!(
        cases,
        [
            "scene-a1_lead_stopped_at_red",
            "scene-a3_slower_truck_ahead",
            "scene-b2_cyclist_ahead_in_lane"
        ]
    );
}

/// `--max` picks scenes spread over a folder's sorted scenes (sidecars are not scenes).
#[test]
fn a_folder_gives_its_scenes_and_max_spreads_them() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("conf");
    let folder = root().join("examples/scenes");
    write_cases(&out, &["--max", "3", path(&folder)]);
    let mut all: Vec<String> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json") && !drkl_scene::is_sidecar(p))
        .map(|p| format!("scene-{}", p.file_stem().unwrap().to_string_lossy()))
        .collect();
    all.sort();
    let step = all.len() as f64 / 3.0;
    let expected: Vec<String> = (0..3)
        .map(|i| all[(i as f64 * step) as usize].clone())
        .collect();
    let mut cases: Vec<String> = std::fs::read_dir(out.join("cases"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    cases.sort();
    assert_eq!(cases, expected);
}

#[test]
fn bad_input_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("conf");

    // A bad scene among good ones: named, status 1, no folder.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{ \"version\": 1, ").unwrap();
    let err = cases_error(&out, &[path(&scene(A)), path(&bad)]);
    assert!(err.contains("bad.json"), "{err}");
    assert!(!out.exists());

    // Two scenes whose cases would share a folder.
    let other = dir.path().join("elsewhere");
    std::fs::create_dir(&other).unwrap();
    std::fs::copy(scene(A), other.join(A)).unwrap();
    let err = cases_error(&out, &[path(&scene(A)), path(&other.join(A))]);
    assert!(
        err.contains("would both be the case scene-a1_lead_stopped_at_red"),
        "{err}"
    );
    assert!(!out.exists());

    // A harness that is not there: the fix is named.
    let err = stderr_of_failure(&[
        "conformance",
        "-o",
        path(&out),
        "--harness",
        path(&dir.path().join("no_such.py")),
        path(&scene(A)),
    ]);
    assert!(err.contains("the Pellet harness is not there"), "{err}");
    assert!(err.contains("--cases-only"), "{err}");
}

/// The harness's files go through drkl's output checks and its atomic group write: a file
/// where the folder should be is refused by name before any scene is closed, and a case that
/// cannot be written leaves the folder as it was: no ontology, no half-written case, no
/// temporary file, and the older cases still there.
#[test]
fn the_harness_files_are_written_as_one_step() {
    let dir = tempfile::tempdir().unwrap();
    let names = |d: &Path| {
        let mut names: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };

    let file = dir.path().join("conf.txt");
    std::fs::write(&file, "not a folder").unwrap();
    let err = cases_error(&file, &[path(&scene(A))]);
    assert!(
        err.contains(&format!(
            "-o {}: a file of that name is in the way",
            file.display()
        )),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder");
    let below = file.join("conf");
    let err = cases_error(&below, &[path(&scene(A))]);
    assert!(err.contains("is a file, not a folder"), "{err}");

    // A folder where one file of B's case goes: A's case and the ontology are not written
    // either, and the case left from before stays.
    let out = dir.path().join("conf");
    let older = out.join("cases/test-left-from-before");
    std::fs::create_dir_all(&older).unwrap();
    std::fs::write(older.join("case.json"), "{}").unwrap();
    let blocked = out.join("cases/scene-a3_slower_truck_ahead/closure.jsonl");
    std::fs::create_dir_all(&blocked).unwrap();
    let err = stderr_of_failure(&[
        "conformance",
        "-o",
        path(&out),
        path(&scene(A)),
        path(&scene(B)),
    ]);
    assert!(
        err.contains(&format!(
            "{}: cannot write: a folder of that name is in the way",
            blocked.display()
        )),
        "{err}"
    );
    assert_eq!(names(&out), ["cases"]);
    assert_eq!(
        names(&out.join("cases")),
        ["scene-a3_slower_truck_ahead", "test-left-from-before"]
    );
    assert_eq!(names(blocked.parent().unwrap()), ["closure.jsonl"]);
    assert_eq!(
        std::fs::read_to_string(older.join("case.json")).unwrap(),
        "{}"
    );

    // Once the way is clear the same run writes everything.
    std::fs::remove_dir(&blocked).unwrap();
    write_cases(&out, &[path(&scene(A)), path(&scene(B))]);
    assert_eq!(
        names(&out),
        ["cases", "drkg.nt", "drkg.ofn", "drkg.owl", "heads.json"]
    );
    assert_eq!(
        names(&out.join("cases/scene-a3_slower_truck_ahead")),
        ["case.json", "closure.jsonl", "derivations.json", "facts.nt"]
    );
}

/// A stand-in harness (the real one's arguments, its verdict as its exit status): what it is
/// given, and its verdict passed on. Without --cases-only the folder's older cases go.
#[test]
fn the_harness_verdict_is_the_exit_status() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("conf");
    let stale = out.join("cases/test-left-from-before");
    std::fs::create_dir_all(&stale).unwrap();
    let harness = dir.path().join("stand_in.py");
    std::fs::write(
        &harness,
        r#"import json, os, sys
folder = sys.argv[1]
cases = sorted(os.listdir(os.path.join(folder, "cases")))
assert os.path.isfile(os.path.join(folder, "drkg.owl"))
assert sys.argv[sys.argv.index("--sample") + 1] == "5"
report = sys.argv[sys.argv.index("--report") + 1]
with open(report, "w") as f:
    json.dump({"cases": cases}, f)
verdict = int(os.environ["STAND_IN_VERDICT"])
print("stand-in: %d case(s), verdict %d" % (len(cases), verdict))
sys.exit(verdict)
"#,
    )
    .unwrap();
    let a = scene(A);
    let args = [
        "conformance",
        "-o",
        path(&out),
        "--python",
        "python3",
        "--harness",
        path(&harness),
        "--sample",
        "5",
        path(&a),
    ];
    let done = succeeds(drkl_cmd().args(args).env("STAND_IN_VERDICT", "0"));
    assert!(String::from_utf8_lossy(&done.stdout).contains("stand-in: 1 case(s), verdict 0"));
    let report = std::fs::read_to_string(out.join("report.json")).unwrap();
    assert_eq!(report, r#"{"cases": ["scene-a1_lead_stopped_at_red"]}"#);
    assert!(!stale.exists());

    let err = fails(drkl_cmd().args(args).env("STAND_IN_VERDICT", "1"));
    assert!(
        err.contains("the Pellet check failed (exit status 1)"),
        "{err}"
    );
}

/// The real check, where tools/conformance/setup.sh has made the .venv and Java is there
/// (tools/test-all.sh does both before the Rust tests): one bundled scene agrees with Pellet.
#[test]
fn a_bundled_scene_agrees_with_pellet() {
    let python = root().join(".venv/bin/python");
    let ready = python.is_file()
        && std::process::Command::new(&python)
            .args(["-c", "import owlready2"])
            .output()
            .is_ok_and(|o| o.status.success())
        && std::process::Command::new("java")
            .arg("-version")
            .output()
            .is_ok_and(|o| o.status.success());
    if !ready {
        eprintln!("skipped: no .venv with owlready2, or no java (run tools/conformance/setup.sh)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("conf");
    let done = drkl_ok(&["conformance", "-o", path(&out), path(&scene(A))]);
    let stdout = String::from_utf8_lossy(&done.stdout);
    assert!(
        stdout.contains("ok   scene-a1_lead_stopped_at_red"),
        "{stdout}"
    );
    assert!(
        stdout.contains("conformance: 2 passed, 0 failed"),
        "{stdout}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert!(report.is_object() || report.is_array(), "{report}");
}

/// `--rules` checks another rule base: its ontology and its interpreter's closure.
#[test]
fn another_rule_base_through_the_interpreter() {
    let dir = tempfile::tempdir().unwrap();
    let (starter, builtin) = (dir.path().join("starter"), dir.path().join("builtin"));
    let rules = root().join("examples/starter");
    let a = scene(A);
    write_cases(&starter, &["--rules", path(&rules), path(&a)]);
    write_cases(&builtin, &[path(&a)]);
    let closure = run(&[
        "closure",
        path(&a),
        "--format",
        "json",
        "--rules",
        path(&rules),
    ]);
    let case = starter.join("cases/scene-a1_lead_stopped_at_red");
    assert_eq!(
        std::fs::read(case.join("closure.jsonl")).unwrap(),
        closure.stdout
    );
    let meta = std::fs::read_to_string(case.join("case.json")).unwrap();
    assert!(meta.contains("reference interpreter"), "{meta}");
    // The starter's ontology is a smaller one than the repository's.
    let size = |d: &Path| std::fs::metadata(d.join("drkg.nt")).unwrap().len();
    assert!(size(&starter) < size(&builtin));
}
