//! The server survives random edits of a rules file and of the ontology: every request is
//! answered and the server keeps running.
//! Seeded, so a failure reproduces; `DRKL_LSP_EDITS=5000` runs longer and `DRKL_LSP_SEED=N`
//! tries other edits.

mod support;

use lsp_types as lsp;
use std::path::Path;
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

/// Pieces of OWL functional syntax for the ontology's edits.
const OFN_SNIPPETS: &[&str] = &[
    "(",
    ")",
    "<",
    ">",
    ":",
    "\"",
    "^^xsd:double",
    "Declaration(Class(:",
    "SubClassOf(",
    "ObjectPropertyChain(",
    "DLSafeRule(",
    "Prefix(",
    "\n",
    "é",
    "\u{1F697}",
    "#",
];

fn edits(n: usize) -> usize {
    std::env::var("DRKL_LSP_EDITS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(n)
}

/// `n` random edits of `edited` (each a few characters replaced by a snippet), each followed
/// by a request on `queried`: every request is answered, with a result or "content modified".
fn edit_and_query(edited: &Path, queried: &Path, snippets: &[&str], n: usize, seed: u64) {
    let mut text = std::fs::read_to_string(edited).unwrap();
    // `DRKL_LSP_SEED` tries another sequence of edits (the default ones reproduce in CI).
    let seed = std::env::var("DRKL_LSP_SEED")
        .ok()
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(seed, |s| seed ^ s.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut rng = XorShift(seed);
    let mut c = Client::start(&starter_root());
    c.open(edited, &text);
    if queried != edited {
        c.open(queried, &std::fs::read_to_string(queried).unwrap());
    }
    let lines = std::fs::read_to_string(queried).unwrap().lines().count();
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
        text.replace_range(at..end, snippets[rng.below(snippets.len())]);
        c.change(edited, version as i32 + 2, &text);
        if version % 5 == 4 {
            // A save runs the tests (when the rule base checks), beside the next requests.
            c.save(edited);
        }
        let line = rng.below(lines.max(text.lines().count()) + 2) as u32;
        let pos = lsp::TextDocumentPositionParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(queried)),
            position: lsp::Position::new(line, rng.below(40) as u32),
        };
        let resp = match version % 13 {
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
            3 => c.request::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
                text_document_position_params: pos,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
            }),
            4 => c.request::<lsp::request::References>(lsp::ReferenceParams {
                text_document_position: pos,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
                context: lsp::ReferenceContext {
                    include_declaration: true,
                },
            }),
            5 => c.request::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
                text_document: pos.text_document,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
            }),
            6 => c.request::<lsp::request::PrepareRenameRequest>(pos),
            7 => c.request::<lsp::request::Rename>(lsp::RenameParams {
                text_document_position: pos,
                new_name: ["renamed", "Renamed", "rule", "x y"][version % 4].into(),
                work_done_progress_params: Default::default(),
            }),
            8 => {
                c.request::<lsp::request::DocumentHighlightRequest>(lsp::DocumentHighlightParams {
                    text_document_position_params: pos,
                    work_done_progress_params: Default::default(),
                    partial_result_params: Default::default(),
                })
            }
            9 => c.request::<lsp::request::CodeActionRequest>(lsp::CodeActionParams {
                text_document: pos.text_document,
                range: lsp::Range::new(pos.position, lsp::Position::new(pos.position.line + 3, 0)),
                context: Default::default(),
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
            }),
            11 => c.request::<lsp::request::CodeLensRequest>(lsp::CodeLensParams {
                text_document: pos.text_document,
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
            }),
            10 => c.request::<lsp::request::WorkspaceSymbolRequest>(lsp::WorkspaceSymbolParams {
                query: snippets[rng.below(snippets.len())].trim().into(),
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
            // A rename may be refused (RequestFailed, with its reason); nothing may fail.
            let refused = e.code == lsp_server::ErrorCode::RequestFailed as i32
                && matches!(version % 13, 6 | 7);
            assert!(
                refused || e.code == lsp_server::ErrorCode::ContentModified as i32,
                "edit {version}: {e:?}"
            );
        }
    }
    // A bug caught while analysing, placing diagnostics or running the tests is told to the
    // user (and the server goes on): none may have been.
    let bugs: Vec<String> = c
        .backlog
        .iter()
        .filter(|n| n.method == "window/showMessage")
        .filter_map(|n| n.params["message"].as_str().map(str::to_string))
        .filter(|m| m.contains("(a bug"))
        .collect();
    assert!(bugs.is_empty(), "{bugs:#?}");
    c.shutdown();
}

#[test]
fn random_edits_never_crash_the_server() {
    let rules = starter_root().join("rules/risks.drkl");
    edit_and_query(&rules, &rules, SNIPPETS, edits(150), 0x9E37_79B9_7F4A_7C15);
}

/// Edits of the ontology reload the vocabulary the rules are checked against; requests on
/// the rules file then meet a broken or changed vocabulary.
#[test]
fn random_ontology_edits_never_crash_the_server() {
    let ontology = starter_root().join("ontology/starter.ofn");
    let rules = starter_root().join("rules/risks.drkl");
    edit_and_query(
        &ontology,
        &rules,
        OFN_SNIPPETS,
        edits(60),
        0xD1B5_4A32_D192_ED03,
    );
}
