//! Property test: an edited rule base that still checks clean never crashes the reference
//! interpreter. One file of `rules-src/` gets rule-level edits a safety engineer might make
//! (a threshold changed to an extreme, a comparison turned round, a condition deleted or
//! repeated); when the edited rule base checks without errors, its own `test` blocks run
//! through the interpreter, and `drkl reason --rules` and `drkl prompt --rules` run over
//! example scenes, in process. Each ends with status 0 or 1, never a panic.
//!
//! CI runs a short pass. A longer run:
//! `DRKL_FUZZ_CASES=500 cargo test -p drkl --release --test fuzz_rules`.

mod support;

use drkl_test_support::rule_edits::{apply_all, rule_edit};
use proptest::prelude::*;
use serde_json::Value;
use std::path::PathBuf;
use std::sync::OnceLock;
use support::{cases, copy_dir, drkl, root};

/// The rule files, as (path under rules-src, text).
fn rule_files() -> &'static [(PathBuf, String)] {
    static R: OnceLock<Vec<(PathBuf, String)>> = OnceLock::new();
    R.get_or_init(|| {
        let base = root().join("rules-src");
        let mut files = Vec::new();
        let mut dirs = vec![base.clone()];
        while let Some(d) = dirs.pop() {
            for e in std::fs::read_dir(&d).expect("rules-src").flatten() {
                let p = e.path();
                if p.is_dir() {
                    dirs.push(p);
                } else if p.extension().is_some_and(|x| x == "drkl") {
                    let text = std::fs::read_to_string(&p).unwrap();
                    files.push((p.strip_prefix(&base).unwrap().to_path_buf(), text));
                }
            }
        }
        files.sort();
        files
    })
}

const SCENES: &[&str] = &[
    "a1_lead_stopped_at_red.json",
    "b1_pedestrian_on_crosswalk.json",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(8), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn edited_rule_bases_never_crash_the_interpreter(
        which in any::<usize>(),
        edits in prop::collection::vec(rule_edit(), 1..4),
    ) {
        let files = rule_files();
        let (name, text) = &files[which % files.len()];
        let edited = apply_all(text, &edits);
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(root().join("drkl.toml"), dir.path().join("drkl.toml")).unwrap();
        copy_dir(&root().join("ontology"), &dir.path().join("ontology"));
        copy_dir(&root().join("rules-src"), &dir.path().join("rules-src"));
        std::fs::write(dir.path().join("rules-src").join(name), &edited).unwrap();

        let project = drklc::Project::load(dir.path()).expect("the copied project loads");
        let Ok(out) = drklc::check(&project) else { return Ok(()) };
        let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
            // An edit the checker rejects: its diagnostics are the product, and render.
            let _ = out.render_text();
            return Ok(());
        };
        // The rule base's own tests: failures are expected after an edit, crashes are not.
        let _ = drkl_ir::testing::run_tests(rb, None);

        let rules = dir.path().to_str().unwrap();
        for scene in SCENES {
            let scene = root().join("examples/scenes").join(scene);
            let scene = scene.to_str().unwrap();
            let out = dir.path().join("evidence.json");
            let _ = std::fs::remove_file(&out);
            let code = drkl(&["reason", scene, "--rules", rules, "--explain", "-o", out.to_str().unwrap()]);
            if code == 0 {
                let text = std::fs::read_to_string(&out).unwrap();
                serde_json::from_str::<Value>(&text).expect("reason writes JSON");
            } else {
                prop_assert!(!out.exists());
            }
        }
        // Each `--rules` run checks the rule base again, so one prompt is enough.
        let scene = root().join("examples/scenes").join(SCENES[0]);
        let prompt = dir.path().join("prompt.txt");
        drkl(&["prompt", scene.to_str().unwrap(), "--rules", rules, "--mode", "both", "-o", prompt.to_str().unwrap()]);
    }
}
