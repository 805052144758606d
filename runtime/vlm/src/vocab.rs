//! The fixed decision vocabularies: longitudinal and lateral meta-actions and the plan token.
//!
//! Each meta-action is written in the answer as one decision token (`<lon:keep>`,
//! `<lat:change_left>`, `<plan>`). A fine-tuned model adds these strings to its tokenizer as
//! single tokens; an off-the-shelf model spells them with several sub-word tokens, and the
//! hidden-state extraction then takes the last of those (see `docs/vlm.md`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// The plan token that ends every answer. Its hidden state carries the planning signal.
pub const PLAN_TOKEN: &str = "<plan>";

/// Longitudinal meta-action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LonAction {
    Accelerate,
    Keep,
    DecelerateGently,
    DecelerateStrongly,
    Stop,
}

/// Lateral meta-action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LatAction {
    KeepLane,
    ChangeLeft,
    ChangeRight,
    NudgeLeft,
    NudgeRight,
}

impl LonAction {
    pub const ALL: [LonAction; 5] = [
        LonAction::Accelerate,
        LonAction::Keep,
        LonAction::DecelerateGently,
        LonAction::DecelerateStrongly,
        LonAction::Stop,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            LonAction::Accelerate => "accelerate",
            LonAction::Keep => "keep",
            LonAction::DecelerateGently => "decelerate_gently",
            LonAction::DecelerateStrongly => "decelerate_strongly",
            LonAction::Stop => "stop",
        }
    }

    /// The decision token as written in the answer, e.g. `<lon:keep>`.
    pub fn token(self) -> String {
        format!("<lon:{}>", self.as_str())
    }

    pub fn from_name(name: &str) -> Option<LonAction> {
        LonAction::ALL.into_iter().find(|a| a.as_str() == name)
    }

    /// Position in [`LonAction::ALL`] (the row of its fallback embedding).
    pub fn index(self) -> usize {
        LonAction::ALL.iter().position(|a| *a == self).unwrap_or(0)
    }
}

impl LatAction {
    pub const ALL: [LatAction; 5] = [
        LatAction::KeepLane,
        LatAction::ChangeLeft,
        LatAction::ChangeRight,
        LatAction::NudgeLeft,
        LatAction::NudgeRight,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            LatAction::KeepLane => "keep_lane",
            LatAction::ChangeLeft => "change_left",
            LatAction::ChangeRight => "change_right",
            LatAction::NudgeLeft => "nudge_left",
            LatAction::NudgeRight => "nudge_right",
        }
    }

    /// The decision token as written in the answer, e.g. `<lat:keep_lane>`.
    pub fn token(self) -> String {
        format!("<lat:{}>", self.as_str())
    }

    pub fn from_name(name: &str) -> Option<LatAction> {
        LatAction::ALL.into_iter().find(|a| a.as_str() == name)
    }

    /// Position in [`LatAction::ALL`] (the row of its fallback embedding).
    pub fn index(self) -> usize {
        LatAction::ALL.iter().position(|a| *a == self).unwrap_or(0)
    }
}

impl fmt::Display for LonAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Display for LatAction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The accepted longitudinal tokens, for error messages and the instruction text.
pub fn lon_tokens() -> Vec<String> {
    LonAction::ALL.iter().map(|a| a.token()).collect()
}

/// The accepted lateral tokens, for error messages and the instruction text.
pub fn lat_tokens() -> Vec<String> {
    LatAction::ALL.iter().map(|a| a.token()).collect()
}
