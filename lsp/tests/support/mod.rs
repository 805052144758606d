//! A client over an in-memory connection to a real server thread.

#![allow(dead_code)]

use lsp_server::{Connection, Message, Notification, Request, RequestId, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;
use std::time::Duration;

pub struct Client {
    pub conn: Connection,
    handle: Option<JoinHandle<Result<(), String>>>,
    next_id: i32,
    /// Notifications received while waiting for something else.
    pub backlog: Vec<Notification>,
}

pub fn starter_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/starter")
        .canonicalize()
        .unwrap()
}

/// A fresh copy of the starter project in a temporary folder: the project is its `proj`.
pub fn starter_copy(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-lsp-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&starter_root(), &dir.join("proj"));
    dir
}

pub fn copy_dir(from: &Path, to: &Path) {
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

pub fn uri(path: &Path) -> lsp::Url {
    lsp::Url::from_file_path(path).unwrap()
}

impl Client {
    /// Starts a server on `root`, then sends `initialize`, `initialized` and `extra` at once,
    /// before the server's main loop runs (so they are all queued together).
    pub fn start_with(root: &Path, extra: Vec<Message>) -> Client {
        #[allow(deprecated)]
        let init = lsp::InitializeParams {
            root_uri: Some(uri(root)),
            ..Default::default()
        };
        Client::start_initialized(init, extra)
    }

    /// [`Client::start_with`] with the client's own `initialize` parameters (capabilities,
    /// `initializationOptions`).
    pub fn start_initialized(init: lsp::InitializeParams, extra: Vec<Message>) -> Client {
        let (server, conn) = Connection::memory();
        let handle = std::thread::spawn(move || drkl_lsp::run(server).map_err(|e| e.to_string()));
        conn.sender
            .send(Message::Request(Request::new(
                RequestId::from(0),
                lsp::request::Initialize::METHOD.into(),
                init,
            )))
            .unwrap();
        conn.sender
            .send(Message::Notification(Notification::new(
                lsp::notification::Initialized::METHOD.into(),
                lsp::InitializedParams {},
            )))
            .unwrap();
        for m in extra {
            conn.sender.send(m).unwrap();
        }
        let mut client = Client {
            conn,
            handle: Some(handle),
            next_id: 100,
            backlog: Vec::new(),
        };
        let init = client.response(RequestId::from(0));
        assert!(init.error.is_none(), "{init:?}");
        client
    }

    pub fn start(root: &Path) -> Client {
        Client::start_with(root, Vec::new())
    }

    pub fn notify(&self, method: &str, params: impl serde::Serialize) {
        self.conn
            .sender
            .send(Message::Notification(Notification::new(
                method.into(),
                params,
            )))
            .unwrap();
    }

    pub fn open(&self, path: &Path, text: &str) {
        self.notify(
            lsp::notification::DidOpenTextDocument::METHOD,
            lsp::DidOpenTextDocumentParams {
                text_document: lsp::TextDocumentItem::new(uri(path), "drkl".into(), 1, text.into()),
            },
        );
    }

    pub fn save(&self, path: &Path) {
        self.notify(
            lsp::notification::DidSaveTextDocument::METHOD,
            lsp::DidSaveTextDocumentParams {
                text_document: lsp::TextDocumentIdentifier::new(uri(path)),
                text: None,
            },
        );
    }

    pub fn change(&self, path: &Path, version: i32, text: &str) {
        self.notify(
            lsp::notification::DidChangeTextDocument::METHOD,
            change_params(path, version, text),
        );
    }

    pub fn request<R: lsp::request::Request>(&mut self, params: R::Params) -> Response {
        let id = self.send_request::<R>(params);
        self.response(id)
    }

    /// Sends a request without waiting for its answer ([`Client::response`] reads it).
    pub fn send_request<R: lsp::request::Request>(&mut self, params: R::Params) -> RequestId {
        self.next_id += 1;
        let id = RequestId::from(self.next_id);
        self.conn
            .sender
            .send(Message::Request(Request::new(
                id.clone(),
                R::METHOD.into(),
                params,
            )))
            .unwrap();
        id
    }

    pub fn result<R: lsp::request::Request>(&mut self, params: R::Params) -> R::Result {
        let resp = self.request::<R>(params);
        assert!(resp.error.is_none(), "{:?}", resp.error);
        serde_json::from_value(resp.result.unwrap_or(serde_json::Value::Null)).unwrap()
    }

    pub fn response(&mut self, id: RequestId) -> Response {
        loop {
            match self.recv() {
                Message::Response(r) if r.id == id => return r,
                Message::Notification(n) => self.backlog.push(n),
                _ => {}
            }
        }
    }

    fn recv(&self) -> Message {
        self.conn
            .receiver
            .recv_timeout(Duration::from_secs(60))
            .expect("the server answers within a minute")
    }

    /// The next diagnostics published for `path` (from the backlog first).
    pub fn diagnostics_for(&mut self, path: &Path) -> Vec<lsp::Diagnostic> {
        let want = uri(path);
        if let Some(i) = self.backlog.iter().position(|n| is_diags_for(n, &want)) {
            let n = self.backlog.remove(i);
            return serde_json::from_value::<lsp::PublishDiagnosticsParams>(n.params)
                .unwrap()
                .diagnostics;
        }
        loop {
            match self.recv() {
                Message::Notification(n) if is_diags_for(&n, &want) => {
                    return serde_json::from_value::<lsp::PublishDiagnosticsParams>(n.params)
                        .unwrap()
                        .diagnostics;
                }
                Message::Notification(n) => self.backlog.push(n),
                _ => {}
            }
        }
    }

    /// Diagnostics published for `path`, one publication after another, until `want` holds
    /// for one (the backlog first).
    pub fn diagnostics_until(
        &mut self,
        path: &Path,
        want: impl Fn(&[lsp::Diagnostic]) -> bool,
    ) -> Vec<lsp::Diagnostic> {
        loop {
            let d = self.diagnostics_for(path);
            if want(&d) {
                return d;
            }
        }
    }

    /// The next notification with this method (from the backlog first); others wait in it.
    pub fn notification(&mut self, method: &str) -> Notification {
        if let Some(i) = self.backlog.iter().position(|n| n.method == method) {
            return self.backlog.remove(i);
        }
        loop {
            match self.recv() {
                Message::Notification(n) if n.method == method => return n,
                Message::Notification(n) => self.backlog.push(n),
                _ => {}
            }
        }
    }

    /// The next request from the server with this method (others are dropped).
    pub fn server_request(&mut self, method: &str) -> Request {
        loop {
            match self.recv() {
                Message::Request(r) if r.method == method => return r,
                Message::Notification(n) => self.backlog.push(n),
                _ => {}
            }
        }
    }

    pub fn shutdown(mut self) {
        let resp = self.request::<lsp::request::Shutdown>(());
        assert!(resp.error.is_none());
        self.notify(lsp::notification::Exit::METHOD, ());
        self.handle.take().unwrap().join().unwrap().unwrap();
    }

    /// Closes the connection (as a client that quits does) and returns how the server's
    /// run ended: `Err` is what makes `drkl-lsp` exit with status 1.
    pub fn hang_up(mut self) -> Result<(), String> {
        let handle = self.handle.take().unwrap();
        drop(self.conn);
        handle.join().unwrap()
    }
}

fn is_diags_for(n: &Notification, uri: &lsp::Url) -> bool {
    n.method == lsp::notification::PublishDiagnostics::METHOD
        && n.params.get("uri").and_then(|u| u.as_str()) == Some(uri.as_str())
}

pub fn change_params(path: &Path, version: i32, text: &str) -> lsp::DidChangeTextDocumentParams {
    lsp::DidChangeTextDocumentParams {
        text_document: lsp::VersionedTextDocumentIdentifier::new(uri(path), version),
        content_changes: vec![lsp::TextDocumentContentChangeEvent {
            range: None,
            range_length: None,
            text: text.into(),
        }],
    }
}

pub fn pos_params(
    path: &Path,
    text: &str,
    needle: &str,
    delta: usize,
) -> lsp::TextDocumentPositionParams {
    nth_pos(path, text, needle, 0, delta)
}

/// The position of the `nth` match of `needle` in `text`, `delta` bytes into it.
pub fn nth_pos(
    path: &Path,
    text: &str,
    needle: &str,
    nth: usize,
    delta: usize,
) -> lsp::TextDocumentPositionParams {
    let offset = text
        .match_indices(needle)
        .nth(nth)
        .unwrap_or_else(|| panic!("{needle:?} #{nth} in text"))
        .0
        + delta;
    let line = text[..offset].matches('\n').count() as u32;
    let col = (offset - text[..offset].rfind('\n').map_or(0, |i| i + 1)) as u32;
    lsp::TextDocumentPositionParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(path)),
        position: lsp::Position::new(line, col),
    }
}
