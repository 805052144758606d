//! The stand-in decision policy used when no VLM server is given: it reads the same risk
//! information a prompt mode carries and states a decision (lon, lat), whose fallback embedding
//! then becomes d_s. It is a documented stand-in, not a VLM: tables that use it say so.
//!
//! - Lateral: the route command (change lane left/right → change, otherwise keep the lane).
//! - Longitudinal, from the risks aimed at the ego:
//!   * none → keep;
//!   * a risk whose source agent is known (bound relations: the `inferred` and `both` modes) →
//!     by that agent's state: stopped or closing to a time-to-collision under 3 s in the ego's
//!     path → decelerate strongly (stop when under 1 s or already slow), in the path otherwise →
//!     decelerate gently, off the path → keep;
//!   * a risk without a bound source (rule descriptions only) → decelerate gently.

use drkl_scene::RouteCommand;
use drkl_vlm::vocab::{LatAction, LonAction};

use crate::batch::Command;
use crate::features::{SceneFeatures, AGENT_FEATURES, MAX_AGENTS};

/// What the policy knows about one risk to the ego.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskCue {
    pub risk_type: String,
    /// The index of the source agent among the features' agent slots, when the relation is bound
    /// and the agent is encoded.
    pub source_slot: Option<usize>,
}

pub fn lateral_from_route(command: Option<RouteCommand>) -> LatAction {
    match command {
        Some(RouteCommand::ChangeLaneLeft) => LatAction::ChangeLeft,
        Some(RouteCommand::ChangeLaneRight) => LatAction::ChangeRight,
        _ => LatAction::KeepLane,
    }
}

pub fn decide(f: &SceneFeatures, route: Option<RouteCommand>, risks: &[RiskCue]) -> Command {
    let lat = lateral_from_route(route);
    let lon = risks
        .iter()
        .map(|r| {
            match r
                .source_slot
                .filter(|&i| i < MAX_AGENTS && f.agent_mask[i] > 0.0)
            {
                Some(slot) => from_agent(f, slot),
                None => LonAction::DecelerateGently,
            }
        })
        .max_by_key(|a| severity(*a))
        .unwrap_or(if route == Some(RouteCommand::Stop) {
            LonAction::Stop
        } else {
            LonAction::Keep
        });
    Command { lon, lat }
}

fn severity(a: LonAction) -> u8 {
    match a {
        LonAction::Accelerate => 0,
        LonAction::Keep => 1,
        LonAction::DecelerateGently => 2,
        LonAction::DecelerateStrongly => 3,
        LonAction::Stop => 4,
    }
}

fn from_agent(f: &SceneFeatures, slot: usize) -> LonAction {
    let a = &f.agents[slot * AGENT_FEATURES..(slot + 1) * AGENT_FEATURES];
    let (x, y) = (f64::from(a[0]) * 30.0, f64::from(a[1]) * 10.0);
    let vx = f64::from(a[4]) * 20.0;
    let length = f64::from(a[6]) * 5.0;
    let in_path = x > 0.0 && y.abs() < 2.5;
    if !in_path {
        return LonAction::Keep;
    }
    let gap = (x - length / 2.0 - 3.85).max(0.0);
    let closing = f.speed - vx;
    let ttc = if closing > 0.1 {
        gap / closing
    } else {
        f64::INFINITY
    };
    if ttc < 1.0 || (vx.abs() < 0.5 && gap < 2.0 * f.speed.max(2.0)) {
        LonAction::Stop
    } else if ttc < 3.0 || vx.abs() < 0.5 {
        LonAction::DecelerateStrongly
    } else {
        LonAction::DecelerateGently
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{features, synth};

    #[test]
    fn no_risk_keeps_and_the_route_sets_the_lateral_action() {
        let f = features::extract(&synth::generate(4, 0).unwrap()).unwrap();
        let c = decide(&f, Some(RouteCommand::ChangeLaneLeft), &[]);
        assert_eq!(
            c,
            Command {
                lon: LonAction::Keep,
                lat: LatAction::ChangeLeft
            }
        );
    }

    #[test]
    fn a_bound_stopped_obstacle_in_the_path_calls_for_hard_braking() {
        let scene = synth::generate(4, 4).unwrap(); // stopped obstacle
        let f = features::extract(&scene).unwrap();
        let slot = (0..MAX_AGENTS)
            .find(|&i| f.agent_mask[i] > 0.0 && f.agents[i * AGENT_FEATURES + 1].abs() < 0.05)
            .unwrap();
        let bound = RiskCue {
            risk_type: "StaticObstacleAhead".into(),
            source_slot: Some(slot),
        };
        let lon = decide(&f, None, &[bound]).lon;
        assert!(
            matches!(lon, LonAction::DecelerateStrongly | LonAction::Stop),
            "{lon:?}"
        );
        let unbound = RiskCue {
            risk_type: "StaticObstacleAhead".into(),
            source_slot: None,
        };
        assert_eq!(
            decide(&f, None, &[unbound]).lon,
            LonAction::DecelerateGently
        );
    }
}
