//! drkl-test-support: the stand-in VLM server of the runtime's tests.
//!
//! [`Server`] is a scripted HTTP/1.1 server on 127.0.0.1 that speaks what the VLM backends
//! speak (OpenAI-compatible chat completions, SGLang `/generate`): each accepted connection
//! takes the next scripted [`Action`], and every request is recorded ([`Server::received`]).
//! `drkl-vlm`'s tests drive the backends against it in process; `drkl`'s tests point the
//! binary's `--vlm` at it.
//!
//! Why a crate of its own, `publish = false` and only ever a dev-dependency: both `drkl-vlm`
//! and `drkl` need it, and a feature-gated module of `drkl-vlm` would put test code into the
//! library's public API and its feature set (a feature switched on by one crate's tests is on
//! for every crate built with them). This crate depends on nothing of DRKL, so it adds no
//! dependency cycle, and it never reaches a non-test build.
//!
//! It also holds what several test files make alike: the tests' one image, [`tiny_png`] (a
//! checked-in PNG, since drawing one would take `drkl-vlm`'s renderer, a dependency cycle), and
//! the text of a small scene file, [`scene_text`].
//!
//! And the rule-level edits of the property tests over the rule base ([`rule_edits`]), which
//! `drkl` and `drkl-tests` both run.

pub mod rule_edits;

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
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

/// One request as the server read it.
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

    /// The body as JSON; panics (failing the test) when it is not.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).expect("request body is JSON")
    }
}

/// Which action answers the next connection.
enum Script {
    /// These, in order; HTTP 500 once they run out.
    Queue(VecDeque<Action>),
    /// This one, for every connection.
    Always(Action),
}

impl Script {
    fn next(&mut self) -> Action {
        match self {
            Script::Queue(q) => q.pop_front().unwrap_or(Action::Json(
                500,
                r#"{"error":"no scripted reply left"}"#.to_string(),
            )),
            Script::Always(a) => a.clone(),
        }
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
        let max = actions.len() + 4;
        Server::spawn(Script::Queue(VecDeque::from(actions)), Some(max))
    }

    /// Start a server that answers every connection with `action`, for commands that send one
    /// request per scene.
    pub fn always(action: Action) -> Server {
        Server::spawn(Script::Always(action), None)
    }

    /// Start a server that answers every chat-completions request with `text`.
    pub fn chat(text: &str) -> Server {
        Server::always(Action::Json(200, chat_response(text)))
    }

    fn spawn(script: Script, max_connections: Option<usize>) -> Server {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind 127.0.0.1");
        let url = format!("http://{}", listener.local_addr().expect("a bound address"));
        let received = Arc::new(Mutex::new(Vec::new()));
        let rec = Arc::clone(&received);
        thread::spawn(move || {
            let mut script = script;
            let connections = listener.incoming();
            let connections: Box<dyn Iterator<Item = _>> = match max_connections {
                Some(max) => Box::new(connections.take(max)),
                None => Box::new(connections),
            };
            for stream in connections {
                let Ok(stream) = stream else { continue };
                let action = script.next();
                let rec = Arc::clone(&rec);
                thread::spawn(move || serve(stream, action, rec));
            }
        });
        Server { url, received }
    }

    /// Every request read so far, in the order they were read. A request is recorded before
    /// it is answered, so once a client has its answer, its request is here.
    pub fn received(&self) -> Vec<Received> {
        lock(&self.received).clone()
    }

    /// The bodies of [`Server::received`].
    pub fn bodies(&self) -> Vec<String> {
        self.received().into_iter().map(|r| r.body).collect()
    }
}

/// The lock, also after a serving thread panicked (each holds it for one push).
fn lock(received: &Mutex<Vec<Received>>) -> std::sync::MutexGuard<'_, Vec<Received>> {
    received.lock().unwrap_or_else(|p| p.into_inner())
}

fn serve(stream: TcpStream, action: Action, rec: Arc<Mutex<Vec<Received>>>) {
    stream.set_read_timeout(Some(Duration::from_secs(5))).ok();
    let Ok(reading) = stream.try_clone() else {
        return;
    };
    let Some(request) = read_request(&mut BufReader::new(reading)) else {
        return;
    };
    lock(&rec).push(request);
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

/// A 16 × 16 px PNG, `fixtures/tiny.png`: `drkl_vlm::bev::render` of an empty
/// `BevScene` at `BevStyle { size_px: 16, half_extent_m: 5.0 }`, rendered once and checked in.
/// The stand-in for a camera image wherever any PNG will do (`drkl-vlm`'s `visual_input` tests
/// check that it decodes).
pub fn tiny_png() -> &'static [u8] {
    include_bytes!("../fixtures/tiny.png")
}

/// Writes [`tiny_png`] to `dir/cam-0.png` … `dir/cam-{n-1}.png`, oldest first, as the images a
/// `--camera` option takes; their paths.
pub fn camera_images(dir: &Path, n: usize) -> Vec<PathBuf> {
    (0..n)
        .map(|i| {
            let path = dir.join(format!("cam-{i}.png"));
            std::fs::write(&path, tiny_png())
                .unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
            path
        })
        .collect()
}

/// A scene file's text: scene `id` with a frame at each of `times` (s), the last the current
/// frame; the ego (4.5 × 1.8 m) drives along x at 10 m/s, from x = 0 at t = 0, on one straight
/// lane `l1`; `agents` is the scene's `agents` array, as JSON.
pub fn scene_text(id: &str, times: &[f64], agents: &str) -> String {
    let frames: Vec<String> = times
        .iter()
        .enumerate()
        .map(|(i, t)| format!(r#"{{"id": {i}, "t": {t}}}"#))
        .collect();
    let states: Vec<String> = times
        .iter()
        .enumerate()
        .map(|(i, t)| format!(r#"{{"frame": {i}, "position": [{}, 0.0], "heading": 0.0, "velocity": [10.0, 0.0]}}"#, 10.0 * t))
        .collect();
    format!(
        r#"{{"version": 1, "id": "{id}", "frames": [{}], "current_frame": {},
            "ego": {{"size": {{"length": 4.5, "width": 1.8}}, "states": [{}]}},
            "agents": {agents},
            "map": {{"lanes": [{{"id": "l1", "centerline": [[-50.0, 0.0], [150.0, 0.0]], "width": 3.5}}]}}}}"#,
        frames.join(","),
        times.len() - 1,
        states.join(","),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sends one POST with `body` and returns the whole response.
    fn post(url: &str, body: &str) -> String {
        let mut stream = TcpStream::connect(url.trim_start_matches("http://")).unwrap();
        write!(
            stream,
            "POST /v1/chat/completions HTTP/1.1\r\nHost: x\r\nContent-Length: {}\r\n\r\n{body}",
            body.len()
        )
        .unwrap();
        let mut reply = String::new();
        stream.read_to_string(&mut reply).unwrap();
        reply
    }

    #[test]
    fn a_queue_answers_in_order_then_fails_and_records_every_request() {
        let server = Server::start(vec![Action::Json(200, "{\"a\":1}".into())]);
        let first = post(&server.url, "{\"n\":1}");
        assert!(first.starts_with("HTTP/1.1 200 OK") && first.ends_with("{\"a\":1}"));
        let second = post(&server.url, "{\"n\":2}");
        assert!(second.starts_with("HTTP/1.1 500"), "{second}");
        assert_eq!(server.bodies(), ["{\"n\":1}", "{\"n\":2}"]);
        assert_eq!(server.received()[0].path, "/v1/chat/completions");
        assert_eq!(server.received()[1].json()["n"], 2);
    }

    #[test]
    fn the_camera_images_are_the_tiny_png() {
        assert!(tiny_png().starts_with(b"\x89PNG\r\n\x1a\n"));
        let dir = std::env::temp_dir().join(format!("drkl-test-support-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let images = camera_images(&dir, 2);
        assert_eq!(images, [dir.join("cam-0.png"), dir.join("cam-1.png")]);
        for p in &images {
            assert_eq!(std::fs::read(p).unwrap(), tiny_png());
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn always_answers_every_request_alike() {
        let server = Server::chat("hello");
        for _ in 0..3 {
            let reply = post(&server.url, "{}");
            let json = reply.split("\r\n\r\n").nth(1).unwrap();
            let json: serde_json::Value = serde_json::from_str(json).unwrap();
            assert_eq!(json["choices"][0]["message"]["content"], "hello");
        }
        assert_eq!(server.received().len(), 3);
    }
}
