//! The planner's inputs for one scene, in the current base-link frame: the BEV raster, agent
//! tokens, the ego history, the agents' futures (for the collision loss) and, when the scene has
//! a logged future, the target waypoints.

use drkl_metrics::Pose;
use drkl_scene::{Category, Scene};

use crate::bev::{rasterize, BEV_CELLS};
use crate::track::{centre_to_base_link, ego_current, ego_timeline, interpolate, timed_states};

/// Waypoints the denoiser works on: 10 at 0.5 s (t = 0.5 … 5 s).
pub const WAYPOINTS: usize = 10;
pub const WAYPOINT_DT_S: f64 = 0.5;
/// Values per waypoint: x, y, yaw.
pub const POSE_DIMS: usize = 3;
/// Agents kept, nearest first.
pub const MAX_AGENTS: usize = 16;
pub const AGENT_FEATURES: usize = 11;
/// Ego history: states at −2.0, −1.5, …, 0 s, five values each, plus speed and acceleration.
pub const HISTORY_STEPS: usize = 5;
pub const EGO_FEATURES: usize = HISTORY_STEPS * 5 + 2;
/// Agents further than this are not encoded.
const AGENT_RANGE_M: f64 = 60.0;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FeatureError {
    #[error("scene `{0}`: the ego has no state at the current frame")]
    NoCurrentState(String),
}

/// Everything the model and the loss read about one scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneFeatures {
    pub id: String,
    /// Current base-link pose in the map frame (the plan's origin).
    pub origin: Pose,
    pub speed: f64,
    /// BEV raster, channel-major `[C, H, W]`.
    pub bev: Vec<f32>,
    /// `[MAX_AGENTS, AGENT_FEATURES]`, zero rows for absent agents.
    pub agents: Vec<f32>,
    /// 1 for present agents, 0 for padding.
    pub agent_mask: Vec<f32>,
    /// The scene's agent id in each present slot, in slot order.
    pub agent_ids: Vec<u64>,
    /// Agent centres at the waypoint times, `[MAX_AGENTS, WAYPOINTS, 2]`, ego frame (logged when the
    /// scene has them, constant velocity otherwise).
    pub agent_future: Vec<f32>,
    pub ego_history: Vec<f32>,
    /// Logged ego future as base-link waypoints `[WAYPOINTS, 3]`, when the scene has 5 s of it.
    pub target: Option<Vec<f32>>,
    /// Distance (m) from the ego to the nearest dynamic agent now; drives the proximity weight.
    pub nearest_agent_m: f32,
}

/// One agent as encoded, before the nearest-first cut.
struct EncodedAgent {
    dist: f64,
    feats: Vec<f32>,
    future: Vec<f32>,
    is_static: bool,
    id: u64,
}

fn category_onehot(c: Category) -> [f32; 3] {
    use Category::*;
    match c {
        Pedestrian | Bicycle | Animal => [0.0, 1.0, 0.0],
        _ if c.is_static() => [0.0, 0.0, 1.0],
        _ => [1.0, 0.0, 0.0],
    }
}

pub fn extract(scene: &Scene) -> Result<SceneFeatures, FeatureError> {
    let now = ego_current(scene).ok_or_else(|| FeatureError::NoCurrentState(scene.id.clone()))?;
    let origin = centre_to_base_link(&now.pose);
    let (s, c) = origin.yaw.sin_cos();
    let to_ego_vel = |vx: f64, vy: f64| (c * vx + s * vy, -s * vx + c * vy);
    let speed = now.vx.hypot(now.vy);

    // Agents, nearest first.
    let mut present: Vec<EncodedAgent> = Vec::new();
    for agent in &scene.agents {
        let track = timed_states(scene, &agent.states);
        let Some(st) = interpolate(&track, now.t, 0.05) else {
            continue;
        };
        let rel = origin.relative(&st.pose);
        let dist = rel.x.hypot(rel.y);
        if dist > AGENT_RANGE_M {
            continue;
        }
        let (vx, vy) = to_ego_vel(st.vx, st.vy);
        let onehot = category_onehot(agent.category);
        let feats = vec![
            (rel.x / 30.0) as f32,
            (rel.y / 10.0) as f32,
            rel.yaw.cos() as f32,
            rel.yaw.sin() as f32,
            (vx / 20.0) as f32,
            (vy / 20.0) as f32,
            (agent.size.length / 5.0) as f32,
            (agent.size.width / 3.0) as f32,
            onehot[0],
            onehot[1],
            onehot[2],
        ];
        let mut future = Vec::with_capacity(WAYPOINTS * 2);
        for k in 1..=WAYPOINTS {
            let t = now.t + k as f64 * WAYPOINT_DT_S;
            let p = match interpolate(&track, t, 0.05) {
                Some(f) => f.pose,
                None => Pose::new(
                    st.pose.x + st.vx * (t - now.t),
                    st.pose.y + st.vy * (t - now.t),
                    st.pose.yaw,
                ),
            };
            let r = origin.relative(&p);
            future.extend([r.x as f32, r.y as f32]);
        }
        present.push(EncodedAgent {
            dist,
            feats,
            future,
            is_static: agent.category.is_static(),
            id: agent.id,
        });
    }
    present.sort_by(|a, b| a.dist.total_cmp(&b.dist));
    present.truncate(MAX_AGENTS);
    let nearest_agent_m = present
        .iter()
        .filter(|p| !p.is_static)
        .map(|p| p.dist as f32)
        .fold(f32::INFINITY, f32::min);
    let agent_ids = present.iter().map(|p| p.id).collect();
    let mut agents = vec![0.0; MAX_AGENTS * AGENT_FEATURES];
    let mut agent_mask = vec![0.0; MAX_AGENTS];
    let mut agent_future = vec![0.0; MAX_AGENTS * WAYPOINTS * 2];
    for (i, a) in present.iter().enumerate() {
        agents[i * AGENT_FEATURES..(i + 1) * AGENT_FEATURES].copy_from_slice(&a.feats);
        agent_future[i * WAYPOINTS * 2..(i + 1) * WAYPOINTS * 2].copy_from_slice(&a.future);
        agent_mask[i] = 1.0;
    }

    // Ego history and target from the ego timeline (base-link poses).
    let timeline = ego_timeline(scene);
    let mut ego_history = Vec::with_capacity(EGO_FEATURES);
    let observed = timed_states(scene, &scene.ego.states);
    for k in (0..HISTORY_STEPS).rev() {
        let t = now.t - k as f64 * WAYPOINT_DT_S;
        let st = interpolate(&observed, t, f64::INFINITY).unwrap_or(now);
        let r = origin.relative(&centre_to_base_link(&st.pose));
        let (vx, _) = to_ego_vel(st.vx, st.vy);
        ego_history.extend([
            (r.x / 20.0) as f32,
            (r.y / 5.0) as f32,
            r.yaw.cos() as f32,
            r.yaw.sin() as f32,
            (vx / 20.0) as f32,
        ]);
    }
    let past = interpolate(&observed, now.t - WAYPOINT_DT_S, f64::INFINITY).unwrap_or(now);
    let accel = (speed - past.vx.hypot(past.vy)) / WAYPOINT_DT_S;
    ego_history.extend([(speed / 20.0) as f32, (accel / 4.0) as f32]);

    let horizon = WAYPOINTS as f64 * WAYPOINT_DT_S;
    let target = (timeline
        .last()
        .is_some_and(|l| l.t >= now.t + horizon - 0.05))
    .then(|| {
        (1..=WAYPOINTS)
            .flat_map(|k| {
                let st =
                    interpolate(&timeline, now.t + k as f64 * WAYPOINT_DT_S, 0.05).unwrap_or(now);
                let r = origin.relative(&centre_to_base_link(&st.pose));
                [r.x as f32, r.y as f32, r.yaw as f32]
            })
            .collect()
    });

    let bev = rasterize(scene, &origin, now.t);
    debug_assert_eq!(bev.len(), BEV_CELLS);
    Ok(SceneFeatures {
        id: scene.id.clone(),
        origin,
        speed,
        bev,
        agents,
        agent_mask,
        agent_ids,
        agent_future,
        ego_history,
        target,
        nearest_agent_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;

    #[test]
    fn synthetic_features_have_the_documented_shapes() {
        let scene = synth::generate(2, 1).unwrap();
        let f = extract(&scene).unwrap();
        assert_eq!(f.agents.len(), MAX_AGENTS * AGENT_FEATURES);
        assert_eq!(f.agent_future.len(), MAX_AGENTS * WAYPOINTS * 2);
        assert_eq!(f.ego_history.len(), EGO_FEATURES);
        let target = f.target.unwrap();
        assert_eq!(target.len(), WAYPOINTS * POSE_DIMS);
        // The ego drives forward along its heading: the last waypoint is ahead, the first past 0.
        assert!(target[0] > 0.0 && target[27] > target[0]);
        // The lead agent is encoded in the ego lane ahead.
        let lead = (0..MAX_AGENTS).find(|&i| {
            let a = &f.agents[i * AGENT_FEATURES..];
            f.agent_mask[i] == 1.0 && a[0] > 0.0 && (a[1] * 10.0).abs() < 0.5
        });
        assert!(lead.is_some());
    }
}
