//! `drkl train-planner`, `drkl plan` and `drkl eval planning` through the binary: a seconds-long
//! training run on synthetic scenes, planning one scene with the fallback and with a local
//! chat-completions stand-in on 127.0.0.1, and the evaluation table in JSON.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::path::Path;

use assert_cmd::Command;

const ANSWER: &str = "SCENE:\nThree-lane road.\nEVENTS:\n- none\nRISKS:\n- none\nDECISION:\nSlow down and keep the lane.\n<lon:decelerate_strongly> <lat:keep_lane> <plan>";

/// Answer every chat-completions request with `ANSWER` (no hidden states: d_s uses the fallback
/// embedding of the VLM's tokens).
fn serve() -> String {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}", listener.local_addr().unwrap());
    std::thread::spawn(move || {
        for stream in listener.incoming() {
            let Ok(stream) = stream else { return };
            let mut reader = BufReader::new(stream.try_clone().unwrap());
            let mut length = 0;
            loop {
                let mut line = String::new();
                if reader.read_line(&mut line).unwrap_or(0) == 0 {
                    break;
                }
                let line = line.trim_end().to_ascii_lowercase();
                if line.is_empty() {
                    break;
                }
                if let Some(v) = line.strip_prefix("content-length:") {
                    length = v.trim().parse().unwrap();
                }
            }
            let mut body = vec![0; length];
            let _ = reader.read_exact(&mut body);
            let reply = serde_json::json!({"choices": [{"message": {"role": "assistant", "content": ANSWER}, "finish_reason": "stop"}]}).to_string();
            let mut stream = stream;
            let _ = write!(stream, "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{reply}", reply.len());
        }
    });
    url
}

fn drkl() -> Command {
    Command::cargo_bin("drkl").unwrap()
}

fn train(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let ckpt = dir.join("planner.safetensors");
    let scenes = dir.join("scenes");
    drkl()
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
        .arg(&scenes)
        .assert()
        .success();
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
    let run = drkl()
        .arg("plan")
        .arg(&files[1])
        .arg("-o")
        .arg(&out)
        .arg("--checkpoint")
        .arg(&ckpt)
        .assert()
        .success();
    let stdout = String::from_utf8(run.get_output().stdout.clone()).unwrap();
    assert!(stdout.contains("fallback"), "{stdout}");
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(plan["trajectory_steps"], 51);
    assert_eq!(plan["trajectory"].as_array().unwrap().len(), 51);
    assert_eq!(plan["trajectory"][0], serde_json::json!([0.0, 0.0, 0.0]));
    assert_eq!(plan["decision"]["origin"], "fallback_policy");
    assert!(tmp.path().join("plan.png").exists());

    // With a VLM: its decision tokens drive d_s.
    let url = serve();
    let out_vlm = tmp.path().join("plan_vlm.json");
    drkl()
        .arg("plan")
        .arg(&files[1])
        .arg("-o")
        .arg(&out_vlm)
        .arg("--checkpoint")
        .arg(&ckpt)
        .arg("--vlm")
        .arg(&url)
        .assert()
        .success();
    let plan: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out_vlm).unwrap()).unwrap();
    assert_eq!(plan["decision"]["origin"], "vlm");
    assert_eq!(plan["decision"]["lon"], "decelerate_strongly");

    let eval = drkl()
        .args(["eval", "planning"])
        .arg(&scenes)
        .args(["--all", "--format", "json", "--checkpoint"])
        .arg(&ckpt)
        .assert()
        .success();
    let rows: serde_json::Value = serde_json::from_slice(&eval.get_output().stdout).unwrap();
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
    let caption = String::from_utf8(eval.get_output().stderr.clone()).unwrap();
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
    let run = drkl()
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
