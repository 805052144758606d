//! Property test: the parser, checker and formatter never panic, on random text or on
//! mutations of valid files, and the formatter stays idempotent on whatever it accepts.
//!
//! CI runs a short pass. A longer run: `DRKL_FUZZ_CASES=20000 cargo test -p drklc --release --test fuzz`.

use drkl_vocab::Vocabulary;
use drklc::fmt::format_source;
mod mutate;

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
    // A byte-order mark: skipped at the start of a file, an error anywhere else.
    "\u{FEFF}",
    // Joiners from other languages, which get their own help.
    "and",
    "or",
    "&&",
    "||",
];

fn check(text: &str) {
    let out = drklc::check_with_vocabulary(
        vocab().clone(),
        &[("fuzz.drkl".to_string(), text.to_string())],
    );
    mutate::assert_diagnostics_render(&out);
    if let Ok(once) = format_source(text) {
        assert_eq!(
            format_source(&once).as_ref(),
            Ok(&once),
            "formatting is not idempotent for {text:?}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: mutate::cases(150), failure_persistence: None, ..ProptestConfig::default() })]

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
    fn mutated_valid_files_never_panic(seed in 0usize..3, edits in prop::collection::vec(mutate::edit(40, 80), 1..6)) {
        let seeds = seeds();
        let text = mutate::apply(&seeds[seed % seeds.len()], &edits, TOKENS);
        check(&text);
    }
}
