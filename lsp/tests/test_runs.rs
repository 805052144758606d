//! The rule base's tests run beside the editor: failures as diagnostics, results as code
//! lenses, the `drkl.runTests` command.

mod support;

use drkl_lsp::test_runs::{RUN_TESTS, SOURCE};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use std::path::{Path, PathBuf};
use support::*;

/// The starter's first test, made to fail: at 60 m the headway is 4 s, over the rule's 2 s.
fn failing(text: &str) -> String {
    let edited = text.replacen(
        "ego @ f0 { speed = 15 m/s, gap_to_lead = 20 m }",
        "ego @ f0 { speed = 15 m/s, gap_to_lead = 60 m }",
        1,
    );
    assert_ne!(edited, text, "the starter's test is as expected");
    edited
}

/// A copy of the starter whose risks.drkl on disk is `edit` of the starter's.
fn project(tag: &str, edit: impl Fn(&str) -> String) -> (PathBuf, PathBuf, String) {
    let dir = starter_copy(&format!("tests-{tag}"));
    let root = dir.join("proj");
    let path = root.join("rules/risks.drkl").canonicalize().unwrap();
    let text = edit(&std::fs::read_to_string(&path).unwrap());
    std::fs::write(&path, &text).unwrap();
    (root, path, text)
}

#[allow(deprecated)] // root_uri, as the other tests' clients send it.
fn init(
    root: &Path,
    options: Option<serde_json::Value>,
    lens_refresh: bool,
) -> lsp::InitializeParams {
    lsp::InitializeParams {
        root_uri: Some(uri(root)),
        initialization_options: options,
        capabilities: lsp::ClientCapabilities {
            workspace: Some(lsp::WorkspaceClientCapabilities {
                code_lens: Some(lsp::CodeLensWorkspaceClientCapabilities {
                    refresh_support: Some(lens_refresh),
                }),
                ..Default::default()
            }),
            ..Default::default()
        },
        ..Default::default()
    }
}

fn test_diagnostics(d: &[lsp::Diagnostic]) -> Vec<&lsp::Diagnostic> {
    d.iter()
        .filter(|d| d.source.as_deref() == Some(SOURCE))
        .collect()
}

fn lenses(c: &mut Client, path: &Path) -> Vec<(u32, String, String)> {
    let lenses: Option<Vec<lsp::CodeLens>> =
        c.result::<lsp::request::CodeLensRequest>(lsp::CodeLensParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(path)),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    lenses
        .unwrap_or_default()
        .into_iter()
        .map(|l| {
            let command = l.command.expect("every lens has its command");
            (l.range.start.line, command.title, command.command)
        })
        .collect()
}

/// A diagnostic as a reader sees it: `file:line:col` (1-based) of its range and of each
/// related place, the severity and source, the message.
fn rendered(d: &lsp::Diagnostic) -> String {
    let place = |uri: Option<&lsp::Url>, r: &lsp::Range| {
        let file = uri.map_or(String::new(), |u| {
            u.path().rsplit('/').next().unwrap_or_default().to_string() + ":"
        });
        format!(
            "{file}{}:{}-{}:{}",
            r.start.line + 1,
            r.start.character + 1,
            r.end.line + 1,
            r.end.character + 1
        )
    };
    let mut s = format!(
        "{} {:?} [{}]\n{}\n",
        place(None, &d.range),
        d.severity.unwrap(),
        d.source.as_deref().unwrap_or(""),
        d.message
    );
    for r in d.related_information.iter().flatten() {
        s.push_str(&format!(
            "related {}: {}\n",
            place(Some(&r.location.uri), &r.location.range),
            r.message
        ));
    }
    s
}

fn line_of(text: &str, needle: &str) -> u32 {
    text[..text.find(needle).unwrap()].matches('\n').count() as u32
}

fn run_tests_command(c: &mut Client, command: &str) -> lsp_server::Response {
    c.request::<lsp::request::ExecuteCommand>(lsp::ExecuteCommandParams {
        command: command.into(),
        arguments: Vec::new(),
        work_done_progress_params: Default::default(),
    })
}

#[test]
fn a_failing_test_is_an_error_at_its_expectation_with_where_the_rule_stops() {
    let (root, path, text) = project("fails", failing);
    let mut c = Client::start(&root);
    c.open(&path, &text);
    // The run at the start finds the failure.
    let diags = c.diagnostics_until(&path, |d| !test_diagnostics(d).is_empty());
    let failures = test_diagnostics(&diags);
    assert_eq!(failures.len(), 1, "{diags:#?}");
    let d = failures[0];
    insta::assert_snapshot!("failed_expectation", rendered(d));
    assert_eq!(d.severity, Some(lsp::DiagnosticSeverity::ERROR));
    assert_eq!(
        d.range.start.line,
        line_of(
            &text,
            "expect poses_risk_to(car1, ego) by lead_hard_braking"
        ),
        "at the expectation: {d:#?}"
    );
    assert_eq!(
        d.range.start.line, d.range.end.line,
        "one line: {:?}",
        d.range
    );
    assert!(
        d.message.starts_with(
            "test `lead_hard_braking_fires` failed: expected poses_risk_to(car1, ego) by \
             lead_hard_braking, but it is not in the closure"
        ),
        "{}",
        d.message
    );
    // Where the rule stops, as `drklc test` says it, and the rule itself as related.
    assert!(
        d.message
            .contains("`lead_hard_braking` fails at `thw < 2 s` (thw is 4 s)"),
        "{}",
        d.message
    );
    let related = d.related_information.as_ref().expect("the rule is related");
    assert_eq!(related.len(), 1);
    assert_eq!(related[0].location.uri, uri(&path));
    assert_eq!(
        related[0].location.range.start.line,
        line_of(&text, "risk rule lead_hard_braking\n")
    );

    // The lenses: one per test, at its name, with its result; each runs the tests.
    let got = lenses(&mut c, &path);
    assert_eq!(
        got,
        vec![
            (
                line_of(&text, "test lead_hard_braking_fires"),
                "✗ failed: 1 of 3 expectations".to_string(),
                RUN_TESTS.to_string()
            ),
            (
                line_of(&text, "test lead_hard_braking_long_headway"),
                "✓ passed: 2 expectations".to_string(),
                RUN_TESTS.to_string()
            ),
        ]
    );

    // Fixed but not saved: the failure goes with the text it was placed in, and the lenses
    // offer a run.
    let fixed = std::fs::read_to_string(starter_root().join("rules/risks.drkl")).unwrap();
    c.change(&path, 2, &fixed);
    let diags = c.diagnostics_until(&path, |d| test_diagnostics(d).is_empty());
    assert!(diags.is_empty(), "{diags:#?}");
    let got = lenses(&mut c, &path);
    assert!(
        got.iter().all(|(_, title, _)| title == "▶ Run tests"),
        "{got:?}"
    );
    // Saved: the run passes, and the lenses say so.
    c.save(&path);
    let passed = (0..3000).any(|_| {
        let got = lenses(&mut c, &path);
        got.iter().all(|(_, t, _)| t.starts_with('✓'))
            || (
                std::thread::sleep(std::time::Duration::from_millis(20)),
                false,
            )
                .1
    });
    assert!(passed, "{:?}", lenses(&mut c, &path));
    assert!(published(&c, &path).is_empty(), "no failure is published");
    c.shutdown();
}

#[test]
fn a_save_runs_the_tests_again_and_a_change_elsewhere_keeps_the_failure_in_place() {
    let (root, path, text) = project("save", |t| t.to_string());
    let events = root.join("rules/events.drkl").canonicalize().unwrap();
    let events_text = std::fs::read_to_string(&events).unwrap();
    let mut c = Client::start(&root);
    c.open(&path, &text);
    c.open(&events, &events_text);
    // Break the test in the editor and save: the run of the saved text fails.
    let broken = failing(&text);
    c.change(&path, 2, &broken);
    c.save(&path);
    let diags = c.diagnostics_until(&path, |d| !test_diagnostics(d).is_empty());
    assert_eq!(test_diagnostics(&diags).len(), 1, "{diags:#?}");
    // An edit of another file leaves this file's failure where it is (its text has not moved)
    // but the lenses no longer claim a result.
    let commented = format!("// a comment\n{events_text}");
    c.change(&events, 2, &commented);
    // The server answers in order, after publishing what the change changed: nothing for
    // risks.drkl, whose failure stands.
    let got = lenses(&mut c, &path);
    assert!(got.iter().all(|(_, t, _)| t == "▶ Run tests"), "{got:?}");
    assert!(published(&c, &path).is_empty(), "{:?}", c.backlog);
    c.shutdown();
}

#[test]
fn on_command_only_the_command_runs_them_and_announces_the_result() {
    let (root, path, text) = project("command", failing);
    let options = serde_json::json!({ "runTests": "onCommand" });
    let mut c = Client::start_initialized(init(&root, Some(options), true), Vec::new());
    c.open(&path, &text);
    c.save(&path);
    // No run at the start or on save: the lenses offer one.
    let got = lenses(&mut c, &path);
    assert_eq!(got.len(), 2);
    assert!(got.iter().all(|(_, t, _)| t == "▶ Run tests"), "{got:?}");

    let resp = run_tests_command(&mut c, RUN_TESTS);
    assert!(resp.error.is_none(), "{resp:?}");
    // The client is asked to fetch the lenses again (once as the run starts, once at its end).
    c.server_request(lsp::request::CodeLensRefresh::METHOD);
    let message = c.notification(lsp::notification::ShowMessage::METHOD);
    let message: lsp::ShowMessageParams = serde_json::from_value(message.params).unwrap();
    assert_eq!(message.message, "drklc test: 1 passed, 1 failed");
    assert_eq!(message.typ, lsp::MessageType::WARNING);
    let diags = c.diagnostics_until(&path, |d| !test_diagnostics(d).is_empty());
    assert_eq!(test_diagnostics(&diags).len(), 1, "{diags:#?}");
    c.server_request(lsp::request::CodeLensRefresh::METHOD);
    let got = lenses(&mut c, &path);
    assert_eq!(got[0].1, "✗ failed: 1 of 3 expectations");

    // An unknown command is refused, naming the one there is.
    let resp = run_tests_command(&mut c, "drkl.runTest");
    let error = resp.error.expect("refused");
    assert_eq!(error.code, lsp_server::ErrorCode::InvalidParams as i32);
    assert!(
        error.message.contains("`drkl.runTests`"),
        "{}",
        error.message
    );
    c.shutdown();
}

#[test]
fn a_rule_base_with_errors_is_not_run_and_the_command_says_why() {
    let (root, path, text) = project("errors", |t| t.to_string());
    let options = serde_json::json!({ "runTests": "onCommand" });
    let mut c = Client::start_initialized(init(&root, Some(options), false), Vec::new());
    c.open(&path, &text);
    let broken = text.replacen("lead: Vehicle", "lead: Vehicel", 1);
    c.change(&path, 2, &broken);
    let diags = c.diagnostics_until(&path, |d| !d.is_empty());
    assert!(test_diagnostics(&diags).is_empty());
    let resp = run_tests_command(&mut c, RUN_TESTS);
    assert!(resp.error.is_none(), "{resp:?}");
    let message = c.notification(lsp::notification::ShowMessage::METHOD);
    let message: lsp::ShowMessageParams = serde_json::from_value(message.params).unwrap();
    assert_eq!(message.typ, lsp::MessageType::WARNING);
    assert!(
        message.message.contains("the rule base has errors"),
        "{}",
        message.message
    );
    c.shutdown();
}

#[test]
fn a_passing_test_on_an_inconsistent_closure_is_a_warning() {
    // `car1` is a Car and a Frame, which the ontology declares disjoint; the test still
    // passes.
    let (root, path, text) = project("inconsistent", |t| {
        let edited = t.replacen(
            "        f0: CurrentFrame\n        ego @ f0 { speed = 10",
            "        f0: CurrentFrame\n        Frame(car1)\n        ego @ f0 { speed = 10",
            1,
        );
        assert_ne!(edited, t);
        edited
    });
    let mut c = Client::start(&root);
    c.open(&path, &text);
    let diags = c.diagnostics_until(&path, |d| !test_diagnostics(d).is_empty());
    let found = test_diagnostics(&diags);
    assert_eq!(found.len(), 1, "{diags:#?}");
    insta::assert_snapshot!("inconsistent_closure", rendered(found[0]));
    assert_eq!(found[0].severity, Some(lsp::DiagnosticSeverity::WARNING));
    assert_eq!(
        found[0].range.start.line,
        line_of(&text, "test lead_hard_braking_long_headway")
    );
    assert_eq!(
        found[0].message,
        "test `lead_hard_braking_long_headway` passed, but its closure is inconsistent: car1 \
         is both Frame and SceneEntity, which the ontology declares disjoint"
    );
    c.shutdown();
}

#[test]
fn the_server_offers_the_lenses_and_the_command() {
    let caps = drkl_lsp::server_capabilities();
    assert_eq!(
        caps.code_lens_provider.and_then(|c| c.resolve_provider),
        Some(false)
    );
    assert_eq!(
        caps.execute_command_provider.map(|c| c.commands),
        Some(vec![RUN_TESTS.to_string()])
    );
}

/// The diagnostics publications for `path` waiting in the backlog.
fn published(c: &Client, path: &Path) -> Vec<Vec<lsp::Diagnostic>> {
    let want = uri(path);
    c.backlog
        .iter()
        .filter(|n| n.method == lsp::notification::PublishDiagnostics::METHOD)
        .filter_map(|n| {
            serde_json::from_value::<lsp::PublishDiagnosticsParams>(n.params.clone()).ok()
        })
        .filter(|p| p.uri == want)
        .map(|p| p.diagnostics)
        .collect()
}
