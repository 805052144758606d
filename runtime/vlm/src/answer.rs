//! The four-level answer y_s = (scene, events, risks, decision) and the instruction text that
//! asks a VLM for it. `parse` reads it back; `docs/vlm.md` documents the format.

use crate::vocab::{lat_tokens, lon_tokens, LatAction, LonAction, PLAN_TOKEN};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Section headers, in the order they must appear.
pub const SCENE_HEADER: &str = "SCENE:";
pub const EVENTS_HEADER: &str = "EVENTS:";
pub const RISKS_HEADER: &str = "RISKS:";
pub const DECISION_HEADER: &str = "DECISION:";

/// The list item that stands for an empty list.
pub const NONE_ITEM: &str = "none";

/// A parsed four-level answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FourLevelAnswer {
    /// y^scene: a short description of the scene.
    pub scene: String,
    /// y^event: the recognised events, one per item.
    pub events: Vec<String>,
    /// y^risk: the risks to the ego, one per item.
    pub risks: Vec<String>,
    /// y^decision.
    pub decision: Decision,
}

/// The decision level: free-text rationale, then the three decision tokens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decision {
    pub rationale: String,
    pub lon: LonAction,
    pub lat: LatAction,
}

impl Decision {
    /// The final line of the answer: `<lon:…> <lat:…> <plan>`.
    pub fn token_line(&self) -> String {
        format!("{} {} {}", self.lon.token(), self.lat.token(), PLAN_TOKEN)
    }
}

impl FourLevelAnswer {
    /// The answer in its canonical text form; `parse` reads it back unchanged.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "{SCENE_HEADER}\n{}", self.scene);
        write_list(&mut out, EVENTS_HEADER, &self.events);
        write_list(&mut out, RISKS_HEADER, &self.risks);
        let _ = writeln!(out, "{DECISION_HEADER}\n{}", self.decision.rationale);
        out.push_str(&self.decision.token_line());
        out.push('\n');
        out
    }
}

fn write_list(out: &mut String, header: &str, items: &[String]) {
    let _ = writeln!(out, "{header}");
    if items.is_empty() {
        let _ = writeln!(out, "- {NONE_ITEM}");
    }
    for item in items {
        let _ = writeln!(out, "- {item}");
    }
}

/// The instruction text a prompt appends so that the VLM answers in the four-level format.
/// The runtime's prompt template includes it after the context and the risk evidence.
pub fn instructions() -> String {
    let mut s = String::new();
    s.push_str(
        "Answer in exactly four sections, in this order, with each header alone on its line and \
         no other formatting (no markdown, no code fences):\n",
    );
    let _ = writeln!(s, "{SCENE_HEADER}");
    s.push_str("<one or two sentences describing the scene>\n");
    let _ = writeln!(s, "{EVENTS_HEADER}");
    s.push_str("- <one recognised event per line>\n");
    let _ = writeln!(s, "{RISKS_HEADER}");
    s.push_str("- <one risk to the ego per line: source, target and why>\n");
    let _ = writeln!(s, "{DECISION_HEADER}");
    s.push_str("<one or two sentences of reasoning for the decision>\n");
    let _ = writeln!(s, "<lon:ACTION> <lat:ACTION> {PLAN_TOKEN}");
    let _ = writeln!(
        s,
        "Write `- {NONE_ITEM}` for an empty list. The last line holds exactly three tokens: one \
         longitudinal token ({}), one lateral token ({}), then {PLAN_TOKEN}. Write nothing after \
         {PLAN_TOKEN}.",
        lon_tokens().join(", "),
        lat_tokens().join(", "),
    );
    s
}
