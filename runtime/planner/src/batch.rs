//! Training and inference samples, and their stacking into batch tensors.

use candle_core::{Device, Result, Tensor};
use drkl_vlm::answer::Decision;
use drkl_vlm::repr::{DecisionRepr, TokenEmbedding};
use drkl_vlm::vocab::{LatAction, LonAction};

use crate::bev::{BEV_CHANNELS, BEV_SIZE};
use crate::features::{
    SceneFeatures, AGENT_FEATURES, EGO_FEATURES, MAX_AGENTS, POSE_DIMS, WAYPOINTS,
};
use crate::labels::{lat_label, lateral_interval, lon_label};
use crate::model::Conditions;

/// The command a sample is held to by the command-consistency loss.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub lon: LonAction,
    pub lat: LatAction,
}

/// One scene ready for the model: its features, its d_s and, for training, its command.
#[derive(Debug, Clone)]
pub struct Sample {
    pub features: SceneFeatures,
    /// d_s: lon, lat, plan.
    pub decision: [Vec<f32>; 3],
    pub command: Command,
}

impl Sample {
    /// A training sample whose d_s is the fallback embedding of the decision read off the logged
    /// future; `None` when the scene has no 5-s future.
    pub fn from_logged(features: SceneFeatures, table: &TokenEmbedding) -> Option<Sample> {
        let target = features.target.as_ref()?;
        let command = Command {
            lon: lon_label(features.speed, target),
            lat: lat_label(target),
        };
        let repr = table.embed(&Decision {
            rationale: String::new(),
            lon: command.lon,
            lat: command.lat,
        });
        Some(Sample::with_decision(features, &repr, command))
    }

    pub fn with_decision(features: SceneFeatures, repr: &DecisionRepr, command: Command) -> Sample {
        Sample {
            features,
            decision: [repr.lon.clone(), repr.lat.clone(), repr.plan.clone()],
            command,
        }
    }
}

/// The tensors of a batch.
pub struct Batch {
    pub conditions: Conditions,
    /// `[B, N, 10, 2]`
    pub agent_future: Tensor,
    /// `[B, N]`
    pub agent_mask: Tensor,
    /// `[B, 10, 3]` metres/radians, when every sample has a target.
    pub target: Option<Tensor>,
    /// `[B]` terminal lateral interval.
    pub lat_lo: Tensor,
    pub lat_hi: Tensor,
    /// `[B]` terminal heading tolerance.
    pub yaw_tol: Tensor,
    /// `[B]` proximity weight w_s.
    pub weight: Tensor,
}

/// Scenes with an agent within ~10 m weigh up to three times as much.
pub fn proximity_weight(nearest_agent_m: f32) -> f32 {
    if nearest_agent_m.is_finite() {
        1.0 + 2.0 * (-nearest_agent_m / 10.0).exp()
    } else {
        1.0
    }
}

pub fn stack(samples: &[&Sample], dev: &Device) -> Result<Batch> {
    let b = samples.len();
    let width = samples.first().map_or(0, |s| s.decision[0].len());
    let cat = |f: &dyn Fn(&Sample) -> Vec<f32>| -> Vec<f32> {
        samples.iter().flat_map(|s| f(s)).collect()
    };
    let decision = Tensor::from_vec(cat(&|s| s.decision.concat()), (b, 3, width), dev)?;
    let bev = Tensor::from_vec(
        cat(&|s| s.features.bev.clone()),
        (b, BEV_CHANNELS, BEV_SIZE, BEV_SIZE),
        dev,
    )?;
    let agents = Tensor::from_vec(
        cat(&|s| s.features.agents.clone()),
        (b, MAX_AGENTS, AGENT_FEATURES),
        dev,
    )?;
    let agent_mask = Tensor::from_vec(
        cat(&|s| s.features.agent_mask.clone()),
        (b, MAX_AGENTS),
        dev,
    )?;
    let ego = Tensor::from_vec(
        cat(&|s| s.features.ego_history.clone()),
        (b, EGO_FEATURES),
        dev,
    )?;
    let agent_future = Tensor::from_vec(
        cat(&|s| s.features.agent_future.clone()),
        (b, MAX_AGENTS, WAYPOINTS, 2),
        dev,
    )?;
    let target = if samples.iter().all(|s| s.features.target.is_some()) {
        Some(Tensor::from_vec(
            cat(&|s| s.features.target.clone().unwrap_or_default()),
            (b, WAYPOINTS, POSE_DIMS),
            dev,
        )?)
    } else {
        None
    };
    let intervals: Vec<(f32, f32)> = samples
        .iter()
        .map(|s| lateral_interval(s.command.lat))
        .collect();
    let yaw_tol: Vec<f32> = samples
        .iter()
        .map(|s| {
            if s.command.lat == LatAction::KeepLane {
                0.15
            } else {
                0.5
            }
        })
        .collect();
    let weight: Vec<f32> = samples
        .iter()
        .map(|s| proximity_weight(s.features.nearest_agent_m))
        .collect();
    Ok(Batch {
        conditions: Conditions {
            decision,
            bev,
            agents,
            agent_mask: agent_mask.clone(),
            ego,
        },
        agent_future,
        agent_mask,
        target,
        lat_lo: Tensor::from_vec(intervals.iter().map(|i| i.0).collect::<Vec<_>>(), b, dev)?,
        lat_hi: Tensor::from_vec(intervals.iter().map(|i| i.1).collect::<Vec<_>>(), b, dev)?,
        yaw_tol: Tensor::from_vec(yaw_tol, b, dev)?,
        weight: Tensor::from_vec(weight, b, dev)?,
    })
}
