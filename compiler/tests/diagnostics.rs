//! Diagnostic cases: each `tests/cases/NAME.drkl` is checked against the starter ontology and
//! snapshotted (source, rendered text, JSON lines). The case's `// expect:` line lists the codes
//! it must produce, exactly (order-insensitive), so a case fails on a missing or extra
//! diagnostic even before its snapshot is reviewed.
//!
//! A case may hold several files: a line `// ==== file: other.drkl` starts another rule file,
//! `// ==== ontology: extra.ofn` an extra ontology file.

use std::path::Path;

include!(concat!(env!("OUT_DIR"), "/diagnostic_cases.rs"));

fn starter_ontology() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter/ontology");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("starter ontology")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ofn"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = format!(
                "starter/{}",
                p.file_name().unwrap_or_default().to_string_lossy()
            );
            (name, std::fs::read_to_string(&p).expect("readable"))
        })
        .collect()
}

struct Case {
    rules: Vec<(String, String)>,
    ontology: Vec<(String, String)>,
    expect: Vec<String>,
}

fn parse_case(name: &str, text: &str) -> Case {
    let mut case = Case {
        rules: Vec::new(),
        ontology: starter_ontology(),
        expect: Vec::new(),
    };
    let mut current: (bool, String, String) = (false, format!("cases/{name}.drkl"), String::new());
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim();
        if let Some(codes) = trimmed.strip_prefix("// expect:") {
            case.expect
                .extend(codes.split_whitespace().map(str::to_string));
        }
        let section = trimmed
            .strip_prefix("// ==== file:")
            .map(|f| (false, f))
            .or_else(|| trimmed.strip_prefix("// ==== ontology:").map(|f| (true, f)));
        if let Some((is_ontology, file)) = section {
            let done = std::mem::replace(
                &mut current,
                (is_ontology, format!("cases/{}", file.trim()), String::new()),
            );
            push(&mut case, done);
            continue;
        }
        current.2.push_str(line);
    }
    push(&mut case, current);
    case
}

fn push(case: &mut Case, (is_ontology, path, text): (bool, String, String)) {
    if is_ontology {
        case.ontology.push((path, text));
    } else {
        case.rules.push((path, text));
    }
}

fn run_case(name: &str) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/cases")
        .join(format!("{name}.drkl"));
    let text = std::fs::read_to_string(&path).expect("case file");
    let case = parse_case(name, &text);
    let out = drklc::check_sources(&case.ontology, &case.rules);
    let mut got: Vec<String> = out.diagnostics.iter().map(|d| d.code.to_string()).collect();
    let mut want = case.expect.clone();
    got.sort();
    want.sort();
    assert_eq!(
        got,
        want,
        "case {name}: codes differ\n{}",
        out.render_text()
    );
    // Every diagnostic of a rule file points into that file.
    for d in &out.diagnostics {
        if let Some(p) = &d.primary {
            let f = out.sources.get(p.file);
            assert!(p.span.end <= f.text.len(), "span out of range in {name}");
        }
    }
    let snapshot = format!(
        "--- source ---\n{text}\n--- text ---\n{}\n--- json ---\n{}",
        out.render_text(),
        out.render_json()
    );
    insta::assert_snapshot!(name, snapshot);
}
