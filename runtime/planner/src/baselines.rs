//! Non-learned baselines for the planning table: constant velocity (the devkit's baseline) and
//! an IDM-style car follower that keeps the lane and brakes for the nearest in-path agent.

use drkl_metrics::Pose;

use crate::features::{SceneFeatures, AGENT_FEATURES, MAX_AGENTS, WAYPOINTS, WAYPOINT_DT_S};

/// Base-link waypoints `[WAYPOINTS]` at 0.5 s in the ego frame.
pub fn constant_velocity(f: &SceneFeatures) -> Vec<Pose> {
    (1..=WAYPOINTS)
        .map(|k| Pose::new(f.speed * k as f64 * WAYPOINT_DT_S, 0.0, 0.0))
        .collect()
}

/// IDM along the current heading; the leader is the nearest agent whose centre lies within
/// 1.8 m of the ego's path at each step (from the agents' futures).
pub fn idm(f: &SceneFeatures) -> Vec<Pose> {
    const A_MAX: f64 = 1.5;
    const B: f64 = 2.5;
    const S0: f64 = 2.5;
    const HEADWAY_S: f64 = 1.4;
    const SUBSTEPS: usize = 5;
    let desired = (f.speed * 1.1).max(8.0);
    let (mut x, mut v) = (0.0f64, f.speed);
    let dt = WAYPOINT_DT_S / SUBSTEPS as f64;
    let mut out = Vec::with_capacity(WAYPOINTS);
    for k in 0..WAYPOINTS {
        for _ in 0..SUBSTEPS {
            let leader = (0..MAX_AGENTS)
                .filter(|&i| f.agent_mask[i] > 0.0)
                .filter_map(|i| {
                    let ax = f64::from(f.agent_future[(i * WAYPOINTS + k) * 2]);
                    let ay = f64::from(f.agent_future[(i * WAYPOINTS + k) * 2 + 1]);
                    let length = f64::from(f.agents[i * AGENT_FEATURES + 6]) * 5.0;
                    let prev_x = if k == 0 {
                        f64::from(f.agents[i * AGENT_FEATURES]) * 30.0
                    } else {
                        f64::from(f.agent_future[(i * WAYPOINTS + k - 1) * 2])
                    };
                    let lead_v = (ax - prev_x) / WAYPOINT_DT_S;
                    (ay.abs() < 1.8 && ax > x).then_some((ax - x - length / 2.0 - 3.85, lead_v))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let free = 1.0 - (v / desired).powi(4);
            let inter = leader.map_or(0.0, |(s, lv)| {
                let s_star =
                    S0 + (v * HEADWAY_S + v * (v - lv) / (2.0 * (A_MAX * B).sqrt())).max(0.0);
                (s_star / s.max(0.1)).powi(2)
            });
            let a = (A_MAX * (free - inter)).clamp(-8.0, A_MAX);
            let nv = (v + a * dt).max(0.0);
            x += (v + nv) / 2.0 * dt;
            v = nv;
        }
        out.push(Pose::new(x, 0.0, 0.0));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{features, synth};

    #[test]
    fn constant_velocity_extrapolates_the_current_speed() {
        let f = features::extract(&synth::generate(1, 0).unwrap()).unwrap();
        let cv = constant_velocity(&f);
        assert!((cv[9].x - 5.0 * f.speed).abs() < 1e-9);
    }

    #[test]
    fn idm_stops_short_of_a_stopped_obstacle() {
        // scenario 4 is the stopped obstacle
        let scene = synth::generate(1, 4).unwrap();
        let f = features::extract(&scene).unwrap();
        let plan = idm(&f);
        let cv = constant_velocity(&f);
        assert!(plan[9].x < cv[9].x, "IDM slows down");
        let obstacle = (0..MAX_AGENTS)
            .filter(|&i| f.agent_mask[i] > 0.0 && f.agents[i * AGENT_FEATURES + 1].abs() < 0.05)
            .map(|i| f64::from(f.agents[i * AGENT_FEATURES]) * 30.0)
            .fold(f64::INFINITY, f64::min);
        assert!(
            plan[9].x + 3.85 < obstacle - 1.0,
            "{} vs {obstacle}",
            plan[9].x
        );
    }
}
