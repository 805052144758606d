//! OpenAI-compatible chat completions (vLLM, SGLang, llama.cpp server): one user message whose
//! content is, for each frame, its caption then the image as a base64 `data:` URL, and finally
//! the prompt text. Chat completions return no hidden states, so d_s uses the fallback.

use super::http::{HttpClient, HttpConfig};
use super::{HiddenOutcome, Vlm, VlmError, VlmReply};
use crate::request::VlmRequest;
use serde::Deserialize;
use serde_json::{json, Value};

pub struct OpenAiChat {
    client: HttpClient,
}

impl OpenAiChat {
    pub fn new(config: HttpConfig) -> Result<Self, VlmError> {
        Ok(OpenAiChat {
            client: HttpClient::new(config)?,
        })
    }

    /// `…/v1/chat/completions`, whether or not the endpoint already ends in `/v1`.
    pub fn url(&self) -> String {
        let config = self.client.config();
        if config.endpoint.trim_end_matches('/').ends_with("/v1") {
            config.url("chat/completions")
        } else {
            config.url("v1/chat/completions")
        }
    }

    /// The JSON request body for `request`.
    pub fn request_body(&self, request: &VlmRequest) -> Value {
        let config = self.client.config();
        let mut content = Vec::with_capacity(request.frames.len() * 2 + 1);
        for frame in &request.frames {
            content.push(json!({"type": "text", "text": frame.caption()}));
            content.push(json!({
                "type": "image_url",
                "image_url": {"url": frame.image.data_url()},
            }));
        }
        content.push(json!({"type": "text", "text": request.prompt}));
        json!({
            "model": config.model,
            "messages": [{"role": "user", "content": content}],
            "max_tokens": config.max_tokens,
            "temperature": config.temperature,
            "stream": false,
        })
    }
}

#[derive(Deserialize)]
struct ChatResponse {
    choices: Vec<Choice>,
}

#[derive(Deserialize)]
struct Choice {
    message: Message,
    #[serde(default)]
    finish_reason: Option<String>,
}

#[derive(Deserialize)]
struct Message {
    #[serde(default)]
    content: Option<String>,
}

impl Vlm for OpenAiChat {
    fn describe(&self) -> String {
        format!(
            "openai {} (model {})",
            self.url(),
            self.client.config().model
        )
    }

    fn generate(&self, request: &VlmRequest) -> Result<VlmReply, VlmError> {
        let url = self.url();
        let response: ChatResponse =
            self.client
                .post_json(&url, &self.request_body(request), status_hint)?;
        let protocol = |detail: String| VlmError::Protocol {
            endpoint: url.clone(),
            detail,
        };
        let choice = response
            .choices
            .into_iter()
            .next()
            .ok_or_else(|| protocol("`choices` is empty".to_string()))?;
        let text = choice.message.content.ok_or_else(|| {
            protocol(format!(
                "`choices[0].message.content` is missing (finish_reason {:?})",
                choice.finish_reason
            ))
        })?;
        Ok(VlmReply {
            text,
            hidden: HiddenOutcome::NotProvided,
        })
    }
}

fn status_hint(status: u16, _body: &str) -> String {
    match status {
        401 | 403 => "; check the API key variable".to_string(),
        404 => "; check the endpoint (it should serve /v1/chat/completions) and the model name"
            .to_string(),
        _ => String::new(),
    }
}
