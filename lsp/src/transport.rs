//! The stdio transport: LSP base-protocol frames in and out, read here rather than by
//! `lsp_server::Connection::stdio`.
//!
//! lsp-server reads a frame straight into its `Message` enum, whose variants are told apart
//! by their fields alone: a request whose `method` is not a string (`{"id": 3, "method": 5}`)
//! then reads as a *response* with neither result nor error, and the loop drops it — the
//! client waits for an answer forever. Reading the frame ourselves, we look at the JSON first:
//! such a message, when it has a usable `id`, is answered `InvalidRequest` (-32600) and the
//! session goes on. Everything else is handed over as lsp-server would: a frame that is not a
//! JSON-RPC message at all (not JSON, not UTF-8, no `Content-Length`, `[]`) still ends the
//! session with a protocol error, which `main` prints.

use lsp_server::{Connection, ErrorCode, Message, RequestId, Response};
use std::io::{self, BufRead};
use std::thread::JoinHandle;

/// The reader and writer threads of a stdio connection.
pub struct IoThreads {
    reader: JoinHandle<io::Result<()>>,
    writer: JoinHandle<io::Result<()>>,
}

impl IoThreads {
    /// Waits for both threads; the reader's error (a malformed message) comes first.
    pub fn join(self) -> io::Result<()> {
        let read = self
            .reader
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p));
        let written = self
            .writer
            .join()
            .unwrap_or_else(|p| std::panic::resume_unwind(p));
        read.and(written)
    }
}

/// A connection over stdin/stdout.
pub fn stdio() -> (Connection, IoThreads) {
    let (to_client, from_server) = crossbeam_channel::unbounded::<Message>();
    let (to_server, from_client) = crossbeam_channel::unbounded::<Message>();
    let writer = std::thread::spawn(move || {
        let stdout = io::stdout();
        let mut out = stdout.lock();
        for m in from_server {
            m.write(&mut out)?;
        }
        Ok(())
    });
    let answer = to_client.clone();
    let reader = std::thread::spawn(move || {
        let stdin = io::stdin();
        let mut input = stdin.lock();
        while let Some(frame) = read_frame(&mut input)? {
            match classify(&frame)? {
                Incoming::Message(m) => {
                    let is_exit = matches!(&m, Message::Notification(n) if n.method == "exit");
                    if to_server.send(m).is_err() || is_exit {
                        break;
                    }
                }
                Incoming::Invalid(id, why) => {
                    let reply = Response::new_err(id, ErrorCode::InvalidRequest as i32, why);
                    if answer.send(reply.into()).is_err() {
                        break;
                    }
                }
            }
        }
        Ok(())
    });
    let threads = IoThreads { reader, writer };
    (
        Connection {
            sender: to_client,
            receiver: from_client,
        },
        threads,
    )
}

/// What one frame holds.
#[derive(Debug)]
pub enum Incoming {
    Message(Message),
    /// A request that is not one (a `method` that is not a string): the id to answer, and
    /// why.
    Invalid(RequestId, String),
}

fn invalid(message: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, message)
}

/// Reads a message's body off its frame (`Content-Length: N\r\n...\r\n\r\n` then N bytes);
/// `None` at the end of input.
pub fn read_frame(input: &mut impl BufRead) -> io::Result<Option<String>> {
    let mut size = None;
    let mut line = String::new();
    loop {
        line.clear();
        if input.read_line(&mut line)? == 0 {
            return Ok(None);
        }
        let Some(header) = line.strip_suffix("\r\n") else {
            return Err(invalid(format!("malformed header: {line:?}")));
        };
        if header.is_empty() {
            break;
        }
        let Some((name, value)) = header.split_once(": ") else {
            return Err(invalid(format!("malformed header: {header:?}")));
        };
        if name.eq_ignore_ascii_case("Content-Length") {
            size = Some(
                value
                    .parse::<usize>()
                    .map_err(|e| invalid(format!("bad Content-Length {value:?}: {e}")))?,
            );
        }
    }
    let size = size.ok_or_else(|| invalid("no Content-Length".into()))?;
    let mut body = vec![0; size];
    input.read_exact(&mut body)?;
    String::from_utf8(body)
        .map(Some)
        .map_err(|e| invalid(format!("message is not UTF-8: {e}")))
}

/// Sorts a message body: a message for the loop, or a request to refuse at once.
pub fn classify(body: &str) -> io::Result<Incoming> {
    let value: serde_json::Value =
        serde_json::from_str(body).map_err(|e| invalid(format!("malformed LSP payload: {e}")))?;
    if let Some(object) = value.as_object() {
        let method = object.get("method");
        if method.is_some_and(|m| !m.is_string()) {
            let id = match object.get("id") {
                Some(serde_json::Value::Number(n)) => n
                    .as_i64()
                    .and_then(|i| i32::try_from(i).ok())
                    .map(RequestId::from),
                Some(serde_json::Value::String(s)) => Some(RequestId::from(s.clone())),
                _ => None,
            };
            if let Some(id) = id {
                return Ok(Incoming::Invalid(
                    id,
                    format!(
                        "invalid request: `method` must be a string, not {}",
                        method.unwrap()
                    ),
                ));
            }
        }
    }
    serde_json::from_value(value)
        .map(Incoming::Message)
        .map_err(|e| invalid(format!("malformed LSP payload: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_whose_method_is_not_a_string_is_refused_with_its_id() {
        let Incoming::Invalid(id, why) =
            classify(r#"{"jsonrpc":"2.0","id":5,"method":5}"#).unwrap()
        else {
            panic!("refused")
        };
        assert_eq!(id, RequestId::from(5));
        assert!(why.contains("must be a string"), "{why}");
        let Incoming::Invalid(id, _) =
            classify(r#"{"jsonrpc":"2.0","id":"a","method":null}"#).unwrap()
        else {
            panic!("refused")
        };
        assert_eq!(id, RequestId::from("a".to_string()));
        // Without an id there is no one to answer: still not a message.
        assert!(classify(r#"{"jsonrpc":"2.0","method":5}"#).is_err());
        // Real messages pass through, responses included.
        assert!(matches!(
            classify(r#"{"jsonrpc":"2.0","id":1,"method":"shutdown"}"#).unwrap(),
            Incoming::Message(Message::Request(_))
        ));
        assert!(matches!(
            classify(r#"{"jsonrpc":"2.0","id":1,"result":null}"#).unwrap(),
            Incoming::Message(Message::Response(_))
        ));
        assert!(classify("[]").is_err() && classify("{not json}").is_err());
    }

    #[test]
    fn frames_are_read_by_their_length() {
        let mut input: &[u8] =
            b"Content-Length: 2\r\nContent-Type: x\r\n\r\n{}Content-Length: 1\r\n\r\n1";
        assert_eq!(read_frame(&mut input).unwrap().as_deref(), Some("{}"));
        assert_eq!(read_frame(&mut input).unwrap().as_deref(), Some("1"));
        assert_eq!(read_frame(&mut input).unwrap(), None);
        let mut bad: &[u8] = b"Content-Type: x\r\n\r\n{}";
        assert!(read_frame(&mut bad).is_err());
    }
}
