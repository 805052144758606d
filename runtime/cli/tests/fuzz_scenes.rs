//! Property test: damaged inputs never crash the runtime. Mutations of the example scenes
//! (values changed, scaled, removed, duplicated; bytes cut and copied), of the importers'
//! fixtures and of the shared CommonRoad scenarios (when `../shared/data` is there) go through
//! `drkl reason`, `prompt`, `facts`, `closure`, `plan`, `batch` and `import` in process. Each
//! run ends with status 0 or 1 (a clear error), never a panic, and a failed run leaves no
//! output file behind.
//!
//! CI runs a short pass. A longer run:
//! `DRKL_FUZZ_CASES=2000 cargo test -p drkl --release --test fuzz_scenes`.

mod support;

use proptest::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use support::{cases, drkl, root};

/// The example scenes, parsed.
fn scenes() -> &'static [Value] {
    static S: OnceLock<Vec<Value>> = OnceLock::new();
    S.get_or_init(|| {
        let mut files: Vec<_> = std::fs::read_dir(root().join("examples/scenes"))
            .expect("examples/scenes")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "json") && !drkl_scene::is_sidecar(p))
            .collect();
        files.sort();
        files
            .iter()
            .map(|p| serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap())
            .collect()
    })
}

fn fixture(name: &str) -> String {
    std::fs::read_to_string(root().join("runtime/scene/tests/fixtures").join(name))
        .expect("importer fixture")
}

/// Every scene command over the file; outputs go to `dir`. A run that fails writes nothing.
fn run_scene_commands(scene: &Path, dir: &Path) {
    // The adapter's contract: a scene that passes validation gives finite numbers only (a
    // broken one is an error the commands below cannot tell from any other).
    let text = std::fs::read_to_string(scene).unwrap();
    if let Ok(valid) =
        drkl_scene::parse_scene(&text, "fuzz").and_then(|v| drkl_scene::check(v, "fuzz"))
    {
        let facts = drkl_scene::adapter::scene_facts(&valid, &Default::default(), "fuzz");
        if let Err(e @ drkl_scene::SceneError::NotFinite { .. }) = facts {
            panic!("{e}");
        }
    }
    let s = scene.to_str().unwrap();
    let outputs: [(&[&str], &str); 5] = [
        (&["reason", s, "--explain"], "reason.json"),
        (
            &["reason", s, "--format", "text", "--all-frames"],
            "reason.txt",
        ),
        (&["prompt", s, "--mode", "both"], "prompt.txt"),
        (&["facts", s], "facts.nt"),
        (&["closure", s], "closure.txt"),
    ];
    for (args, name) in outputs {
        let out = dir.join(name);
        let out_s = out.to_str().unwrap().to_string();
        let mut all = args.to_vec();
        all.extend(["-o", &out_s]);
        let code = drkl(&all);
        if code == 0 {
            let text = std::fs::read_to_string(&out).expect("output written");
            if name.ends_with(".json") {
                serde_json::from_str::<Value>(&text).expect("reason writes JSON");
            }
            std::fs::remove_file(&out).unwrap();
        } else {
            assert!(!out.exists(), "drkl {args:?} failed but left {name}");
        }
    }
    // `plan` writes a trajectory and its picture over the BEV (fallback decision, the
    // committed checkpoint): both or neither.
    let plan = dir.join("plan.json");
    let png = dir.join("plan.png");
    let code = drkl(&["plan", s, "-o", plan.to_str().unwrap()]);
    if code == 0 {
        let text = std::fs::read_to_string(&plan).expect("plan written");
        serde_json::from_str::<Value>(&text).expect("plan writes JSON");
        assert!(png.is_file(), "plan wrote no PNG");
        std::fs::remove_file(&plan).unwrap();
        std::fs::remove_file(&png).unwrap();
    } else {
        assert!(!plan.exists() && !png.exists(), "a failed plan left output");
    }
}

/// A damaged scene's text through the scene commands and `batch`.
fn run_damaged_scene(text: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.json");
    std::fs::write(&path, text).unwrap();
    run_scene_commands(&path, dir.path());
    run_batch(text, dir.path());
}

/// `batch` over a folder of the damaged scene and a good one: the good one's evidence is
/// written whatever the damaged one does, and a failure is listed in the summary.
fn run_batch(scene_text: &str, dir: &Path) {
    let input = dir.join("batch-in");
    std::fs::create_dir_all(&input).unwrap();
    std::fs::write(input.join("damaged.json"), scene_text).unwrap();
    std::fs::copy(
        root().join("examples/scenes/a1_lead_stopped_at_red.json"),
        input.join("good.json"),
    )
    .unwrap();
    let out = dir.join("batch-out");
    let code = drkl(&[
        "batch",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "1",
    ]);
    assert!(out.join("good.evidence.json").is_file());
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let failed = summary["failed"].as_array().unwrap();
    assert_eq!(code == 1, failed.len() == 1, "{summary}");
    assert_eq!(
        out.join("damaged.evidence.json").is_file(),
        failed.is_empty()
    );
}

/// One change to a JSON tree, at the `at`-th node in document order.
#[derive(Debug, Clone)]
enum ValueEdit {
    Number {
        at: usize,
        value: usize,
    },
    /// A number scaled by one of [`FACTORS`]: mostly still a valid scene, with its geometry
    /// bent (a point moved onto its neighbour, a speed reversed, a size halved).
    Scale {
        at: usize,
        factor: usize,
    },
    Text {
        at: usize,
        value: usize,
    },
    Remove {
        at: usize,
    },
    Duplicate {
        at: usize,
    },
    Null {
        at: usize,
    },
}

/// Numbers a damaged scene may hold: out of range, negative, zero, huge, tiny.
const NUMBERS: &[f64] = &[0.0, -1.0, 1.0, 0.5, -1e9, 1e300, -1e300, 1e-300, 4e9, 12.0];
const FACTORS: &[f64] = &[0.0, 0.5, 0.999, 1.001, 2.0, -1.0, 10.0];
/// Strings: empty, ids that exist in many scenes, odd text.
const TEXTS: &[&str] = &[
    "",
    "ego",
    "car_1",
    "f0",
    "lane_1",
    "x",
    "car",
    "é\u{1F697}",
    "0",
    "a/b",
    "../x",
];

fn edit_value(v: &mut Value, edit: &ValueEdit) {
    if let ValueEdit::Scale { at, factor } = edit {
        // The `at`-th number, so that the edit always lands on one.
        let mut numbers: Vec<&mut Value> = Vec::new();
        collect_numbers(v, &mut numbers);
        if !numbers.is_empty() {
            let n = numbers.len();
            let x = &mut numbers[at % n];
            let scaled = x.as_f64().unwrap() * FACTORS[factor % FACTORS.len()];
            // An integer (a frame id) stays one.
            **x = if x.is_f64() {
                serde_json::json!(scaled)
            } else {
                serde_json::json!(scaled.round() as i64)
            };
        }
        return;
    }
    let target = match edit {
        ValueEdit::Number { at, .. }
        | ValueEdit::Scale { at, .. }
        | ValueEdit::Text { at, .. }
        | ValueEdit::Remove { at }
        | ValueEdit::Duplicate { at }
        | ValueEdit::Null { at } => *at,
    };
    let count = count_nodes(v);
    let mut n = target % count;
    apply_at(v, &mut n, edit);
}

fn collect_numbers<'a>(v: &'a mut Value, out: &mut Vec<&'a mut Value>) {
    match v {
        Value::Number(_) => out.push(v),
        Value::Array(a) => a.iter_mut().for_each(|x| collect_numbers(x, out)),
        Value::Object(o) => o.values_mut().for_each(|x| collect_numbers(x, out)),
        _ => {}
    }
}

fn count_nodes(v: &Value) -> usize {
    1 + match v {
        Value::Array(a) => a.iter().map(count_nodes).sum(),
        Value::Object(o) => o.values().map(count_nodes).sum(),
        _ => 0,
    }
}

/// Applies `edit` at node `n` of `v` in pre-order (`v` itself is node 0); true once applied.
/// `n` counts down as nodes are passed, so it is never decremented below the target.
fn apply_at(v: &mut Value, n: &mut usize, edit: &ValueEdit) -> bool {
    if *n == 0 {
        match edit {
            ValueEdit::Number { value, .. } => {
                *v = serde_json::json!(NUMBERS[value % NUMBERS.len()]);
            }
            ValueEdit::Scale { .. } => unreachable!("scaled in edit_value"),
            ValueEdit::Text { value, .. } => {
                *v = Value::String(TEXTS[value % TEXTS.len()].to_string());
            }
            ValueEdit::Null { .. } => *v = Value::Null,
            // Removing and duplicating act on a child, so the container does them (below);
            // the document itself is left as it is.
            ValueEdit::Remove { .. } | ValueEdit::Duplicate { .. } => {}
        }
        return true;
    }
    let structural = matches!(edit, ValueEdit::Remove { .. } | ValueEdit::Duplicate { .. });
    match v {
        Value::Array(a) => {
            for i in 0..a.len() {
                *n -= 1;
                if *n == 0 && structural {
                    if let ValueEdit::Remove { .. } = edit {
                        a.remove(i);
                    } else {
                        let copy = a[i].clone();
                        a.insert(i, copy);
                    }
                    return true;
                }
                if apply_at(&mut a[i], n, edit) {
                    return true;
                }
            }
        }
        Value::Object(o) => {
            let keys: Vec<String> = o.keys().cloned().collect();
            for k in keys {
                *n -= 1;
                if *n == 0 && structural {
                    // An object cannot hold a key twice, so a duplicate is a removal's no-op.
                    if let ValueEdit::Remove { .. } = edit {
                        o.remove(&k);
                    }
                    return true;
                }
                if apply_at(o.get_mut(&k).unwrap(), n, edit) {
                    return true;
                }
            }
        }
        _ => {}
    }
    false
}

fn value_edit() -> impl Strategy<Value = ValueEdit> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(at, value)| ValueEdit::Number { at, value }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, factor)| ValueEdit::Scale { at, factor }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, factor)| ValueEdit::Scale { at, factor }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, value)| ValueEdit::Text { at, value }),
        any::<usize>().prop_map(|at| ValueEdit::Remove { at }),
        any::<usize>().prop_map(|at| ValueEdit::Duplicate { at }),
        any::<usize>().prop_map(|at| ValueEdit::Null { at }),
    ]
}

/// A byte-level change: a cut, or a copied span, on a character boundary.
#[derive(Debug, Clone)]
enum ByteEdit {
    Delete { at: usize, len: usize },
    Duplicate { at: usize, len: usize },
}

fn apply_bytes(text: &str, edits: &[ByteEdit]) -> String {
    let mut s = text.to_string();
    let fix = |s: &str, i: usize| {
        let mut i = i % (s.len() + 1);
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    for e in edits {
        match e {
            ByteEdit::Delete { at, len } => {
                let a = fix(&s, *at);
                let b = fix(&s, a + len).max(a);
                s.replace_range(a..b, "");
            }
            ByteEdit::Duplicate { at, len } => {
                let a = fix(&s, *at);
                let b = fix(&s, a + len).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| ByteEdit::Delete { at, len }),
        (any::<usize>(), 1usize..80).prop_map(|(at, len)| ByteEdit::Duplicate { at, len }),
    ]
}

/// The smaller CommonRoad scenarios of the shared data, or `None` (said once) without it.
fn commonroad_files() -> Option<&'static [String]> {
    static F: OnceLock<Option<Vec<String>>> = OnceLock::new();
    F.get_or_init(|| {
        let dir = root().join("../shared/data/commonroad");
        let Ok(entries) = std::fs::read_dir(&dir) else {
            eprintln!("skipped: {} is absent", dir.display());
            return None;
        };
        let mut files: Vec<(u64, PathBuf)> = entries
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.extension().is_some_and(|x| x == "xml"))
            .map(|p| (std::fs::metadata(&p).map_or(u64::MAX, |m| m.len()), p))
            .collect();
        files.sort();
        // The four smallest keep a debug-build case fast.
        let texts: Vec<String> = files
            .iter()
            .take(4)
            .filter_map(|(_, p)| std::fs::read_to_string(p).ok())
            .collect();
        (!texts.is_empty()).then_some(texts)
    })
    .as_deref()
}

/// What a number in the XML may become.
const XML_VALUES: &[&str] = &[
    "0", "-1", "1e300", "-1e300", "nan", "inf", "", "x", "1e-300", "4e9",
];

/// Byte ranges of the numbers in XML text (between `>` and `<`, or any digit run).
fn xml_numbers(xml: &str) -> Vec<(usize, usize)> {
    let b = xml.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i].is_ascii_digit() || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit()) {
            let s = i;
            i += 1;
            while i < b.len()
                && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'-'))
            {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(48), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn scenes_with_damaged_values_never_crash(
        which in any::<usize>(),
        edits in prop::collection::vec(value_edit(), 1..5),
    ) {
        let scenes = scenes();
        let mut scene = scenes[which % scenes.len()].clone();
        for e in &edits {
            edit_value(&mut scene, e);
        }
        run_damaged_scene(&serde_json::to_string_pretty(&scene).unwrap());
    }

    #[test]
    fn scenes_with_damaged_bytes_never_crash(
        which in any::<usize>(),
        edits in prop::collection::vec(byte_edit(), 1..4),
    ) {
        let scenes = scenes();
        let text = serde_json::to_string_pretty(&scenes[which % scenes.len()]).unwrap();
        run_damaged_scene(&apply_bytes(&text, &edits));
    }

    #[test]
    fn damaged_importer_inputs_never_crash(
        nureasoning in any::<bool>(),
        value_edits in prop::collection::vec(value_edit(), 0..4),
        byte_edits in prop::collection::vec(byte_edit(), 0..2),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let (format, input) = if nureasoning {
            let mut clip: Value = serde_json::from_str(&fixture("nureasoning_clip.json")).unwrap();
            for e in &value_edits {
                edit_value(&mut clip, e);
            }
            ("nureasoning", serde_json::to_string(&clip).unwrap())
        } else {
            // A JSON-lines log: the edits fall on one line each.
            let text = fixture("highway.jsonl");
            let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
            for (i, e) in value_edits.iter().enumerate() {
                let k = i * 7 % lines.len();
                if let Ok(mut v) = serde_json::from_str::<Value>(&lines[k]) {
                    edit_value(&mut v, e);
                    lines[k] = serde_json::to_string(&v).unwrap();
                }
            }
            ("highway-env", lines.join("\n"))
        };
        let input_path = dir.path().join("input");
        std::fs::write(&input_path, apply_bytes(&input, &byte_edits)).unwrap();
        let out = dir.path().join("scenes");
        let code = drkl(&["import", format, input_path.to_str().unwrap(), "-o", out.to_str().unwrap(), "--every", "4"]);
        if code == 1 {
            prop_assert!(!out.exists(), "a failed import left {}", out.display());
            return Ok(());
        }
        let mut written: Vec<PathBuf> = if out.is_dir() {
            std::fs::read_dir(&out).unwrap().flatten().map(|e| e.path()).collect()
        } else {
            vec![out.clone()]
        };
        written.sort();
        for scene in written.iter().take(2) {
            run_scene_commands(scene, dir.path());
        }
    }

    /// CommonRoad XML from `../shared/data` (skipped when it is absent): numbers in the text
    /// replaced by extremes or junk, lines dropped, bytes cut.
    #[test]
    fn damaged_commonroad_never_crashes(
        which in any::<usize>(),
        numbers in prop::collection::vec((any::<usize>(), any::<usize>()), 0..4),
        drop_lines in prop::collection::vec(any::<usize>(), 0..3),
        byte_edits in prop::collection::vec(byte_edit(), 0..2),
    ) {
        let Some(files) = commonroad_files() else {
            return Ok(());
        };
        let mut xml = files[which % files.len()].clone();
        for (at, value) in &numbers {
            let places = xml_numbers(&xml);
            if !places.is_empty() {
                let (a, b) = places[at % places.len()];
                xml.replace_range(a..b, XML_VALUES[value % XML_VALUES.len()]);
            }
        }
        for at in &drop_lines {
            let mut lines: Vec<&str> = xml.lines().collect();
            let k = at % lines.len().max(1);
            if k < lines.len() {
                lines.remove(k);
            }
            xml = lines.join("\n");
        }
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("scenario.xml");
        std::fs::write(&input, apply_bytes(&xml, &byte_edits)).unwrap();
        let out = dir.path().join("scene.json");
        let code = drkl(&["import", "commonroad", input.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        if code == 1 {
            prop_assert!(!out.exists(), "a failed import left {}", out.display());
        } else {
            run_scene_commands(&out, dir.path());
        }
    }
}
