//! The replay backend and the recorder that writes its files.

use drkl_test_support::{generate_response, Action, Server};
use drkl_vlm::backend::replay::{Recorder, Replay};
use drkl_vlm::backend::sglang::{ChatTemplate, SglangGenerate};
use drkl_vlm::backend::HttpConfig;
use drkl_vlm::{instructions, Decider, HiddenOutcome, TokenEmbedding, Vlm, VlmRequest};
use std::path::PathBuf;

const ANSWER: &str = "SCENE:\nA road.\nEVENTS:\n- none\nRISKS:\n- none\nDECISION:\nCruise.\n<lon:keep> <lat:keep_lane> <plan>";

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-vlm-replay-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn request(id: &str) -> VlmRequest {
    VlmRequest {
        id: id.to_string(),
        frames: vec![],
        prompt: instructions(),
        prompt_version: None,
    }
}

#[test]
fn responses_are_served_per_scene_in_file_order() {
    let dir = scratch("order");
    let path = dir.join("rec.jsonl");
    let lines = [
        serde_json::json!({"id": "a", "text": "first"}),
        serde_json::json!({"id": "b", "text": ANSWER}),
        serde_json::json!({"id": "a", "text": ANSWER}),
    ];
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    std::fs::write(&path, text).unwrap();

    let replay = Replay::open(&path).unwrap();
    assert_eq!(replay.generate(&request("a")).unwrap().text, "first");
    assert_eq!(replay.generate(&request("a")).unwrap().text, ANSWER);
    assert_eq!(
        replay.generate(&request("b")).unwrap().hidden,
        HiddenOutcome::NotProvided
    );
    let used_up = replay.generate(&request("a")).unwrap_err().to_string();
    let missing = replay.generate(&request("zzz")).unwrap_err().to_string();
    let shown = |s: String| s.replace(&path.display().to_string(), "rec.jsonl");
    insta::assert_snapshot!(format!("{}\n{}", shown(used_up), shown(missing)), @r"
    rec.jsonl: all 2 recorded responses for scene `a` are used up; a retry needs one more line
    rec.jsonl: no recorded response for scene `zzz` (the file records: a, b)
    ");

    // A malformed first answer replays into the same retry.
    let replay = Replay::open(&path).unwrap();
    let table = TokenEmbedding::seeded(3, 8).unwrap();
    let decided = Decider::new(&replay, &table, 2)
        .decide(&request("a"))
        .unwrap();
    assert_eq!(decided.attempts, 2);
}

#[test]
fn a_bad_line_names_the_file_and_line() {
    let dir = scratch("bad");
    let path = dir.join("rec.jsonl");
    std::fs::write(
        &path,
        "{\"id\": \"a\", \"text\": \"x\"}\n\n{\"id\": \"b\"}\n",
    )
    .unwrap();
    let err = Replay::open(&path).err().unwrap().to_string();
    insta::assert_snapshot!(err.replace(&path.display().to_string(), "rec.jsonl"), @r#"rec.jsonl: line 3: not a recorded response (missing field `text` at line 1 column 11); each line must be {"id": …, "text": …, "states"?: …, "prompt_version"?: …}"#);
}

#[test]
fn a_recorded_sglang_run_replays_to_the_same_d_s() {
    let pieces: Vec<&str> = ANSWER.split_inclusive('\n').chain(["<|im_end|>"]).collect();
    let server = Server::start(vec![Action::Json(200, generate_response(&pieces, 7))]);
    let dir = scratch("record");
    let path = dir.join("rec.jsonl");
    let live =
        SglangGenerate::new(HttpConfig::new(server.url.clone()), ChatTemplate::qwen_vl()).unwrap();
    let recorder = Recorder::new(live, &path);
    let table = TokenEmbedding::seeded(3, 8).unwrap();
    let live_run = Decider::new(&recorder, &table, 1)
        .decide(&request("s"))
        .unwrap();

    let replay = Replay::open(&path).unwrap();
    let replayed = Decider::new(&replay, &table, 1)
        .decide(&request("s"))
        .unwrap();
    assert_eq!(replayed.answer, live_run.answer);
    assert_eq!(replayed.repr.concat(), live_run.repr.concat());
    assert_eq!(replayed.repr.width(), drkl_test_support::WIDTH);
}

/// The recorder notes the template that made the prompt; replay reads recordings with and
/// without that note (those made before it was recorded) alike.
#[test]
fn recordings_name_the_prompt_version_and_old_ones_still_replay() {
    let server = Server::start(vec![
        Action::Json(200, drkl_test_support::chat_response(ANSWER)),
        Action::Json(200, drkl_test_support::chat_response(ANSWER)),
    ]);
    let dir = scratch("version");
    let path = dir.join("rec.jsonl");
    let live =
        drkl_vlm::backend::openai::OpenAiChat::new(HttpConfig::new(server.url.clone())).unwrap();
    let recorder = Recorder::new(live, &path);
    let versioned = VlmRequest {
        prompt_version: Some("prompt-v2".into()),
        ..request("new")
    };
    recorder.generate(&versioned).unwrap();
    recorder.generate(&request("unknown")).unwrap();
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines[0]["prompt_version"], "prompt-v2");
    assert!(lines[1].get("prompt_version").is_none(), "{}", lines[1]);
    // A line as recordings had it before, beside the new ones.
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str(&format!(
        "{}\n",
        serde_json::json!({"id": "old", "text": ANSWER})
    ));
    std::fs::write(&path, text).unwrap();
    let replay = Replay::open(&path).unwrap();
    for id in ["new", "unknown", "old"] {
        assert_eq!(replay.generate(&request(id)).unwrap().text, ANSWER);
    }
}
