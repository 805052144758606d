//! Replay of recorded responses, for reproducible runs, and the recorder that writes them.
//!
//! A recording is JSON Lines, one response per line:
//! `{"id": "<scene id>", "text": "<answer>", "states": {"tokens": [...], "lon": [...],
//! "lat": [...], "plan": [...]}, "prompt_version": "prompt-v2"}` with `states` optional (absent
//! for chat-completion backends) and `prompt_version` optional (the template that made the
//! prompt, [`VlmRequest::prompt_version`]; absent when unknown, and in recordings made before
//! it was recorded, which replay as before).
//! Responses for one id are served in file order, so a recorded malformed answer followed by
//! its corrected retry replays the same way.

use super::{DecisionStates, HiddenOutcome, Vlm, VlmError, VlmReply};
use crate::request::VlmRequest;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// One recorded response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Recorded {
    pub id: String,
    pub text: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub states: Option<DecisionStates>,
    /// The template that made the prompt answered (`prompt-v2`, `prompt-v1`, `template FILE`);
    /// informative only: replay serves responses by id and order whatever it says.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prompt_version: Option<String>,
}

pub struct Replay {
    path: PathBuf,
    by_id: HashMap<String, Vec<Recorded>>,
    served: Mutex<HashMap<String, usize>>,
}

impl Replay {
    /// Read a recording; a bad line is reported with the file and line number.
    pub fn open(path: &Path) -> Result<Self, VlmError> {
        let err = |detail: String| VlmError::Replay {
            path: path.display().to_string(),
            detail,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(e.to_string()))?;
        let mut by_id: HashMap<String, Vec<Recorded>> = HashMap::new();
        for (i, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let rec: Recorded = serde_json::from_str(line).map_err(|e| {
                err(format!(
                    "line {}: not a recorded response ({e}); each line must be \
                     {{\"id\": …, \"text\": …, \"states\"?: …, \"prompt_version\"?: …}}",
                    i + 1
                ))
            })?;
            by_id.entry(rec.id.clone()).or_default().push(rec);
        }
        Ok(Replay {
            path: path.to_path_buf(),
            by_id,
            served: Mutex::new(HashMap::new()),
        })
    }
}

impl Vlm for Replay {
    fn describe(&self) -> String {
        format!("replay {}", self.path.display())
    }

    fn generate(&self, request: &VlmRequest) -> Result<VlmReply, VlmError> {
        let err = |detail: String| VlmError::Replay {
            path: self.path.display().to_string(),
            detail,
        };
        let Some(recorded) = self.by_id.get(&request.id) else {
            let mut ids: Vec<&str> = self.by_id.keys().map(String::as_str).collect();
            ids.sort_unstable();
            return Err(err(format!(
                "no recorded response for scene `{}` (the file records: {})",
                request.id,
                if ids.is_empty() {
                    "nothing".to_string()
                } else {
                    ids.join(", ")
                }
            )));
        };
        let mut served = self.served.lock().unwrap_or_else(|p| p.into_inner());
        let next = served.entry(request.id.clone()).or_insert(0);
        let Some(rec) = recorded.get(*next) else {
            return Err(err(format!(
                "all {} recorded responses for scene `{}` are used up; a retry needs one more line",
                recorded.len(),
                request.id
            )));
        };
        *next += 1;
        Ok(VlmReply {
            text: rec.text.clone(),
            hidden: match &rec.states {
                Some(s) => HiddenOutcome::Found(s.clone()),
                None => HiddenOutcome::NotProvided,
            },
        })
    }
}

/// A backend wrapper that appends every reply to a recording that [`Replay`] can read.
pub struct Recorder<V> {
    inner: V,
    path: PathBuf,
}

impl<V: Vlm> Recorder<V> {
    pub fn new(inner: V, path: impl Into<PathBuf>) -> Self {
        Recorder {
            inner,
            path: path.into(),
        }
    }
}

impl<V: Vlm> Vlm for Recorder<V> {
    fn describe(&self) -> String {
        format!(
            "{} (recording to {})",
            self.inner.describe(),
            self.path.display()
        )
    }

    fn generate(&self, request: &VlmRequest) -> Result<VlmReply, VlmError> {
        let reply = self.inner.generate(request)?;
        let rec = Recorded {
            id: request.id.clone(),
            text: reply.text.clone(),
            states: match &reply.hidden {
                HiddenOutcome::Found(s) => Some(s.clone()),
                _ => None,
            },
            prompt_version: request.prompt_version.clone(),
        };
        let err = |e: std::io::Error| VlmError::Replay {
            path: self.path.display().to_string(),
            detail: format!("cannot append the recording: {e}"),
        };
        let line = serde_json::to_string(&rec).map_err(|e| VlmError::Replay {
            path: self.path.display().to_string(),
            detail: e.to_string(),
        })?;
        let mut file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .map_err(err)?;
        writeln!(file, "{line}").map_err(err)?;
        Ok(reply)
    }
}
