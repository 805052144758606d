//! Meta-action labels read off a logged future: the decision a driver who drove that future
//! would state. They supply d_s for training scenes (through the VLM's fallback embedding) and
//! the command the command-consistency loss holds the plan to.
//!
//! Thresholds (ego frame, 5 s horizon): lateral end offset |y| < 0.8 m keeps the lane, up to 2 m
//! is a nudge, beyond a lane change (left is +y). Longitudinal: end speed < 0.5 m/s is a stop;
//! mean acceleration < −2 m/s² decelerates strongly, < −0.5 gently, > 0.5 accelerates, else keep.

use drkl_vlm::vocab::{LatAction, LonAction};

use crate::features::{POSE_DIMS, WAYPOINTS, WAYPOINT_DT_S};

const KEEP_LANE_M: f64 = 0.8;
const NUDGE_M: f64 = 2.0;

pub fn lon_label(current_speed: f64, target: &[f32]) -> LonAction {
    let last = |k: usize, d: usize| f64::from(target[k * POSE_DIMS + d]);
    let n = WAYPOINTS - 1;
    let end_speed =
        (last(n, 0) - last(n - 1, 0)).hypot(last(n, 1) - last(n - 1, 1)) / WAYPOINT_DT_S;
    let mean_accel = (end_speed - current_speed) / (WAYPOINTS as f64 * WAYPOINT_DT_S);
    if end_speed < 0.5 {
        LonAction::Stop
    } else if mean_accel < -2.0 {
        LonAction::DecelerateStrongly
    } else if mean_accel < -0.5 {
        LonAction::DecelerateGently
    } else if mean_accel > 0.5 {
        LonAction::Accelerate
    } else {
        LonAction::Keep
    }
}

pub fn lat_label(target: &[f32]) -> LatAction {
    let y = f64::from(target[(WAYPOINTS - 1) * POSE_DIMS + 1]);
    match y {
        _ if y.abs() < KEEP_LANE_M => LatAction::KeepLane,
        _ if y.abs() < NUDGE_M && y > 0.0 => LatAction::NudgeLeft,
        _ if y.abs() < NUDGE_M => LatAction::NudgeRight,
        _ if y > 0.0 => LatAction::ChangeLeft,
        _ => LatAction::ChangeRight,
    }
}

/// The terminal lateral interval (m, ego frame) a lateral command asks for; the
/// command-consistency loss penalises the plan's end offset outside it.
pub fn lateral_interval(lat: LatAction) -> (f32, f32) {
    let (k, n) = (KEEP_LANE_M as f32, NUDGE_M as f32);
    match lat {
        LatAction::KeepLane => (-k, k),
        LatAction::NudgeLeft => (k, n),
        LatAction::NudgeRight => (-n, -k),
        LatAction::ChangeLeft => (n, 6.0),
        LatAction::ChangeRight => (-6.0, -n),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(f: impl Fn(f64) -> (f64, f64)) -> Vec<f32> {
        (1..=WAYPOINTS)
            .flat_map(|k| {
                let (x, y) = f(k as f64 * WAYPOINT_DT_S);
                [x as f32, y as f32, 0.0]
            })
            .collect()
    }

    #[test]
    fn labels_follow_the_thresholds() {
        assert_eq!(lon_label(10.0, &traj(|t| (10.0 * t, 0.0))), LonAction::Keep);
        assert_eq!(
            lon_label(10.0, &traj(|t| (10.0 * t + 0.3 * t * t, 0.0))),
            LonAction::Accelerate
        );
        // 10 → 0 m/s over 4 s then standing: a stop
        assert_eq!(
            lon_label(
                10.0,
                &traj(|t| (
                    if t < 4.0 {
                        10.0 * t - 1.25 * t * t
                    } else {
                        20.0
                    },
                    0.0
                ))
            ),
            LonAction::Stop
        );
        // end speed ≈ 20 − 2.4·4.75 = 8.6 m/s: mean −2.28 m/s²
        assert_eq!(
            lon_label(20.0, &traj(|t| (20.0 * t - 1.2 * t * t, 0.0))),
            LonAction::DecelerateStrongly
        );
        assert_eq!(
            lon_label(10.0, &traj(|t| (10.0 * t - 0.3 * t * t, 0.0))),
            LonAction::DecelerateGently
        );
        assert_eq!(
            lat_label(&traj(|t| (10.0 * t, 0.7 * t))),
            LatAction::ChangeLeft
        );
        assert_eq!(
            lat_label(&traj(|t| (10.0 * t, -0.3 * t))),
            LatAction::NudgeRight
        );
        assert_eq!(lat_label(&traj(|t| (10.0 * t, 0.1))), LatAction::KeepLane);
        let (lo, hi) = lateral_interval(LatAction::ChangeLeft);
        assert!(lo > 0.0 && hi > lo);
    }
}
