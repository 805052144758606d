//! The server survives random edits: every request is answered and the server keeps running.
//! Seeded, so a failure reproduces; `DRKL_LSP_EDITS=5000` runs longer.

mod support;

use lsp_types as lsp;
use support::*;

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const SNIPPETS: &[&str] = &[
    "{",
    "}",
    "(",
    ")",
    "@",
    ":",
    "\"",
    "=>",
    "let x = ",
    " / 0",
    "1.5 m/s^2",
    "km/h",
    "risk rule r",
    "\n",
    "///",
    "// c",
    "Ve",
    "speed(",
    "é",
    "→",
    "test t { facts { ",
    "expect not ",
    "by ",
    ",",
];

#[test]
fn random_edits_never_crash_the_server() {
    let n: usize = std::env::var("DRKL_LSP_EDITS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(150);
    let path = starter_root().join("rules/risks.drkl");
    let mut text = std::fs::read_to_string(&path).unwrap();
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    for version in 0..n {
        // Edit at a char boundary: delete a few chars, insert a snippet.
        let mut at = rng.below(text.len() + 1);
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let mut end = (at + rng.below(8)).min(text.len());
        while !text.is_char_boundary(end) {
            end += 1;
        }
        text.replace_range(at..end, SNIPPETS[rng.below(SNIPPETS.len())]);
        c.change(&path, version as i32 + 2, &text);
        let line = rng.below(text.lines().count() + 2) as u32;
        let pos = lsp::TextDocumentPositionParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
            position: lsp::Position::new(line, rng.below(40) as u32),
        };
        let resp = match version % 4 {
            0 => c.request::<lsp::request::HoverRequest>(lsp::HoverParams {
                text_document_position_params: pos,
                work_done_progress_params: Default::default(),
            }),
            1 => c.request::<lsp::request::Completion>(lsp::CompletionParams {
                text_document_position: pos,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
                context: None,
            }),
            2 => c.request::<lsp::request::SemanticTokensFullRequest>(lsp::SemanticTokensParams {
                text_document: pos.text_document,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
            }),
            _ => c.request::<lsp::request::Formatting>(lsp::DocumentFormattingParams {
                text_document: pos.text_document,
                options: Default::default(),
                work_done_progress_params: Default::default(),
            }),
        };
        if let Some(e) = resp.error {
            assert_eq!(
                e.code,
                lsp_server::ErrorCode::ContentModified as i32,
                "edit {version}: {e:?}"
            );
        }
    }
    c.shutdown();
}
