//! The binary over real stdio: a malformed message ends the session with an error.

use std::io::Write;
use std::process::{Command, Stdio};

fn frame(body: &[u8]) -> Vec<u8> {
    let mut out = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
    out.extend_from_slice(body);
    out
}

/// Runs `drkl-lsp` on an initialized session followed by `bad`, then end of input; returns
/// the exit status and stderr.
fn run_with(bad: &[u8]) -> (Option<i32>, String) {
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
    input.extend_from_slice(bad);
    let mut stdin = child.stdin.take().unwrap();
    stdin.write_all(&input).unwrap();
    drop(stdin);
    let out = child.wait_with_output().unwrap();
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
