//! `drkl eval retrieval`: the table is recomputable from the per-scene file it writes, the
//! SWRL-activated row scores 100 % by construction, and bad arguments fail clearly.

mod support;

use drkl_test_support::Server;
use serde_json::Value;
use std::collections::BTreeSet;
use support::{drkl_cmd, fails, root, stderr_of_failure, succeeds};

fn set(v: &Value) -> BTreeSet<String> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()
}

/// Recall and applicability recomputed from the per-scene lines (METRICS.md's definitions).
fn recompute(lines: &[Value], key: &str, pool: &str) -> (Option<f64>, Option<f64>) {
    let (mut r, mut rn, mut a, mut an) = (0.0, 0, 0.0, 0);
    for l in lines {
        let reference = set(&l["reference"][pool]);
        let got = set(&l["retrieved"][key][pool]);
        let hits = got.intersection(&reference).count() as f64;
        if !reference.is_empty() {
            r += hits / reference.len() as f64;
            rn += 1;
        }
        if !got.is_empty() {
            a += hits / got.len() as f64;
            an += 1;
        }
    }
    (
        (rn > 0).then(|| r / rn as f64),
        (an > 0).then(|| a / an as f64),
    )
}

#[test]
fn table_is_recomputable_from_the_per_scene_file() {
    let dir = tempfile::tempdir().unwrap();
    let per_scene = dir.path().join("scenes.jsonl");
    let out = succeeds(
        drkl_cmd()
            .args(["eval", "retrieval"])
            .arg(root().join("examples/scenes"))
            .args([
                "--generate",
                "20",
                "--k",
                "5,16",
                "--format",
                "json",
                "--per-scene",
            ])
            .arg(&per_scene),
    );
    let table: Value = serde_json::from_slice(&out.stdout).unwrap();
    let lines: Vec<Value> = std::fs::read_to_string(&per_scene)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(table["scenes"].as_u64().unwrap() as usize, lines.len());
    assert!(
        table["scenes_with_risk"].as_u64().unwrap() > 0,
        "the example scenes infer risks"
    );
    assert!(
        table["skipped"].as_array().unwrap().is_empty(),
        "{:?}",
        table["skipped"]
    );

    let rows = table["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 5);
    for row in rows {
        let method = row["method"].as_str().unwrap();
        if method == "SWRL-activated" {
            for pool in ["risk_rules", "risk_chains"] {
                assert_eq!(row[pool]["recall"], 1.0);
                assert_eq!(row[pool]["applicability"], 1.0);
            }
            continue;
        }
        // "KnowVal top-5" → per-scene key "KnowVal@5".
        let (name, k) = method.split_once(" top-").unwrap();
        let key = format!("{name}@{k}");
        for (pool, table_pool) in [("risk_rules", "risk_rules"), ("chain_rules", "risk_chains")] {
            let (recall, appl) = recompute(&lines, &key, pool);
            let close = |a: &Value, b: Option<f64>| match (a.as_f64(), b) {
                (Some(x), Some(y)) => (x - y).abs() < 1e-9,
                (None, None) => true,
                _ => false,
            };
            assert!(
                close(&row[table_pool]["recall"], recall),
                "{method} {pool} recall"
            );
            assert!(
                close(&row[table_pool]["applicability"], appl),
                "{method} {pool} applicability"
            );
        }
        // No retrieval exceeds its k.
        let k: usize = k.parse().unwrap();
        assert!(lines
            .iter()
            .all(|l| l["retrieved"][&key]["risk_rules"].as_array().unwrap().len() <= k));
    }
    // Every risk rule of a reference is also in its chain.
    for l in &lines {
        assert!(set(&l["reference"]["risk_rules"]).is_subset(&set(&l["reference"]["chain_rules"])));
    }
}

#[test]
fn depth_zero_is_rejected() {
    let err = stderr_of_failure(&["eval", "retrieval", "--generate", "1", "--k", "0"]);
    assert!(err.contains("--k"));
}

/// The ids a baseline retrieved for a scene feed `drkl prompt --mode retrieved --retrieved @FILE`,
/// which lists exactly those rules.
#[test]
fn retrieved_ids_feed_the_prompt() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    let scene = root().join("examples/scenes/a2_lead_hard_braking.json");
    std::fs::copy(&scene, scenes.join("a2_lead_hard_braking.json")).unwrap();
    let ids_dir = dir.path().join("ids");
    succeeds(
        drkl_cmd()
            .args(["eval", "retrieval"])
            .arg(&scenes)
            .args(["--k", "5", "--format", "json", "--ids-dir"])
            .arg(&ids_dir),
    );
    for method in ["KnowVal@5", "DriveReg@5"] {
        let file = ids_dir.join(format!("a2_lead_hard_braking.{method}.txt"));
        let ids: Vec<String> = std::fs::read_to_string(&file)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect();
        assert!(!ids.is_empty() && ids.len() <= 5, "{method}: {ids:?}");
        let prompt = succeeds(
            drkl_cmd()
                .arg("prompt")
                .arg(&scene)
                .args(["--mode", "retrieved", "--retrieved"])
                .arg(format!("@{}", file.display())),
        );
        let text = String::from_utf8_lossy(&prompt.stdout);
        assert!(text.contains("Retrieved risk rules"), "{text}");
        // The evidence block: the lines after its title, up to the blank line.
        let listed = text
            .lines()
            .skip_while(|l| !l.starts_with("Retrieved risk rules"))
            .skip(1)
            .take_while(|l| !l.is_empty())
            .filter(|l| l.starts_with("- "))
            .count();
        assert_eq!(
            listed,
            ids.len(),
            "{method}: one line per retrieved rule\n{text}"
        );
    }
}

const DESCRIPTION: &str =
    "KEYWORDS: pedestrian, crosswalk, braking truck\nSUMMARY: A truck brakes before a crosswalk.";

/// `--query-source vlm`: each scene's frames and the describe prompt go to the server, and its
/// keywords and summary become the query recorded per scene.
#[test]
fn vlm_query_source_asks_a_local_server() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    for s in ["a2_lead_hard_braking.json", "a3_slower_truck_ahead.json"] {
        std::fs::copy(root().join("examples/scenes").join(s), scenes.join(s)).unwrap();
    }
    let per_scene = dir.path().join("scenes.jsonl");
    // Answers every request with `DESCRIPTION`.
    let server = Server::chat(DESCRIPTION);
    let out = succeeds(
        drkl_cmd()
            .args(["eval", "retrieval"])
            .arg(&scenes)
            .args([
                "--k",
                "5",
                "--format",
                "json",
                "--query-source",
                "vlm",
                "--vlm",
                &server.url,
            ])
            .arg("--per-scene")
            .arg(&per_scene),
    );
    let table: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(table["scenes"], 2);
    assert!(table["query_source"].as_str().unwrap().contains("VLM"));
    let bodies = server.bodies();
    assert_eq!(bodies.len(), 2, "one request per scene");
    for b in &bodies {
        assert!(b.contains("KEYWORDS:") && b.contains("SUMMARY:"), "{b}");
        assert!(b.contains("data:image/png;base64,"), "the frames are sent");
        // The prompt says what the request carries: these scenes' five BEV renderings.
        assert!(
            b.contains("You see five rendered bird's-eye views"),
            "the describe prompt words the frames sent: {b}"
        );
        assert_eq!(b.matches("data:image/png;base64,").count(), 5, "{b}");
    }
    for line in std::fs::read_to_string(&per_scene).unwrap().lines() {
        let l: Value = serde_json::from_str(line).unwrap();
        assert_eq!(l["query"]["source"], "Vlm");
        assert_eq!(
            set(&l["query"]["keywords"]),
            set(&serde_json::json!([
                "brak",
                "crosswalk",
                "pedestrian",
                "truck"
            ]))
        );
        assert_eq!(l["query"]["summary"], "A truck brakes before a crosswalk.");
    }
    // Without a server the option is refused, naming what is missing.
    let err = stderr_of_failure(&[
        "eval",
        "retrieval",
        "--generate",
        "1",
        "--query-source",
        "vlm",
    ]);
    assert!(err.contains("--vlm URL"));
}

/// A depth given twice is refused (once it corrupted the table: the duplicate retrievals
/// shifted every method's scenes against the references); repeated runs of a depth agree.
#[test]
fn a_repeated_depth_is_refused_and_depths_do_not_mix() {
    let eval = |k: &str| {
        let mut cmd = drkl_cmd();
        cmd.args(["eval", "retrieval"])
            .arg(root().join("examples/scenes"))
            .args(["--k", k, "--format", "json"]);
        cmd
    };
    let err = fails(&mut eval("5,5"));
    assert!(err.contains("--k 5,5: depth 5 is given twice"), "{err}");
    let rows = |k: &str| -> Vec<Value> {
        let o = succeeds(&mut eval(k));
        let t: Value = serde_json::from_slice(&o.stdout).unwrap();
        t["rows"].as_array().unwrap().clone()
    };
    let alone = rows("5");
    let with_16 = rows("16,5");
    for method in ["KnowVal top-5", "DriveReg top-5"] {
        let find = |rs: &[Value]| rs.iter().find(|r| r["method"] == method).cloned().unwrap();
        assert_eq!(find(&alone), find(&with_16), "{method}");
    }
}
