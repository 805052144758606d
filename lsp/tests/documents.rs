//! Which documents join the analysis, under which key, and what closing one does.

mod support;

use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use std::path::{Path, PathBuf};
use support::*;

fn starter_file(name: &str) -> (PathBuf, String) {
    let path = starter_root().join("rules").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// A fresh copy of the starter project in a temporary folder.
fn starter_copy(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-lsp-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&starter_root(), &dir.join("proj"));
    dir
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Waits until the server has handled everything sent so far (it answers in order, after
/// publishing), then returns and drops the diagnostics published meanwhile, by URI.
fn settle(c: &mut Client, any_file: &Path) -> Vec<(String, Vec<lsp::Diagnostic>)> {
    c.result::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(any_file)),
        work_done_progress_params: Default::default(),
        partial_result_params: Default::default(),
    });
    std::mem::take(&mut c.backlog)
        .into_iter()
        .filter(|n| n.method == lsp::notification::PublishDiagnostics::METHOD)
        .map(|n| {
            let p: lsp::PublishDiagnosticsParams = serde_json::from_value(n.params).unwrap();
            (p.uri.to_string(), p.diagnostics)
        })
        .collect()
}

fn codes(diags: &[lsp::Diagnostic]) -> Vec<String> {
    diags
        .iter()
        .map(|d| match &d.code {
            Some(lsp::NumberOrString::String(s)) => s.clone(),
            other => format!("{other:?}"),
        })
        .collect()
}

#[test]
fn a_file_opened_through_a_symlinked_root_is_one_file() {
    let dir = starter_copy("symlink");
    let link = dir.join("link");
    std::os::unix::fs::symlink(dir.join("proj"), &link).unwrap();
    let path = link.join("rules/events.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut c = Client::start(&link);
    settle(&mut c, &path);
    c.open(&path, &text);
    let published = settle(&mut c, &path);
    for (u, diags) in &published {
        assert!(diags.is_empty(), "{u}: {:?}", codes(diags));
    }
    // Published under the URI the client used.
    assert!(
        published.iter().any(|(u, _)| *u == uri(&path).to_string()),
        "{published:?}"
    );
    let hover: Option<lsp::Hover> = c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
        text_document_position_params: pos_params(&path, &text, "stopped_speed", 0),
        work_done_progress_params: Default::default(),
    });
    assert!(hover.is_some(), "hover through the symlinked URI");
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn only_the_projects_rule_files_join_the_analysis() {
    let (events, text) = starter_file("events.drkl");
    let mut c = Client::start(&starter_root());
    settle(&mut c, &events);
    let dir = std::env::temp_dir().join(format!("drkl-lsp-outside-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Copies of events.drkl: each would clash with every rule of it (E0701) if it joined.
    let outside = dir.join("copy.drkl");
    let json = starter_root().join("rules/copy.json");
    let untitled = lsp::Url::parse("untitled:Untitled-1").unwrap();
    c.open(&outside, &text);
    c.notify(
        lsp::notification::DidOpenTextDocument::METHOD,
        lsp::DidOpenTextDocumentParams {
            text_document: lsp::TextDocumentItem::new(uri(&json), "json".into(), 1, text.clone()),
        },
    );
    c.notify(
        lsp::notification::DidOpenTextDocument::METHOD,
        lsp::DidOpenTextDocumentParams {
            text_document: lsp::TextDocumentItem::new(untitled, "drkl".into(), 1, text.clone()),
        },
    );
    // A change to a document that was never opened is ignored.
    let never_opened = starter_root().join("rules/new.drkl");
    c.change(&never_opened, 2, &text);
    let published = settle(&mut c, &events);
    assert!(
        published.is_empty(),
        "nothing joined, so nothing is published: {:?}",
        published
            .iter()
            .map(|(u, d)| (u, codes(d)))
            .collect::<Vec<_>>()
    );
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn closing_a_document_goes_back_to_the_file_on_disk() {
    let dir = starter_copy("close");
    let rules = dir.join("proj/rules");
    let path = rules.join("events.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut c = Client::start(&dir.join("proj"));
    settle(&mut c, &path);
    c.open(&path, &text);
    let broken = text.replacen("a: TrafficParticipant", "a: TraficParticipant", 1);
    c.change(&path, 2, &broken);
    assert_eq!(codes(&c.diagnostics_for(&path)), ["E0101"]);
    c.notify(
        lsp::notification::DidCloseTextDocument::METHOD,
        lsp::DidCloseTextDocumentParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
        },
    );
    let published = settle(&mut c, &path);
    assert_eq!(
        published,
        [(uri(&path).to_string(), Vec::new())],
        "the clean disk text is re-checked"
    );

    // A document that is not on disk leaves the analysis when it closes.
    let new = rules.join("new.drkl");
    c.open(&new, &broken);
    let diags = c.diagnostics_for(&new);
    assert!(!diags.is_empty(), "a copy clashes with events.drkl");
    settle(&mut c, &path);
    c.notify(
        lsp::notification::DidCloseTextDocument::METHOD,
        lsp::DidCloseTextDocumentParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&new)),
        },
    );
    let published = settle(&mut c, &path);
    assert!(
        published
            .iter()
            .any(|(u, d)| *u == uri(&new).to_string() && d.is_empty()),
        "its diagnostics are cleared: {published:?}"
    );
    for (u, d) in &published {
        assert!(d.is_empty(), "{u}: {:?}", codes(d));
    }
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

fn watched(c: &Client, changes: &[(&Path, lsp::FileChangeType)]) {
    c.notify(
        lsp::notification::DidChangeWatchedFiles::METHOD,
        lsp::DidChangeWatchedFilesParams {
            changes: changes
                .iter()
                .map(|(p, typ)| lsp::FileEvent::new(uri(p), *typ))
                .collect(),
        },
    );
}

#[test]
fn files_changed_on_disk_are_picked_up_unless_open() {
    let dir = starter_copy("watched");
    let rules = dir.join("proj/rules");
    let events = rules.join("events.drkl");
    let text = std::fs::read_to_string(&events).unwrap();
    let mut c = Client::start(&dir.join("proj"));
    settle(&mut c, &events);

    // A new file (a checkout): a copy of events.drkl clashes with it.
    let new = rules.join("new.drkl");
    std::fs::write(&new, &text).unwrap();
    watched(&c, &[(&new, lsp::FileChangeType::CREATED)]);
    let published = settle(&mut c, &events);
    let diags_of = |published: &[(String, Vec<lsp::Diagnostic>)], p: &Path| {
        published
            .iter()
            .find(|(u, _)| *u == uri(p).to_string())
            .map(|(_, d)| codes(d))
    };
    assert!(
        diags_of(&published, &new).is_some_and(|c| c.contains(&"E0701".to_string())),
        "{published:?}"
    );

    // Deleted: it no longer counts, and its diagnostics are cleared.
    std::fs::remove_file(&new).unwrap();
    watched(&c, &[(&new, lsp::FileChangeType::DELETED)]);
    let published = settle(&mut c, &events);
    assert_eq!(diags_of(&published, &new), Some(vec![]), "{published:?}");
    for (u, d) in &published {
        assert!(d.is_empty(), "{u}: {:?}", codes(d));
    }

    // Changed on disk: re-read, and checked once for several events.
    let broken = text.replacen("a: TrafficParticipant", "a: TraficParticipant", 1);
    let relations = rules.join("relations.drkl");
    let relations_text = std::fs::read_to_string(&relations).unwrap();
    std::fs::write(&events, &broken).unwrap();
    std::fs::write(&relations, format!("{relations_text}\n")).unwrap();
    watched(
        &c,
        &[
            (&events, lsp::FileChangeType::CHANGED),
            (&relations, lsp::FileChangeType::CHANGED),
        ],
    );
    let published = settle(&mut c, &events);
    assert_eq!(
        diags_of(&published, &events),
        Some(vec!["E0101".to_string()])
    );

    // An open document keeps the client's text, whatever is on disk.
    c.open(&events, &text);
    assert!(c.diagnostics_for(&events).is_empty());
    std::fs::write(&events, format!("{broken}\n")).unwrap();
    watched(&c, &[(&events, lsp::FileChangeType::CHANGED)]);
    // Nor do files outside the rule and ontology folders join.
    let outside = dir.join("proj/descriptions/copy.drkl");
    std::fs::write(&outside, &text).unwrap();
    watched(&c, &[(&outside, lsp::FileChangeType::CREATED)]);
    let published = settle(&mut c, &events);
    assert!(published.is_empty(), "{published:?}");

    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without a drkl.toml only open files are analysed, so a closed one leaves the analysis
/// (its diagnostics are cleared) rather than staying in it with its text from disk.
#[test]
fn without_a_project_a_closed_document_leaves_the_analysis() {
    let dir = std::env::temp_dir().join(format!("drkl-lsp-noproject-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("loose.drkl");
    let text = "module loose\n\nevent rule r {\n    a: NoSuchClass\n} => AlsoMissing(a)\n";
    std::fs::write(&path, text).unwrap();
    let mut c = Client::start(&dir);
    c.open(&path, text);
    assert!(
        !c.diagnostics_for(&path).is_empty(),
        "an open file is checked"
    );
    c.notify(
        lsp::notification::DidCloseTextDocument::METHOD,
        lsp::DidCloseTextDocumentParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
        },
    );
    assert_eq!(
        c.diagnostics_for(&path),
        Vec::new(),
        "closed: no longer analysed"
    );
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}
