//! Time from a change to published diagnostics, on the repository's full rule base.
//!
//! `cargo bench -p drkl-lsp --bench change_to_diagnostics` runs the real server over an
//! in-memory connection: it opens a rule file, then repeatedly sends a full-text change
//! (alternately introducing and removing an error) and waits for the publishDiagnostics that
//! answers it. Prints the median and percentiles. Then it runs the rule base's tests through
//! the `drkl.runTests` command, as a save does, and prints the time from the command to the
//! announced result (the run lowers the rules and runs every test on a thread of its own).

use lsp_server::{Connection, Message, Notification, Request, RequestId};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf();
    let file = std::fs::read_dir(root.join("rules-src"))
        .expect("rules-src/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|x| x == "drkl"))
        .expect("a rule file");
    let text = std::fs::read_to_string(&file).unwrap();
    let uri = lsp::Url::from_file_path(&file).unwrap();

    let (server, client) = Connection::memory();
    let handle = std::thread::spawn(move || drkl_lsp::run(server).map_err(|e| e.to_string()));
    #[allow(deprecated)]
    let init = lsp::InitializeParams {
        root_uri: Some(lsp::Url::from_file_path(&root).unwrap()),
        // No test run at the start: it would share the cores with the changes measured.
        initialization_options: Some(serde_json::json!({ "runTests": "onCommand" })),
        ..Default::default()
    };
    client
        .sender
        .send(Message::Request(Request::new(
            RequestId::from(1),
            lsp::request::Initialize::METHOD.into(),
            init,
        )))
        .unwrap();
    wait_for(&client, |m| matches!(m, Message::Response(_)));
    send(
        &client,
        lsp::notification::Initialized::METHOD,
        lsp::InitializedParams {},
    );
    send(
        &client,
        lsp::notification::DidOpenTextDocument::METHOD,
        lsp::DidOpenTextDocumentParams {
            text_document: lsp::TextDocumentItem::new(uri.clone(), "drkl".into(), 1, text.clone()),
        },
    );
    drain(&client);

    let broken = format!("{text}\nrule broken {{\n");
    let mut times = Vec::new();
    for i in 0..40 {
        let new_text = if i % 2 == 0 {
            broken.clone()
        } else {
            text.clone()
        };
        let start = Instant::now();
        send(
            &client,
            lsp::notification::DidChangeTextDocument::METHOD,
            lsp::DidChangeTextDocumentParams {
                text_document: lsp::VersionedTextDocumentIdentifier::new(uri.clone(), i + 2),
                content_changes: vec![lsp::TextDocumentContentChangeEvent {
                    range: None,
                    range_length: None,
                    text: new_text,
                }],
            },
        );
        wait_for(
            &client,
            |m| matches!(m, Message::Notification(n) if n.method == lsp::notification::PublishDiagnostics::METHOD),
        );
        times.push(start.elapsed());
    }
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    // The changes to the broken text and back to the clean one apart too: their costs differ
    // (an item that does not parse is parsed again for its error's detail), so the median of
    // all of them falls between the two.
    let figures = |mut t: Vec<Duration>| {
        t.sort();
        format!(
            "median {:.2} ms, p90 {:.2} ms, max {:.2} ms",
            ms(t[t.len() / 2]),
            ms(t[t.len() * 9 / 10]),
            ms(*t.last().unwrap())
        )
    };
    let (to_broken, to_clean): (Vec<_>, Vec<_>) =
        times.iter().enumerate().partition(|(i, _)| i % 2 == 0);
    println!(
        "change → publishDiagnostics on {} ({} bytes), {} changes: {}; to the broken text {}; to the clean one {}",
        file.file_name().unwrap().to_string_lossy(),
        text.len(),
        times.len(),
        figures(times.clone()),
        figures(to_broken.into_iter().map(|(_, t)| *t).collect()),
        figures(to_clean.into_iter().map(|(_, t)| *t).collect()),
    );

    let mut runs = Vec::new();
    let mut summary = String::new();
    for i in 0..7 {
        let start = Instant::now();
        client
            .sender
            .send(Message::Request(Request::new(
                RequestId::from(1000 + i),
                lsp::request::ExecuteCommand::METHOD.into(),
                lsp::ExecuteCommandParams {
                    command: drkl_lsp::test_runs::RUN_TESTS.into(),
                    arguments: Vec::new(),
                    work_done_progress_params: Default::default(),
                },
            )))
            .unwrap();
        let said = wait_for(
            &client,
            |m| matches!(m, Message::Notification(n) if n.method == lsp::notification::ShowMessage::METHOD),
        );
        runs.push(start.elapsed());
        summary = match said {
            Message::Notification(n) => n.params["message"].as_str().unwrap_or("").to_string(),
            _ => String::new(),
        };
    }
    runs.sort();
    println!(
        "drkl.runTests → the announced result ({summary}), {} runs: median {:.1} ms, max {:.1} ms",
        runs.len(),
        ms(runs[runs.len() / 2]),
        ms(*runs.last().unwrap())
    );
    client
        .sender
        .send(Message::Request(Request::new(
            RequestId::from(99),
            "shutdown".into(),
            serde_json::Value::Null,
        )))
        .unwrap();
    wait_for(&client, |m| matches!(m, Message::Response(_)));
    send(&client, "exit", serde_json::Value::Null);
    handle.join().unwrap().unwrap();
}

fn send(client: &Connection, method: &str, params: impl serde::Serialize) {
    client
        .sender
        .send(Message::Notification(Notification::new(
            method.into(),
            params,
        )))
        .unwrap();
}

/// The first message that `pred` accepts.
fn wait_for(client: &Connection, pred: impl Fn(&Message) -> bool) -> Message {
    loop {
        let m = client
            .receiver
            .recv_timeout(Duration::from_secs(30))
            .expect("server answers");
        if pred(&m) {
            return m;
        }
    }
}

fn drain(client: &Connection) {
    while client
        .receiver
        .recv_timeout(Duration::from_millis(300))
        .is_ok()
    {}
}
