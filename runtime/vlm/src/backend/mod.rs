//! The `Vlm` interface and its backends: OpenAI-compatible chat completions, SGLang's native
//! `/generate` with hidden states, and replay of recorded responses.

mod http;
pub mod openai;
pub mod replay;
pub mod sglang;

pub use http::HttpConfig;

use crate::request::VlmRequest;
use serde::{Deserialize, Serialize};
use std::time::Duration;

/// A vision-language model: frames and prompt in, answer text (and maybe hidden states) out.
pub trait Vlm {
    /// A short description for messages, e.g. `openai http://127.0.0.1:8000 (model qwen3-vl)`.
    fn describe(&self) -> String;

    fn generate(&self, request: &VlmRequest) -> Result<VlmReply, VlmError>;
}

/// What a backend returns for one request.
#[derive(Debug, Clone, PartialEq)]
pub struct VlmReply {
    /// The generated answer text.
    pub text: String,
    pub hidden: HiddenOutcome,
}

/// The final-layer hidden states at the three decision tokens, as far as the backend knows them.
#[derive(Debug, Clone, PartialEq)]
pub enum HiddenOutcome {
    /// The backend does not return hidden states (chat completions): d_s uses the fallback.
    NotProvided,
    /// The states at `<lon:…>`, `<lat:…>` and `<plan>`, with the tokens they were taken at.
    Found(DecisionStates),
    /// The backend returned hidden states, but the decision tokens could not be located in the
    /// generated tokens (why, in words). Usually the answer also fails to parse.
    Unaligned(String),
}

/// Final-layer hidden states at the three decision tokens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecisionStates {
    /// The decision tokens the states were taken at, e.g. `["<lon:keep>", "<lat:keep_lane>",
    /// "<plan>"]`; checked against the parsed answer.
    pub tokens: [String; 3],
    pub lon: Vec<f32>,
    pub lat: Vec<f32>,
    pub plan: Vec<f32>,
}

/// Why a backend produced no reply. Each message names the endpoint (or file) and the fix.
#[derive(Debug, thiserror::Error)]
pub enum VlmError {
    #[error("{endpoint}: no response within {timeout:?} (tried {attempts} times); raise --timeout-s or check that the server is up and not overloaded")]
    Timeout {
        endpoint: String,
        timeout: Duration,
        attempts: u32,
    },
    #[error("{endpoint}: connection failed: {detail} (tried {attempts} times); check the URL and that the server is running")]
    Connect {
        endpoint: String,
        detail: String,
        attempts: u32,
    },
    #[error("{endpoint}: HTTP {status} (tried {attempts} times): {body}{hint}")]
    Status {
        endpoint: String,
        status: u16,
        /// The start of the response body, which usually says what the server disliked.
        body: String,
        hint: String,
        attempts: u32,
    },
    #[error("{endpoint}: response body is not complete JSON: {detail} (tried {attempts} times)")]
    MalformedBody {
        endpoint: String,
        detail: String,
        attempts: u32,
    },
    #[error("{endpoint}: unexpected response: {detail}")]
    Protocol { endpoint: String, detail: String },
    #[error("VLM configuration: {0}")]
    Config(String),
    #[error("{path}: {detail}")]
    Replay { path: String, detail: String },
}
