//! A scripted HTTP/1.1 server on 127.0.0.1 that stands in for vLLM/SGLang in the tests: each
//! accepted connection takes the next scripted action, and every request is recorded.
#![allow(dead_code)]

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::thread;
use std::time::Duration;

/// What the server does with one request.
#[derive(Debug, Clone)]
pub enum Action {
    /// Answer with this status and JSON body.
    Json(u16, String),
    /// Wait, then answer.
    Delay(Duration, Box<Action>),
    /// Send headers claiming `declared` bytes, send `body` (shorter), then close.
    CutOff { body: String, declared: usize },
}

#[derive(Debug, Clone)]
pub struct Received {
    pub method: String,
    pub path: String,
    pub headers: Vec<(String, String)>,
    pub body: String,
}

impl Received {
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(k, _)| k.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).expect("request body is JSON")
    }
}

pub struct Server {
    pub url: String,
    received: Arc<Mutex<Vec<Received>>>,
}

impl Server {
    /// Start a server that answers connections with `actions` in order (HTTP 500 when they run
    /// out). The accept thread ends after `actions.len() + 4` connections or when the test ends.
    pub fn start(actions: Vec<Action>) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1");
        let url = format!("http://{}", listener.local_addr().unwrap());
        let received = Arc::new(Mutex::new(Vec::new()));
        let max = actions.len() + 4;
        let queue = Arc::new(Mutex::new(VecDeque::from(actions)));
        let rec = Arc::clone(&received);
        thread::spawn(move || {
            for stream in listener.incoming().take(max) {
                let Ok(stream) = stream else { continue };
                let action = queue.lock().unwrap().pop_front().unwrap_or(Action::Json(
                    500,
                    r#"{"error":"no scripted reply left"}"#.to_string(),
                ));
                let rec = Arc::clone(&rec);
                thread::spawn(move || serve(stream, action, rec));
            }
        });
        Server { url, received }
    }

    pub fn received(&self) -> Vec<Received> {
        self.received.lock().unwrap().clone()
    }
}

fn serve(stream: TcpStream, action: Action, rec: Arc<Mutex<Vec<Received>>>) {
    stream.set_read_timeout(Some(Duration::from_secs(5))).ok();
    let mut reader = BufReader::new(stream.try_clone().unwrap());
    let Some(request) = read_request(&mut reader) else {
        return;
    };
    rec.lock().unwrap().push(request);
    let mut stream = stream;
    respond(&mut stream, action);
}

fn read_request(reader: &mut BufReader<TcpStream>) -> Option<Received> {
    let mut line = String::new();
    reader.read_line(&mut line).ok()?;
    let mut parts = line.split_whitespace();
    let method = parts.next()?.to_string();
    let path = parts.next()?.to_string();
    let mut headers = Vec::new();
    let mut length = 0usize;
    loop {
        let mut h = String::new();
        reader.read_line(&mut h).ok()?;
        let h = h.trim_end();
        if h.is_empty() {
            break;
        }
        let (k, v) = h.split_once(':')?;
        let (k, v) = (k.trim().to_string(), v.trim().to_string());
        if k.eq_ignore_ascii_case("content-length") {
            length = v.parse().ok()?;
        }
        headers.push((k, v));
    }
    let mut body = vec![0; length];
    reader.read_exact(&mut body).ok()?;
    Some(Received {
        method,
        path,
        headers,
        body: String::from_utf8(body).ok()?,
    })
}

fn respond(stream: &mut TcpStream, action: Action) {
    match action {
        Action::Json(status, body) => {
            let head = format!(
                "HTTP/1.1 {status} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                reason(status),
                body.len()
            );
            let _ = stream.write_all(head.as_bytes());
            let _ = stream.write_all(body.as_bytes());
        }
        Action::Delay(d, then) => {
            thread::sleep(d);
            return respond(stream, *then);
        }
        Action::CutOff { body, declared } => {
            let head = format!(
                "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: {declared}\r\nConnection: close\r\n\r\n"
            );
            let _ = stream.write_all(head.as_bytes());
            let _ = stream.write_all(body.as_bytes());
        }
    }
    let _ = stream.flush();
    let _ = stream.shutdown(std::net::Shutdown::Both);
}

fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        404 => "Not Found",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        _ => "Status",
    }
}

/// A chat-completions response carrying `text`.
pub fn chat_response(text: &str) -> String {
    serde_json::json!({
        "id": "chatcmpl-test",
        "object": "chat.completion",
        "model": "test-model",
        "choices": [{"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 10, "completion_tokens": 5, "total_tokens": 15},
    })
    .to_string()
}

/// Width of the fake hidden states.
pub const WIDTH: usize = 8;

/// A hidden-state row that encodes its position `r`: `[10r, 10r + 1, …]`.
pub fn row(r: usize) -> Vec<f32> {
    (0..WIDTH).map(|k| (10 * r + k) as f32).collect()
}

/// An SGLang `/generate` response for the generated `pieces` after a prompt of `prompt_rows`
/// tokens: a 2-D prefill block, then one 1-D row per decode step (n - 1 of them), as SGLang
/// lays them out. Row r is [`row`]`(r)`.
pub fn generate_response(pieces: &[&str], prompt_rows: usize) -> String {
    let n = pieces.len();
    let prefill: Vec<Vec<f32>> = (0..prompt_rows).map(row).collect();
    let mut hidden = vec![serde_json::json!(prefill)];
    for j in 0..n.saturating_sub(1) {
        hidden.push(serde_json::json!(row(prompt_rows + j)));
    }
    let logprobs: Vec<serde_json::Value> = pieces
        .iter()
        .enumerate()
        .map(|(j, p)| serde_json::json!([-0.1, 1000 + j, p]))
        .collect();
    let text: String = pieces
        .iter()
        .filter(|p| **p != "<|im_end|>")
        .copied()
        .collect();
    serde_json::json!({
        "text": text,
        "output_ids": (0..n).map(|j| 1000 + j).collect::<Vec<_>>(),
        "meta_info": {
            "id": "req-1",
            "finish_reason": {"type": "stop", "matched": 151645},
            "prompt_tokens": prompt_rows,
            "completion_tokens": n,
            "cached_tokens": 0,
            "output_token_logprobs": logprobs,
            "hidden_states": hidden,
        }
    })
    .to_string()
}
