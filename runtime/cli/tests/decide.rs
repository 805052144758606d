//! `drkl decide` through the binary: the risk-evidence prompt reaches a local chat-completions
//! server on 127.0.0.1, the answer is printed and d_s written.

mod support;

use drkl_test_support::{camera_images, Server};
use std::path::Path;
use support::{drkl_cmd, drkl_ok, fails, minimal, root, stderr_of_failure, succeeds};

const ANSWER: &str = "SCENE:\nStraight two-lane road; car 7 ahead slows down.\nEVENTS:\n- car 7 decelerates\nRISKS:\n- car 7 -> ego: rear-end risk\nDECISION:\nBrake gently and keep the lane.\n<lon:decelerate_gently> <lat:keep_lane> <plan>";

/// The one request a stand-in server answered: `drkl decide` asks once for a good answer.
fn only_request(server: &Server) -> String {
    let mut bodies = server.bodies();
    assert_eq!(bodies.len(), 1, "one request: {bodies:?}");
    bodies.remove(0)
}

/// The images of a chat-completions request and the prompt sent with them.
fn images_and_prompt(body: &str) -> (Vec<String>, String) {
    let body: serde_json::Value = serde_json::from_str(body).unwrap();
    let content = body["messages"][0]["content"].as_array().unwrap();
    let captions = content
        .iter()
        .zip(content.iter().skip(1))
        .filter(|(_, next)| next["type"] == "image_url")
        .map(|(caption, _)| caption["text"].as_str().unwrap().to_string())
        .collect();
    let prompt = content.last().unwrap()["text"]
        .as_str()
        .unwrap()
        .to_string();
    (captions, prompt)
}

const NUMBERS: [&str; 6] = ["no", "one", "two", "three", "four", "five"];

/// The prompt `drkl decide` sends describes the images of the same request: as many as it
/// attaches (rendered frames for full and short history, or the --camera images), and of the
/// kind they are; the prompt's version is printed and recorded with the answer. prompt-v1
/// keeps its fixed sentence whatever is sent.
#[test]
fn decide_describes_the_images_it_sends() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cams: Vec<String> = camera_images(d, 2)
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    let full = root().join("examples/scenes/d4_paper_hidden_pedestrian.json");
    let full = full.to_str().unwrap().to_string();
    let short = minimal().to_str().unwrap().to_string();
    let cases: Vec<(&str, Vec<&str>, usize, &str)> = vec![
        (&full, vec![], 5, "rendered bird's-eye views"),
        (&short, vec![], 3, "rendered bird's-eye views"),
        (
            &short,
            vec!["--history", "0"],
            3,
            "rendered bird's-eye views",
        ),
        (
            &full,
            vec!["--camera", &cams[0], &cams[1]],
            2,
            "front camera images",
        ),
        (&full, vec!["--camera", &cams[1]], 1, "front camera image"),
    ];
    for (i, (scene, extra, n, kind)) in cases.into_iter().enumerate() {
        let server = Server::chat(ANSWER);
        let url = &server.url;
        let record = d.join(format!("rec-{i}.jsonl"));
        let out = succeeds(
            drkl_cmd()
                .args(["decide", scene, "--vlm", url, "--json", "--mode", "none"])
                .args(["--record", record.to_str().unwrap()])
                .args(["-o", d.join(format!("ds-{i}.json")).to_str().unwrap()])
                .args(&extra),
        );
        let (captions, prompt) = images_and_prompt(&only_request(&server));
        assert_eq!(captions.len(), n, "{extra:?}: {captions:?}");
        let sentence = prompt.lines().next().unwrap();
        assert!(
            sentence.contains(&format!("You see {} {kind}", NUMBERS[n])),
            "{extra:?}: {sentence}"
        );
        let earlier = n - 1;
        if earlier == 0 {
            assert!(sentence.contains("with no earlier frames"), "{sentence}");
        } else {
            assert!(
                sentence.contains(&format!("{} earlier frame", NUMBERS[earlier])),
                "{sentence}"
            );
        }
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(summary["prompt_version"], "prompt-v2");
        assert_eq!(summary["frames"].as_array().unwrap().len(), n);
        assert_eq!(summary["frames"][n - 1], captions[n - 1]);
        let line: serde_json::Value =
            serde_json::from_str(std::fs::read_to_string(&record).unwrap().trim()).unwrap();
        assert_eq!(line["prompt_version"], "prompt-v2");
    }

    // prompt-v1: the paper's sentence, whatever is sent, and named so.
    let server = Server::chat(ANSWER);
    let out = drkl_ok(&[
        "decide",
        &short,
        "--vlm",
        &server.url,
        "--json",
        "--prompt-version",
        "v1",
        "-o",
        d.join("ds-v1.json").to_str().unwrap(),
    ]);
    let (captions, prompt) = images_and_prompt(&only_request(&server));
    assert_eq!(captions.len(), 3);
    assert!(prompt.starts_with("You are the decision module of an automated vehicle. You see the current front-camera frame and four earlier frames sampled at 2 Hz.\n"), "{prompt}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(summary["prompt_version"], "prompt-v1");
}

/// A prompt given whole (`drkl prompt -o FILE`, then `drkl decide --prompt FILE`) is sent as
/// written. Its version cannot be told from the text: `--prompt-version` states the template
/// that made it, and without it the version is recorded as `unknown`, in so many words (a
/// missing field would read like a recording made before versions were recorded).
#[test]
fn a_prompt_file_has_the_version_stated_or_unknown() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let short = minimal().to_str().unwrap().to_string();
    let p = d.join("p.txt").to_str().unwrap().to_string();
    let ds = d.join("ds.json").to_str().unwrap().to_string();
    drkl_ok(&[
        "prompt",
        &short,
        "--prompt-version",
        "v1",
        "--mode",
        "none",
        "-o",
        &p,
    ]);
    let written = std::fs::read_to_string(&p).unwrap();
    for (stated, expected) in [
        (&["--prompt-version", "v1"][..], "prompt-v1"),
        (&[], "unknown"),
    ] {
        let server = Server::chat(ANSWER);
        let record = d.join(format!("rec-{expected}.jsonl"));
        let mut args = vec![
            "decide",
            &short,
            "--vlm",
            &server.url,
            "--json",
            "--prompt",
            &p,
        ];
        args.extend_from_slice(stated);
        args.extend(["--record", record.to_str().unwrap(), "-o", &ds]);
        let out = drkl_ok(&args);
        let (_, prompt) = images_and_prompt(&only_request(&server));
        assert_eq!(prompt, written, "the file is sent as written");
        let summary: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(summary["prompt_version"], expected, "{summary}");
        let line: serde_json::Value =
            serde_json::from_str(std::fs::read_to_string(&record).unwrap().trim()).unwrap();
        assert_eq!(line["prompt_version"], expected, "{line}");
    }
    // The text report names it too.
    let server = Server::chat(ANSWER);
    let out = drkl_ok(&[
        "decide",
        &short,
        "--vlm",
        &server.url,
        "--prompt",
        &p,
        "-o",
        &ds,
    ]);
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("1 answer(s) to unknown;"), "{report}");

    // An empty prompt file is refused before anything is asked or written.
    let empty = d.join("empty.txt");
    std::fs::write(&empty, "\n").unwrap();
    let ds_empty = d.join("ds-empty.json").to_str().unwrap().to_string();
    let server = Server::chat(ANSWER);
    let err = stderr_of_failure(&[
        "decide",
        &short,
        "--vlm",
        &server.url,
        "-o",
        &ds_empty,
        "--prompt",
        empty.to_str().unwrap(),
        "--prompt-version",
        "v2",
    ]);
    assert!(
        err.contains(&format!("--prompt {}: the file is empty", empty.display())),
        "{err}"
    );
    assert!(server.received().is_empty());
    assert!(!Path::new(&ds_empty).exists());
}

#[test]
fn decide_sends_the_evidence_prompt_and_writes_d_s() {
    let dir = tempfile::tempdir().unwrap();
    let ds = dir.path().join("minimal.ds.json");
    let server = Server::chat(ANSWER);
    let out = drkl_ok(&[
        "decide",
        minimal().to_str().unwrap(),
        "--vlm",
        &server.url,
        "--mode",
        "both",
        "--out",
        ds.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.starts_with("SCENE:\nStraight two-lane road"),
        "{stdout}"
    );
    assert!(stdout.contains("scene minimal:"), "{stdout}");

    let body: serde_json::Value = serde_json::from_str(&only_request(&server)).unwrap();
    let content = body["messages"][0]["content"].as_array().unwrap();
    // The fixture has 1 s of history at 2 Hz: three rendered frames, then the prompt.
    assert_eq!(content.len(), 7);
    assert_eq!(content[4]["text"], "t=0.0 s, bird's-eye view (rendered)");
    let prompt = content[6]["text"].as_str().unwrap();
    // prompt-v2 says so.
    assert!(
        prompt.starts_with("You are the decision module of an automated vehicle. You see three rendered bird's-eye views of the scene"),
        "{prompt}"
    );
    assert!(stdout.contains("1 answer(s) to prompt-v2;"), "{stdout}");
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
    let err = stderr_of_failure(&[
        "decide",
        minimal().to_str().unwrap(),
        "--vlm",
        "http://127.0.0.1:9",
        "--mode",
        "retrieved",
    ]);
    insta::assert_snapshot!(err.trim_end(), @"error: --mode retrieved needs the retrieved rule ids: write the prompt with `drkl prompt --mode retrieved --retrieved …` and pass it with --prompt FILE");
}

/// A replayed recording is not recorded again: `--record` with `--backend replay` would be
/// silently ignored, so it is refused before anything is asked or written.
#[test]
fn decide_refuses_record_with_replay() {
    let dir = tempfile::tempdir().unwrap();
    let recording = dir.path().join("rec.jsonl");
    std::fs::write(&recording, "").unwrap();
    let again = dir.path().join("again.jsonl");
    let err = fails(
        drkl_cmd()
            .args(["decide", minimal().to_str().unwrap(), "--backend", "replay"])
            .args(["--vlm", recording.to_str().unwrap()])
            .args(["--record", again.to_str().unwrap()])
            .args(["-o", dir.path().join("d.json").to_str().unwrap()]),
    );
    insta::assert_snapshot!(err.trim_end(), @"error: --record: a replayed recording is not recorded again; drop --record, or record from a live backend (openai or sglang)");
    assert!(!again.exists() && !dir.path().join("d.json").exists());
}
