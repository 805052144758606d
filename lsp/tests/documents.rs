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

fn diags_of(published: &[(String, Vec<lsp::Diagnostic>)], p: &Path) -> Option<Vec<String>> {
    published
        .iter()
        .rev()
        .find(|(u, _)| *u == uri(p).to_string())
        .map(|(_, d)| codes(d))
}

fn hover_at(c: &mut Client, path: &Path, text: &str, needle: &str) -> Option<lsp::Hover> {
    c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
        text_document_position_params: pos_params(path, text, needle, 0),
        work_done_progress_params: Default::default(),
    })
}

/// A drkl.toml that changes — on disk (a watched change), in the editor (unsaved), closed
/// unsaved, or saved — reloads the project: its rules folder and ontology, with the open
/// documents' texts; files that left the project get their diagnostics cleared.
#[test]
fn a_changed_drkl_toml_reloads_the_project() {
    let dir = starter_copy("toml");
    let proj = dir.join("proj");
    let events = proj.join("rules/events.drkl");
    let text = std::fs::read_to_string(&events).unwrap();
    let toml = proj.join("drkl.toml");
    let config = std::fs::read_to_string(&toml).unwrap();
    let moved = config
        .replace("rules = \"rules\"", "rules = \"rules2\"")
        .replace("ontology = \"ontology\"", "ontology = \"ontology2\"");
    assert_ne!(moved, config);
    // A second rule folder (a clean copy of events.drkl) and ontology (TrafficParticipant
    // renamed), not in the project yet.
    let only = proj.join("rules2/only.drkl");
    std::fs::create_dir_all(only.parent().unwrap()).unwrap();
    std::fs::write(&only, &text).unwrap();
    std::fs::create_dir_all(proj.join("ontology2")).unwrap();
    let ontology = std::fs::read_to_string(proj.join("ontology/starter.ofn")).unwrap();
    std::fs::write(
        proj.join("ontology2/starter.ofn"),
        ontology.replace("TrafficParticipant", "RoadUser"),
    )
    .unwrap();

    let mut c = Client::start(&proj);
    settle(&mut c, &events);
    // An open document with an error, in the first rule folder.
    let broken = text.replacen("a: TrafficParticipant", "a: TraficParticipant", 1);
    c.open(&events, &broken);
    assert_eq!(codes(&c.diagnostics_for(&events)), ["E0101"]);
    assert!(settle(&mut c, &events).is_empty());

    // On disk: the project moves to rules2/ and ontology2/.
    std::fs::write(&toml, &moved).unwrap();
    watched(&c, &[(&toml, lsp::FileChangeType::CHANGED)]);
    let published = settle(&mut c, &events);
    let unknown = |published: &[(String, Vec<lsp::Diagnostic>)]| {
        let d = published
            .iter()
            .rev()
            .find(|(u, _)| *u == uri(&only).to_string())
            .map(|(_, d)| d.clone())
            .unwrap_or_default();
        !d.is_empty()
            && d.iter().all(|d| {
                d.code == Some(lsp::NumberOrString::String("E0101".into()))
                    && d.message.contains("TrafficParticipant")
            })
    };
    assert!(
        unknown(&published),
        "rules2/ against ontology2/: {published:?}"
    );
    assert_eq!(
        diags_of(&published, &events),
        Some(vec![]),
        "events.drkl left the project: cleared"
    );
    assert!(
        hover_at(&mut c, &events, &broken, "HardBraking").is_none(),
        "and no longer answered"
    );

    // In the editor, unsaved: back to rules/ and ontology/, with the open text.
    let toml_uri = uri(&toml);
    c.notify(
        lsp::notification::DidOpenTextDocument::METHOD,
        lsp::DidOpenTextDocumentParams {
            text_document: lsp::TextDocumentItem::new(
                toml_uri.clone(),
                "toml".into(),
                1,
                moved.clone(),
            ),
        },
    );
    assert!(
        settle(&mut c, &events).is_empty(),
        "opening changes nothing"
    );
    c.change(&toml, 2, &config);
    let published = settle(&mut c, &events);
    assert_eq!(
        diags_of(&published, &events),
        Some(vec!["E0101".to_string()])
    );
    assert_eq!(diags_of(&published, &only), Some(vec![]), "{published:?}");
    assert!(hover_at(&mut c, &events, &broken, "HardBraking").is_some());

    // Closed without saving: the disk's version again.
    c.notify(
        lsp::notification::DidCloseTextDocument::METHOD,
        lsp::DidCloseTextDocumentParams {
            text_document: lsp::TextDocumentIdentifier::new(toml_uri.clone()),
        },
    );
    let published = settle(&mut c, &events);
    assert!(unknown(&published), "{published:?}");
    assert_eq!(diags_of(&published, &events), Some(vec![]));

    // Saved: the saved version is the project.
    std::fs::write(&toml, &config).unwrap();
    c.notify(
        lsp::notification::DidSaveTextDocument::METHOD,
        lsp::DidSaveTextDocumentParams {
            text_document: lsp::TextDocumentIdentifier::new(toml_uri),
            text: None,
        },
    );
    let published = settle(&mut c, &events);
    assert_eq!(
        diags_of(&published, &events),
        Some(vec!["E0101".to_string()])
    );
    assert_eq!(diags_of(&published, &only), Some(vec![]));

    // A drkl.toml that is not valid (half typed): the project stays, and the user is told.
    std::fs::write(&toml, "[project\nrules = ").unwrap();
    watched(&c, &[(&toml, lsp::FileChangeType::CHANGED)]);
    c.result::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(&events)),
        work_done_progress_params: Default::default(),
        partial_result_params: Default::default(),
    });
    let backlog = std::mem::take(&mut c.backlog);
    assert!(
        backlog
            .iter()
            .all(|n| n.method != lsp::notification::PublishDiagnostics::METHOD),
        "nothing changes: {backlog:?}"
    );
    assert!(
        backlog
            .iter()
            .any(|n| n.method == lsp::notification::ShowMessage::METHOD
                && n.params["message"]
                    .as_str()
                    .is_some_and(|m| m.contains("not a valid project file"))),
        "{backlog:?}"
    );
    assert!(hover_at(&mut c, &events, &broken, "HardBraking").is_some());

    // Deleted: no project, so only the open document is checked (without an ontology), and
    // the other files' diagnostics go.
    std::fs::remove_file(&toml).unwrap();
    watched(&c, &[(&toml, lsp::FileChangeType::DELETED)]);
    let published = settle(&mut c, &events);
    assert!(
        diags_of(&published, &events).is_some_and(|d| !d.is_empty()),
        "{published:?}"
    );
    assert!(
        published
            .iter()
            .all(|(u, d)| *u == uri(&events).to_string() || d.is_empty()),
        "{published:?}"
    );
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

/// Answers name an open document by the URI the client opened it under (here through a
/// symlinked root), not by its canonical path: the client would see another document.
#[test]
fn definition_and_references_answer_with_the_uri_the_client_opened() {
    let dir = starter_copy("client-uri");
    let link = dir.join("link");
    std::os::unix::fs::symlink(dir.join("proj"), &link).unwrap();
    let path = link.join("rules/risks.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut c = Client::start(&link);
    c.open(&path, &text);
    settle(&mut c, &path);
    let def: Option<lsp::GotoDefinitionResponse> =
        c.result::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
            text_document_position_params: pos_params(&path, &text, "thw < lead", 0),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let Some(lsp::GotoDefinitionResponse::Scalar(loc)) = def else {
        panic!("{def:?}")
    };
    assert_eq!(loc.uri, uri(&path));
    let refs: Option<Vec<lsp::Location>> =
        c.result::<lsp::request::References>(lsp::ReferenceParams {
            text_document_position: pos_params(&path, &text, "lead_braking_thw", 0),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
            context: lsp::ReferenceContext {
                include_declaration: true,
            },
        });
    let refs = refs.unwrap();
    assert_eq!(refs.len(), text.matches("lead_braking_thw").count());
    assert!(refs.iter().all(|l| l.uri == uri(&path)), "{refs:#?}");
    // A rename edits the open document under the client's URI, and the files it has not
    // opened under their own (canonical) paths.
    let edit: Option<lsp::WorkspaceEdit> = c.result::<lsp::request::Rename>(lsp::RenameParams {
        text_document_position: pos_params(&path, &text, "HardBraking(lead", 0),
        new_name: "SevereBraking".into(),
        work_done_progress_params: Default::default(),
    });
    let changes = edit.unwrap().changes.unwrap();
    let mut uris: Vec<String> = changes.keys().map(|u| u.to_string()).collect();
    uris.sort();
    let canonical = |rel: &str| uri(&std::fs::canonicalize(dir.join("proj").join(rel)).unwrap());
    let mut want = vec![
        uri(&path).to_string(),
        canonical("rules/events.drkl").to_string(),
        canonical("ontology/starter.ofn").to_string(),
    ];
    want.sort();
    assert_eq!(uris, want);
    c.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}
