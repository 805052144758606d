//! `drkl train-planner`, `drkl plan` and `drkl eval planning` through the binary: a seconds-long
//! training run on synthetic scenes, planning one scene with the fallback and with a local
//! chat-completions stand-in on 127.0.0.1, and the evaluation table in JSON.

mod support;

use std::path::Path;

use drkl_test_support::Server;
use support::{drkl_cmd, succeeds};

const ANSWER: &str = "SCENE:\nThree-lane road.\nEVENTS:\n- none\nRISKS:\n- none\nDECISION:\nSlow down and keep the lane.\n<lon:decelerate_strongly> <lat:keep_lane> <plan>";

fn train(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let ckpt = dir.join("planner.safetensors");
    let scenes = dir.join("scenes");
    succeeds(
        drkl_cmd()
            .args([
                "train-planner",
                "--synthetic",
                "24",
                "--stage1-steps",
                "3",
                "--stage2-steps",
                "3",
                "--batch-size",
                "8",
                "--quiet",
                "--export-count",
                "6",
            ])
            .arg("-o")
            .arg(&ckpt)
            .arg("--export-synthetic")
            .arg(&scenes),
    );
    (ckpt, scenes)
}

#[test]
fn train_plan_and_evaluate() {
    let tmp = tempfile::tempdir().unwrap();
    let (ckpt, scenes) = train(tmp.path());
    assert!(ckpt.exists());
    assert!(tmp.path().join("planner.loss.png").exists());
    assert!(tmp.path().join("planner.train.json").exists());

    let mut files: Vec<_> = std::fs::read_dir(&scenes)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert_eq!(files.len(), 6);
    let out = tmp.path().join("plan.json");
    let run = succeeds(
        drkl_cmd()
            .arg("plan")
            .arg(&files[1])
            .arg("-o")
            .arg(&out)
            .arg("--checkpoint")
            .arg(&ckpt),
    );
    let stdout = String::from_utf8(run.stdout).unwrap();
    assert!(stdout.contains("fallback"), "{stdout}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(plan["trajectory_steps"], 51);
    assert_eq!(plan["trajectory"].as_array().unwrap().len(), 51);
    assert_eq!(plan["trajectory"][0], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(plan["decision"]["origin"], "fallback_policy");
    assert!(tmp.path().join("plan.png").exists());

    // With a VLM: its decision tokens drive d_s (a chat-completions stand-in has no hidden
    // states, so d_s is the fallback embedding of the VLM's tokens).
    let server = Server::chat(ANSWER);
    let out_vlm = tmp.path().join("plan_vlm.json");
    succeeds(
        drkl_cmd()
            .arg("plan")
            .arg(&files[1])
            .arg("-o")
            .arg(&out_vlm)
            .arg("--checkpoint")
            .arg(&ckpt)
            .arg("--vlm")
            .arg(&server.url),
    );
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_vlm).unwrap()).unwrap();
    assert_eq!(plan["decision"]["origin"], "vlm");
    assert_eq!(plan["decision"]["lon"], "decelerate_strongly");
    assert_eq!(
        server.received().len(),
        1,
        "one well-formed answer is asked once"
    );

    let eval = succeeds(
        drkl_cmd()
            .args(["eval", "planning"])
            .arg(&scenes)
            .args(["--all", "--format", "json", "--checkpoint"])
            .arg(&ckpt),
    );
    let rows: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    let names: Vec<&str> = rows
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["condition"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "constant_velocity",
            "idm",
            "none",
            "inferred",
            "descriptions",
            "both",
            "knowval_top5",
            "drivereg_top5",
            "knowval_top16",
            "drivereg_top16"
        ]
    );
    for r in rows.as_array().unwrap() {
        for key in ["nps", "nc", "da", "ep", "cf", "hl", "ade"] {
            assert!(r[key].is_number(), "{key} in {r}");
        }
        assert_eq!(r["scenes"], 6);
    }
    let caption = String::from_utf8(eval.stderr).unwrap();
    assert!(caption.contains("fallback"), "{caption}");
}

#[test]
fn a_missing_checkpoint_says_how_to_make_one() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = tmp.path().join("s");
    std::fs::create_dir_all(&scenes).unwrap();
    for (path, bytes) in drkl_planner::command::train::synthetic_files(&scenes, 1, 1).unwrap() {
        std::fs::write(path, bytes).unwrap();
    }
    let file = std::fs::read_dir(&scenes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let run = drkl_cmd()
        .arg("plan")
        .arg(&file)
        .arg("--checkpoint")
        .arg(tmp.path().join("none.safetensors"))
        .assert()
        .failure();
    let err = String::from_utf8(run.get_output().stderr.clone()).unwrap();
    assert!(
        err.contains("none.safetensors") && err.contains("drkl train-planner"),
        "{err}"
    );
}
