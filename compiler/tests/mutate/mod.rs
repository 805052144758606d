//! What the property tests share (`fuzz.rs` for DSL sources, `fuzz_ontology.rs` for ontology
//! modules): text mutations (cuts, inserted tokens and copied spans, each on a character
//! boundary, so that every damaged text is still a valid `&str`) and the check that what the
//! checker says of the result can be shown.

use proptest::prelude::*;

/// How many cases a property runs: `DRKL_FUZZ_CASES`, else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("DRKL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One change to a text, at a byte offset taken modulo its length.
#[derive(Debug, Clone)]
pub enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, token: usize },
    Duplicate { at: usize, len: usize },
}

/// The edits up to `max_cut` bytes cut and `max_copy` bytes copied.
pub fn edit(max_cut: usize, max_copy: usize) -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..max_cut).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, token)| Edit::Insert { at, token }),
        (any::<usize>(), 1usize..max_copy).prop_map(|(at, len)| Edit::Duplicate { at, len }),
    ]
}

/// `text` with `edits` applied in turn; inserted tokens are drawn from `tokens`.
pub fn apply(text: &str, edits: &[Edit], tokens: &[&str]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match e {
            Edit::Delete { at, len } => {
                let a = boundary(&s, *at);
                let b = boundary(&s, a + len).max(a);
                s.replace_range(a..b, "");
            }
            Edit::Insert { at, token } => {
                let a = boundary(&s, *at);
                s.insert_str(a, tokens[token % tokens.len()]);
            }
            Edit::Duplicate { at, len } => {
                let a = boundary(&s, *at);
                let b = boundary(&s, a + len).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
        }
    }
    s
}

/// `i` modulo the text's length plus one, moved back to a character boundary.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Every place a diagnostic names lies inside its file, on character boundaries, and the
/// diagnostics render as text and as JSON.
pub fn assert_diagnostics_render(out: &drklc::CheckOutput) {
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
}
