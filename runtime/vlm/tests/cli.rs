//! `drkl decide` end to end: scene file in, four-level answer printed, d_s written.

use clap::Parser;
use drkl_test_support::{camera_images, chat_response, generate_response, Action, Server};
use drkl_vlm::cli::{decide, DecideArgs, DecideCommandError};
use drkl_vlm::DecisionRepr;
use std::path::PathBuf;

#[derive(Parser)]
struct Decide {
    #[command(flatten)]
    args: DecideArgs,
}

const ANSWER: &str = "SCENE:\nStraight two-lane road; a car 24 m ahead brakes.\nEVENTS:\n- car 7 decelerates at 4 m/s²\nRISKS:\n- car 7 -> ego: rear-end risk\nDECISION:\nBrake gently and keep the lane.\n<lon:decelerate_gently> <lat:keep_lane> <plan>";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-vlm-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A scene file (10 Hz, 2.5 s) in `dir`.
fn scene_file(dir: &std::path::Path) -> PathBuf {
    let times: Vec<f64> = (0..=25).map(|i| f64::from(i) * 0.1).collect();
    let frames: Vec<String> = times
        .iter()
        .enumerate()
        .map(|(i, t)| format!(r#"{{"id": {i}, "t": {t:.1}}}"#))
        .collect();
    let ego: Vec<String> = times.iter().enumerate().map(|(i, t)| format!(r#"{{"frame": {i}, "position": [{:.1}, 0.0], "heading": 0.0, "velocity": [10.0, 0.0]}}"#, 10.0 * t)).collect();
    let car: Vec<String> = times.iter().enumerate().map(|(i, t)| format!(r#"{{"frame": {i}, "position": [{:.2}, 0.0], "heading": 0.0, "velocity": [6.0, 0.0]}}"#, 34.0 + 6.0 * t)).collect();
    let text = format!(
        r#"{{"version": 1, "id": "cli-scene", "frames": [{}], "current_frame": 25,
            "ego": {{"size": {{"length": 4.5, "width": 1.8}}, "states": [{}]}},
            "agents": [{{"id": 7, "category": "car", "size": {{"length": 4.0, "width": 1.8}}, "states": [{}]}}],
            "map": {{"lanes": [{{"id": "l1", "centerline": [[-50.0, 0.0], [150.0, 0.0]], "width": 3.5}}]}}}}"#,
        frames.join(","),
        ego.join(","),
        car.join(",")
    );
    let path = dir.join("scene.json");
    std::fs::write(&path, text).unwrap();
    path
}

/// What `drkl decide` does around [`decide`]: reads the scene, writes d_s and the frames
/// (the frames' folder made), prints the report to `out`.
fn run(
    args: &DecideArgs,
    prompt: Option<String>,
    out: &mut Vec<u8>,
) -> Result<(), DecideCommandError> {
    let scene = drkl_scene::read_scene(&args.scene)?;
    let done = decide(args, &scene, prompt)?;
    for (path, bytes) in &done.files {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, bytes).unwrap();
    }
    out.extend_from_slice(done.report.as_bytes());
    Ok(())
}

fn parse(args: &[&str]) -> DecideArgs {
    Decide::try_parse_from(std::iter::once("decide").chain(args.iter().copied()))
        .unwrap()
        .args
}

#[test]
fn decide_with_chat_completions_prints_the_answer_and_writes_d_s() {
    let dir = scratch("openai");
    let scene = scene_file(&dir);
    let prompt = dir.join("prompt.txt");
    std::fs::write(
        &prompt,
        "Ego: 10 m/s in lane l1.\nRisk evidence: car 7 brakes ahead.",
    )
    .unwrap();
    let server = Server::start(vec![Action::Json(200, chat_response(ANSWER))]);
    let ds = dir.join("d_s.json");
    let frames_dir = dir.join("frames");
    let args = parse(&[
        scene.to_str().unwrap(),
        "--vlm",
        &server.url,
        "--prompt",
        prompt.to_str().unwrap(),
        "--out",
        ds.to_str().unwrap(),
        "--save-frames",
        frames_dir.to_str().unwrap(),
        "--model",
        "qwen3-vl-8b",
        "--embedding-width",
        "32",
    ]);
    let mut out = Vec::new();
    run(&args, None, &mut out).unwrap();
    let printed = String::from_utf8(out)
        .unwrap()
        .replace(&server.url, "http://SERVER")
        .replace(&ds.display().to_string(), "d_s.json");
    insta::assert_snapshot!(printed, @r"
    SCENE:
    Straight two-lane road; a car 24 m ahead brakes.
    EVENTS:
    - car 7 decelerates at 4 m/s²
    RISKS:
    - car 7 -> ego: rear-end risk
    DECISION:
    Brake gently and keep the lane.
    <lon:decelerate_gently> <lat:keep_lane> <plan>

    scene cli-scene: openai http://SERVER/v1/chat/completions (model qwen3-vl-8b), 1 answer(s); d_s 3 × 32 from fallback embedding (seed:0) written to d_s.json
    ");

    let repr = DecisionRepr::load(&ds).unwrap();
    assert_eq!(repr.width(), 32);
    // Five rendered BEV frames were sent and saved; the prompt got the format instructions.
    assert_eq!(std::fs::read_dir(&frames_dir).unwrap().count(), 5);
    let body = server.received()[0].json();
    let content = body["messages"][0]["content"].as_array().unwrap();
    assert_eq!(content.len(), 11);
    assert_eq!(content[8]["text"], "t=0.0 s, bird's-eye view (rendered)");
    let sent_prompt = content[10]["text"].as_str().unwrap();
    assert!(sent_prompt.starts_with("Ego: 10 m/s in lane l1."));
    assert!(sent_prompt.ends_with(&drkl_vlm::instructions()));
}

#[test]
fn decide_with_sglang_writes_hidden_state_d_s_as_safetensors() {
    let dir = scratch("sglang");
    let scene = scene_file(&dir);
    let pieces: Vec<&str> = ANSWER.split_inclusive('\n').chain(["<|im_end|>"]).collect();
    let server = Server::start(vec![Action::Json(200, generate_response(&pieces, 20))]);
    let ds = dir.join("d_s.safetensors");
    let args = parse(&[
        scene.to_str().unwrap(),
        "--vlm",
        &server.url,
        "--backend",
        "sglang",
        "--out",
        ds.to_str().unwrap(),
        "--json",
    ]);
    let mut out = Vec::new();
    run(&args, Some("Ego: 10 m/s.".to_string()), &mut out).unwrap();
    let summary: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(summary["answer"]["decision"]["lon"], "decelerate_gently");
    assert_eq!(summary["d_s"]["source"]["kind"], "hidden_states");
    let repr = DecisionRepr::load(&ds).unwrap();
    assert_eq!(repr.width(), drkl_test_support::WIDTH);
    // <plan> is the second-to-last piece; its own state is row 20 + its index.
    assert_eq!(repr.plan, drkl_test_support::row(20 + pieces.len() - 2));
}

#[test]
fn decide_replays_a_recording_and_reports_a_missing_prompt() {
    let dir = scratch("replay");
    let scene = scene_file(&dir);
    let rec = dir.join("rec.jsonl");
    std::fs::write(
        &rec,
        format!(
            "{}\n",
            serde_json::json!({"id": "cli-scene", "text": ANSWER})
        ),
    )
    .unwrap();
    let ds = dir.join("d_s.json");
    let args = parse(&[
        scene.to_str().unwrap(),
        "--vlm",
        rec.to_str().unwrap(),
        "--backend",
        "replay",
        "--out",
        ds.to_str().unwrap(),
    ]);
    let err = run(&args, None, &mut Vec::new()).unwrap_err();
    insta::assert_snapshot!(err.to_string(), @"no prompt: pass --prompt FILE with the risk-evidence prompt p_s");
    // An empty --prompt file is refused, not sent as the answer format alone.
    let empty = dir.join("empty.txt");
    std::fs::write(&empty, "\n  \n").unwrap();
    let mut with_empty = args.clone();
    with_empty.prompt = Some(empty.clone());
    let err = run(&with_empty, None, &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with(&format!("--prompt {}: the file is empty", empty.display())),
        "{err}"
    );
    assert!(!ds.exists());
    let mut out = Vec::new();
    run(&args, Some("p".to_string()), &mut out).unwrap();
    assert!(String::from_utf8(out)
        .unwrap()
        .starts_with("SCENE:\nStraight two-lane road"));
    assert!(ds.exists());
}

#[test]
fn camera_images_replace_the_rendered_frames() {
    let dir = scratch("camera");
    let scene = scene_file(&dir);
    let [older, current]: [PathBuf; 2] = camera_images(&dir, 2).try_into().unwrap();
    let server = Server::start(vec![Action::Json(200, chat_response(ANSWER))]);
    let ds = dir.join("d_s.json");
    let args = parse(&[
        scene.to_str().unwrap(),
        "--vlm",
        &server.url,
        "--out",
        ds.to_str().unwrap(),
        "--camera",
        older.to_str().unwrap(),
        current.to_str().unwrap(),
    ]);
    run(&args, Some("p".to_string()), &mut Vec::new()).unwrap();
    let body = server.received()[0].json();
    let content = body["messages"][0]["content"].as_array().unwrap();
    assert_eq!(content.len(), 5);
    assert_eq!(content[0]["text"], "t=-0.5 s, front camera");
    assert_eq!(content[2]["text"], "t=0.0 s, front camera");

    let not_an_image = dir.join("notes.txt");
    std::fs::write(&not_an_image, "hello").unwrap();
    let args = parse(&[
        scene.to_str().unwrap(),
        "--vlm",
        &server.url,
        "--camera",
        not_an_image.to_str().unwrap(),
    ]);
    let err = run(&args, Some("p".to_string()), &mut Vec::new())
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        format!(
            "{}: not a PNG or JPEG image (the VLM backends send PNG or JPEG only)",
            not_an_image.display()
        )
    );
}
