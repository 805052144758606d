//! Time from a change to published diagnostics, on the repository's full rule base.
//!
//! `cargo bench -p drkl-lsp --bench change_to_diagnostics` runs the real server over an
//! in-memory connection: it opens a rule file, then repeatedly sends a full-text change
//! (alternately introducing and removing an error) and waits for the publishDiagnostics that
//! answers it. Prints the median and percentiles.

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
    times.sort();
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "change → publishDiagnostics on {} ({} bytes), {} changes: median {:.2} ms, p90 {:.2} ms, max {:.2} ms",
        file.file_name().unwrap().to_string_lossy(),
        text.len(),
        times.len(),
        ms(times[times.len() / 2]),
        ms(times[times.len() * 9 / 10]),
        ms(*times.last().unwrap())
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

fn wait_for(client: &Connection, pred: impl Fn(&Message) -> bool) {
    loop {
        let m = client
            .receiver
            .recv_timeout(Duration::from_secs(30))
            .expect("server answers");
        if pred(&m) {
            return;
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
