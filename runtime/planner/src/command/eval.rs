//! `drkl eval planning`: NPS, its five terms and ADE per condition on the held-out split, with
//! the constant-velocity and IDM baselines beside.

use drkl_metrics::{ego_plan_to_map, mean, score_clip, ClipScore, Pose};
use drkl_scene::Scene;
use serde::Serialize;

use crate::baselines;
use crate::batch::Sample;
use crate::clip::clip_input;
use crate::command::source::{Comparison, DecisionSource, Origin};
use crate::data::{split_of, Split};
use crate::features::{self, SceneFeatures};
use crate::planner::{PlannedTrajectory, Planner};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
    Csv,
}

/// One table row: the mean over the evaluated scenes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub condition: String,
    pub comparison: Comparison,
    pub nps: f64,
    pub nc: f64,
    pub da: f64,
    pub ep: f64,
    pub cf: f64,
    pub hl: f64,
    /// Devkit ADE over the 51 grid poses, t = 0 included (m).
    pub ade: f64,
    /// ADE over the ten 0.5-s poses (m).
    pub ade_10: f64,
    pub scenes: usize,
    /// Who decided: `vlm`, `fallback_policy`, or `-` for a baseline.
    pub decision: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub rows: Vec<Row>,
    pub caption: String,
    /// Scenes left out, with the reason (no 5-s future, ...).
    pub skipped: Vec<String>,
}

/// Which scenes to evaluate.
pub fn held_out(scenes: Vec<Scene>, all: bool) -> Vec<Scene> {
    if all {
        scenes
    } else {
        scenes
            .into_iter()
            .filter(|s| split_of(&s.id) == Split::Test)
            .collect()
    }
}

fn row(condition: &str, comparison: Comparison, scores: &[ClipScore], decision: &str) -> Row {
    let m = mean(scores).unwrap_or(ClipScore {
        nc: f64::NAN,
        da: f64::NAN,
        ep: f64::NAN,
        cf: f64::NAN,
        hl: f64::NAN,
        nps: f64::NAN,
        ade: f64::NAN,
        ade_10: f64::NAN,
        fde: f64::NAN,
    });
    Row {
        condition: condition.to_string(),
        comparison,
        nps: m.nps,
        nc: m.nc,
        da: m.da,
        ep: m.ep,
        cf: m.cf,
        hl: m.hl,
        ade: m.ade,
        ade_10: m.ade_10,
        scenes: scores.len(),
        decision: decision.to_string(),
    }
}

/// Score an ego-frame plan (waypoints at 0.5 s, or the 51-pose grid) on a scene.
fn score(
    plan_ego: &[Pose],
    origin: &Pose,
    clip: &drkl_metrics::ClipInput,
) -> Result<ClipScore, String> {
    let map = ego_plan_to_map(plan_ego, origin);
    score_clip(&map, clip).map_err(|e| e.to_string())
}

pub fn evaluate(
    scenes: &[Scene],
    planner: &Planner,
    source: &dyn DecisionSource,
) -> Result<Report, String> {
    let mut skipped = Vec::new();
    let mut usable: Vec<(&Scene, SceneFeatures, drkl_metrics::ClipInput)> = Vec::new();
    for scene in scenes {
        match (features::extract(scene), clip_input(scene)) {
            (Ok(f), Ok(c)) => usable.push((scene, f, c)),
            (Err(e), _) => skipped.push(e.to_string()),
            (_, Err(e)) => skipped.push(e.to_string()),
        }
    }
    // Means over no scene are NaN: a table of them would read as a result.
    if usable.is_empty() {
        let mut msg = format!(
            "no scene could be scored: each of the {} scene(s) lacks what scoring needs \
             (a logged 5-s ego future, `ego.future`, at 0.5-s steps after the current frame)",
            scenes.len()
        );
        for k in skipped.iter().take(5) {
            msg.push_str(&format!("\n  {k}"));
        }
        if skipped.len() > 5 {
            msg.push_str(&format!("\n  … and {} more", skipped.len() - 5));
        }
        msg.push_str(
            "\n  help: pass a folder of scenes with logged futures, e.g. the held-out scenes \
             `drkl train-planner --export-synthetic DIR` writes",
        );
        return Err(msg);
    }
    let mut rows = Vec::new();
    for (name, plan_fn) in [
        (
            "constant_velocity",
            baselines::constant_velocity as fn(&SceneFeatures) -> Vec<Pose>,
        ),
        ("idm", baselines::idm),
    ] {
        let scores = usable
            .iter()
            .map(|(_, f, c)| score(&plan_fn(f), &f.origin, c))
            .collect::<Result<Vec<_>, _>>()?;
        rows.push(row(name, Comparison::Baseline, &scores, "-"));
    }
    let mut origins = std::collections::BTreeSet::new();
    for condition in source.conditions() {
        let mut samples = Vec::with_capacity(usable.len());
        for (scene, f, _) in &usable {
            let d = source.decide(scene, f, &condition).map_err(|e| {
                format!("scene `{}`, condition `{}`: {e}", scene.id, condition.name)
            })?;
            planner
                .check_decision(&scene.id, &d.repr)
                .map_err(|e| format!("condition `{}`: {e}", condition.name))?;
            origins.insert(match d.origin {
                Origin::Vlm => "vlm",
                Origin::FallbackPolicy => "fallback_policy",
            });
            samples.push((
                Sample::with_decision(f.clone(), &d.repr, d.command),
                d.origin,
            ));
        }
        let refs: Vec<&Sample> = samples.iter().map(|(s, _)| s).collect();
        let mut plans: Vec<PlannedTrajectory> = Vec::with_capacity(refs.len());
        for chunk in refs.chunks(64) {
            plans.extend(planner.plan(chunk).map_err(|e| e.to_string())?);
        }
        let scores = usable
            .iter()
            .zip(&plans)
            .map(|((_, f, c), p)| score(&p.grid(), &f.origin, c))
            .collect::<Result<Vec<_>, _>>()?;
        let decision = match samples.first().map(|s| &s.1) {
            Some(Origin::Vlm) => "vlm",
            _ => "fallback_policy",
        };
        rows.push(row(
            &condition.name,
            condition.comparison,
            &scores,
            decision,
        ));
    }
    let mut caption = format!(
        "Planning on {} held-out scenes (NPS = NC·DA·(0.3·EP + 0.2·CF + 0.5·HL); ADE: the devkit's \
         51-point mean including t = 0, ade_10: the ten 0.5-s poses).",
        usable.len()
    );
    if origins.contains("fallback_policy") {
        caption.push_str(
            " No VLM server: d_s came from the fallback — the stand-in decision policy read the \
             condition's risk information and its decision tokens were embedded with the seeded \
             fallback table; these rows measure the planner under that policy, not a VLM.",
        );
    }
    Ok(Report {
        rows,
        caption,
        skipped,
    })
}

pub fn render(report: &Report, format: Format) -> String {
    match format {
        Format::Json => serde_json::to_string_pretty(&report.rows).unwrap_or_default() + "\n",
        Format::Csv => {
            let mut s = String::from(
                "condition,comparison,nps,nc,da,ep,cf,hl,ade,ade_10,scenes,decision\n",
            );
            for r in &report.rows {
                s.push_str(&format!(
                    "{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{}\n",
                    r.condition,
                    serde_json::to_value(r.comparison)
                        .ok()
                        .and_then(|v| v.as_str().map(String::from))
                        .unwrap_or_default(),
                    r.nps,
                    r.nc,
                    r.da,
                    r.ep,
                    r.cf,
                    r.hl,
                    r.ade,
                    r.ade_10,
                    r.scenes,
                    r.decision
                ));
            }
            s
        }
        Format::Text => {
            let mut s = String::new();
            let header = format!(
                "{:<22} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7}\n",
                "condition", "NC", "DA", "EP", "CF", "HL", "NPS", "ADE", "ADE10"
            );
            let line = |r: &Row| {
                format!(
                    "{:<22} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>7.3} {:>7.3}\n",
                    r.condition,
                    100.0 * r.nc,
                    100.0 * r.da,
                    100.0 * r.ep,
                    100.0 * r.cf,
                    100.0 * r.hl,
                    100.0 * r.nps,
                    r.ade,
                    r.ade_10
                )
            };
            let tables = [
                ("Baselines", vec![Comparison::Baseline]),
                (
                    "Risk-information source (Table II)",
                    vec![Comparison::Source, Comparison::Both],
                ),
                (
                    "Evidence representation (Table III)",
                    vec![Comparison::Representation, Comparison::Both],
                ),
            ];
            for (title, kinds) in tables {
                let rows: Vec<&Row> = report
                    .rows
                    .iter()
                    .filter(|r| kinds.contains(&r.comparison))
                    .collect();
                if rows.is_empty() {
                    continue;
                }
                s.push_str(&format!("{title}\n{header}"));
                for r in rows {
                    s.push_str(&line(r));
                }
                s.push('\n');
            }
            s.push_str(&report.caption);
            s.push('\n');
            if !report.skipped.is_empty() {
                s.push_str(&format!("skipped {} scenes:\n", report.skipped.len()));
                for k in &report.skipped {
                    s.push_str(&format!("  {k}\n"));
                }
            }
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::command::source::{Condition, PolicySource};
    use crate::policy::RiskCue;
    use crate::{synth, train, Planner, TrainConfig};
    use drkl_vlm::TokenEmbedding;

    /// A local stand-in for the evidence chain: the synthetic scene's scripted hazard (its first
    /// agent in the ego lane), bound or unbound by condition.
    fn scripted_cues(
        scene: &Scene,
        f: &SceneFeatures,
        c: &Condition,
    ) -> Result<Vec<RiskCue>, String> {
        let hazard = scene.source.as_ref().and_then(|s| s.note.as_deref()) != Some("cruise");
        if c.name == "none" || !hazard {
            return Ok(vec![]);
        }
        let slot = (0..crate::features::MAX_AGENTS).find(|&i| {
            f.agent_mask[i] > 0.0 && f.agents[i * crate::features::AGENT_FEATURES + 1].abs() < 0.2
        });
        Ok(vec![RiskCue {
            risk_type: "Scripted".into(),
            source_slot: if c.name == "descriptions" { None } else { slot },
        }])
    }

    /// Scenes without a logged future cannot be scored: an error, not a table of NaN.
    #[test]
    fn no_scorable_scene_is_an_error() {
        let table = TokenEmbedding::seeded(0, 16).unwrap();
        let planner = Planner::new(crate::model::ModelConfig::small(16), 1).unwrap();
        let source = PolicySource {
            table: &table,
            conditions: Condition::standard(),
            cues: scripted_cues,
        };
        let mut scenes = synth::generate_set(31, 2).unwrap();
        for s in &mut scenes {
            s.ego.future.clear();
        }
        let err = evaluate(&scenes, &planner, &source).unwrap_err();
        assert!(
            err.contains("no scene could be scored") && err.contains("ego.future"),
            "{err}"
        );
    }

    #[test]
    fn the_table_has_baselines_and_every_condition_and_says_the_policy_decided() {
        let table = TokenEmbedding::seeded(0, 16).unwrap();
        let train_scenes = synth::generate_set(30, 20).unwrap();
        let samples: Vec<Sample> = train_scenes
            .iter()
            .map(|s| Sample::from_logged(features::extract(s).unwrap(), &table).unwrap())
            .collect();
        let cfg = TrainConfig {
            batch_size: 8,
            stage1_steps: 2,
            stage2_steps: 2,
            show_progress: false,
            ..Default::default()
        };
        let (planner, _): (Planner, _) = train(&samples, &cfg, None).unwrap();
        let source = PolicySource {
            table: &table,
            conditions: Condition::standard(),
            cues: scripted_cues,
        };
        let scenes = synth::generate_set(31, 6).unwrap();
        let report = evaluate(&scenes, &planner, &source).unwrap();
        let names: Vec<&str> = report.rows.iter().map(|r| r.condition.as_str()).collect();
        assert_eq!(
            names,
            [
                "constant_velocity",
                "idm",
                "none",
                "inferred",
                "descriptions",
                "both"
            ]
        );
        assert!(report
            .rows
            .iter()
            .all(|r| r.scenes == 6 && (0.0..=1.0).contains(&r.nps)));
        assert!(report.caption.contains("fallback"));
        let json: serde_json::Value = serde_json::from_str(&render(&report, Format::Json)).unwrap();
        for key in ["condition", "nps", "nc", "da", "ep", "cf", "hl", "ade"] {
            assert!(json[0].get(key).is_some(), "{key}");
        }
        let csv = render(&report, Format::Csv);
        assert_eq!(csv.lines().count(), 7);
        assert!(render(&report, Format::Text).contains("Evidence representation"));
    }
}
