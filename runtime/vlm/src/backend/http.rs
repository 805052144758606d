//! The blocking JSON-over-HTTP client the HTTP backends share: API key, timeouts, bounded
//! retries with exponential backoff, and a size limit on response bodies.

use super::VlmError;
use serde::de::DeserializeOwned;
use std::io;
use std::time::Duration;

/// Where and how to reach an HTTP VLM server.
#[derive(Debug, Clone, PartialEq)]
pub struct HttpConfig {
    /// Base URL, e.g. `http://127.0.0.1:30000` (a trailing `/v1` is accepted for chat).
    pub endpoint: String,
    /// The model name sent with chat completions (SGLang's `/generate` ignores it).
    pub model: String,
    /// The environment variable that holds the API key (sent as `Authorization: Bearer`).
    pub api_key_env: Option<String>,
    /// Limit for one whole attempt: connect, send, generate, receive.
    pub timeout: Duration,
    pub connect_timeout: Duration,
    /// Extra attempts after a timeout, a dropped connection, HTTP 429/5xx or a cut-off body.
    pub retries: u32,
    /// Wait before the first retry; doubles on each further retry.
    pub backoff: Duration,
    /// Largest accepted response body, bytes (SGLang's hidden states can be large).
    pub max_response_bytes: u64,
    /// Generation length limit, tokens.
    pub max_tokens: u32,
    pub temperature: f64,
}

impl HttpConfig {
    pub fn new(endpoint: impl Into<String>) -> Self {
        HttpConfig {
            endpoint: endpoint.into(),
            model: "default".to_string(),
            api_key_env: None,
            timeout: Duration::from_secs(120),
            connect_timeout: Duration::from_secs(10),
            retries: 2,
            backoff: Duration::from_millis(500),
            max_response_bytes: 4 << 30,
            max_tokens: 1024,
            temperature: 0.0,
        }
    }

    /// `endpoint` joined with `path` (exactly one slash between them).
    pub fn url(&self, path: &str) -> String {
        format!(
            "{}/{}",
            self.endpoint.trim_end_matches('/'),
            path.trim_start_matches('/')
        )
    }
}

/// An HTTP client bound to one configuration.
pub(crate) struct HttpClient {
    config: HttpConfig,
    agent: ureq::Agent,
    api_key: Option<String>,
}

/// The outcome of one attempt, before retry policy is applied.
enum Attempt<T> {
    Done(T),
    Retry(VlmError),
    Fail(VlmError),
}

impl HttpClient {
    pub(crate) fn new(config: HttpConfig) -> Result<Self, VlmError> {
        if !config.endpoint.starts_with("http://") {
            return Err(VlmError::Config(format!(
                "endpoint `{}` is not an http:// URL (e.g. http://127.0.0.1:30000); TLS is not \
                 built in, so reach a remote server through a local TLS proxy",
                config.endpoint
            )));
        }
        let api_key = match &config.api_key_env {
            None => None,
            Some(var) => Some(std::env::var(var).map_err(|_| {
                VlmError::Config(format!(
                    "environment variable `{var}` (named as the API-key variable) is not set"
                ))
            })?),
        };
        let agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(config.timeout))
            .timeout_connect(Some(config.connect_timeout))
            .build()
            .into();
        Ok(HttpClient {
            config,
            agent,
            api_key,
        })
    }

    pub(crate) fn config(&self) -> &HttpConfig {
        &self.config
    }

    /// POST `body` as JSON to `url` and decode the response as `T`, retrying transient faults.
    /// `hint_for_status` adds backend-specific advice to an HTTP error.
    pub(crate) fn post_json<T: DeserializeOwned>(
        &self,
        url: &str,
        body: &serde_json::Value,
        hint_for_status: fn(u16, &str) -> String,
    ) -> Result<T, VlmError> {
        let payload = serde_json::to_vec(body)
            .map_err(|e| VlmError::Config(format!("request does not serialise: {e}")))?;
        let mut wait = self.config.backoff;
        let total = self.config.retries + 1;
        for attempt in 1..=total {
            match self.attempt(url, &payload, attempt, hint_for_status) {
                Attempt::Done(v) => return Ok(v),
                Attempt::Fail(e) => return Err(e),
                Attempt::Retry(e) if attempt == total => return Err(e),
                Attempt::Retry(_) => {
                    std::thread::sleep(wait);
                    wait = wait.saturating_mul(2);
                }
            }
        }
        Err(VlmError::Config(
            "retries exhausted without an attempt".to_string(),
        ))
    }

    fn attempt<T: DeserializeOwned>(
        &self,
        url: &str,
        payload: &[u8],
        attempts: u32,
        hint_for_status: fn(u16, &str) -> String,
    ) -> Attempt<T> {
        let endpoint = url.to_string();
        let mut req = self
            .agent
            .post(url)
            .header("Content-Type", "application/json");
        if let Some(key) = &self.api_key {
            req = req.header("Authorization", format!("Bearer {key}"));
        }
        let response = match req.send(payload) {
            Ok(r) => r,
            Err(e) => return self.transport_error(endpoint, e, attempts),
        };
        let status = response.status().as_u16();
        let body = response
            .into_body()
            .into_with_config()
            .limit(self.config.max_response_bytes);
        if status != 200 {
            let text = body.lossy_utf8(true).read_to_string().unwrap_or_default();
            let snippet: String = text.trim().chars().take(300).collect();
            let err = VlmError::Status {
                endpoint,
                status,
                hint: hint_for_status(status, &text),
                body: if snippet.is_empty() {
                    "(empty body)".to_string()
                } else {
                    snippet
                },
                attempts,
            };
            return if status == 429 || status >= 500 {
                Attempt::Retry(err)
            } else {
                Attempt::Fail(err)
            };
        }
        match serde_json::from_reader::<_, T>(io::BufReader::new(body.reader())) {
            Ok(v) => Attempt::Done(v),
            Err(e) => self.decode_error(endpoint, e, attempts),
        }
    }

    fn transport_error<T>(&self, endpoint: String, e: ureq::Error, attempts: u32) -> Attempt<T> {
        let timed_out = match &e {
            ureq::Error::Timeout(_) => true,
            ureq::Error::Io(io) => io.kind() == io::ErrorKind::TimedOut,
            _ => false,
        };
        if timed_out {
            return Attempt::Retry(VlmError::Timeout {
                endpoint,
                timeout: self.config.timeout,
                attempts,
            });
        }
        match e {
            ureq::Error::BadUri(_) | ureq::Error::TlsRequired | ureq::Error::HostNotFound => {
                Attempt::Fail(VlmError::Connect {
                    endpoint,
                    detail: e.to_string(),
                    attempts,
                })
            }
            _ => Attempt::Retry(VlmError::Connect {
                endpoint,
                detail: e.to_string(),
                attempts,
            }),
        }
    }

    fn decode_error<T>(&self, endpoint: String, e: serde_json::Error, attempts: u32) -> Attempt<T> {
        use serde_json::error::Category;
        match e.classify() {
            Category::Io => {
                let io_err = io::Error::from(e);
                if io_err.kind() == io::ErrorKind::TimedOut {
                    return Attempt::Retry(VlmError::Timeout {
                        endpoint,
                        timeout: self.config.timeout,
                        attempts,
                    });
                }
                let detail = format!("reading the body failed: {io_err}");
                if detail.contains("limit") {
                    // A body over the size limit will be over it again.
                    Attempt::Fail(VlmError::MalformedBody {
                        endpoint,
                        detail: format!(
                            "{detail} (the limit is {} bytes; raise max_response_bytes)",
                            self.config.max_response_bytes
                        ),
                        attempts,
                    })
                } else {
                    Attempt::Retry(VlmError::MalformedBody {
                        endpoint,
                        detail,
                        attempts,
                    })
                }
            }
            Category::Eof | Category::Syntax => Attempt::Retry(VlmError::MalformedBody {
                endpoint,
                detail: e.to_string(),
                attempts,
            }),
            Category::Data => Attempt::Fail(VlmError::Protocol {
                endpoint,
                detail: e.to_string(),
            }),
        }
    }
}
