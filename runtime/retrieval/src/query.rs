//! What a retriever knows of a scene: keywords and a one-paragraph summary drawn from structured
//! perception (the scene's initial facts: participant categories, road elements, the adapter's
//! geometric relations and perception states, and coarse motion states at the current frame such
//! as "braking hard" or "stopped", the words a VLM would use for what it sees). It never looks at
//! the closure, so the baselines see exactly what a retrieval pipeline upstream of the reasoner
//! would see.

use crate::text::tokenize;
use drkl_ir::{Fact, PredKind, RuleBase, Value};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap};

/// Where the keywords and summary came from (reported beside the table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum QuerySource {
    /// Built from the scene's initial facts (the default).
    StructuredPerception,
    /// Supplied by a VLM backend.
    Vlm,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneQuery {
    pub keywords: Vec<String>,
    pub summary: String,
    pub source: QuerySource,
}

/// What the retrieval baselines ask a VLM about a scene's frames (the paper's VLM-extracted
/// keywords and VLM-generated summary), after the sentence that says what the frames are
/// ([`vlm_describe_prompt`]); [`SceneQuery::from_vlm_answer`] reads the answer.
pub const VLM_DESCRIBE_INSTRUCTIONS: &str = "Describe the scene for a search in a driving-risk rule base. \
Answer in exactly two parts, with no other text:\n\
KEYWORDS: <comma-separated keywords: road users, their states and manoeuvres, road elements, visibility>\n\
SUMMARY: <one paragraph describing the scene and what each road user is doing>";

/// The describe prompt for frames that `visual_input` words (`drkl_vlm`'s
/// `VisualInput::describe`, as prompt-v2 does), so the prompt says what the request carries.
pub fn vlm_describe_prompt(visual_input: &str) -> String {
    format!("{visual_input}\n{VLM_DESCRIBE_INSTRUCTIONS}")
}

/// Classes that every scene has; they would match every rule. The driving side's frame class
/// is on every frame of a scene: context a describer would not list as scene content.
const UBIQUITOUS: &[&str] = &[
    "Frame",
    "CurrentFrame",
    "State",
    "EgoVehicle",
    "RightHandTrafficFrame",
    "LeftHandTrafficFrame",
];

/// The adapter's measurement carriers: individuals (and the relation naming their state) that
/// exist only to hold one measured number each, a look-ahead point's distance and the curvature
/// or lane width there (W3C n-ary pattern). Like `has_state` and `at_frame` they are structure,
/// not content: every vehicle state has a `LaneWidthPoint` for its own lane, so their words
/// (`look`, `point`, `width`, `curvatur`) were on nearly every query and matched the two rules
/// that read them (`curve_too_fast`, `lane_narrows_ahead`), which KnowVal then returned for
/// almost every scene (EXPERIMENTS.md, Table I discussion). Measured numbers are not keywords,
/// whatever carries them.
const MEASUREMENT_CARRIERS: &[&str] = &[
    "LookAheadPoint",
    "CurvaturePoint",
    "LaneWidthPoint",
    "look_ahead_point_of",
];

/// Whether facts of `name` are scene content a describer would name (a class or relation).
fn is_content(name: &str) -> bool {
    !UBIQUITOUS.contains(&name)
        && !MEASUREMENT_CARRIERS.contains(&name)
        && name != "has_state"
        && name != "at_frame"
}

/// Coarse motion and road-context states, read at the current frame off the adapter's measured
/// numbers. The thresholds are fixed a priori (plain-language meanings, not tuned on the
/// evaluation scenes) so that the baseline queries stay what a describer would say.
pub mod motion {
    /// Speed below which an entity is "stopped", m/s.
    pub const STOPPED_SPEED: f64 = 0.5;
    /// Deceleration at which an entity is "braking hard" / "braking", m/s².
    pub const HARD_BRAKING: f64 = -3.0;
    pub const BRAKING: f64 = -1.0;
    /// Acceleration at which an entity is "accelerating", m/s².
    pub const ACCELERATING: f64 = 1.0;
    /// Yaw rate at which an entity is "turning", rad/s.
    pub const TURNING: f64 = 0.1;
    /// Lateral velocity at which an entity is "moving sideways, changing lane", m/s.
    pub const LATERAL: f64 = 0.5;
    /// Distance within which a road element ahead is mentioned, m.
    pub const NEAR: f64 = 30.0;
}

/// The phrases describing one state's numbers (empty when it is cruising in its lane).
fn state_phrases(numbers: &HashMap<&str, f64>) -> Vec<&'static str> {
    let get = |k: &str| numbers.get(k).copied();
    let mut out = Vec::new();
    if get("speed").is_some_and(|v| v < motion::STOPPED_SPEED) {
        out.push("stopped");
    }
    match get("acceleration") {
        Some(a) if a <= motion::HARD_BRAKING => out.push("braking hard"),
        Some(a) if a <= motion::BRAKING => out.push("braking"),
        Some(a) if a >= motion::ACCELERATING => out.push("accelerating"),
        _ => {}
    }
    if get("yaw_rate").is_some_and(|v| v.abs() >= motion::TURNING) {
        out.push("turning");
    }
    if get("lateral_velocity").is_some_and(|v| v.abs() >= motion::LATERAL) {
        out.push("moving sideways, changing lane");
    }
    let near = |k: &str| get(k).is_some_and(|v| (0.0..motion::NEAR).contains(&v));
    for (key, phrase) in [
        ("distance_to_crosswalk", "approaching a crosswalk"),
        ("distance_to_intersection", "approaching an intersection"),
        ("distance_to_stop_line", "approaching a stop line"),
        ("distance_to_lane_end", "approaching the end of its lane"),
    ] {
        if near(key) {
            out.push(phrase);
        }
    }
    out
}

fn ind(v: &Value) -> Option<&str> {
    match v {
        Value::Ind(s) => Some(s.as_str()),
        Value::Num(_) => None,
    }
}

/// `(entity, its category label, phrases)` for every entity with a state at the current frame
/// that says something, in entity order.
fn current_states(rb: &RuleBase, facts: &[Fact]) -> Vec<(String, String, Vec<&'static str>)> {
    let name_of = |f: &Fact| rb.pred(f.pred).name.as_str();
    let current: BTreeSet<&str> = facts
        .iter()
        .filter(|f| name_of(f) == "CurrentFrame")
        .filter_map(|f| f.args.first().and_then(ind))
        .collect();
    let mut owner: HashMap<&str, &str> = HashMap::new();
    let mut at_current: BTreeSet<&str> = BTreeSet::new();
    let mut category: HashMap<&str, String> = HashMap::new();
    let mut numbers: HashMap<&str, HashMap<&str, f64>> = HashMap::new();
    for f in facts {
        let pred = rb.pred(f.pred);
        match (pred.kind, f.args.as_slice()) {
            (PredKind::ObjectProperty, [a, b]) if pred.name == "has_state" => {
                if let (Some(e), Some(s)) = (ind(a), ind(b)) {
                    owner.insert(s, e);
                }
            }
            (PredKind::ObjectProperty, [a, b]) if pred.name == "at_frame" => {
                if let (Some(s), Some(fr)) = (ind(a), ind(b)) {
                    if current.contains(fr) {
                        at_current.insert(s);
                    }
                }
            }
            (PredKind::DataProperty, [a, Value::Num(v)]) => {
                if let Some(s) = ind(a) {
                    numbers.entry(s).or_default().insert(pred.name.as_str(), *v);
                }
            }
            (PredKind::Class, [a]) if is_content(&pred.name) => {
                if let Some(e) = ind(a) {
                    let label = pred.label.clone().unwrap_or_else(|| pred.name.clone());
                    category.entry(e).or_insert(label);
                }
            }
            _ => {}
        }
    }
    let mut out: Vec<(String, String, Vec<&'static str>)> = at_current
        .iter()
        .filter_map(|s| {
            let entity = *owner.get(s)?;
            let phrases = state_phrases(numbers.get(s)?);
            if phrases.is_empty() {
                return None;
            }
            let cat = if entity == "ego" {
                "the ego vehicle".to_string()
            } else {
                category
                    .get(entity)
                    .cloned()
                    .unwrap_or_else(|| "an entity".to_string())
            };
            Some((entity.to_string(), cat, phrases))
        })
        .collect();
    out.sort();
    out
}

impl SceneQuery {
    /// Builds the query from the initial facts F_s: class assertions and object properties only
    /// (measured numbers are not keywords).
    pub fn from_facts(rb: &RuleBase, facts: &[Fact]) -> Self {
        let mut class_counts: BTreeMap<String, usize> = BTreeMap::new();
        let mut relations: BTreeMap<String, usize> = BTreeMap::new();
        for fact in facts {
            let pred = rb.pred(fact.pred);
            match pred.kind {
                PredKind::Class if is_content(&pred.name) => {
                    *class_counts.entry(pred.name.clone()).or_default() += 1;
                }
                PredKind::ObjectProperty if is_content(&pred.name) => {
                    *relations.entry(pred.name.clone()).or_default() += 1;
                }
                _ => {}
            }
        }
        let states = current_states(rb, facts);
        let mut keywords: Vec<String> = class_counts
            .keys()
            .chain(relations.keys())
            .flat_map(|t| tokenize(t))
            .chain(
                states
                    .iter()
                    .flat_map(|(_, _, ps)| ps.iter().flat_map(|p| tokenize(p))),
            )
            .collect();
        keywords.sort();
        keywords.dedup();

        let label = |name: &str| {
            rb.pred_by_name(name)
                .and_then(|p| rb.pred(p).label.clone())
                .unwrap_or_else(|| name.replace('_', " "))
        };
        let things: Vec<String> = class_counts
            .iter()
            .map(|(c, n)| format!("{n} × {}", label(c)))
            .collect();
        let rels: Vec<String> = relations.keys().map(|r| label(r)).collect();
        let motions: Vec<String> = states
            .iter()
            .map(|(_, cat, ps)| format!("{cat} is {}", ps.join(", ")))
            .collect();
        let mut summary = format!(
            "The scene contains {}. Observed relations: {}.",
            if things.is_empty() {
                "no classified entities".to_string()
            } else {
                things.join(", ")
            },
            if rels.is_empty() {
                "none".to_string()
            } else {
                rels.join(", ")
            }
        );
        if !motions.is_empty() {
            summary.push_str(&format!(" Motion: {}.", motions.join("; ")));
        }
        SceneQuery {
            keywords,
            summary,
            source: QuerySource::StructuredPerception,
        }
    }

    /// Reads a VLM's answer to [`vlm_describe_prompt`]: a `KEYWORDS:` line (comma-separated) and a
    /// `SUMMARY:` that runs to the end of the answer. Headers are case-insensitive; either one
    /// missing or empty is an error that quotes the answer's start.
    pub fn from_vlm_answer(text: &str) -> Result<Self, String> {
        let mut keywords: Option<&str> = None;
        let mut summary: Vec<&str> = Vec::new();
        let mut in_summary = false;
        for line in text.lines() {
            let t = line.trim();
            let upper = t.to_ascii_uppercase();
            if upper.starts_with("KEYWORDS:") {
                keywords = Some(t["KEYWORDS:".len()..].trim());
                in_summary = false;
            } else if upper.starts_with("SUMMARY:") {
                summary.push(t["SUMMARY:".len()..].trim());
                in_summary = true;
            } else if in_summary && !t.is_empty() {
                summary.push(t);
            }
        }
        let start: String = text.chars().take(80).collect();
        let keywords = keywords
            .filter(|k| !k.is_empty())
            .ok_or_else(|| format!("the VLM's description has no `KEYWORDS:` line: {start:?}"))?;
        let summary = summary.join(" ");
        if summary.trim().is_empty() {
            return Err(format!(
                "the VLM's description has no `SUMMARY:` text: {start:?}"
            ));
        }
        let kws: Vec<&str> = keywords.split(',').map(str::trim).collect();
        Ok(SceneQuery::new(&kws, summary.trim(), QuerySource::Vlm))
    }

    /// A query given directly (e.g. by a VLM backend, or in tests).
    pub fn new(keywords: &[&str], summary: &str, source: QuerySource) -> Self {
        let mut kw: Vec<String> = keywords.iter().flat_map(|k| tokenize(k)).collect();
        kw.sort();
        kw.dedup();
        SceneQuery {
            keywords: kw,
            summary: summary.to_string(),
            source,
        }
    }
}
