//! The binary over real stdio: a malformed message ends the session with an error.

use std::io::Write;
use std::process::{Command, Stdio};

fn frame(body: &[u8]) -> Vec<u8> {
    let mut out = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
    out.extend_from_slice(body);
    out
}

/// Runs `drkl-lsp` on the starter project: `initialize`, `initialized`, then `rest` (raw
/// bytes), all written in one go, then end of input.
fn run_session(rest: &[u8]) -> std::process::Output {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
    let mut child = Command::new(env!("CARGO_BIN_EXE_drkl-lsp"))
        .current_dir(root)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input =
        frame(br#"{"jsonrpc":"2.0","id":1,"method":"initialize","params":{"capabilities":{}}}"#);
    input.extend(frame(
        br#"{"jsonrpc":"2.0","method":"initialized","params":{}}"#,
    ));
    input.extend_from_slice(rest);
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(&input).unwrap();
    drop(stdin);
    child.wait_with_output().unwrap()
}

/// An initialized session followed by `bad`: the exit status and stderr.
fn run_with(bad: &[u8]) -> (Option<i32>, String) {
    let out = run_session(bad);
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn malformed_input_exits_with_status_1_and_a_message() {
    let cases: [(&str, Vec<u8>); 4] = [
        ("not JSON", frame(b"{not json}")),
        ("no Content-Length", b"Content-Type: x\r\n\r\n{}".to_vec()),
        ("invalid UTF-8", frame(b"\xff\xfe{}")),
        ("not a message", frame(b"[]")),
    ];
    for (what, bad) in cases {
        let (code, stderr) = run_with(&bad);
        assert_eq!(code, Some(1), "{what}: {stderr}");
        assert!(stderr.contains("protocol error"), "{what}: {stderr:?}");
    }
}

#[test]
fn a_client_that_closes_the_stream_ends_the_session_normally() {
    let (code, stderr) = run_with(b"");
    assert_eq!(code, Some(0), "{stderr}");
}

/// Runs `drkl-lsp` on the starter project with `messages` (JSON bodies) written in one go
/// after `initialize`/`initialized`, then `shutdown` and `exit`; returns what it wrote.
fn session(messages: &[serde_json::Value]) -> Vec<serde_json::Value> {
    let mut input = Vec::new();
    for m in messages {
        input.extend(frame(m.to_string().as_bytes()));
    }
    input.extend(frame(br#"{"jsonrpc":"2.0","id":99,"method":"shutdown"}"#));
    input.extend(frame(br#"{"jsonrpc":"2.0","method":"exit"}"#));
    let out = run_session(&input);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut rest = &out.stdout[..];
    let mut messages = Vec::new();
    while let Some(at) = rest.windows(4).position(|w| w == b"\r\n\r\n") {
        let header = std::str::from_utf8(&rest[..at]).unwrap();
        let len: usize = header
            .trim()
            .strip_prefix("Content-Length: ")
            .unwrap()
            .parse()
            .unwrap();
        let body = &rest[at + 4..at + 4 + len];
        messages.push(serde_json::from_slice(body).unwrap());
        rest = &rest[at + 4 + len..];
    }
    messages
}

fn events_file() -> (String, String) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/starter/rules/events.drkl")
        .canonicalize()
        .unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    (format!("file://{}", path.display()), text)
}

fn did_change(uri: &str, version: i32, text: &str) -> serde_json::Value {
    serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didChange", "params": {
        "textDocument": {"uri": uri, "version": version},
        "contentChanges": [{"text": text}]}})
}

fn hover(id: i32, uri: &str) -> serde_json::Value {
    serde_json::json!({"jsonrpc": "2.0", "id": id, "method": "textDocument/hover", "params": {
        "textDocument": {"uri": uri}, "position": {"line": 0, "character": 3}}})
}

fn error_code(out: &[serde_json::Value], id: i32) -> Option<i64> {
    let response = out
        .iter()
        .find(|m| m["id"] == id && m.get("method").is_none())
        .unwrap_or_else(|| panic!("an answer to {id}"));
    response["error"]["code"].as_i64()
}

/// lsp-server's reader hands messages over one at a time; the server still sees a burst
/// written in one go as one, so ten changes are analysed (and published) once.
#[test]
fn a_burst_of_changes_is_analysed_once_for_the_last_text() {
    let (uri, text) = events_file();
    let mut burst = vec![serde_json::json!({"jsonrpc": "2.0",
        "method": "textDocument/didOpen", "params": {"textDocument": {
        "uri": uri, "languageId": "drkl", "version": 1, "text": text}}})];
    // Each version misspells a type on a line of its own, so each has other diagnostics.
    let broken = text.replacen("a: TrafficParticipant", "a: TraficParticipant", 1);
    for i in 1..=10 {
        let version = format!("{}{broken}", "\n".repeat(i));
        burst.push(did_change(&uri, i as i32 + 1, &version));
    }
    // A request behind them: it is answered from their analysis (a `shutdown` would not be).
    burst.push(hover(50, &uri));
    let out = session(&burst);
    let published: Vec<&serde_json::Value> = out
        .iter()
        .filter(|m| m["method"] == "textDocument/publishDiagnostics" && m["params"]["uri"] == uri)
        .map(|m| &m["params"]["diagnostics"])
        .filter(|d| !d.as_array().unwrap().is_empty())
        .collect();
    assert!(
        published.len() <= 2,
        "{} analyses published for one burst",
        published.len()
    );
    let last_line = broken[..broken.find("TraficParticipant").unwrap()]
        .matches('\n')
        .count()
        + 10;
    assert_eq!(
        published.last().unwrap()[0]["range"]["start"]["line"],
        last_line,
        "the last text's diagnostic"
    );
}

/// Requests queued behind other messages: a later `$/cancelRequest` cancels one, a later
/// change to its document makes one stale; those behind them are answered.
#[test]
fn queued_requests_see_a_later_cancel_or_change() {
    let (uri, text) = events_file();
    let out = session(&[
        serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
            "textDocument": {"uri": uri, "languageId": "drkl", "version": 1, "text": text}}}),
        hover(5, &uri),
        serde_json::json!({"jsonrpc": "2.0", "method": "$/cancelRequest", "params": {"id": 5}}),
        hover(6, &uri),
        did_change(&uri, 2, &format!("{text}\n")),
        hover(7, &uri),
    ]);
    assert_eq!(error_code(&out, 5), Some(-32800), "cancelled");
    assert_eq!(error_code(&out, 6), Some(-32801), "content modified");
    assert_eq!(error_code(&out, 7), None, "answered against the new text");
}

/// A JSON-valid request whose `method` is not a string is not a response (lsp-server's
/// reader takes it for one, and it would go unanswered): it is refused with InvalidRequest,
/// and the session goes on.
#[test]
fn a_request_whose_method_is_not_a_string_is_answered_invalid_request() {
    let (uri, text) = events_file();
    let out = session(&[
        serde_json::json!({"jsonrpc": "2.0", "id": 7, "method": 5}),
        serde_json::json!({"jsonrpc": "2.0", "id": "eight", "method": {"name": "hover"},
            "params": {}}),
        serde_json::json!({"jsonrpc": "2.0", "method": "textDocument/didOpen", "params": {
            "textDocument": {"uri": uri, "languageId": "drkl", "version": 1, "text": text}}}),
        hover(9, &uri),
    ]);
    assert_eq!(error_code(&out, 7), Some(-32600), "{out:#?}");
    let eight = out
        .iter()
        .find(|m| m["id"] == "eight")
        .expect("an answer to \"eight\"");
    assert_eq!(eight["error"]["code"], -32600);
    assert!(
        eight["error"]["message"]
            .as_str()
            .is_some_and(|m| m.contains("`method` must be a string")),
        "{eight}"
    );
    assert_eq!(error_code(&out, 9), None, "the session goes on: {out:#?}");
    assert!(out.iter().any(|m| m["id"] == 99), "shutdown is answered");
}
