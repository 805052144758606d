//! Reading poses out of a scene: state interpolation in time and the base-link convention.
//!
//! Scenes give footprint centres; the planner and the metrics use the devkit's base-link pose
//! (rear axle), which sits l/2 − 0.79 m behind the centre of the 4.640-m ego box.

use drkl_metrics::clip::{EGO_LENGTH_M, EGO_REAR_OVERHANG_M};
use drkl_metrics::trajectory::{unwrap_angles, wrap_to_pi};
use drkl_metrics::Pose;
use drkl_scene::{Scene, State};

/// Centre-to-rear-axle distance of the ego box.
pub const BASE_LINK_OFFSET_M: f64 = EGO_LENGTH_M / 2.0 - EGO_REAR_OVERHANG_M;

/// A timed pose with its velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedState {
    pub t: f64,
    pub pose: Pose,
    pub vx: f64,
    pub vy: f64,
}

pub fn centre_to_base_link(p: &Pose) -> Pose {
    Pose::new(
        p.x - BASE_LINK_OFFSET_M * p.yaw.cos(),
        p.y - BASE_LINK_OFFSET_M * p.yaw.sin(),
        p.yaw,
    )
}

pub fn base_link_to_centre(p: &Pose) -> Pose {
    Pose::new(
        p.x + BASE_LINK_OFFSET_M * p.yaw.cos(),
        p.y + BASE_LINK_OFFSET_M * p.yaw.sin(),
        p.yaw,
    )
}

/// The timed states of a track, in time order (states whose frame is unknown are dropped).
pub fn timed_states(scene: &Scene, states: &[State]) -> Vec<TimedState> {
    let mut out: Vec<TimedState> = states
        .iter()
        .filter_map(|s| {
            scene.frame(s.frame).map(|f| TimedState {
                t: f.t,
                pose: Pose::new(s.position[0], s.position[1], s.heading),
                vx: s.velocity[0],
                vy: s.velocity[1],
            })
        })
        .collect();
    out.sort_by(|a, b| a.t.total_cmp(&b.t));
    out
}

/// The ego's observed states followed by its logged future (centre poses).
pub fn ego_timeline(scene: &Scene) -> Vec<TimedState> {
    let mut out = timed_states(scene, &scene.ego.states);
    let last_t = out.last().map_or(f64::NEG_INFINITY, |s| s.t);
    for p in &scene.ego.future {
        if p.t > last_t {
            let v = p.velocity.unwrap_or([f64::NAN, f64::NAN]);
            out.push(TimedState {
                t: p.t,
                pose: Pose::new(p.position[0], p.position[1], p.heading),
                vx: v[0],
                vy: v[1],
            });
        }
    }
    out
}

/// Linear interpolation at `t`; `None` outside the covered span (beyond `tolerance_s`).
pub fn interpolate(track: &[TimedState], t: f64, tolerance_s: f64) -> Option<TimedState> {
    let first = track.first()?;
    let last = track.last()?;
    if t < first.t - tolerance_s || t > last.t + tolerance_s {
        return None;
    }
    if t <= first.t {
        return Some(*first);
    }
    if t >= last.t {
        return Some(*last);
    }
    let k = track.partition_point(|s| s.t <= t) - 1;
    let (a, b) = (&track[k], &track[k + 1]);
    let u = if b.t > a.t {
        (t - a.t) / (b.t - a.t)
    } else {
        1.0
    };
    let yaws = unwrap_angles(&[a.pose.yaw, b.pose.yaw]);
    let lerp = |p: f64, q: f64| p + (q - p) * u;
    let vel = |p: f64, q: f64| if q.is_finite() { lerp(p, q) } else { p };
    Some(TimedState {
        t,
        pose: Pose::new(
            lerp(a.pose.x, b.pose.x),
            lerp(a.pose.y, b.pose.y),
            wrap_to_pi(lerp(yaws[0], yaws[1])),
        ),
        vx: vel(a.vx, b.vx),
        vy: vel(a.vy, b.vy),
    })
}

/// The ego's current state (centre pose), when the scene has one.
pub fn ego_current(scene: &Scene) -> Option<TimedState> {
    let t = scene.frame(scene.current_frame)?.t;
    let st = scene
        .ego
        .states
        .iter()
        .find(|s| s.frame == scene.current_frame)?;
    Some(TimedState {
        t,
        pose: Pose::new(st.position[0], st.position[1], st.heading),
        vx: st.velocity[0],
        vy: st.velocity[1],
    })
}

/// The devkit's category strings, so the metrics classify scene categories as it does.
pub fn devkit_category(c: drkl_scene::Category) -> &'static str {
    use drkl_scene::Category::*;
    match c {
        Car => "vehicle.car",
        Truck => "vehicle.truck",
        Bus => "vehicle.bus",
        Motorcycle => "vehicle.motorcycle",
        Bicycle => "bicycle",
        Pedestrian => "pedestrian",
        Vehicle => "vehicle",
        Animal => "animal",
        StaticObstacle => "generic_object",
        TrafficCone => "traffic_cone",
        Barrier => "barrier",
        ConstructionSign => "czone_sign",
    }
}
