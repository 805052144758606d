//! The message loop.

use crate::features;
use crate::test_runs::{self, Policy, TestRun, TestRunner};
use crate::world::World;
use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use std::collections::{BTreeMap, VecDeque};
use std::error::Error;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn Error + Send + Sync>>;

pub fn server_capabilities() -> lsp::ServerCapabilities {
    lsp::ServerCapabilities {
        // Full sync, and `didSave` (without the text) for drkl.toml, whose saved version is
        // what a reload reads.
        text_document_sync: Some(lsp::TextDocumentSyncCapability::Options(
            lsp::TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(lsp::TextDocumentSyncKind::FULL),
                save: Some(lsp::TextDocumentSyncSaveOptions::Supported(true)),
                ..Default::default()
            },
        )),
        hover_provider: Some(lsp::HoverProviderCapability::Simple(true)),
        definition_provider: Some(lsp::OneOf::Left(true)),
        references_provider: Some(lsp::OneOf::Left(true)),
        completion_provider: Some(lsp::CompletionOptions {
            trigger_characters: Some(vec![":".into(), "(".into(), "{".into(), " ".into()]),
            ..Default::default()
        }),
        document_symbol_provider: Some(lsp::OneOf::Left(true)),
        document_highlight_provider: Some(lsp::OneOf::Left(true)),
        workspace_symbol_provider: Some(lsp::OneOf::Left(true)),
        rename_provider: Some(lsp::OneOf::Right(lsp::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        code_action_provider: Some(lsp::CodeActionProviderCapability::Options(
            lsp::CodeActionOptions {
                code_action_kinds: Some(vec![lsp::CodeActionKind::QUICKFIX]),
                resolve_provider: Some(false),
                work_done_progress_options: Default::default(),
            },
        )),
        document_formatting_provider: Some(lsp::OneOf::Left(true)),
        // The tests' lenses, and the command they run (`drkl.runTests`).
        code_lens_provider: Some(lsp::CodeLensOptions {
            resolve_provider: Some(false),
        }),
        execute_command_provider: Some(lsp::ExecuteCommandOptions {
            commands: vec![test_runs::RUN_TESTS.into()],
            work_done_progress_options: Default::default(),
        }),
        semantic_tokens_provider: Some(
            lsp::SemanticTokensServerCapabilities::SemanticTokensOptions(
                lsp::SemanticTokensOptions {
                    legend: lsp::SemanticTokensLegend {
                        token_types: features::TOKEN_TYPES.to_vec(),
                        token_modifiers: vec![],
                    },
                    full: Some(lsp::SemanticTokensFullOptions::Bool(true)),
                    range: None,
                    ..Default::default()
                },
            ),
        ),
        ..Default::default()
    }
}

/// Runs the server until the client sends `shutdown` and `exit`.
pub fn run(connection: Connection) -> Result<()> {
    let caps = serde_json::to_value(server_capabilities())?;
    let params = connection.initialize(caps)?;
    let params: lsp::InitializeParams = serde_json::from_value(params)?;
    #[allow(deprecated)] // root_uri is what Neovim 0.7 and pytest-lsp send.
    let root = params
        .workspace_folders
        .as_ref()
        .and_then(|f| f.first())
        .and_then(|f| f.uri.to_file_path().ok())
        .or_else(|| params.root_uri.as_ref().and_then(|u| u.to_file_path().ok()))
        .unwrap_or_else(|| std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")));
    let root = std::fs::canonicalize(&root).unwrap_or(root);
    let (policy, policy_note) = Policy::from_options(params.initialization_options.as_ref());
    let mut server = Server {
        world: World::load(&root),
        published: BTreeMap::new(),
        docs: BTreeMap::new(),
        root,
        root_loaded: true,
        paths: PathCache::default(),
        note: None,
        tests: TestRunner::new(policy),
        tests_due: true,
        lens_refresh: refreshes_lenses(&params),
    };
    let inbox = forward(&connection);
    if watches_dynamically(&params) {
        register_watchers(&connection)?;
    }
    for note in [server.world.project_note.clone(), policy_note]
        .into_iter()
        .flatten()
    {
        show_message(&connection, lsp::MessageType::WARNING, &note)?;
    }
    server.refresh(&connection)?;
    server.run_due_tests(&connection)?;
    server.main_loop(&connection, &inbox)
}

/// Whether the client lets the server ask it to fetch the code lenses again (after a test
/// run changed what they say).
fn refreshes_lenses(params: &lsp::InitializeParams) -> bool {
    params
        .capabilities
        .workspace
        .as_ref()
        .and_then(|w| w.code_lens.as_ref())
        .and_then(|c| c.refresh_support)
        .unwrap_or(false)
}

/// The client's messages, as [`forward`] queues them.
type Inbox = crossbeam_channel::Receiver<Message>;

/// Moves the client's messages into an unbounded queue as they arrive. lsp-server's stdio
/// reader hands them over through a zero-capacity channel, one at a time, so without this the
/// loop's drain would never see a message waiting (no cancellation, no ContentModified, one
/// analysis per change). The queue closes when the reader stops (end of input, `exit`, or a
/// protocol error, which `main` reports from the reader thread) or when the loop is gone.
fn forward(conn: &Connection) -> Inbox {
    let (tx, rx) = crossbeam_channel::unbounded();
    let from_client = conn.receiver.clone();
    std::thread::spawn(move || {
        for m in from_client {
            if tx.send(m).is_err() {
                break;
            }
        }
    });
    rx
}

fn watches_dynamically(params: &lsp::InitializeParams) -> bool {
    params
        .capabilities
        .workspace
        .as_ref()
        .and_then(|w| w.did_change_watched_files.as_ref())
        .and_then(|d| d.dynamic_registration)
        .unwrap_or(false)
}

/// The globs of the files whose changes on disk count: rules, ontology, the project file.
pub const WATCHED: [&str; 3] = ["**/*.drkl", "**/*.ofn", "**/drkl.toml"];

/// Asks the client to watch rule and ontology files and drkl.toml, so that edits on disk (a
/// checkout) reach the server from editors that, unlike our VS Code extension, set up no
/// watcher of their own. The client's answer is not needed: the loop drops responses.
fn register_watchers(conn: &Connection) -> Result<()> {
    let watchers = WATCHED
        .into_iter()
        .map(|glob| lsp::FileSystemWatcher {
            glob_pattern: lsp::GlobPattern::String(glob.into()),
            kind: None,
        })
        .collect();
    let params = lsp::RegistrationParams {
        registrations: vec![lsp::Registration {
            id: "drkl-lsp/watched-files".into(),
            method: lsp::notification::DidChangeWatchedFiles::METHOD.into(),
            register_options: Some(serde_json::to_value(
                lsp::DidChangeWatchedFilesRegistrationOptions { watchers },
            )?),
        }],
    };
    conn.sender.send(Message::Request(Request::new(
        RequestId::from("drkl-lsp/register-watchers".to_string()),
        lsp::request::RegisterCapability::METHOD.into(),
        params,
    )))?;
    Ok(())
}

struct Server {
    world: World,
    /// The diagnostics last published per URI, so unchanged files are not re-sent.
    published: BTreeMap<lsp::Url, Vec<lsp::Diagnostic>>,
    /// Every `file:` document the client has open, joined the analysis or not (drkl.toml, a
    /// rule file outside the rules folder): canonical path → its URI and current text. A
    /// project reload takes the ones the new project includes back into the analysis.
    docs: BTreeMap<String, (lsp::Url, String)>,
    /// Where the project is looked for (canonical): the client's root folder, or the folder
    /// of the first opened file when there is no project there.
    root: PathBuf,
    root_loaded: bool,
    paths: PathCache,
    /// A message about the project to show the user (after a reload found a problem).
    note: Option<String>,
    /// The rule base's tests, run in the background.
    tests: TestRunner,
    /// A save (or the start, or a change on disk) asks for a test run once the analysis is
    /// current; under [`Policy::OnSave`] it starts one.
    tests_due: bool,
    /// The client takes `workspace/codeLens/refresh`.
    lens_refresh: bool,
}

/// The key of each URI (`uri_path`), computed once: finding it canonicalises the path, a
/// system call, and every request and notification about a document needs it. An entry is
/// dropped (so computed again) when the document is opened or closed, when a watched file
/// event names it (a file created or deleted may change its canonical path), and on a
/// project reload.
#[derive(Default)]
pub struct PathCache {
    keys: std::cell::RefCell<std::collections::HashMap<lsp::Url, String>>,
    /// How many keys were computed (for tests).
    computed: std::cell::Cell<usize>,
}

impl PathCache {
    pub fn key(&self, uri: &lsp::Url) -> String {
        if let Some(k) = self.keys.borrow().get(uri) {
            return k.clone();
        }
        let k = uri_path(uri);
        self.computed.set(self.computed.get() + 1);
        self.keys.borrow_mut().insert(uri.clone(), k.clone());
        k
    }

    pub fn forget(&self, uri: &lsp::Url) {
        self.keys.borrow_mut().remove(uri);
    }

    pub fn clear(&self) {
        self.keys.borrow_mut().clear();
    }

    pub fn computed(&self) -> usize {
        self.computed.get()
    }
}

/// Answers `shutdown`, then waits for `exit`: the LSP end of a session, after which the
/// server exits with status 0. `queued` are the messages that came in after `shutdown` and
/// before it was read; they go first. A client that closes the stream instead, or sends
/// nothing for 30 s, has ended the session too, so that is also a normal end (not an error, as
/// `lsp_server::Connection::handle_shutdown` makes it). Requests meanwhile get
/// `InvalidRequest`, as the protocol asks; other notifications are dropped.
fn shutdown(
    conn: &Connection,
    inbox: &Inbox,
    req: Request,
    queued: VecDeque<Message>,
) -> Result<()> {
    conn.sender
        .send(Response::new_ok(req.id, serde_json::Value::Null).into())?;
    let mut queued = queued.into_iter();
    loop {
        let next = queued
            .next()
            .or_else(|| inbox.recv_timeout(std::time::Duration::from_secs(30)).ok());
        match next {
            Some(Message::Notification(n)) if n.method == lsp::notification::Exit::METHOD => {
                return Ok(())
            }
            Some(Message::Request(r)) => {
                respond_error(
                    conn,
                    r.id,
                    ErrorCode::InvalidRequest,
                    "the server is shut down",
                )?;
            }
            Some(_) => {}
            None => return Ok(()),
        }
    }
}

fn show_message(conn: &Connection, typ: lsp::MessageType, message: &str) -> Result<()> {
    let params = lsp::ShowMessageParams {
        typ,
        message: message.to_string(),
    };
    conn.sender.send(Message::Notification(Notification::new(
        lsp::notification::ShowMessage::METHOD.to_string(),
        params,
    )))?;
    Ok(())
}

/// The key of a document: its canonical path when the file exists (files read from disk are
/// keyed so, and a symlinked root must not make one file two), else its path, else (not a
/// file URI) the URI itself.
fn uri_path(uri: &lsp::Url) -> String {
    match uri.to_file_path() {
        Ok(p) => std::fs::canonicalize(&p).unwrap_or(p).display().to_string(),
        Err(_) => uri.to_string(),
    }
}

/// The document a request is about, if it names one.
fn request_document(paths: &PathCache, req: &Request) -> Option<String> {
    document(paths, &req.params)
}

fn notification_document(paths: &PathCache, n: &Notification) -> Option<String> {
    document(paths, &n.params)
}

fn document(paths: &PathCache, params: &serde_json::Value) -> Option<String> {
    let uri = params.get("textDocument")?.get("uri")?.as_str()?;
    lsp::Url::parse(uri).ok().map(|u| paths.key(&u))
}

/// Whether a `$/cancelRequest` for `id` is waiting in `queue`.
fn is_cancelled(queue: &VecDeque<Message>, id: &RequestId) -> bool {
    queue.iter().any(|m| match m {
        Message::Notification(n) if n.method == lsp::notification::Cancel::METHOD => {
            serde_json::from_value::<lsp::CancelParams>(n.params.clone()).is_ok_and(|p| {
                let cancelled = match p.id {
                    lsp::NumberOrString::Number(i) => RequestId::from(i),
                    lsp::NumberOrString::String(s) => RequestId::from(s),
                };
                cancelled == *id
            })
        }
        _ => false,
    })
}

/// Whether `n` is a change of a document whose next change comes right after it.
fn superseded(paths: &PathCache, n: &Notification, next: Option<&Message>) -> bool {
    let is_change = |n: &Notification| n.method == lsp::notification::DidChangeTextDocument::METHOD;
    match next {
        Some(Message::Notification(next)) if is_change(n) && is_change(next) => {
            let doc = notification_document(paths, n);
            doc.is_some() && doc == notification_document(paths, next)
        }
        _ => false,
    }
}

/// The key of a file on disk that may be gone (a watched deletion): as [`uri_path`], with the
/// folder made canonical when the file itself no longer is there to be.
fn disk_path(uri: &lsp::Url) -> Option<PathBuf> {
    let path = uri.to_file_path().ok()?;
    if let Ok(p) = std::fs::canonicalize(&path) {
        return Some(p);
    }
    let dir = std::fs::canonicalize(path.parent()?).ok()?;
    Some(dir.join(path.file_name()?))
}

impl Server {
    fn main_loop(&mut self, conn: &Connection, inbox: &Inbox) -> Result<()> {
        let mut queue: VecDeque<Message> = VecDeque::new();
        let finished = self.tests.finished_channel();
        loop {
            if queue.is_empty() {
                crossbeam_channel::select! {
                    recv(inbox) -> m => match m {
                        Ok(m) => queue.push_back(m),
                        Err(_) => return Ok(()),
                    },
                    recv(finished) -> run => {
                        if let Ok(run) = run {
                            self.tests_finished(conn, run)?;
                        }
                        continue;
                    }
                }
            }
            let mut changed = false;
            loop {
                // Take in whatever came meanwhile (while the last message was handled)
                // before each message: a cancel for a request, a later change of its
                // document, the next change of a burst; the analysis waits for a lull.
                while let Ok(m) = inbox.try_recv() {
                    queue.push_back(m);
                }
                let Some(msg) = queue.pop_front() else { break };
                match msg {
                    Message::Request(req) => {
                        if req.method == lsp::request::Shutdown::METHOD {
                            return shutdown(conn, inbox, req, std::mem::take(&mut queue));
                        }
                        if is_cancelled(&queue, &req.id) {
                            respond_error(conn, req.id, ErrorCode::RequestCanceled, "cancelled")?;
                            continue;
                        }
                        let doc = request_document(&self.paths, &req);
                        let stale = doc.as_ref().is_some_and(|d| {
                            queue.iter().any(|m| {
                                matches!(m, Message::Notification(n)
                                if n.method == lsp::notification::DidChangeTextDocument::METHOD
                                    && notification_document(&self.paths, n).as_ref() == Some(d))
                            })
                        });
                        if stale {
                            respond_error(
                                conn,
                                req.id,
                                ErrorCode::ContentModified,
                                "content modified",
                            )?;
                            continue;
                        }
                        if changed {
                            // Requests see the analysis of the text they were sent against.
                            self.refresh(conn)?;
                            changed = false;
                        }
                        self.handle_request(conn, req)?;
                    }
                    Message::Notification(n) if n.method == lsp::notification::Exit::METHOD => {
                        return Err("the client sent `exit` before `shutdown`".into());
                    }
                    Message::Notification(n) if superseded(&self.paths, &n, queue.front()) => {
                        // Full sync: the next change to the same document holds its whole
                        // text, so this one need not be applied (an ontology change would
                        // reload the vocabulary for nothing).
                    }
                    Message::Notification(n) => {
                        let method = n.method.clone();
                        match caught(|| self.handle_notification(n)) {
                            Ok(c) => {
                                changed |= c;
                                if let Some(note) = self.note.take() {
                                    show_message(conn, lsp::MessageType::WARNING, &note)?;
                                }
                            }
                            Err(what) => {
                                // The text may be in and the vocabulary half loaded: analyse
                                // afresh.
                                self.world.forget_analysis();
                                report_failure(conn, &format!("applying `{method}`"), &what)?;
                                changed = true;
                            }
                        }
                    }
                    Message::Response(_) => {}
                }
            }
            if changed {
                self.refresh(conn)?;
            }
            self.run_due_tests(conn)?;
        }
    }

    /// Starts the test run a save asked for, now that the analysis is current. A rule base
    /// with errors is not run: its diagnostics say what to fix.
    fn run_due_tests(&mut self, conn: &Connection) -> Result<()> {
        let due = std::mem::take(&mut self.tests_due) && self.tests.policy == Policy::OnSave;
        if due && self.tests.start(&self.world, false).is_ok() {
            self.refresh_lenses(conn)?;
        }
        Ok(())
    }

    /// Runs the tests because the user asked (`drkl.runTests`): the end is announced, and so
    /// is a refusal.
    fn run_tests_now(&mut self, conn: &Connection) -> Result<()> {
        match self.tests.start(&self.world, true) {
            Ok(()) => self.refresh_lenses(conn),
            Err(why) => show_message(conn, lsp::MessageType::WARNING, &why),
        }
    }

    /// A run came back: its failures join the diagnostics, its results the lenses.
    fn tests_finished(&mut self, conn: &Connection, run: TestRun) -> Result<()> {
        for notice in self.tests.finished(&self.world, run) {
            show_message(conn, notice.typ, &notice.message)?;
        }
        match caught(|| self.diagnostics()) {
            Ok(diagnostics) => self.publish(conn, diagnostics)?,
            Err(what) => report_failure(conn, "placing the test results", &what)?,
        }
        self.refresh_lenses(conn)
    }

    /// Asks the client to fetch the lenses again, when it can be asked.
    fn refresh_lenses(&self, conn: &Connection) -> Result<()> {
        if self.lens_refresh {
            // The answer is not needed: the loop drops responses.
            conn.sender.send(Message::Request(Request::new(
                RequestId::from("drkl-lsp/refresh-lenses".to_string()),
                lsp::request::CodeLensRefresh::METHOD.into(),
                serde_json::Value::Null,
            )))?;
        }
        Ok(())
    }

    /// Analyses the documents and publishes their diagnostics. A bug that panics here leaves
    /// no analysis (requests then answer from none, not from a stale one) and a message for
    /// the user; the server goes on, and the next change analyses again.
    fn refresh(&mut self, conn: &Connection) -> Result<()> {
        if let Err(what) = caught(|| self.world.analyse()) {
            self.world.forget_analysis();
            return report_failure(conn, "analysing the rules", &what);
        }
        match caught(|| self.diagnostics()) {
            Ok(diagnostics) => self.publish(conn, diagnostics),
            Err(what) => report_failure(conn, "placing the diagnostics", &what),
        }
    }

    /// Returns whether the documents changed.
    fn handle_notification(&mut self, n: Notification) -> bool {
        match n.method.as_str() {
            lsp::notification::DidOpenTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<lsp::DidOpenTextDocumentParams>(n.params)
                else {
                    return false;
                };
                let uri = p.text_document.uri;
                if uri.scheme() != "file" {
                    // `untitled:` and the like: no path to place in the project, and their
                    // diagnostics could not be published. Kept out of the analysis.
                    return false;
                }
                // Opened: its canonical path is found afresh (the file may be new).
                self.paths.forget(&uri);
                let path = self.paths.key(&uri);
                if !self.root_loaded || self.world.project_note.is_some() {
                    // No project at the root: try the one above the opened file.
                    if let Some(dir) = Path::new(&path).parent() {
                        if crate::world::find_project(dir).is_some() && self.world.rules.is_empty()
                        {
                            self.world = World::load(dir);
                            self.root = dir.to_path_buf();
                            self.tests_due = true;
                        }
                    }
                    self.root_loaded = true;
                }
                self.docs
                    .insert(path.clone(), (uri.clone(), p.text_document.text.clone()));
                // Only the project's own rule and ontology files join its analysis (another
                // project's file, or a JSON file, would add rules or clashes of its own).
                // Others get no diagnostics and no answers.
                if !self.world.accepts(Path::new(&path)) {
                    return false;
                }
                self.world.open.insert(path.clone(), uri);
                self.world.set_text(&path, p.text_document.text);
                true
            }
            lsp::notification::DidCloseTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<lsp::DidCloseTextDocumentParams>(n.params)
                else {
                    return false;
                };
                let uri = p.text_document.uri;
                let path = self.paths.key(&uri);
                self.paths.forget(&uri);
                if self.docs.remove(&path).is_some() && self.is_config(Path::new(&path)) {
                    // Its unsaved text, if any, goes: the project is the one on disk.
                    return self.reload_project();
                }
                if self.world.open.remove(&path).is_none() {
                    return false;
                }
                // The unsaved text goes. Without a project only open files are analysed, so
                // the file leaves; in one, it goes back to the file on disk (or out if none).
                if !self.world.has_project() {
                    self.world.remove(&path);
                    return true;
                }
                self.reload_from_disk(&uri)
            }
            lsp::notification::DidChangeTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<lsp::DidChangeTextDocumentParams>(n.params)
                else {
                    return false;
                };
                let path = self.paths.key(&p.text_document.uri);
                // Full sync: the last change holds the whole text.
                let Some(text) = p.content_changes.into_iter().last().map(|c| c.text) else {
                    return false;
                };
                let Some(doc) = self.docs.get_mut(&path) else {
                    // Never opened.
                    return false;
                };
                doc.1.clone_from(&text);
                if self.is_config(Path::new(&path)) {
                    return self.reload_project();
                }
                if !self.world.open.contains_key(&path) {
                    // Kept out of the analysis at open (or by the last project reload).
                    return false;
                }
                self.world.set_text(&path, text);
                true
            }
            lsp::notification::DidSaveTextDocument::METHOD => {
                let Ok(p) = serde_json::from_value::<lsp::DidSaveTextDocumentParams>(n.params)
                else {
                    return false;
                };
                // A saved rule or ontology file changes nothing (the analysis has its text
                // already) but asks for a test run; a saved drkl.toml is the project now.
                let path = self.paths.key(&p.text_document.uri);
                if self.is_config(Path::new(&path)) {
                    let reloaded = self.reload_project();
                    self.tests_due |= reloaded;
                    return reloaded;
                }
                self.tests_due |= self.world.open.contains_key(&path);
                false
            }
            lsp::notification::DidChangeWatchedFiles::METHOD => {
                let Ok(p) = serde_json::from_value::<lsp::DidChangeWatchedFilesParams>(n.params)
                else {
                    return false;
                };
                let mut changed = false;
                let mut reload = false;
                for event in &p.changes {
                    self.paths.forget(&event.uri);
                    reload |= disk_path(&event.uri).is_some_and(|p| self.is_config(&p));
                }
                if reload {
                    // Reads every file afresh, so the other events are in it.
                    changed = self.reload_project();
                } else {
                    for event in p.changes {
                        changed |= self.reload_from_disk(&event.uri);
                    }
                }
                // Files changed on disk (a checkout, a script) are saved files too.
                self.tests_due |= changed;
                changed
            }
            _ => false,
        }
    }

    /// Whether `path` (canonical) is a drkl.toml that decides the project: the one in force,
    /// or one in the root folder or above it (a new or deleted one may change which is
    /// found).
    fn is_config(&self, path: &Path) -> bool {
        if path.file_name().is_none_or(|n| n != "drkl.toml") {
            return false;
        }
        self.world.config() == Some(path)
            || path.parent().is_some_and(|dir| self.root.starts_with(dir))
    }

    /// Loads the project afresh after its drkl.toml changed (its text in the editor when it is
    /// open there, else on disk): new folders, ontology and rules. The client's open documents
    /// keep their text, and join the analysis if the new project includes them; the files
    /// that left it get their diagnostics cleared at the next publication. A drkl.toml that
    /// cannot be loaded or read leaves the project as it was (and a message says why); one
    /// that is gone leaves no project. Returns whether the analysis' inputs changed.
    fn reload_project(&mut self) -> bool {
        let config =
            crate::world::find_project(&self.root).map(|c| std::fs::canonicalize(&c).unwrap_or(c));
        let open_config = config
            .as_ref()
            .and_then(|c| Some((c, &self.docs.get(&c.display().to_string())?.1)));
        let mut world = match open_config {
            Some((config, text)) => World::load_with_config_text(&self.root, config, text),
            None => World::load(&self.root),
        };
        if config.is_some() && world.project_note.is_some() {
            // A drkl.toml that cannot be used (half typed, a folder that is not there): the
            // project stays as it was, and the user is told why.
            self.note.clone_from(&world.project_note);
            return false;
        }
        for (path, (uri, text)) in &self.docs {
            if world.accepts(Path::new(path)) {
                world.open.insert(path.clone(), uri.clone());
                world.set_text(path, text.clone());
            }
        }
        if world.project_note.is_some() && world.project_note != self.world.project_note {
            // No drkl.toml any more: only open files are checked.
            self.note.clone_from(&world.project_note);
        }
        self.world = world;
        self.paths.clear();
        true
    }

    /// Brings a project file in line with the disk after a watched change (whatever the
    /// event's kind says, the disk is what counts: events may come late or twice). Open
    /// documents keep the client's text; a file without a project is not part of any
    /// analysis unless open. Returns whether the analysis' inputs changed.
    fn reload_from_disk(&mut self, uri: &lsp::Url) -> bool {
        let Some(path) = disk_path(uri) else {
            return false;
        };
        if !self.world.has_project() || !self.world.accepts(&path) {
            return false;
        }
        let key = path.display().to_string();
        if self.world.open.contains_key(&key) {
            return false;
        }
        match std::fs::read_to_string(&path) {
            Ok(text) if self.world.text(&key) == Some(text.as_str()) => false,
            Ok(text) => {
                self.world.set_text(&key, text);
                true
            }
            Err(_) if self.world.text(&key).is_some() => {
                self.world.remove(&key);
                true
            }
            Err(_) => false,
        }
    }

    /// Answers a request. Requests only read the world, so a bug that panics while
    /// answering one leaves nothing half-changed: [`guarded`] turns the panic into an
    /// internal-error response (and a line in the client's log), and the server goes on.
    fn handle_request(&mut self, conn: &Connection, req: Request) -> Result<()> {
        if req.method == lsp::request::ExecuteCommand::METHOD {
            return self.execute_command(conn, req);
        }
        let (world, paths, tests) = (&self.world, &self.paths, &self.tests);
        match guarded(&req.method, || answer(world, paths, tests, &req)) {
            Answer::Value(value) => {
                conn.sender
                    .send(Message::Response(Response::new_ok(req.id, value)))?;
                Ok(())
            }
            Answer::BadParams(e) => respond_error(conn, req.id, ErrorCode::InvalidParams, &e),
            Answer::Refused(e) => respond_error(conn, req.id, ErrorCode::RequestFailed, &e),
            Answer::UnknownMethod => {
                respond_error(conn, req.id, ErrorCode::MethodNotFound, "unknown method")
            }
            Answer::Failed(message) => {
                eprintln!("{message}");
                respond_error(conn, req.id, ErrorCode::InternalError, &message)
            }
        }
    }

    /// `workspace/executeCommand`: `drkl.runTests` is the one command.
    fn execute_command(&mut self, conn: &Connection, req: Request) -> Result<()> {
        let p = match params::<lsp::ExecuteCommandParams>(&req) {
            Ok(p) => p,
            Err(e) => return respond_error(conn, req.id, ErrorCode::InvalidParams, &e),
        };
        if p.command != test_runs::RUN_TESTS {
            let message = format!(
                "unknown command `{}`: drkl-lsp has `{}`",
                p.command,
                test_runs::RUN_TESTS
            );
            return respond_error(conn, req.id, ErrorCode::InvalidParams, &message);
        }
        conn.sender.send(Message::Response(Response::new_ok(
            req.id,
            serde_json::Value::Null,
        )))?;
        self.run_tests_now(conn)
    }

    /// The diagnostics of every file, in the protocol's terms: the analysis', then the last
    /// test run's.
    fn diagnostics(&self) -> Vec<(String, Vec<lsp::Diagnostic>)> {
        let mut tests = self.tests.diagnostics(&self.world);
        self.world
            .diagnostics_by_file()
            .into_iter()
            .map(|(path, diags)| {
                let mut lsp_diags: Vec<lsp::Diagnostic> = diags
                    .iter()
                    .map(|(d, p)| features::to_lsp_diagnostic(&self.world, d, p))
                    .collect();
                lsp_diags.extend(tests.remove(&path).unwrap_or_default());
                (path, lsp_diags)
            })
            .collect()
    }

    /// Sends the diagnostics of the files whose list changed since it was last sent.
    fn publish(
        &mut self,
        conn: &Connection,
        diagnostics: Vec<(String, Vec<lsp::Diagnostic>)>,
    ) -> Result<()> {
        let mut wanted: BTreeMap<lsp::Url, Vec<lsp::Diagnostic>> = BTreeMap::new();
        for (path, lsp_diags) in diagnostics {
            let Some(uri) = self.world.uri(&path) else {
                continue;
            };
            wanted.insert(uri, lsp_diags);
        }
        // URIs no longer in use (a closed document that is not on disk, or one that was open
        // under another URI) get cleared.
        let gone: Vec<lsp::Url> = self
            .published
            .keys()
            .filter(|u| !wanted.contains_key(*u))
            .cloned()
            .collect();
        for uri in gone {
            if self.published.remove(&uri).is_some_and(|d| !d.is_empty()) {
                send_diagnostics(conn, uri, Vec::new())?;
            }
        }
        for (uri, lsp_diags) in wanted {
            if self.published.get(&uri) == Some(&lsp_diags) {
                continue;
            }
            send_diagnostics(conn, uri.clone(), lsp_diags.clone())?;
            self.published.insert(uri, lsp_diags);
        }
        Ok(())
    }
}

fn send_diagnostics(
    conn: &Connection,
    uri: lsp::Url,
    diagnostics: Vec<lsp::Diagnostic>,
) -> Result<()> {
    let params = lsp::PublishDiagnosticsParams {
        uri,
        diagnostics,
        version: None,
    };
    conn.sender.send(Message::Notification(Notification::new(
        lsp::notification::PublishDiagnostics::METHOD.to_string(),
        params,
    )))?;
    Ok(())
}

/// What a request gets back, computed from the world alone.
#[derive(Debug)]
enum Answer {
    Value(serde_json::Value),
    BadParams(String),
    /// A request the server understood but will not carry out (a rename it refuses): the
    /// message says why, for the user.
    Refused(String),
    UnknownMethod,
    /// The computation panicked (a bug); the message says so.
    Failed(String),
}

/// Runs `compute`, turning a panic into [`Answer::Failed`].
fn guarded(method: &str, compute: impl FnOnce() -> Answer) -> Answer {
    caught(compute).unwrap_or_else(|what| {
        Answer::Failed(format!(
            "drkl-lsp failed while answering `{method}`: {what} (a bug: please report it with \
             the file being edited); the server goes on"
        ))
    })
}

/// Runs `f`; a panic becomes its message. The server's state is either read only in `f`
/// or reset by the caller afterwards, so unwinding through it leaves nothing inconsistent.
fn caught<T>(f: impl FnOnce() -> T) -> std::result::Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|panic| {
        panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".to_string())
    })
}

/// Tells the user (a message) and the log that `doing` failed on a bug; the server goes on.
fn report_failure(conn: &Connection, doing: &str, what: &str) -> Result<()> {
    let message = format!(
        "drkl-lsp failed while {doing}: {what} (a bug: please report it with the files being \
         edited); the server goes on, and the next edit tries again"
    );
    eprintln!("{message}");
    show_message(conn, lsp::MessageType::ERROR, &message)
}

fn answer(world: &World, paths: &PathCache, tests: &TestRunner, req: &Request) -> Answer {
    let uri_path = |uri: &lsp::Url| paths.key(uri);
    use lsp::request::*;
    let result: std::result::Result<serde_json::Value, String> = match req.method.as_str() {
        HoverRequest::METHOD => params::<lsp::HoverParams>(req).map(|p| {
            let tdp = p.text_document_position_params;
            json(features::hover(
                world,
                &uri_path(&tdp.text_document.uri),
                tdp.position,
            ))
        }),
        GotoDefinition::METHOD => params::<lsp::GotoDefinitionParams>(req).map(|p| {
            let tdp = p.text_document_position_params;
            json(features::definition(
                world,
                &uri_path(&tdp.text_document.uri),
                tdp.position,
            ))
        }),
        References::METHOD => params::<lsp::ReferenceParams>(req).map(|p| {
            let tdp = p.text_document_position;
            json(features::references(
                world,
                &uri_path(&tdp.text_document.uri),
                tdp.position,
                p.context.include_declaration,
            ))
        }),
        Completion::METHOD => params::<lsp::CompletionParams>(req).map(|p| {
            let tdp = p.text_document_position;
            json(lsp::CompletionResponse::Array(features::completion(
                world,
                &uri_path(&tdp.text_document.uri),
                tdp.position,
            )))
        }),
        DocumentSymbolRequest::METHOD => params::<lsp::DocumentSymbolParams>(req).map(|p| {
            json(lsp::DocumentSymbolResponse::Nested(
                features::document_symbols(world, &uri_path(&p.text_document.uri)),
            ))
        }),
        CodeLensRequest::METHOD => params::<lsp::CodeLensParams>(req)
            .map(|p| json(tests.code_lenses(world, &uri_path(&p.text_document.uri)))),
        Formatting::METHOD => params::<lsp::DocumentFormattingParams>(req)
            .map(|p| json(features::formatting(world, &uri_path(&p.text_document.uri)))),
        SemanticTokensFullRequest::METHOD => params::<lsp::SemanticTokensParams>(req).map(|p| {
            json(lsp::SemanticTokens {
                result_id: None,
                data: features::semantic_tokens(world, &uri_path(&p.text_document.uri)),
            })
        }),
        DocumentHighlightRequest::METHOD => params::<lsp::DocumentHighlightParams>(req).map(|p| {
            let tdp = p.text_document_position_params;
            json(crate::rename::highlight(
                world,
                &uri_path(&tdp.text_document.uri),
                tdp.position,
            ))
        }),
        WorkspaceSymbolRequest::METHOD => params::<lsp::WorkspaceSymbolParams>(req).map(|p| {
            json(lsp::WorkspaceSymbolResponse::Flat(
                features::workspace_symbols(world, &p.query),
            ))
        }),
        CodeActionRequest::METHOD => params::<lsp::CodeActionParams>(req).map(|p| {
            json(crate::actions::code_actions(
                world,
                &uri_path(&p.text_document.uri),
                p.range,
                p.context.only.as_deref(),
            ))
        }),
        PrepareRenameRequest::METHOD => {
            let p = match params::<lsp::TextDocumentPositionParams>(req) {
                Ok(p) => p,
                Err(e) => return Answer::BadParams(e),
            };
            let path = uri_path(&p.text_document.uri);
            match crate::rename::prepare(world, &path, p.position) {
                Ok(r) => Ok(json(r)),
                Err(why) => return Answer::Refused(why),
            }
        }
        Rename::METHOD => {
            let p = match params::<lsp::RenameParams>(req) {
                Ok(p) => p,
                Err(e) => return Answer::BadParams(e),
            };
            let tdp = p.text_document_position;
            let path = uri_path(&tdp.text_document.uri);
            match crate::rename::rename(world, &path, tdp.position, &p.new_name) {
                Ok(edit) => Ok(json(edit)),
                Err(why) => return Answer::Refused(why),
            }
        }
        _ => return Answer::UnknownMethod,
    };
    match result {
        Ok(value) => Answer::Value(value),
        Err(e) => Answer::BadParams(e),
    }
}

fn params<P: serde::de::DeserializeOwned>(req: &Request) -> std::result::Result<P, String> {
    serde_json::from_value(req.params.clone()).map_err(|e| format!("invalid parameters: {e}"))
}

fn json<T: serde::Serialize>(v: T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

fn respond_error(conn: &Connection, id: RequestId, code: ErrorCode, message: &str) -> Result<()> {
    conn.sender.send(Message::Response(Response::new_err(
        id,
        code as i32,
        message.to_string(),
    )))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::{caught, guarded, Answer, PathCache};

    /// A document's key is found (its path made canonical, a system call) once per URI, not
    /// once per message; dropping the entry finds it afresh.
    #[test]
    fn document_keys_are_computed_once_per_uri() {
        let dir = std::env::temp_dir().join(format!("drkl-lsp-keys-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("a.drkl");
        std::fs::write(&file, "module a\n").unwrap();
        let link = dir.join("link.drkl");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&file, &link).unwrap();
        let canonical = std::fs::canonicalize(&file).unwrap().display().to_string();
        let cache = PathCache::default();
        let uri = lsp_types::Url::from_file_path(&link).unwrap();
        for _ in 0..10 {
            assert_eq!(cache.key(&uri), canonical);
        }
        assert_eq!(cache.computed(), 1);
        cache.forget(&uri);
        assert_eq!(cache.key(&uri), canonical);
        assert_eq!(cache.computed(), 2);
        // Not a file: the URI itself, cached too.
        let untitled = lsp_types::Url::parse("untitled:Untitled-1").unwrap();
        assert_eq!(cache.key(&untitled), "untitled:Untitled-1");
        assert_eq!(cache.key(&untitled), "untitled:Untitled-1");
        assert_eq!(cache.computed(), 3);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_panicking_request_becomes_an_internal_error() {
        let Answer::Failed(message) = guarded("textDocument/hover", || {
            let text = "a→b";
            Answer::Value(text[..2].into())
        }) else {
            panic!("the panic is caught")
        };
        assert!(message.contains("`textDocument/hover`"), "{message}");
        assert!(message.contains("not a char boundary"), "{message}");
        assert!(matches!(
            guarded("x", || Answer::UnknownMethod),
            Answer::UnknownMethod
        ));
    }

    /// What the analysis after an edit runs under: a value, or the panic's message.
    #[test]
    fn caught_gives_the_value_or_the_panic_message() {
        assert_eq!(caught(|| 7), Ok(7));
        let failed = caught(|| -> usize { panic!("index {} out of range", 9) });
        assert_eq!(failed, Err("index 9 out of range".to_string()));
        assert_eq!(
            caught(|| -> () { std::panic::panic_any(3_u8) }),
            Err("unknown panic".to_string())
        );
    }
}
