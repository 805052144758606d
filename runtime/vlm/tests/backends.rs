//! The HTTP backends against a local server speaking chat completions and SGLang `/generate`:
//! request contents, hidden-state extraction, and faults (timeout, HTTP 500, truncated JSON,
//! answers without decision tokens).

use base64::Engine as _;
use drkl_test_support::{chat_response, generate_response, row, Action, Server};
use drkl_vlm::backend::openai::OpenAiChat;
use drkl_vlm::backend::sglang::{ChatTemplate, SglangGenerate};
use drkl_vlm::backend::HttpConfig;
use drkl_vlm::bev::{self, AgentKind, BevAgent, BevScene, BevStyle, Footprint};
use drkl_vlm::request::FRAME_OFFSETS;
use drkl_vlm::{
    instructions, DecideError, Decider, Frame, HiddenOutcome, ReprSource, TokenEmbedding, Vlm,
    VlmError, VlmRequest,
};
use serde_json::Value;
use std::time::Duration;

const BODY: &str = "SCENE:
Two-lane urban road in daylight; the ego drives in the right lane at 12 m/s.
EVENTS:
- vehicle 3 brakes hard 20 m ahead of the ego
RISKS:
- pedestrian 7 -> ego: hidden behind the braking vehicle 3
DECISION:
Slow down and keep the lane until the area in front of vehicle 3 is visible.
";
const TOKENS: &str = "<lon:decelerate_gently> <lat:keep_lane> <plan>";

fn good() -> String {
    format!("{BODY}{TOKENS}")
}

/// Five frames at 2 Hz, each a small rendered PNG of a different ego position.
fn frames() -> Vec<Frame> {
    FRAME_OFFSETS
        .iter()
        .map(|&t| {
            let scene = BevScene {
                ego: Footprint {
                    position: [12.0 * t, 0.0],
                    heading: 0.0,
                    length: 4.5,
                    width: 1.8,
                },
                agents: vec![BevAgent {
                    kind: AgentKind::Static,
                    footprint: Footprint {
                        position: [0.0, 3.0],
                        heading: 0.0,
                        length: 2.0,
                        width: 2.0,
                    },
                }],
                ..BevScene::default()
            };
            let style = BevStyle {
                size_px: 32,
                half_extent_m: 20.0,
            };
            Frame {
                offset_s: t,
                view: "front camera".to_string(),
                image: bev::render(&scene, style).unwrap(),
            }
        })
        .collect()
}

fn request() -> VlmRequest {
    VlmRequest {
        id: "scene-1".to_string(),
        frames: frames(),
        prompt: format!(
            "Ego: 12.0 m/s, lane 2, command follow_lane.\n\n{}",
            instructions()
        ),
        prompt_version: None,
    }
}

fn config(server: &Server) -> HttpConfig {
    HttpConfig {
        timeout: Duration::from_millis(400),
        connect_timeout: Duration::from_millis(400),
        retries: 1,
        backoff: Duration::from_millis(10),
        model: "qwen3-vl-8b".to_string(),
        ..HttpConfig::new(server.url.clone())
    }
}

fn openai(server: &Server) -> OpenAiChat {
    OpenAiChat::new(config(server)).unwrap()
}

fn sglang(server: &Server) -> SglangGenerate {
    SglangGenerate::new(config(server), ChatTemplate::qwen_vl()).unwrap()
}

/// An error message with the server's random port replaced.
fn message(server: &Server, e: &dyn std::fmt::Display) -> String {
    e.to_string().replace(&server.url, "http://SERVER")
}

/// Check that `url` is a base64 PNG data URL equal to `expected`, then redact it.
fn check_and_redact_image(url: &mut Value, expected: &[u8]) {
    let s = url.as_str().expect("data URL is a string");
    let b64 = s
        .strip_prefix("data:image/png;base64,")
        .expect("data:image/png;base64, prefix");
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(b64)
        .expect("valid base64");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "decodes to a PNG");
    assert_eq!(bytes, expected, "the image sent is the frame's image");
    *url = Value::String("data:image/png;base64,<checked PNG>".to_string());
}

#[test]
fn chat_request_has_captioned_frames_then_prompt() {
    let server = Server::start(vec![Action::Json(200, chat_response(&good()))]);
    let req = request();
    let reply = openai(&server).generate(&req).unwrap();
    assert_eq!(reply.text, good());
    assert_eq!(reply.hidden, HiddenOutcome::NotProvided);

    let received = server.received();
    assert_eq!(received.len(), 1);
    assert_eq!(received[0].method, "POST");
    assert_eq!(received[0].path, "/v1/chat/completions");
    assert_eq!(received[0].header("content-type"), Some("application/json"));
    assert_eq!(received[0].header("authorization"), None);

    let mut body = received[0].json();
    let content = body["messages"][0]["content"].as_array_mut().unwrap();
    assert_eq!(content.len(), 11, "5 × (caption, image) + prompt");
    let captions: Vec<&str> = content
        .iter()
        .step_by(2)
        .take(5)
        .map(|c| c["text"].as_str().unwrap())
        .collect();
    assert_eq!(
        captions,
        [
            "t=-2.0 s, front camera",
            "t=-1.5 s, front camera",
            "t=-1.0 s, front camera",
            "t=-0.5 s, front camera",
            "t=0.0 s, front camera"
        ]
    );
    assert_eq!(content[10]["text"].as_str().unwrap(), req.prompt);
    for (i, frame) in req.frames.iter().enumerate() {
        let part = &mut content[2 * i + 1];
        assert_eq!(part["type"], "image_url");
        check_and_redact_image(&mut part["image_url"]["url"], &frame.image.bytes);
    }
    insta::assert_json_snapshot!("chat_request_body", body);
}

#[test]
fn chat_sends_the_api_key_from_the_named_variable() {
    let server = Server::start(vec![Action::Json(200, chat_response(&good()))]);
    std::env::set_var("DRKL_VLM_TEST_KEY_SET", "sk-test-123");
    let backend = OpenAiChat::new(HttpConfig {
        api_key_env: Some("DRKL_VLM_TEST_KEY_SET".to_string()),
        ..config(&server)
    })
    .unwrap();
    backend.generate(&request()).unwrap();
    assert_eq!(
        server.received()[0].header("authorization"),
        Some("Bearer sk-test-123")
    );
}

#[test]
fn a_missing_api_key_variable_is_a_configuration_error() {
    let err = OpenAiChat::new(HttpConfig {
        api_key_env: Some("DRKL_VLM_TEST_KEY_NEVER_SET".to_string()),
        ..HttpConfig::new("http://127.0.0.1:1")
    })
    .err()
    .unwrap();
    insta::assert_snapshot!(err.to_string(), @"VLM configuration: environment variable `DRKL_VLM_TEST_KEY_NEVER_SET` (named as the API-key variable) is not set");
}

#[test]
fn chat_answers_get_the_fallback_embedding() {
    let server = Server::start(vec![Action::Json(200, chat_response(&good()))]);
    let backend = openai(&server);
    let table = TokenEmbedding::seeded(7, 64).unwrap();
    let decided = Decider::new(&backend, &table, 2)
        .decide(&request())
        .unwrap();
    assert_eq!(decided.attempts, 1);
    assert_eq!(decided.repr.width(), 64);
    assert_eq!(decided.repr, table.embed(&decided.answer.decision));
    assert!(matches!(
        decided.repr.source,
        ReprSource::TokenEmbedding { ref table, .. } if table == "seed:7"
    ));
}

#[test]
fn a_timeout_is_retried_then_reported() {
    let slow = || {
        Action::Delay(
            Duration::from_millis(1500),
            Box::new(Action::Json(200, chat_response(&good()))),
        )
    };
    let server = Server::start(vec![slow(), slow()]);
    let err = openai(&server).generate(&request()).unwrap_err();
    assert!(
        matches!(err, VlmError::Timeout { attempts: 2, .. }),
        "{err:?}"
    );
    insta::assert_snapshot!(message(&server, &err), @"http://SERVER/v1/chat/completions: no response within 400ms (tried 2 times); raise --timeout-s or check that the server is up and not overloaded");
}

#[test]
fn a_timeout_followed_by_an_answer_succeeds() {
    let server = Server::start(vec![
        Action::Delay(
            Duration::from_millis(1500),
            Box::new(Action::Json(200, chat_response("late"))),
        ),
        Action::Json(200, chat_response(&good())),
    ]);
    let reply = openai(&server).generate(&request()).unwrap();
    assert_eq!(reply.text, good());
}

#[test]
fn http_500_is_retried() {
    let server = Server::start(vec![
        Action::Json(500, r#"{"error":"CUDA out of memory"}"#.to_string()),
        Action::Json(200, chat_response(&good())),
    ]);
    let reply = openai(&server).generate(&request()).unwrap();
    assert_eq!(reply.text, good());
    assert_eq!(server.received().len(), 2);
}

#[test]
fn http_500_on_every_attempt_names_status_and_body() {
    let server = Server::start(vec![
        Action::Json(500, r#"{"error":"CUDA out of memory"}"#.to_string()),
        Action::Json(500, r#"{"error":"CUDA out of memory"}"#.to_string()),
    ]);
    let err = openai(&server).generate(&request()).unwrap_err();
    insta::assert_snapshot!(message(&server, &err), @r#"http://SERVER/v1/chat/completions: HTTP 500 (tried 2 times): {"error":"CUDA out of memory"}"#);
}

#[test]
fn http_404_is_not_retried_and_hints_at_the_endpoint() {
    let server = Server::start(vec![Action::Json(
        404,
        r#"{"detail":"Not Found"}"#.to_string(),
    )]);
    let err = openai(&server).generate(&request()).unwrap_err();
    assert_eq!(server.received().len(), 1);
    insta::assert_snapshot!(message(&server, &err), @r#"http://SERVER/v1/chat/completions: HTTP 404 (tried 1 times): {"detail":"Not Found"}; check the endpoint (it should serve /v1/chat/completions) and the model name"#);
}

#[test]
fn truncated_json_is_retried() {
    let full = chat_response(&good());
    let server = Server::start(vec![
        Action::Json(200, full[..full.len() / 2].to_string()),
        Action::Json(200, full),
    ]);
    let reply = openai(&server).generate(&request()).unwrap();
    assert_eq!(reply.text, good());
}

#[test]
fn truncated_json_on_every_attempt_is_reported() {
    let full = chat_response(&good());
    let half = full[..60].to_string();
    let server = Server::start(vec![
        Action::Json(200, half.clone()),
        Action::Json(200, half),
    ]);
    let err = openai(&server).generate(&request()).unwrap_err();
    insta::assert_snapshot!(message(&server, &err), @"http://SERVER/v1/chat/completions: response body is not complete JSON: EOF while parsing a string at line 1 column 60 (tried 2 times)");
}

#[test]
fn a_body_cut_off_mid_transfer_is_reported() {
    let full = chat_response(&good());
    let cut = || Action::CutOff {
        body: full[..80].to_string(),
        declared: full.len(),
    };
    let server = Server::start(vec![cut(), cut()]);
    let err = openai(&server).generate(&request()).unwrap_err();
    assert!(
        matches!(err, VlmError::MalformedBody { attempts: 2, .. }),
        "{err:?}"
    );
}

#[test]
fn a_refused_connection_is_reported() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let backend = OpenAiChat::new(HttpConfig {
        retries: 0,
        ..HttpConfig::new(format!("http://127.0.0.1:{port}"))
    })
    .unwrap();
    let err = backend.generate(&request()).unwrap_err();
    assert!(
        matches!(err, VlmError::Connect { attempts: 1, .. }),
        "{err:?}"
    );
}

#[test]
fn an_answer_without_decision_tokens_is_asked_again_with_a_correction() {
    let server = Server::start(vec![
        Action::Json(200, chat_response(BODY)),
        Action::Json(200, chat_response(&good())),
    ]);
    let backend = openai(&server);
    let table = TokenEmbedding::seeded(1, 16).unwrap();
    let decided = Decider::new(&backend, &table, 3)
        .decide(&request())
        .unwrap();
    assert_eq!(decided.attempts, 2);
    let received = server.received();
    assert_eq!(received.len(), 2);
    let prompt = |i: usize| {
        received[i].json()["messages"][0]["content"][10]["text"]
            .as_str()
            .unwrap()
            .to_string()
    };
    let original = request().prompt;
    assert_eq!(prompt(0), original);
    let correction = prompt(1);
    let added = correction
        .strip_prefix(&original)
        .expect("retry keeps the prompt");
    insta::assert_snapshot!(added.trim(), @r"
    Your previous answer did not follow the required format (line 8, decision.tokens: expected a final line `<lon:ACTION> <lat:ACTION> <plan>`, found `Slow down and keep the lane until the area in front of vehicle 3 is visible.`). Answer again from the start, following the format exactly.
    ");
}

#[test]
fn an_answer_that_never_has_decision_tokens_fails_after_the_bound() {
    let server = Server::start(vec![
        Action::Json(200, chat_response(BODY)),
        Action::Json(200, chat_response(BODY)),
    ]);
    let backend = openai(&server);
    let table = TokenEmbedding::seeded(1, 16).unwrap();
    let err = Decider::new(&backend, &table, 2)
        .decide(&request())
        .unwrap_err();
    assert!(matches!(err, DecideError::Malformed { attempts: 2, .. }));
    assert_eq!(server.received().len(), 2);
    insta::assert_snapshot!(message(&server, &err), @"openai http://SERVER/v1/chat/completions (model qwen3-vl-8b): the answer did not follow the four-level format after 2 attempts; last error: line 8, decision.tokens: expected a final line `<lon:ACTION> <lat:ACTION> <plan>`, found `Slow down and keep the lane until the area in front of vehicle 3 is visible.`");
}

/// The answer as SGLang would tokenise it, the decision tokens split into sub-words, followed by
/// the end-of-sequence token.
fn pieces() -> Vec<&'static str> {
    let mut p: Vec<&str> = BODY.split_inclusive('\n').collect();
    p.extend([
        "<lon:",
        "decel",
        "erate_gently",
        ">",
        " <lat:",
        "keep_lane>",
        " <plan>",
        "<|im_end|>",
    ]);
    p
}

fn index_of(pieces: &[&str], piece: &str) -> usize {
    pieces.iter().position(|p| *p == piece).unwrap()
}

#[test]
fn sglang_request_has_template_images_and_hidden_state_flags() {
    let server = Server::start(vec![Action::Json(200, generate_response(&pieces(), 40))]);
    let req = request();
    sglang(&server).generate(&req).unwrap();
    let received = server.received();
    assert_eq!(received[0].path, "/generate");
    let mut body = received[0].json();
    assert_eq!(body["return_hidden_states"], true);
    assert_eq!(body["return_logprob"], true);
    assert_eq!(body["return_text_in_logprobs"], true);
    let images = body["image_data"].as_array_mut().unwrap();
    assert_eq!(images.len(), 5);
    for (url, frame) in images.iter_mut().zip(&req.frames) {
        check_and_redact_image(url, &frame.image.bytes);
    }
    let text = body["text"].as_str().unwrap().to_string();
    assert_eq!(text.matches("<|image_pad|>").count(), 5);
    let caption_at = |c: &str| text.find(c).unwrap();
    assert!(caption_at("t=-2.0 s") < caption_at("t=-0.5 s"));
    assert!(caption_at("t=-0.5 s") < caption_at("t=0.0 s"));
    assert!(text.contains(&req.prompt));
    assert!(text.ends_with("<|im_start|>assistant\n"));
    body["text"] = Value::String(text.replace(&req.prompt, "<prompt>"));
    insta::assert_json_snapshot!("sglang_request_body", body);
}

#[test]
fn sglang_hidden_states_are_taken_at_the_decision_tokens() {
    let pieces = pieces();
    let prompt_rows = 40;
    let server = Server::start(vec![Action::Json(
        200,
        generate_response(&pieces, prompt_rows),
    )]);
    let backend = sglang(&server);
    let table = TokenEmbedding::seeded(1, 64).unwrap();
    let decided = Decider::new(&backend, &table, 1)
        .decide(&request())
        .unwrap();
    // Output token j's own state is row prompt_rows + j; each decision token's state is that of
    // its last sub-word.
    let expect = |piece: &str| row(prompt_rows + index_of(&pieces, piece));
    assert_eq!(decided.repr.lon, expect(">"));
    assert_eq!(decided.repr.lat, expect("keep_lane>"));
    assert_eq!(decided.repr.plan, expect(" <plan>"));
    assert_eq!(decided.repr.width(), drkl_test_support::WIDTH);
    assert_eq!(
        decided.repr.source,
        ReprSource::HiddenStates {
            backend: backend.describe(),
            tokens: [
                "<lon:decelerate_gently>".to_string(),
                "<lat:keep_lane>".to_string(),
                "<plan>".to_string()
            ],
        }
    );
}

#[test]
fn sglang_without_a_state_for_the_plan_token_is_unaligned() {
    let mut pieces = pieces();
    pieces.pop(); // generation stopped at <plan>: no end-of-sequence token after it
    let server = Server::start(vec![Action::Json(200, generate_response(&pieces, 12))]);
    let reply = sglang(&server).generate(&request()).unwrap();
    let HiddenOutcome::Unaligned(why) = reply.hidden else {
        panic!("expected Unaligned, got {:?}", reply.hidden)
    };
    insta::assert_snapshot!(why, @"`<plan>` is the last generated token, and SGLang returns no state for the last token; let generation end with the end-of-sequence token after `<plan>` (no stop string there, max_new_tokens large enough)");
}

#[test]
fn sglang_without_hidden_states_names_the_server_flag() {
    let mut response: Value = serde_json::from_str(&generate_response(&pieces(), 5)).unwrap();
    response["meta_info"]
        .as_object_mut()
        .unwrap()
        .remove("hidden_states");
    let server = Server::start(vec![Action::Json(200, response.to_string())]);
    let err = sglang(&server).generate(&request()).unwrap_err();
    insta::assert_snapshot!(message(&server, &err), @"http://SERVER/generate: unexpected response: no `meta_info.hidden_states`: start the server with --enable-return-hidden-states");
}

#[test]
fn sglang_answer_missing_its_decision_tokens_is_retried() {
    let short: Vec<&str> = BODY.split_inclusive('\n').chain(["<|im_end|>"]).collect();
    let server = Server::start(vec![
        Action::Json(200, generate_response(&short, 30)),
        Action::Json(200, generate_response(&pieces(), 30)),
    ]);
    let backend = sglang(&server);
    let table = TokenEmbedding::seeded(1, 64).unwrap();
    let decided = Decider::new(&backend, &table, 2)
        .decide(&request())
        .unwrap();
    assert_eq!(decided.attempts, 2);
    assert!(matches!(
        decided.repr.source,
        ReprSource::HiddenStates { .. }
    ));

    let server = Server::start(vec![Action::Json(200, generate_response(&short, 30))]);
    let first = sglang(&server).generate(&request()).unwrap();
    insta::assert_snapshot!(format!("{:?}", first.hidden), @r#"Unaligned("no `<plan>` among the generated tokens")"#);
}

#[test]
fn sglang_truncated_json_is_reported() {
    let full = generate_response(&pieces(), 10);
    let cut = full[..full.len() - 40].to_string();
    let server = Server::start(vec![Action::Json(200, cut.clone()), Action::Json(200, cut)]);
    let err = sglang(&server).generate(&request()).unwrap_err();
    assert!(
        matches!(err, VlmError::MalformedBody { attempts: 2, .. }),
        "{err:?}"
    );
}
