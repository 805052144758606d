//! The `drkl` binary end to end: outputs, bad input (exit 1, a message naming the file, no
//! half-written output), the subcommands, and the generated reasoner agreeing with the
//! reference interpreter (`--rules`) on the bundled example scenes.

mod support;

use std::path::{Path, PathBuf};
use support::{copy_dir, drkl_cmd, drkl_ok, minimal, root, run, stderr_of_failure, stdout_of};

#[test]
fn reason_json_has_events_and_risks() {
    let text = stdout_of(&["reason", minimal().to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["events"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e["event"] == "HardBraking" && e["entity"] == "car_7"));
    let risks = v["risks"].as_array().unwrap();
    assert!(risks.iter().any(|r| r["source"] == "car_7"
        && r["target"] == "ego"
        && r["risk_type"] == "lead_vehicle_braking_risk"));
    for r in risks {
        assert!(
            !r["description"].as_str().unwrap().contains('{'),
            "unrendered placeholder: {r}"
        );
        assert_eq!(r["chain"].as_array().unwrap().last().unwrap(), &r["rule"]);
    }
}

#[test]
fn reason_text_with_explain_draws_trees() {
    let text = stdout_of(&[
        "reason",
        minimal().to_str().unwrap(),
        "--format",
        "text",
        "--explain",
    ]);
    assert!(text.contains("why poses_risk_to(car_7, ego):"), "{text}");
    assert!(text.contains("[asserted]"));
}

/// `--why-not RULE`: a rule that fires says so; one that concludes nothing says where it stops
/// matching the scene, with the values there, in text and in JSON; an unknown rule is an error
/// that suggests the nearest name, before the scene is read.
#[test]
fn reason_why_not_says_where_a_silent_rule_stops() {
    let scene = minimal();
    let scene = scene.to_str().unwrap();
    let text = stdout_of(&[
        "reason",
        scene,
        "--format",
        "text",
        "--why-not",
        "lead_vehicle_hard_braking",
        "--why-not",
        "red_light_not_braking",
    ]);
    assert!(
        text.contains("why not: `lead_vehicle_hard_braking` fires in this scene"),
        "{text}"
    );
    assert!(
        text.contains(
            "why not: `red_light_not_braking` fails at `distance < v_ego * 3` \
             (distance is 45.75 m, v_ego * 3 is 30 m)"
        ),
        "{text}"
    );

    let json = stdout_of(&["reason", scene, "--why-not", "red_light_not_braking"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let w = &v["why_not"][0];
    assert_eq!(w["rule"], "red_light_not_braking");
    assert_eq!(w["fires"], false);
    assert_eq!(w["fails_at"], "distance < v_ego * 3");
    assert!(w["held"].as_u64().unwrap() > 0);
    // Without the option the JSON is the evidence alone.
    let plain: serde_json::Value = serde_json::from_str(&stdout_of(&["reason", scene])).unwrap();
    assert!(plain.get("why_not").is_none() && plain.get("explanations").is_none());

    let err = stderr_of_failure(&[
        "reason",
        "/no/such/scene.json",
        "--why-not",
        "lead_hard_braking",
    ]);
    assert!(
        err.contains("no rule `lead_hard_braking`: did you mean `lead_vehicle_hard_braking`?"),
        "{err}"
    );
}

#[test]
fn reason_writes_the_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("z.json");
    stdout_of(&[
        "reason",
        minimal().to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["scene"], "minimal");
    // No temporary file is left beside it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn bad_scenes_exit_1_naming_the_file_and_leave_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("malformed.json", "{ \"version\": 1, ".to_string()),
        (
            "unknown_category.json",
            std::fs::read_to_string(minimal())
                .unwrap()
                .replace("\"car\"", "\"tank\""),
        ),
        (
            "out_of_order.json",
            std::fs::read_to_string(minimal())
                .unwrap()
                .replace("\"t\": 1.0", "\"t\": 0.2"),
        ),
    ];
    let mut messages = String::new();
    for (name, text) in cases {
        let scene = dir.path().join(name);
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join(format!("{name}.out"));
        let err = stderr_of_failure(&[
            "reason",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(err.contains(name), "{err}");
        assert!(!out.exists(), "an output was written for a bad scene");
        messages.push_str(&err.replace(dir.path().to_str().unwrap(), "<dir>"));
    }
    let missing = stderr_of_failure(&["reason", "/nonexistent/scene.json"]);
    messages.push_str(&missing);
    insta::assert_snapshot!(messages);
}

#[test]
fn prompt_modes() {
    let scene = minimal();
    let s = scene.to_str().unwrap();
    let none = stdout_of(&["prompt", s, "--mode", "none"]);
    assert!(
        !none.contains("risk evidence") && none.contains("<plan>"),
        "{none}"
    );
    let both = stdout_of(&["prompt", s, "--mode", "both"]);
    assert!(
        both.contains("Scene-grounded risk evidence") && both.contains("car 7 poses a risk to ego")
    );
    let retrieved = stdout_of(&[
        "prompt",
        s,
        "--mode",
        "retrieved",
        "--retrieved",
        "lead_vehicle_hard_braking",
    ]);
    assert!(retrieved.contains("Retrieved risk rules"));
    let err = stderr_of_failure(&["prompt", s, "--mode", "retrieved"]);
    assert!(err.contains("--retrieved"), "{err}");
    let err = stderr_of_failure(&[
        "prompt",
        s,
        "--mode",
        "retrieved",
        "--retrieved",
        "no_such_rule",
    ]);
    assert!(err.contains("no_such_rule"), "{err}");
}

#[test]
fn facts_as_ntriples_and_closure_as_json_lines() {
    let s = minimal();
    let nt = stdout_of(&["facts", s.to_str().unwrap()]);
    assert!(nt.lines().all(|l| l.ends_with(" .")), "not N-Triples");
    assert!(nt.contains("drkg#EgoVehicle>"));
    assert!(nt.contains("drkg#acceleration>"));
    let jl = stdout_of(&["closure", s.to_str().unwrap(), "--format", "json"]);
    let mut kinds = std::collections::BTreeSet::new();
    for line in jl.lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        kinds.insert(v["kind"].as_str().unwrap().to_string());
        assert!(v["subject"].is_string() && v["predicate"].is_string());
    }
    assert_eq!(
        kinds.into_iter().collect::<Vec<_>>(),
        ["class", "data", "object"]
    );
    assert!(jl.contains("poses_risk_to"));
}

#[test]
fn import_highway_env_and_reason_over_it() {
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("runtime/scene/tests/fixtures/highway.jsonl");
    let out = dir.path().join("scenes");
    drkl_ok(&[
        "import",
        "highway-env",
        log.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--every",
        "2",
    ]);
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "highway-0004.json",
            "highway-0006.json",
            "highway-0008.json"
        ]
    );
    stdout_of(&["reason", out.join("highway-0004.json").to_str().unwrap()]);
}

/// `--driving-side` states the side on every imported scene, in place of the importer's own
/// reading (highway-env: right, left unstated), and the adapter's kerb side follows it.
#[test]
fn import_driving_side_overrides_the_importers_reading() {
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("runtime/scene/tests/fixtures/highway.jsonl");
    let side_of = |args: &[&str]| -> (serde_json::Value, String) {
        let out = dir.path().join(format!("scene-{}.json", args.len()));
        let mut cmd = vec!["import", "highway-env", log.to_str().unwrap(), "-o"];
        cmd.push(out.to_str().unwrap());
        cmd.extend_from_slice(args);
        drkl_ok(&cmd);
        let scene: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let facts = stdout_of(&["facts", out.to_str().unwrap()]);
        (scene["driving_side"].clone(), facts)
    };
    let (unstated, facts) = side_of(&[]);
    assert!(unstated.is_null(), "{unstated}");
    assert!(facts.contains("#RightHandTrafficFrame>"), "{facts}");
    let (left, facts) = side_of(&["--driving-side", "left"]);
    assert_eq!(left, "left");
    assert!(facts.contains("#LeftHandTrafficFrame>"), "{facts}");
    assert!(!facts.contains("#RightHandTrafficFrame>"), "{facts}");
    let bad = drkl_cmd()
        .args(["import", "highway-env", log.to_str().unwrap(), "-o"])
        .arg(dir.path().join("x.json"))
        .args(["--driving-side", "middle"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("middle"));
    assert!(!dir.path().join("x.json").exists());
}

/// A scene id comes from the input (here a nuReasoning clip token), so the file it names is
/// kept inside the output folder; a failed multi-scene import leaves no folder behind.
#[test]
fn import_keeps_untrusted_ids_inside_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = root().join("runtime/scene/tests/fixtures/nureasoning_clip.json");
    let mut clip: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture).unwrap()).unwrap();
    clip["clip_token"] = "../escape/clip".into();
    let input = dir.path().join("clip.json");
    std::fs::write(&input, clip.to_string()).unwrap();
    let out = dir.path().join("nested/scenes");
    std::fs::create_dir_all(&out).unwrap();
    let args = |out: &Path| {
        [
            "import".to_string(),
            "nureasoning".into(),
            input.to_str().unwrap().into(),
            "-o".into(),
            out.to_str().unwrap().into(),
            "--every".into(),
            "2".into(),
        ]
    };
    drkl_ok(&args(&out));
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.is_empty());
    for n in &names {
        assert!(n.starts_with("scene.._escape_clip-"), "{n}");
    }
    assert!(!dir.path().join("nested/escape").exists());
    // Each written scene keeps its id and reads back.
    let first = drkl_scene::read_scene(&out.join(&names[0])).unwrap();
    assert!(first.id.starts_with("../escape/clip-"), "{}", first.id);

    // A folder the import cannot write into: the error names it, and a folder the import
    // created is gone again.
    let blocked = dir.path().join("blocked");
    std::fs::write(&blocked, "a file, not a folder").unwrap();
    let inner = blocked.join("scenes");
    let err = stderr_of_failure(&args(&inner));
    assert!(err.contains("blocked"), "{err}");
    assert!(!inner.exists());

    // A write that fails in a folder that was already there: no file there changes, an
    // older scene of the same name included, and none of this run's scenes is left.
    let mut names = names;
    names.sort();
    let partial = dir.path().join("partial");
    let in_the_way = partial.join(names.last().unwrap());
    std::fs::create_dir_all(in_the_way.join("keep")).unwrap();
    let older = partial.join(&names[0]);
    std::fs::write(&older, "an older scene").unwrap();
    let err = stderr_of_failure(&args(&partial));
    assert!(err.contains("a folder of that name is in the way"), "{err}");
    let mut left: Vec<String> = std::fs::read_dir(&partial)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, [names[0].clone(), names.last().unwrap().clone()]);
    assert_eq!(std::fs::read_to_string(&older).unwrap(), "an older scene");
    assert!(in_the_way.join("keep").is_dir());
}

#[test]
fn import_commonroad_when_the_data_is_there() {
    let data = root().join("../shared/data/commonroad/OSC_CutIn-1_2_T-1.xml");
    if !data.is_file() {
        eprintln!("skipped: ../shared/data/commonroad is absent");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cutin.json");
    drkl_ok(&[
        "import",
        "commonroad",
        data.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--at",
        "40",
    ]);
    let scene = drkl_scene::read_scene(&out).unwrap();
    assert_eq!(scene.current_frame, 40);
    stdout_of(&["reason", out.to_str().unwrap()]);
    let bad = dir.path().join("bad.xml");
    std::fs::write(&bad, "<commonRoad><lanelet id=\"1\"></commonRoad>").unwrap();
    let err = stderr_of_failure(&[
        "import",
        "commonroad",
        bad.to_str().unwrap(),
        "-o",
        dir.path().join("x.json").to_str().unwrap(),
    ]);
    assert!(err.contains("bad.xml"), "{err}");
}

fn copy_scenes(to: &Path, names: &[&str]) {
    for n in names {
        std::fs::copy(root().join("examples/scenes").join(n), to.join(n)).unwrap();
    }
}

/// `drkl batch INPUT --out OUT` and then `extra`.
fn batch_args<'a>(input: &'a Path, out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec![
        "batch",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    args
}

/// The `summary.json` a batch wrote into `out`.
fn summary_of(out: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn batch_reports_bad_scenes_and_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    copy_scenes(
        &input,
        &[
            "a2_lead_hard_braking.json",
            "a2_lead_hard_braking.expect.json",
            "c1_overspeed.json",
        ],
    );
    std::fs::write(input.join("broken.json"), "{").unwrap();
    let out = dir.path().join("out");
    let o = run(&batch_args(&input, &out, &["--jobs", "2"]));
    assert_eq!(o.status.code(), Some(1));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(table.contains("overspeed_risk"), "{table}");
    assert!(table.contains("3 scene(s): 2 ok, 1 failed"), "{table}");
    assert!(table.contains("broken.json"));
    assert!(out.join("a2_lead_hard_braking.evidence.json").is_file());
    assert!(out.join("c1_overspeed.evidence.json").is_file());
    assert!(!out.join("broken.evidence.json").exists());
    let summary = summary_of(&out);
    assert_eq!(summary["ok"], 2);
    assert_eq!(summary["risk_types"]["overspeed_risk"]["scenes"], 1);
}

/// `batch --why-not RULE`: per rule, the scenes it fires in and, over the others, the
/// condition it stops at, in the table and in `summary.json`; without the option the summary
/// has no `why_not`.
#[test]
fn batch_why_not_counts_where_a_rule_stops() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    copy_scenes(&input, &["a2_lead_hard_braking.json", "c1_overspeed.json"]);
    let out = dir.path().join("out");
    let o = run(&batch_args(
        &input,
        &out,
        &["--why-not", "lead_vehicle_hard_braking"],
    ));
    assert_eq!(o.status.code(), Some(0));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains(
            "why not `lead_vehicle_hard_braking`: fires in 1 of 2 scene(s); in the others it \
             stops at\n       1  lead_of(lead @ now, ego @ now)\n"
        ),
        "{table}"
    );
    let summary = summary_of(&out);
    let w = &summary["why_not"]["lead_vehicle_hard_braking"];
    assert_eq!(w["fires"], 1);
    assert_eq!(w["stops_at"]["lead_of(lead @ now, ego @ now)"], 1);

    let o = run(&batch_args(&input, &out, &[]));
    assert_eq!(o.status.code(), Some(0));
    let summary = summary_of(&out);
    assert!(summary.get("why_not").is_none(), "{summary}");
}

/// The evidence files are written by writer threads of their own, behind a bounded queue:
/// with more scenes than the queue holds, every file still lands, and a write that fails (the
/// evidence path is a folder) is that scene's failure while the rest go on.
#[test]
fn batch_writers_keep_up_and_report_a_failed_write() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let n = 90;
    for i in 0..n {
        std::fs::copy(minimal(), scenes.join(format!("s{i:02}.json"))).unwrap();
    }
    let out = dir.path().join("out");
    std::fs::create_dir_all(out.join("s07.evidence.json")).unwrap();
    let o = run(&batch_args(&scenes, &out, &["--jobs", "2"]));
    assert_eq!(o.status.code(), Some(1));
    let summary = summary_of(&out);
    assert_eq!(summary["scenes"], n);
    assert_eq!(summary["ok"], n - 1);
    let failed = &summary["failed"];
    assert_eq!(failed.as_array().unwrap().len(), 1, "{failed}");
    assert!(
        failed[0]["file"].as_str().unwrap().ends_with("s07.json"),
        "{failed}"
    );
    for i in (0..n).filter(|&i| i != 7) {
        let evidence = out.join(format!("s{i:02}.evidence.json"));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&evidence).unwrap()).unwrap();
        assert!(v.get("risks").is_some(), "{}", evidence.display());
    }
    assert!(out.join("s07.evidence.json").is_dir());
    // No temporary file is left beside the outputs.
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// `--rules` runs the repository's rule base through the reference interpreter: on every
/// bundled example scene it must find exactly the risks the generated reasoner finds.
#[test]
fn interpreter_and_generated_reasoner_agree_on_the_examples() {
    let dir = root().join("examples/scenes");
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.to_string_lossy().ends_with(".json") && !p.to_string_lossy().ends_with(".expect.json")
        })
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 30);
    let project = root().join("drkl.toml");
    let risks = |args: &[&str]| -> Vec<(String, String, String)> {
        let v: serde_json::Value = serde_json::from_str(&stdout_of(args)).unwrap();
        v["risks"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["source"].to_string(),
                    r["rule"].to_string(),
                    r["description"].to_string(),
                )
            })
            .collect()
    };
    // A handful keeps the test fast; batch-level agreement is the conformance suite's job.
    for s in scenes.iter().step_by(6) {
        let s = s.to_str().unwrap();
        assert_eq!(
            risks(&["reason", s]),
            risks(&["reason", s, "--rules", project.to_str().unwrap()]),
            "{s}"
        );
    }
}

#[test]
fn schema_prints_the_checked_in_schema() {
    let text = stdout_of(&["schema"]);
    assert_eq!(
        text,
        std::fs::read_to_string(root().join("docs/scene.schema.json")).unwrap()
    );
}

/// Every CommonRoad scenario of the shared data imports and reasons end to end (adapter,
/// generated reasoner, evidence) without error.
#[test]
fn every_commonroad_scenario_reasons_end_to_end() {
    let dir = root().join("../shared/data/commonroad");
    if !dir.is_dir() {
        eprintln!("skipped: ../shared/data/commonroad is absent");
        return;
    }
    let p = drkl::Pipeline::generated();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|f| f.extension().is_some_and(|x| x == "xml"))
        .collect();
    files.sort();
    for f in files {
        let name = f.display().to_string();
        let text = std::fs::read_to_string(&f).unwrap();
        let scene =
            drkl_scene::import::import_commonroad(&text, &name, &Default::default()).unwrap();
        let out = p.reason(&scene, &name).unwrap_or_else(|e| panic!("{e}"));
        assert!(out.warnings.is_empty(), "{:?}", out.warnings);
        assert!(out.closure.is_consistent(), "{name}: inconsistent closure");
        assert!(!out.ir_facts.is_empty());
    }
}

#[test]
fn statistics_measure_the_closure_predicate_by_predicate() {
    let scene = root().join("examples/scenes/a5_cut_in.json");
    let scene = scene.to_str().unwrap();
    let out = drkl_ok(&["statistics", scene]);
    let stats: drkl_ir::statistics::Statistics = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(stats.scenes, 1);
    // Two participants: the plans would be fitted to a small scene, which is said.
    let warning = String::from_utf8_lossy(&out.stderr);
    assert!(warning.contains("2.0 participants on average"), "{warning}");
    // Against the closure itself: rows per predicate, and distinct values per column.
    let closure = stdout_of(&["closure", scene, "--format", "text"]);
    let rows_of = |pred: &str| -> Vec<Vec<String>> {
        closure
            .lines()
            .filter_map(|l| l.strip_prefix(&format!("{pred}(")))
            .map(|args| {
                args.trim_end_matches(')')
                    .split(", ")
                    .map(str::to_string)
                    .collect()
            })
            .collect()
    };
    for pred in [
        "has_state",
        "at_frame",
        "in_lane",
        "ahead_of",
        "Car",
        "State",
    ] {
        let rows = rows_of(pred);
        assert!(!rows.is_empty(), "{pred} has rows in this scene");
        let size = &stats.predicates[pred];
        assert_eq!(size.rows, rows.len() as f64, "{pred}");
        for (c, d) in size.distinct.iter().enumerate() {
            let distinct: std::collections::BTreeSet<&String> =
                rows.iter().map(|r| &r[c]).collect();
            assert_eq!(*d, distinct.len() as f64, "{pred} column {c}");
        }
    }
    // Every predicate of the rule base is listed, so that a later check can tell stale files.
    assert_eq!(
        stats.predicates.len(),
        drkl_reasoner::rule_base().predicates.len()
    );
    // Generated scenes, and folders; with nothing to measure, a clear error.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stats.json");
    let run = drkl_ok(&[
        "statistics",
        "--synthetic",
        "2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let synthetic: drkl_ir::statistics::Statistics =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(synthetic.scenes, 2);
    assert!(
        synthetic.about.contains("--synthetic 2"),
        "{}",
        synthetic.about
    );
    // The ego, 30 agents and the traffic light each have states.
    assert_eq!(synthetic.predicates["has_state"].distinct[0], 32.0);
    // A folder without scenes is an error naming it (it would add nothing without a word),
    // as in `drkl conformance`.
    let empty = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(&["statistics", empty.path().to_str().unwrap()]);
    assert!(
        err.contains(&format!(
            "{}: the folder holds no scene (*.json) files",
            empty.path().display()
        )),
        "{err}"
    );
}

/// `/dev/full` as stdout, where the system has one.
fn dev_full() -> Option<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .ok()
}

/// Writes `(path, bytes)` files, folders made as needed.
fn write_files(files: &[(PathBuf, Vec<u8>)]) {
    for (path, bytes) in files {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
}

/// A few scenes with logged 5-s futures (the planner's held-out synthetic scenes).
fn scenes_with_futures(dir: &Path, count: usize) -> PathBuf {
    let scenes = dir.join("futures");
    write_files(&drkl_planner::command::train::synthetic_files(&scenes, 1, count).unwrap());
    scenes
}

/// A reader that closes the pipe early (`drkl facts S | head`) ends the output quietly: exit 0,
/// nothing on stderr (the facts of a scene are more than a pipe holds, so the write fails).
#[test]
fn a_closed_stdout_pipe_ends_quietly() {
    let scene = root().join("examples/scenes/d4_paper_hidden_pedestrian.json");
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("drkl"))
        .arg("facts")
        .arg(&scene)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// stdout that cannot be written: every command reports it (exit 1, naming `<stdout>`)
/// instead of panicking (exit 101).
#[test]
fn a_full_stdout_is_an_error_not_a_panic() {
    let Some(_) = dev_full() else {
        eprintln!("skipped: no /dev/full");
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scenes = scenes_with_futures(d, 2);
    let s = minimal();
    let cases: Vec<Vec<String>> = vec![
        vec![
            "batch".into(),
            scenes.display().to_string(),
            "--out".into(),
            d.join("batch").display().to_string(),
        ],
        vec![
            "plan".into(),
            s.display().to_string(),
            "-o".into(),
            d.join("p.json").display().to_string(),
        ],
        vec![
            "eval".into(),
            "planning".into(),
            scenes.display().to_string(),
            "--all".into(),
        ],
        vec![
            "train-planner".into(),
            "--synthetic".into(),
            "4".into(),
            "--stage1-steps".into(),
            "1".into(),
            "--stage2-steps".into(),
            "1".into(),
            "--batch-size".into(),
            "4".into(),
            "--quiet".into(),
            "-o".into(),
            d.join("t.safetensors").display().to_string(),
        ],
        vec!["reason".into(), s.display().to_string()],
    ];
    for args in cases {
        let mut cmd = std::process::Command::new(assert_cmd::cargo::cargo_bin("drkl"));
        let out = cmd
            .args(&args)
            .stdout(dev_full().unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "drkl {args:?}: {err}");
        assert!(
            err.contains("error: <stdout>: cannot write:"),
            "drkl {args:?}: {err}"
        );
    }
}

/// An output that is the input would replace it (the write itself succeeds): refused, and
/// the input is untouched.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let scene = d.join("s.json");
    std::fs::copy(minimal(), &scene).unwrap();
    let log = d.join("highway.jsonl");
    std::fs::copy(
        root().join("runtime/scene/tests/fixtures/highway.jsonl"),
        &log,
    )
    .unwrap();
    let rec = d.join("rec.jsonl");
    let answer = "SCENE:\nRoad.\nEVENTS:\n- none\nRISKS:\n- none\nDECISION:\nBrake gently.\n<lon:decelerate_gently> <lat:keep_lane> <plan>";
    std::fs::write(
        &rec,
        format!("{}\n", serde_json::json!({"id": "minimal", "text": answer})),
    )
    .unwrap();
    // The same file by another name is the same file.
    let link = d.join("link.json");
    std::fs::hard_link(&scene, &link).unwrap();
    let (s, l, h, r) = (
        scene.to_str().unwrap(),
        link.to_str().unwrap(),
        log.to_str().unwrap(),
        rec.to_str().unwrap(),
    );
    let cases: Vec<(Vec<&str>, &Path)> = vec![
        (vec!["reason", s, "-o", s], &scene),
        (vec!["reason", s, "-o", l], &scene),
        (vec!["facts", s, "-o", s], &scene),
        (vec!["import", "highway-env", h, "-o", h], &log),
        (vec!["plan", s, "-o", s], &scene),
        (vec!["plan", s, "--png", s, "-o", "x.json"], &scene),
        (
            vec!["decide", s, "--backend", "replay", "--vlm", r, "-o", r],
            &rec,
        ),
    ];
    let mut messages = String::new();
    for (args, input) in cases {
        let before = std::fs::read(input).unwrap();
        let err = stderr_of_failure(&args);
        assert!(
            err.contains("is also an input of the command") && err.contains("choose another"),
            "drkl {args:?}: {err}"
        );
        assert_eq!(std::fs::read(input).unwrap(), before, "drkl {args:?}");
        messages.push_str(&err.replace(d.to_str().unwrap(), "<dir>"));
    }
    assert!(!Path::new("x.json").exists() && !Path::new("x.png").exists());
    insta::assert_snapshot!(messages);
}

/// plan's two outputs: one path for both is refused, and a failed write leaves neither.
#[test]
fn plan_writes_its_json_and_png_together_or_not_at_all() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = minimal();
    let s = s.to_str().unwrap();
    let q = d.join("q.png");
    let err = stderr_of_failure(&["plan", s, "-o", q.to_str().unwrap()]);
    // The default PNG path is -o itself here: refused as two outputs on one file, the
    // message saying where the PNG path came from and how to choose another.
    assert!(
        err.contains("-o ")
            && err.contains(
                "the PNG (default: -o's path with extension .png; choose it with --png FILE)"
            )
            && err.contains("are the same file"),
        "{err}"
    );
    let x = d.join("X");
    let err = stderr_of_failure(&[
        "plan",
        s,
        "-o",
        x.to_str().unwrap(),
        "--png",
        x.to_str().unwrap(),
    ]);
    assert!(err.contains("are the same file"), "{err}");
    let ok = d.join("ok.png");
    let missing = d.join("missing_dir/pp.json");
    let err = stderr_of_failure(&[
        "plan",
        s,
        "-o",
        missing.to_str().unwrap(),
        "--png",
        ok.to_str().unwrap(),
    ]);
    assert!(err.contains("missing_dir does not exist"), "{err}");
    assert_eq!(std::fs::read_dir(d).unwrap().count(), 0, "nothing is left");
    // And the good case writes both.
    let json = d.join("p.json");
    stdout_of(&["plan", s, "-o", json.to_str().unwrap()]);
    assert!(json.is_file() && d.join("p.png").is_file());
}

/// A checkpoint trained on one fallback table refuses d_s from another (same width).
#[test]
fn a_checkpoint_refuses_another_embedding_seed() {
    let dir = tempfile::tempdir().unwrap();
    let s = minimal();
    let out = dir.path().join("p.json");
    let err = stderr_of_failure(&[
        "plan",
        s.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--embedding-seed",
        "5",
    ]);
    assert!(
        err.contains("seed:5") && err.contains("seed:0") && err.contains("--embedding-seed 0"),
        "{err}"
    );
    assert!(!out.exists());
    let scenes = scenes_with_futures(dir.path(), 2);
    let err = stderr_of_failure(&[
        "eval",
        "planning",
        scenes.to_str().unwrap(),
        "--all",
        "--embedding-seed",
        "5",
    ]);
    assert!(err.contains("--embedding-seed 0"), "{err}");
}

#[test]
fn eval_planning_without_scorable_scenes_fails_and_says_why() {
    let err = stderr_of_failure(&[
        "eval",
        "planning",
        root().join("examples/scenes").to_str().unwrap(),
        "--all",
    ]);
    assert!(
        err.contains("no scene could be scored") && err.contains("ego.future"),
        "{err}"
    );
    assert!(err.contains("--export-synthetic"), "{err}");
    let empty = tempfile::tempdir().unwrap();
    let err = stderr_of_failure(&["eval", "planning", empty.path().to_str().unwrap(), "--all"]);
    assert!(err.contains("no scene files"), "{err}");
    assert!(!err.contains("pass --all"), "{err}");
}

#[test]
fn batch_jobs_are_checked_and_capped() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    copy_scenes(&input, &["c1_overspeed.json"]);
    let out = dir.path().join("out");
    let args = |jobs: &str| {
        vec![
            "batch".to_string(),
            input.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--jobs".into(),
            jobs.into(),
        ]
    };
    let err = stderr_of_failure(&args("0"));
    assert!(err.contains("--jobs 0: give at least 1"), "{err}");
    assert!(!out.exists());
    // One scene, one worker: a large --jobs starts no thousands of threads (uncapped, this
    // run would start 1000 of them, each with a 64 MiB stack).
    drkl_ok(&args("1000"));
    // Above the maximum, --jobs is refused.
    let err = stderr_of_failure(&args("200000"));
    assert!(
        err.contains("--jobs 200000: at most 1024 worker threads"),
        "{err}"
    );
    let help = stdout_of(&["batch", "--help"]);
    assert!(help.contains("never more than there are scenes"), "{help}");
}

/// A scene called summary.json is skipped (batch writes its summary under that name), with a
/// warning; it is never replaced by the summary either.
#[test]
fn batch_warns_about_a_scene_named_summary_json() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    copy_scenes(&input, &["c1_overspeed.json"]);
    std::fs::copy(minimal(), input.join("summary.json")).unwrap();
    let out = dir.path().join("out");
    let o = drkl_ok(&batch_args(&input, &out, &[]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("summary.json: skipped") && err.contains("rename the scene"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 scene(s): 1 ok"));
    // Into its own folder: the scene would be replaced, so batch refuses.
    let before = std::fs::read(input.join("summary.json")).unwrap();
    let err = stderr_of_failure(&batch_args(&input, &input, &[]));
    assert!(err.contains("is not a batch summary"), "{err}");
    assert_eq!(std::fs::read(input.join("summary.json")).unwrap(), before);
    // A summary of an earlier run is skipped without a word.
    let o = run(&batch_args(&out, &out, &[]));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("skipped"));
    let help = stdout_of(&["batch", "--help"]);
    assert!(
        help.contains("the name batch writes its summary under"),
        "{help}"
    );
}

#[test]
fn train_planner_checks_its_options_and_outputs_before_training() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = d.join("existing");
    std::fs::write(&file, "a file").unwrap();
    let ckpt = d.join("out.safetensors");
    // A quick run but for the one option under test.
    let base = |extra: &[&str]| -> Vec<String> {
        let mut v: Vec<String> = ["train-planner", "--synthetic", "4", "--quiet", "-o"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        v.push(ckpt.display().to_string());
        for (flag, value) in [
            ("--stage1-steps", "1"),
            ("--stage2-steps", "1"),
            ("--batch-size", "4"),
        ] {
            if !extra.contains(&flag) {
                v.extend([flag.to_string(), value.to_string()]);
            }
        }
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--export-synthetic", file.to_str().unwrap()],
            "--export-synthetic",
        ),
        (vec!["--batch-size", "0"], "--batch-size 0"),
        (
            vec!["--stage1-steps", "0", "--stage2-steps", "0"],
            "--stage1-steps 0 --stage2-steps 0",
        ),
        (vec!["--learning-rate", "0"], "--learning-rate 0"),
        (vec!["--learning-rate", "-1"], "--learning-rate -1"),
        (vec!["--learning-rate", "NaN"], "--learning-rate NaN"),
        (vec!["--embedding-width", "0"], "--embedding-width 0"),
        (
            vec!["--loss-curve", ckpt.to_str().unwrap()],
            "are the same file",
        ),
    ];
    let mut messages = String::new();
    for (extra, flag) in cases {
        let args = base(&extra);
        let err = stderr_of_failure(&args);
        assert!(err.contains(flag), "{args:?}: {err}");
        messages.push_str(&err.replace(d.to_str().unwrap(), "<dir>"));
    }
    // Nothing was trained or written.
    assert_eq!(std::fs::read_dir(d).unwrap().count(), 1);
    insta::assert_snapshot!(messages);
    let help = stdout_of(&["train-planner", "--help"]);
    assert!(
        help.contains(".train.json") && help.contains(".loss.png"),
        "{help}"
    );
}

/// A rule base without rules would find nothing and look like a scene without risk.
#[test]
fn a_rule_base_without_rule_files_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let json = dir.path().join("some.json");
    std::fs::write(&json, "{}").unwrap();
    let s = minimal();
    let s = s.to_str().unwrap();
    for rules in [&empty, &json] {
        let r = rules.to_str().unwrap();
        for cmd in ["reason", "facts", "closure", "plan"] {
            let err = stderr_of_failure(&[cmd, s, "--rules", r]);
            assert!(err.contains(&format!("--rules {r}")), "{cmd}: {err}");
            assert!(err.contains(".drkl"), "{cmd}: {err}");
        }
    }
    // The repository's rule base still loads.
    stdout_of(&[
        "reason",
        s,
        "--rules",
        root().join("drkl.toml").to_str().unwrap(),
    ]);
}

#[test]
fn plan_help_lists_only_the_modes_plan_takes() {
    let help = stdout_of(&["plan", "--help"]);
    let line = help
        .lines()
        .find(|l| l.contains("possible values: none"))
        .unwrap();
    assert!(!line.contains("retrieved"), "{line}");
}

#[test]
fn import_refuses_options_its_format_ignores() {
    let dir = tempfile::tempdir().unwrap();
    let log = root().join("runtime/scene/tests/fixtures/highway.jsonl");
    let clip = root().join("runtime/scene/tests/fixtures/nureasoning_clip.json");
    let out = dir.path().join("o.json");
    let o = out.to_str().unwrap();
    let (l, c) = (log.to_str().unwrap(), clip.to_str().unwrap());
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["import", "highway-env", l, "-o", o, "--every", "0"],
            "--every 0",
        ),
        (
            vec!["import", "highway-env", l, "-o", o, "--ego", "3"],
            "--ego applies to commonroad only",
        ),
        (
            vec!["import", "nureasoning", c, "-o", o, "--ego", "3"],
            "--ego applies to commonroad only",
        ),
        (
            vec!["import", "commonroad", "x.xml", "-o", o, "--every", "2"],
            "--every applies to highway-env and nureasoning only",
        ),
    ];
    for (args, want) in cases {
        let err = stderr_of_failure(&args);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!out.exists());
}

/// Errors about an output name the flag or path and say what to do.
#[test]
fn output_errors_name_the_flag_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let file = d.join("FILE");
    std::fs::write(&file, "a file").unwrap();
    let f = file.to_str().unwrap();
    let s = minimal();
    let s = s.to_str().unwrap();
    let log = root().join("runtime/scene/tests/fixtures/highway.jsonl");
    let rec = d.join("rec.jsonl");
    std::fs::write(&rec, "").unwrap();
    let r = rec.to_str().unwrap();
    let scenes = root().join("examples/scenes");
    let cases: Vec<Vec<&str>> = vec![
        vec![
            "decide",
            s,
            "--backend",
            "replay",
            "--vlm",
            r,
            "--save-frames",
            f,
        ],
        vec!["batch", scenes.to_str().unwrap(), "--out", f],
        vec![
            "import",
            "highway-env",
            log.to_str().unwrap(),
            "-o",
            f,
            "--every",
            "2",
        ],
        vec![
            "eval",
            "retrieval",
            scenes.to_str().unwrap(),
            "--ids-dir",
            f,
        ],
        vec![
            "decide",
            s,
            "--backend",
            "replay",
            "--vlm",
            r,
            "--embedding-width",
            "0",
        ],
        vec![
            "decide",
            s,
            "--backend",
            "replay",
            "--vlm",
            r,
            "--attempts",
            "0",
        ],
        vec![
            "prompt",
            s,
            "--mode",
            "retrieved",
            "--retrieved",
            "nonexistent_rule",
        ],
    ];
    let mut messages = String::new();
    for args in cases {
        let err = stderr_of_failure(&args);
        assert!(!err.contains("os error"), "drkl {args:?}: {err}");
        messages.push_str(&err.replace(d.to_str().unwrap(), "<dir>"));
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "a file");
    insta::assert_snapshot!(messages);
}

#[test]
fn closure_text_is_one_fact_per_line() {
    let text = stdout_of(&["closure", minimal().to_str().unwrap(), "--format", "text"]);
    assert!(!text.is_empty());
    for line in text.lines() {
        assert!(
            line.ends_with(')') && !line.contains('['),
            "not `pred(a, b)`: {line}"
        );
    }
}

/// Every option of every subcommand says what it does in --help.
#[test]
fn every_option_has_a_description() {
    fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
        for a in cmd.get_arguments() {
            if a.get_help().is_none() && a.get_long_help().is_none() {
                missing.push(format!("{path} {}", a.get_id()));
            }
        }
        for sub in cmd.get_subcommands() {
            walk(sub, &format!("{path} {}", sub.get_name()), missing);
        }
    }
    let mut missing = Vec::new();
    let mut cmd = drkl::cli();
    cmd.build();
    walk(&cmd, "drkl", &mut missing);
    assert!(
        missing.is_empty(),
        "options without a description: {missing:?}"
    );
}

/// A rule of thousands of body atoms through the reference interpreter, which recurses once
/// per atom: `reason` and `batch`'s workers run on big stacks, so it is evaluated, not a stack
/// overflow (batch's workers overflowed on rayon's default stack).
#[test]
fn a_very_long_rule_runs_through_the_interpreter() {
    let dir = tempfile::tempdir().unwrap();
    let rules = dir.path().join("rules");
    copy_dir(&root().join("examples/starter"), &rules);
    let mut body = String::from(
        "module long\n\n/// Long on purpose.\nevent rule long_one {\n    a: TrafficParticipant\n    \
         f: Frame\n    let x0 = speed(a @ f)\n",
    );
    for i in 1..6000 {
        body.push_str(&format!("    let x{i} = x{} * 1\n", i - 1));
    }
    body.push_str("    x5999 < 0.1 m/s\n} => Stopped(a @ f)\n");
    std::fs::write(rules.join("rules/long.drkl"), body).unwrap();
    let input = dir.path().join("in");
    std::fs::create_dir(&input).unwrap();
    copy_scenes(&input, &["a1_lead_stopped_at_red.json"]);
    let out = dir.path().join("out");
    let rules = rules.to_str().unwrap();
    drkl_ok(&batch_args(&input, &out, &["--rules", rules]));
    drkl_ok(&[
        "reason",
        input.join("a1_lead_stopped_at_red.json").to_str().unwrap(),
        "--rules",
        rules,
    ]);
}

/// `--retrieved` outside `--mode retrieved` would be silently unused: refused.
#[test]
fn prompt_refuses_retrieved_rules_outside_the_retrieved_mode() {
    let err = stderr_of_failure(&[
        "prompt",
        minimal().to_str().unwrap(),
        "--mode",
        "both",
        "--retrieved",
        "lead_vehicle_braking_drac",
    ]);
    assert!(
        err.contains("--retrieved is used only with --mode retrieved"),
        "{err}"
    );
}

/// A `--template` is checked before any scene is reasoned over, in `prompt` and in `decide`:
/// an empty file, a missing required placeholder and an unknown one are refused, naming the
/// file, the placeholder and the fix; a good template is used.
#[test]
fn templates_are_checked_by_prompt_and_decide() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = minimal();
    let s = s.to_str().unwrap();
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    let empty = write("empty.txt", "\n");
    let no_instructions = write("no-instr.txt", "{{context}}\n{{evidence}}\n");
    let unknown = write(
        "unknown.txt",
        "{{context}}\n{{evidence}}\n{{weather}}\n{{instructions}}\n",
    );
    let rec = write(
        "rec.jsonl",
        &format!("{}\n", serde_json::json!({"id": "minimal", "text": "x"})),
    );
    let out = d.join("p.txt");
    for command in ["prompt", "decide"] {
        let args = |t: &str| -> Vec<String> {
            let mut v = vec![
                command.to_string(),
                s.to_string(),
                "--template".into(),
                t.into(),
            ];
            if command == "decide" {
                v.extend(["--backend", "replay", "--vlm", &rec].map(String::from));
                v.extend(["-o".to_string(), d.join("ds.json").display().to_string()]);
            } else {
                v.extend(["-o".to_string(), out.display().to_string()]);
            }
            v
        };
        let run = |t: &str| stderr_of_failure(&args(t));
        let err = run(&empty);
        assert!(
            err.contains(&format!("--template {empty}: the template is empty")),
            "{command}: {err}"
        );
        let err = run(&no_instructions);
        assert!(
            err.contains(&format!(
                "--template {no_instructions}: no {{{{instructions}}}} placeholder"
            )) && err.contains("add {{instructions}}"),
            "{command}: {err}"
        );
        let err = run(&unknown);
        assert!(
            err.contains(&format!(
                "--template {unknown}: line 3, column 1: unknown placeholder `{{{{weather}}}}`"
            )),
            "{command}: {err}"
        );
    }
    assert!(!out.exists() && !d.join("ds.json").exists());
    // --template and --prompt together are a usage error.
    let out = run(&[
        "decide",
        s,
        "--vlm",
        &rec,
        "--backend",
        "replay",
        "--template",
        &unknown,
        "--prompt",
        &empty,
    ]);
    assert_eq!(out.status.code(), Some(2));
    // A good template is what the prompt is made of.
    let good = write(
        "good.txt",
        "CONTEXT\n{{context}}\nEVIDENCE\n{{evidence}}\nFORMAT\n{{instructions}}\n",
    );
    let text = stdout_of(&["prompt", s, "--template", &good, "--mode", "inferred"]);
    assert!(text.starts_with("CONTEXT\n- ego speed"), "{text}");
    assert!(text.contains("\nEVIDENCE\nRecognised events:"), "{text}");
    assert!(
        text.contains("\nFORMAT\n") && text.contains("<plan>"),
        "{text}"
    );
}

/// Every size option has a maximum: a larger value is refused before any work, naming the
/// flag, the maximum and the default.
#[test]
fn size_options_have_a_maximum() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let s = minimal();
    let s = s.to_str().unwrap();
    let scenes = root().join("examples/scenes");
    let scenes = scenes.to_str().unwrap();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let rec = d.join("rec.jsonl");
    std::fs::write(&rec, "").unwrap();
    let r = rec.to_str().unwrap();
    let replay = ["--backend", "replay", "--vlm", r];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["reason", s, "--history", "101"], "--history 101: at most 100 frames"),
        (vec!["reason", s, "--rate", "1000"], "--rate 1000: at most 100 Hz"),
        (
            vec!["statistics", "--synthetic", "1", "--agents", "100000"],
            "--agents 100000: at most 500 participants per generated scene; give 500 or less (default 30)",
        ),
        (
            vec!["statistics", "--synthetic", "10001"],
            "--synthetic 10001: at most 10000 scenes",
        ),
        (
            vec!["batch", scenes, "--out", o, "--jobs", "5000"],
            "--jobs 5000: at most 1024 worker threads",
        ),
        (
            vec!["eval", "retrieval", "--generate", "100000"],
            "--generate 100000: at most 10000 scenes",
        ),
        (
            [&["decide", s][..], &replay, &["--embedding-width", "100000000"]].concat(),
            "--embedding-width 100000000: at most 65536",
        ),
        (
            [&["decide", s][..], &replay, &["--attempts", "11"]].concat(),
            "--attempts 11: at most 10 answers",
        ),
        (
            [&["decide", s][..], &replay, &["--retries", "1000"]].concat(),
            "--retries 1000: at most 10",
        ),
        (
            [&["decide", s][..], &replay, &["--max-tokens", "4000000"]].concat(),
            "--max-tokens 4000000: at most 131072 tokens",
        ),
        (
            [&["decide", s][..], &replay, &["--max-tokens", "0"]].concat(),
            "--max-tokens 0:",
        ),
        (
            [&["decide", s][..], &replay, &["--timeout-s", "1e9"]].concat(),
            "--timeout-s 1000000000: at most 3600 seconds",
        ),
        (
            vec!["plan", s, "--embedding-width", "100000000"],
            "--embedding-width 100000000: at most 65536 values per vector",
        ),
        (
            vec!["train-planner", "--synthetic", "1000000", "-o", o],
            "--synthetic 1000000: at most 20000 scenes",
        ),
        (
            vec!["train-planner", "--batch-size", "100000", "-o", o],
            "--batch-size 100000: at most 1024 samples",
        ),
    ];
    for (args, want) in cases {
        let err = stderr_of_failure(&args);
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read_dir(d).unwrap().count(),
        1,
        "only the recording"
    );
}

/// `eval retrieval` reports every bad scene, scores the rest, writes its outputs and exits 1,
/// as `batch` does; `--allow-failures` makes it exit 0 (the scenes still reported).
#[test]
fn eval_retrieval_reports_bad_scenes_and_exits_1_unless_allowed() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    std::fs::copy(minimal(), scenes.join("minimal.json")).unwrap();
    std::fs::write(scenes.join("broken.json"), "{ \"version\": 1, ").unwrap();
    std::fs::write(scenes.join("bad.xml"), "<commonroad").unwrap();
    let per_scene = dir.path().join("per-scene.jsonl");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "eval".to_string(),
            "retrieval".into(),
            scenes.display().to_string(),
            "--format".into(),
            "json".into(),
            "--per-scene".into(),
            per_scene.display().to_string(),
        ];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let out = run(&args(&[]));
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("failed: ") && err.contains("broken.json"),
        "{err}"
    );
    assert!(err.contains("bad.xml"), "{err}");
    assert!(
        err.contains("2 of 3 scene(s) failed (listed above)") && err.contains("--allow-failures"),
        "{err}"
    );
    // The rest was scored and written.
    let table: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(table["scenes"], 1);
    assert_eq!(table["skipped"].as_array().unwrap().len(), 2);
    assert_eq!(
        std::fs::read_to_string(&per_scene).unwrap().lines().count(),
        1
    );
    std::fs::remove_file(&per_scene).unwrap();
    let out = drkl_ok(&args(&["--allow-failures"]));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("warning: skipped ") && err.contains("broken.json"),
        "{err}"
    );
    assert!(per_scene.is_file());
    // batch takes the same flag.
    let evidence = dir.path().join("evidence");
    let out = stdout_of(&batch_args(&scenes, &evidence, &["--allow-failures"]));
    assert!(out.contains("1 failed"));
    // When no scene can be read, the error lists them (not "no scenes").
    let only_bad = dir.path().join("only-bad");
    std::fs::create_dir(&only_bad).unwrap();
    std::fs::write(only_bad.join("broken.json"), "{").unwrap();
    let err = stderr_of_failure(&["eval", "retrieval", only_bad.to_str().unwrap()]);
    assert!(
        err.contains("none of the 1 scene file(s) could be read")
            && err.contains(&format!("{}: line", only_bad.join("broken.json").display())),
        "{err}"
    );
}

/// The scene files `train-planner` reads from `--scenes` are inputs: exporting held-out
/// scenes over them is refused before training, and nothing is written.
#[test]
fn train_planner_refuses_to_export_over_its_training_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    // The scenes `--export-synthetic` writes for seed 7, already there as training scenes.
    write_files(&drkl_planner::command::train::synthetic_files(&scenes, 7 + 1_000_003, 2).unwrap());
    let before: Vec<_> = std::fs::read_dir(&scenes).unwrap().collect();
    let ckpt = dir.path().join("p.safetensors");
    let err = stderr_of_failure(&[
        "train-planner",
        "--scenes",
        scenes.to_str().unwrap(),
        "--synthetic",
        "0",
        "--export-synthetic",
        scenes.to_str().unwrap(),
        "--export-count",
        "2",
        "-o",
        ckpt.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(
        err.contains("--export-synthetic ") && err.contains("also an input of the command"),
        "{err}"
    );
    assert!(!ckpt.exists());
    assert_eq!(std::fs::read_dir(&scenes).unwrap().count(), before.len());
}

/// `batch`'s worker threads use the run's input registry: an evidence file that would go
/// where an input scene is (here through a symbolic link) is refused for that scene.
#[cfg(unix)]
#[test]
fn batch_workers_refuse_to_write_over_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    std::fs::copy(minimal(), scenes.join("a.json")).unwrap();
    std::fs::copy(minimal(), scenes.join("b.json")).unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::os::unix::fs::symlink(scenes.join("b.json"), out.join("b.evidence.json")).unwrap();
    stderr_of_failure(&batch_args(&scenes, &out, &["--jobs", "2"]));
    let summary = summary_of(&out);
    assert_eq!(summary["ok"], 1);
    let failed = summary["failed"][0]["error"].as_str().unwrap();
    assert!(failed.contains("also an input of the command"), "{failed}");
    assert!(out.join("b.evidence.json").is_symlink());
    assert_eq!(
        std::fs::read(scenes.join("b.json")).unwrap(),
        std::fs::read(minimal()).unwrap()
    );
}
