//! Property test: the parser, checker and formatter never panic, on random text or on
//! mutations of valid files, and the formatter stays idempotent on whatever it accepts.
//!
//! CI runs a short pass. A longer run: `DRKL_FUZZ_CASES=20000 cargo test -p drklc --release --test fuzz`.

use drkl_vocab::Vocabulary;
use drklc::fmt::format_source;
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

fn vocab() -> &'static Vocabulary {
    static V: OnceLock<Vocabulary> = OnceLock::new();
    V.get_or_init(|| {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter/ontology/starter.ofn");
        let text = std::fs::read_to_string(path).expect("starter ontology");
        drkl_owl::load_ontology_files(&[("starter.ofn".to_string(), text)]).0
    })
}

fn seeds() -> &'static Vec<String> {
    static S: OnceLock<Vec<String>> = OnceLock::new();
    S.get_or_init(|| {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter/rules");
        let mut files: Vec<_> = std::fs::read_dir(dir)
            .expect("starter rules")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .collect();
        files.sort();
        files
            .iter()
            .map(|p| std::fs::read_to_string(p).expect("readable"))
            .collect()
    })
}

fn cases() -> u32 {
    std::env::var("DRKL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(150)
}

const TOKENS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "=>",
    ",",
    ":",
    "@",
    "=",
    "<",
    "<=",
    "!=",
    "+",
    "-",
    "*",
    "/",
    "^",
    "\"",
    "//",
    "///",
    "\n",
    " ",
    "let",
    "rule",
    "risk",
    "event",
    "relation",
    "test",
    "facts",
    "expect",
    "not",
    "by",
    "const",
    "module",
    "type",
    "category",
    "describe",
    "source",
    "0",
    "2.5",
    "-3",
    "1e9",
    "m/s",
    "m/s^2",
    "km/h",
    "deg",
    "x",
    "f",
    "Car",
    "Vehicle",
    "speed",
    "pow",
    "abs",
    "min",
    "{x}",
    "poses_risk_to",
    "é",
    "\u{1F697}",
];

fn check(text: &str) {
    let out = drklc::check_with_vocabulary(
        vocab().clone(),
        &[("fuzz.drkl".to_string(), text.to_string())],
    );
    // Every reported place lies inside its file, on character boundaries.
    for d in &out.diagnostics {
        for l in d.primary.iter().chain(d.secondary.iter()) {
            let f = out.sources.get(l.file);
            assert!(
                l.span.start <= l.span.end && l.span.end <= f.text.len(),
                "{d:?}"
            );
            assert!(
                f.text.is_char_boundary(l.span.start) && f.text.is_char_boundary(l.span.end),
                "{d:?}"
            );
        }
    }
    let _ = out.render_text();
    let _ = out.render_json();
    if let Ok(once) = format_source(text) {
        assert_eq!(
            format_source(&once).as_ref(),
            Ok(&once),
            "formatting is not idempotent for {text:?}"
        );
    }
}

#[derive(Debug, Clone)]
enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Duplicate { at: usize, len: usize },
}

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        let fix = |s: &str, i: usize| {
            let mut i = i % (s.len() + 1);
            while !s.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        match e {
            Edit::Delete { at, len } => {
                let a = fix(&s, *at);
                let b = fix(&s, a + len);
                s.replace_range(a..b.max(a), "");
            }
            Edit::Insert { at, token } => {
                let a = fix(&s, *at);
                s.insert_str(a, TOKENS[token % TOKENS.len()]);
            }
            Edit::Duplicate { at, len } => {
                let a = fix(&s, *at);
                let b = fix(&s, a + len).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, token)| Edit::Insert { at, token }),
        (any::<usize>(), 1usize..80).prop_map(|(at, len)| Edit::Duplicate { at, len }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_token_soup_never_panics(tokens in prop::collection::vec(any::<usize>(), 0..120)) {
        let text: String = tokens.iter().map(|t| TOKENS[t % TOKENS.len()]).collect::<Vec<_>>().join(" ");
        check(&text);
    }

    #[test]
    fn random_text_never_panics(text in "\\PC{0,300}") {
        check(&text);
    }

    #[test]
    fn mutated_valid_files_never_panic(seed in 0usize..3, edits in prop::collection::vec(edit(), 1..6)) {
        let seeds = seeds();
        let text = apply(&seeds[seed % seeds.len()], &edits);
        check(&text);
    }
}
