//! `drkl decide` through the binary: the risk-evidence prompt reaches a local chat-completions
//! server on 127.0.0.1, the answer is printed and d_s written.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpListener;
use std::path::PathBuf;
use std::sync::mpsc;

const ANSWER: &str = "SCENE:\nStraight two-lane road; car 7 ahead slows down.\nEVENTS:\n- car 7 decelerates\nRISKS:\n- car 7 -> ego: rear-end risk\nDECISION:\nBrake gently and keep the lane.\n<lon:decelerate_gently> <lat:keep_lane> <plan>";

/// Serve one chat-completions request with `ANSWER`; the request body comes back on the channel.
fn serve_once() -> (String, mpsc::Receiver<String>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let url = format!("http://{}", listener.local_addr().unwrap());
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let Ok((stream, _)) = listener.accept() else {
            return;
        };
        let mut reader = BufReader::new(stream.try_clone().unwrap());
        let mut length = 0;
        loop {
            let mut line = String::new();
            if reader.read_line(&mut line).unwrap_or(0) == 0 {
                return;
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
        reader.read_exact(&mut body).unwrap();
        let _ = tx.send(String::from_utf8(body).unwrap());
        let reply = serde_json::json!({"choices": [{"message": {"role": "assistant", "content": ANSWER}, "finish_reason": "stop"}]}).to_string();
        let mut stream = stream;
        let _ = write!(stream, "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{reply}", reply.len());
    });
    (url, rx)
}

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scene/tests/fixtures/minimal.json")
}

#[test]
fn decide_sends_the_evidence_prompt_and_writes_d_s() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("minimal.ds.json");
    let (url, body) = serve_once();
    let out = assert_cmd::Command::cargo_bin("drkl")
        .unwrap()
        .args([
            "decide",
            fixture().to_str().unwrap(),
            "--vlm",
            &url,
            "--mode",
            "both",
            "--out",
            ds.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.starts_with("SCENE:\nStraight two-lane road"),
        "{stdout}"
    );
    assert!(stdout.contains("scene minimal:"), "{stdout}");

    let body: serde_json::Value = serde_json::from_str(&body.recv().unwrap()).unwrap();
    let content = body["messages"][0]["content"].as_array().unwrap();
    // The fixture has 1 s of history at 2 Hz: three rendered frames, then the prompt.
    assert_eq!(content.len(), 7);
    assert_eq!(content[4]["text"], "t=0.0 s, bird's-eye view (rendered)");
    let prompt = content[6]["text"].as_str().unwrap();
    assert_eq!(
        prompt.matches(&drkl_vlm::instructions()).count(),
        1,
        "the prompt carries the format instructions"
    );

    let repr = drkl_vlm::DecisionRepr::load(&ds).unwrap();
    assert_eq!(repr.width(), drkl_vlm::repr::DEFAULT_FALLBACK_WIDTH);
}

#[test]
fn decide_rejects_retrieved_mode_without_a_prompt_file() {
    let out = assert_cmd::Command::cargo_bin("drkl")
        .unwrap()
        .args([
            "decide",
            fixture().to_str().unwrap(),
            "--vlm",
            "http://127.0.0.1:9",
            "--mode",
            "retrieved",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    insta::assert_snapshot!(String::from_utf8_lossy(&out.stderr).trim_end(), @"error: --mode retrieved needs the retrieved rule ids: write the prompt with `drkl prompt --mode retrieved --retrieved …` and pass it with --prompt FILE");
}

/// A replayed recording is not recorded again: `--record` with `--backend replay` would be
/// silently ignored, so it is refused before anything is asked or written.
#[test]
fn decide_refuses_record_with_replay() {
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("rec.jsonl");
    std::fs::write(&recording, "").unwrap();
    let again = dir.path().join("again.jsonl");
    let out = assert_cmd::Command::cargo_bin("drkl")
        .unwrap()
        .args(["decide", fixture().to_str().unwrap(), "--backend", "replay"])
        .args(["--vlm", recording.to_str().unwrap()])
        .args(["--record", again.to_str().unwrap()])
        .args(["-o", dir.path().join("d.json").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    insta::assert_snapshot!(String::from_utf8_lossy(&out.stderr).trim_end(), @"error: --record: a replayed recording is not recorded again; drop --record, or record from a live backend (openai or sglang)");
    assert!(!again.exists() && !dir.path().join("d.json").exists());
}
