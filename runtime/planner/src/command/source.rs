//! Where d_s comes from, per scene and experimental condition.

use drkl_scene::Scene;
use drkl_vlm::answer::Decision;
use drkl_vlm::repr::{DecisionRepr, TokenEmbedding};

use crate::batch::Command;
use crate::features::SceneFeatures;
use crate::policy::{self, RiskCue};

/// Which of the paper's planning comparisons a condition belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Comparison {
    /// Table II: risk-information source (none, scene-grounded evidence, retrieval baselines).
    Source,
    /// Table III: evidence representation (none, inferred results, rule descriptions, both).
    Representation,
    /// In both tables (no evidence; the scene-grounded evidence with both representations).
    Both,
    /// A non-learned baseline planner.
    Baseline,
}

/// One experimental condition: its name in the table and the prompt mode behind it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Condition {
    pub name: String,
    pub comparison: Comparison,
}

impl Condition {
    pub fn new(name: &str, comparison: Comparison) -> Self {
        Self {
            name: name.to_string(),
            comparison,
        }
    }

    /// The conditions every decision chain supports: no evidence and the three representations
    /// of the scene-grounded evidence (`both` is the paper's "scene-grounded risk evidence").
    pub fn standard() -> Vec<Condition> {
        vec![
            Condition::new("none", Comparison::Both),
            Condition::new("inferred", Comparison::Representation),
            Condition::new("descriptions", Comparison::Representation),
            Condition::new("both", Comparison::Both),
        ]
    }
}

/// Who made the decision behind d_s.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// A VLM answered (its hidden states, or the fallback embedding of its tokens).
    Vlm,
    /// No VLM server: the stand-in policy decided (see [`crate::policy`]).
    FallbackPolicy,
}

#[derive(Debug, Clone, PartialEq)]
pub struct SourcedDecision {
    pub repr: DecisionRepr,
    pub command: Command,
    pub origin: Origin,
}

pub trait DecisionSource {
    /// The conditions this source can produce, in table order.
    fn conditions(&self) -> Vec<Condition>;

    fn decide(
        &self,
        scene: &Scene,
        features: &SceneFeatures,
        condition: &Condition,
    ) -> Result<SourcedDecision, String>;
}

/// The fallback source: risk cues per condition from `cues`, the stand-in policy's decision, and
/// its fallback embedding as d_s.
pub struct PolicySource<'a, F> {
    pub table: &'a TokenEmbedding,
    pub conditions: Vec<Condition>,
    pub cues: F,
}

impl<F> DecisionSource for PolicySource<'_, F>
where
    F: Fn(&Scene, &SceneFeatures, &Condition) -> Result<Vec<RiskCue>, String>,
{
    fn conditions(&self) -> Vec<Condition> {
        self.conditions.clone()
    }

    fn decide(
        &self,
        scene: &Scene,
        features: &SceneFeatures,
        condition: &Condition,
    ) -> Result<SourcedDecision, String> {
        let cues = (self.cues)(scene, features, condition)?;
        let command = policy::decide(features, scene.route.as_ref().map(|r| r.command), &cues);
        let repr = self.table.embed(&Decision {
            rationale: String::new(),
            lon: command.lon,
            lat: command.lat,
        });
        Ok(SourcedDecision {
            repr,
            command,
            origin: Origin::FallbackPolicy,
        })
    }
}
