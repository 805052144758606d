//! The input registry is per invocation: commands run at once in one process (as the
//! in-process tests are) never see, or reset, each other's inputs.

mod support;

#[cfg(unix)]
use std::path::Path;
use support::minimal;

/// One thread runs `drkl batch` where one evidence file would replace an input scene (a
/// symbolic link to it sits in `--out`): refused, each time, by the worker that reasons over
/// the scene, long after the scene was registered. Meanwhile another thread runs command after
/// command, each starting and ending its own registry (a global registry reset by each would
/// let the batch write over the link).
#[cfg(unix)]
#[test]
fn parallel_invocations_keep_their_own_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let scenes = dir.path().join("scenes");
    std::fs::create_dir(&scenes).unwrap();
    for name in ["a.json", "b.json", "c.json"] {
        std::fs::copy(minimal(), scenes.join(name)).unwrap();
    }
    let other = dir.path().join("other.json");
    std::fs::copy(minimal(), &other).unwrap();
    let busy_out = dir.path().join("busy.json");
    let (o, w) = (
        other.to_str().unwrap().to_string(),
        busy_out.to_str().unwrap().to_string(),
    );
    let done = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        let busy = scope.spawn(|| {
            let mut codes = Vec::new();
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                codes.push(drkl::main_with(["drkl", "reason", &o, "-o", &w]));
            }
            codes
        });
        for i in 0..8 {
            let out = dir.path().join(format!("out-{i}"));
            std::fs::create_dir(&out).unwrap();
            let link = out.join("b.evidence.json");
            std::os::unix::fs::symlink(scenes.join("b.json"), &link).unwrap();
            let code = drkl::main_with([
                "drkl",
                "batch",
                scenes.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--jobs",
                "2",
            ]);
            assert_eq!(code, 1, "run {i}: the evidence of b.json must be refused");
            assert!(link.is_symlink(), "run {i}: the link was replaced");
            assert_failed_b(&out);
        }
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        let codes = busy.join().unwrap();
        assert!(
            !codes.is_empty() && codes.iter().all(|&c| c == 0),
            "{codes:?}"
        );
    });
    assert_eq!(
        std::fs::read(scenes.join("b.json")).unwrap(),
        std::fs::read(minimal()).unwrap()
    );
}

#[cfg(unix)]
fn assert_failed_b(out: &Path) {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["ok"], 2);
    let failed = summary["failed"][0]["error"].as_str().unwrap();
    assert!(failed.contains("also an input of the command"), "{failed}");
}

/// An input of one invocation is not one of the next: a process that runs several commands
/// may write, in a later one, a file an earlier one read.
#[test]
fn an_earlier_invocations_input_is_not_a_later_ones() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.json");
    std::fs::copy(minimal(), &scene).unwrap();
    let other = dir.path().join("other.json");
    std::fs::copy(minimal(), &other).unwrap();
    let (s, o) = (scene.to_str().unwrap(), other.to_str().unwrap());
    assert_eq!(drkl::main_with(["drkl", "reason", s, "-o", s]), 1);
    assert_eq!(
        std::fs::read(&scene).unwrap(),
        std::fs::read(minimal()).unwrap()
    );
    assert_eq!(drkl::main_with(["drkl", "reason", o, "-o", s]), 0);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&scene).unwrap()).unwrap();
    assert_eq!(v["scene"], "minimal");
}
