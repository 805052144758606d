//! `drkl prompt` with the built-in templates: prompt-v2 (the default) says what images `drkl
//! decide` sends with the prompt for the same scene and options; prompt-v1 (`--prompt-version
//! v1`) keeps the paper's fixed sentence.

mod support;

use support::{minimal, root, run, stdout_of};

/// Current frame at 1 s, frames every 0.5 s: 1 s of history.
fn short_history() -> String {
    minimal().display().to_string()
}

/// Current frame at 2 s, frames every 0.5 s: the paper's 2 s of history.
fn full_history() -> String {
    root()
        .join("examples/scenes/d4_paper_hidden_pedestrian.json")
        .display()
        .to_string()
}

const V1_LINE: &str = "You are the decision module of an automated vehicle. You see the current front-camera frame and four earlier frames sampled at 2 Hz.";

/// The first line, the one the versions differ in.
fn first_line(prompt: &str) -> &str {
    prompt.lines().next().unwrap()
}

#[test]
fn prompt_v2_for_a_scene_with_full_history() {
    let p = stdout_of(&["prompt", &full_history(), "--mode", "both"]);
    insta::assert_snapshot!(p);
}

#[test]
fn prompt_v2_for_a_scene_with_short_history() {
    let p = stdout_of(&["prompt", &short_history(), "--mode", "both"]);
    insta::assert_snapshot!(p);
}

/// prompt-v1 is v2 with the paper's fixed sentence in place of the visual-input one, for every
/// scene and mode; it does not follow the frames.
#[test]
fn prompt_v1_keeps_the_fixed_sentence() {
    for scene in [full_history(), short_history()] {
        for mode in ["none", "inferred", "descriptions", "both"] {
            let v1 = stdout_of(&["prompt", &scene, "--mode", mode, "--prompt-version", "v1"]);
            let v2 = stdout_of(&["prompt", &scene, "--mode", mode]);
            assert_eq!(first_line(&v1), V1_LINE);
            assert_ne!(first_line(&v2), V1_LINE);
            assert_eq!(
                v1.replacen(V1_LINE, first_line(&v2), 1),
                v2,
                "{scene} --mode {mode}"
            );
            // Naming the default gives the default.
            let named = stdout_of(&["prompt", &scene, "--mode", mode, "--prompt-version", "v2"]);
            assert_eq!(named, v2);
        }
    }
}

/// The sentence follows what `drkl decide` sends: the scene's frames at 2 Hz rendered (not the
/// adapter's --history / --rate, which do not change the frames sent), or the --camera images.
#[test]
fn the_sentence_follows_what_decide_would_send() {
    let s = short_history();
    let first = |extra: &[&str]| {
        let mut args = vec!["prompt", s.as_str(), "--mode", "none"];
        args.extend_from_slice(extra);
        first_line(&stdout_of(&args)).to_string()
    };
    let rendered = first(&[]);
    assert!(
        rendered.contains("You see three rendered bird's-eye views"),
        "{rendered}"
    );
    assert_eq!(first(&["--history", "1", "--rate", "1"]), rendered);
    // The images are only counted, not read.
    let one = first(&["--camera", "now.png"]);
    assert!(
        one.ends_with("You see one front camera image: the current frame, with no earlier frames."),
        "{one}"
    );
    let views = first(&["--camera", "a.jpg", "b.jpg", "--camera-view", "dash camera"]);
    assert!(
        views.contains("You see two dash camera images, oldest first: one earlier frame from 0.5 s before, then the current frame."),
        "{views}"
    );
    let full = first_line(&stdout_of(&["prompt", &full_history(), "--mode", "none"])).to_string();
    assert!(
        full.contains("You see five rendered bird's-eye views"),
        "{full}"
    );
    assert!(
        full.contains("four earlier frames sampled at 2 Hz (0.5 s apart)"),
        "{full}"
    );
}

/// A template of one's own may carry {{visual_input}}; a built-in version and --template are
/// not given together.
#[test]
fn own_templates_may_describe_the_visual_input() {
    let dir = tempfile::tempdir().unwrap();
    let t = dir.path().join("t.txt");
    std::fs::write(
        &t,
        "IMAGES: {{visual_input}}\n{{context}}\n{{evidence}}\n{{instructions}}\n",
    )
    .unwrap();
    let t = t.to_str().unwrap();
    let p = stdout_of(&["prompt", &short_history(), "--template", t]);
    assert!(
        p.starts_with("IMAGES: You see three rendered bird's-eye views"),
        "{p}"
    );
    let out = run(&[
        "prompt",
        &short_history(),
        "--template",
        t,
        "--prompt-version",
        "v1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("cannot be used with"), "{err}");
}
