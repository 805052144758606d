//! The bundled synthetic scene generator: a straight three-lane road with a logged ego future, so
//! that the planner trains with no data at all. Scenarios: free cruising, a lead vehicle braking,
//! a cut-in from a neighbouring lane, an ego lane change, and a stopped obstacle ahead. The ego
//! (the "human" whose future is logged) drives an IDM car-follower with smooth lane changes.

use drkl_scene::{parse_scene, Scene, SceneError};
use serde_json::{json, Value};

use crate::rng::Rng;

/// Frames at 10 Hz: 2 s of history, the current frame, 5 s of logged future.
pub const DT_S: f64 = 0.1;
pub const HISTORY_FRAMES: usize = 20;
pub const FUTURE_FRAMES: usize = 50;
const LANE_WIDTH_M: f64 = 3.5;
const LANES: [f64; 3] = [-LANE_WIDTH_M, 0.0, LANE_WIDTH_M];
const EGO_LENGTH_M: f64 = 4.64;
const EGO_WIDTH_M: f64 = 2.176;

/// The scripted situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    Cruise,
    LeadBraking,
    CutIn,
    LaneChange,
    StoppedObstacle,
}

impl Scenario {
    pub const ALL: [Scenario; 5] = [
        Scenario::Cruise,
        Scenario::LeadBraking,
        Scenario::CutIn,
        Scenario::LaneChange,
        Scenario::StoppedObstacle,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Scenario::Cruise => "cruise",
            Scenario::LeadBraking => "lead_braking",
            Scenario::CutIn => "cut_in",
            Scenario::LaneChange => "lane_change",
            Scenario::StoppedObstacle => "stopped_obstacle",
        }
    }
}

/// A lateral move between lane centres with a half-cosine profile.
#[derive(Debug, Clone, Copy)]
struct LateralMove {
    start_s: f64,
    duration_s: f64,
    from_y: f64,
    to_y: f64,
}

impl LateralMove {
    fn y(&self, t: f64) -> (f64, f64) {
        let s = ((t - self.start_s) / self.duration_s).clamp(0.0, 1.0);
        let dy = self.to_y - self.from_y;
        let y = self.from_y + dy * (1.0 - (std::f64::consts::PI * s).cos()) / 2.0;
        let rate = if s > 0.0 && s < 1.0 {
            dy * std::f64::consts::PI * (std::f64::consts::PI * s).sin() / (2.0 * self.duration_s)
        } else {
            0.0
        };
        (y, rate)
    }
}

#[derive(Debug, Clone)]
struct Actor {
    category: &'static str,
    length: f64,
    width: f64,
    x: f64,
    y: f64,
    v: f64,
    /// Constant deceleration from this time on, until standstill.
    brake: Option<(f64, f64)>,
    lateral: Option<LateralMove>,
}

#[derive(Debug, Clone, Copy)]
struct Sample {
    x: f64,
    y: f64,
    heading: f64,
    vx: f64,
    vy: f64,
}

/// Generate the scene numbered `index` for `seed`; `index` cycles through the scenarios.
pub fn generate(seed: u64, index: usize) -> Result<Scene, SceneError> {
    let scenario = Scenario::ALL[index % Scenario::ALL.len()];
    let id = format!("synthetic-{seed}-{index:05}-{}", scenario.name());
    let mut rng = Rng::derived(seed, &id);
    let scene = build(&id, scenario, &mut rng);
    // Through the scene crate's parser, so generated scenes obey exactly what files must.
    parse_scene(&scene.to_string(), &id)
}

/// A batch of scenes: indices `0..count`.
pub fn generate_set(seed: u64, count: usize) -> Result<Vec<Scene>, SceneError> {
    (0..count).map(|i| generate(seed, i)).collect()
}

fn build(id: &str, scenario: Scenario, rng: &mut Rng) -> Value {
    let ego_lane = rng.below(LANES.len());
    let ego_y = LANES[ego_lane];
    let v0 = rng.range(6.0, 24.0);
    let mut desired = v0 + rng.range(-1.0, 4.0);
    let mut ego_lateral = None;
    let mut command = "follow_lane";
    let mut route_lane = ego_lane;
    let mut actors: Vec<Actor> = Vec::new();
    let car = |x: f64, y: f64, v: f64| Actor {
        category: "car",
        length: 4.5,
        width: 1.9,
        x,
        y,
        v,
        brake: None,
        lateral: None,
    };
    match scenario {
        Scenario::Cruise => {
            if rng.uniform() < 0.5 {
                // a lead at a comfortable gap
                actors.push(car(
                    v0 * rng.range(2.0, 3.5) + 8.0,
                    ego_y,
                    v0 + rng.range(-1.0, 2.0),
                ));
            }
        }
        Scenario::LeadBraking => {
            let mut lead = car(
                rng.range(15.0, 35.0) + v0 * 0.8,
                ego_y,
                v0 + rng.range(-1.5, 1.5),
            );
            lead.brake = Some((rng.range(1.0, 3.0), rng.range(2.0, 6.0)));
            if rng.uniform() < 0.3 {
                lead.category = "truck";
                lead.length = 9.0;
                lead.width = 2.5;
            }
            actors.push(lead);
        }
        Scenario::CutIn => {
            let from = LANES[neighbour_lane(ego_lane, rng)];
            let mut c = car(
                rng.range(6.0, 20.0),
                from,
                (v0 - rng.range(0.0, 4.0)).max(2.0),
            );
            c.lateral = Some(LateralMove {
                start_s: rng.range(1.6, 3.0),
                duration_s: rng.range(2.0, 3.0),
                from_y: from,
                to_y: ego_y,
            });
            actors.push(c);
        }
        Scenario::LaneChange => {
            let target = neighbour_lane(ego_lane, rng);
            command = if target > ego_lane {
                "change_lane_left"
            } else {
                "change_lane_right"
            };
            route_lane = target;
            ego_lateral = Some(LateralMove {
                start_s: rng.range(2.0, 2.6),
                duration_s: rng.range(3.5, 5.0),
                from_y: ego_y,
                to_y: LANES[target],
            });
        }
        Scenario::StoppedObstacle => {
            let x = rng.range(30.0, 70.0) + v0 * 1.5;
            let mut obstacle = car(x, ego_y, 0.0);
            if rng.uniform() < 0.5 {
                obstacle.category = "static_obstacle";
                obstacle.length = 2.0;
                obstacle.width = 2.0;
            }
            actors.push(obstacle);
            command = "follow_lane";
            desired = desired.max(v0);
        }
    }
    // Background traffic in the other lanes, never in the ego's path.
    for (lane, &y) in LANES.iter().enumerate() {
        if lane == ego_lane || lane == route_lane || rng.uniform() < 0.4 {
            continue;
        }
        let x = rng.range(-30.0, 60.0);
        if actors
            .iter()
            .any(|a| (a.y - y).abs() < 1.0 && (a.x - x).abs() < 12.0)
        {
            continue;
        }
        actors.push(car(x, y, (v0 + rng.range(-4.0, 4.0)).max(1.0)));
    }

    let frames = HISTORY_FRAMES + FUTURE_FRAMES + 1;
    let (ego_track, actor_tracks) = simulate(ego_y, v0, desired, ego_lateral, &mut actors, frames);

    let state = |f: usize, s: &Sample| json!({"frame": f, "position": [s.x, s.y], "heading": s.heading, "velocity": [s.vx, s.vy]});
    let ego_states: Vec<Value> = (0..=HISTORY_FRAMES)
        .map(|f| state(f, &ego_track[f]))
        .collect();
    let future: Vec<Value> = (HISTORY_FRAMES + 1..frames)
        .map(|f| {
            let s = &ego_track[f];
            json!({"t": f as f64 * DT_S, "position": [s.x, s.y], "heading": s.heading, "velocity": [s.vx, s.vy]})
        })
        .collect();
    let agents: Vec<Value> = actors
        .iter()
        .zip(&actor_tracks)
        .enumerate()
        .map(|(i, (a, track))| {
            json!({
                "id": i + 1,
                "category": a.category,
                "size": {"length": a.length, "width": a.width},
                "states": track.iter().enumerate().map(|(f, s)| state(f, s)).collect::<Vec<_>>(),
            })
        })
        .collect();
    let lanes: Vec<Value> = LANES
        .iter()
        .enumerate()
        .map(|(i, &y)| {
            let mut lane = json!({
                "id": format!("lane{i}"),
                "centerline": [[-150.0, y], [400.0, y]],
                "width": LANE_WIDTH_M,
                "speed_limit": 30.0,
            });
            if i + 1 < LANES.len() {
                lane["left"] = json!({"lane": format!("lane{}", i + 1), "same_direction": true});
            }
            if i > 0 {
                lane["right"] = json!({"lane": format!("lane{}", i - 1), "same_direction": true});
            }
            lane
        })
        .collect();
    json!({
        "version": 1,
        "id": id,
        "source": {"dataset": "synthetic", "note": scenario.name()},
        "frames": (0..frames).map(|f| json!({"id": f, "t": f as f64 * DT_S})).collect::<Vec<_>>(),
        "current_frame": HISTORY_FRAMES,
        "ego": {
            "size": {"length": EGO_LENGTH_M, "width": EGO_WIDTH_M},
            "states": ego_states,
            "future": future,
        },
        "agents": agents,
        "map": {"lanes": lanes},
        "route": {"command": command, "lanes": [format!("lane{route_lane}")]},
    })
}

/// A lane next to `lane`, picked at random when there are two.
fn neighbour_lane(lane: usize, rng: &mut Rng) -> usize {
    match lane {
        0 => 1,
        1 if rng.uniform() < 0.5 => 0,
        1 => 2,
        _ => lane - 1,
    }
}

/// Intelligent Driver Model acceleration.
fn idm(v: f64, desired: f64, gap: Option<(f64, f64)>) -> f64 {
    const A_MAX: f64 = 1.5;
    const B_COMF: f64 = 2.5;
    const S0: f64 = 2.5;
    const HEADWAY_S: f64 = 1.4;
    let free = 1.0 - (v / desired.max(1.0)).powi(4);
    let interaction = gap.map_or(0.0, |(s, lead_v)| {
        let s_star =
            S0 + (v * HEADWAY_S + v * (v - lead_v) / (2.0 * (A_MAX * B_COMF).sqrt())).max(0.0);
        (s_star / s.max(0.1)).powi(2)
    });
    (A_MAX * (free - interaction)).clamp(-8.0, A_MAX)
}

fn simulate(
    ego_y: f64,
    v0: f64,
    desired: f64,
    lateral: Option<LateralMove>,
    actors: &mut [Actor],
    frames: usize,
) -> (Vec<Sample>, Vec<Vec<Sample>>) {
    let (mut ex, mut ev) = (0.0, v0);
    let mut ego = Vec::with_capacity(frames);
    let mut tracks = vec![Vec::with_capacity(frames); actors.len()];
    for f in 0..frames {
        let t = f as f64 * DT_S;
        let (ey, ey_rate) = lateral.map_or((ego_y, 0.0), |m| m.y(t));
        let heading = ey_rate.atan2(ev.max(0.1));
        ego.push(Sample {
            x: ex,
            y: ey,
            heading: if ev < 0.1 { 0.0 } else { heading },
            vx: ev,
            vy: ey_rate,
        });
        let mut leader: Option<(f64, f64)> = None;
        for (a, track) in actors.iter_mut().zip(tracks.iter_mut()) {
            let (ay, ay_rate) = a.lateral.map_or((a.y, 0.0), |m| m.y(t));
            let heading = if a.v < 0.1 { 0.0 } else { ay_rate.atan2(a.v) };
            track.push(Sample {
                x: a.x,
                y: ay,
                heading,
                vx: a.v,
                vy: ay_rate,
            });
            let gap = a.x - ex - (a.length + EGO_LENGTH_M) / 2.0;
            let overlaps = (ay - ey).abs() < (a.width + EGO_WIDTH_M) / 2.0 + 0.3;
            if a.x > ex && overlaps && leader.is_none_or(|(g, _)| gap < g) {
                leader = Some((gap, a.v));
            }
            let acc = match a.brake {
                Some((start, decel)) if t >= start => -decel,
                _ => 0.0,
            };
            let nv = (a.v + acc * DT_S).max(0.0);
            a.x += (a.v + nv) / 2.0 * DT_S;
            a.v = nv;
        }
        let acc = idm(ev, desired, leader);
        let nv = (ev + acc * DT_S).max(0.0);
        ex += (ev + nv) / 2.0 * DT_S;
        ev = nv;
    }
    (ego, tracks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scenario_yields_a_valid_scene_with_a_logged_future() {
        for i in 0..10 {
            let s = generate(3, i).unwrap();
            assert_eq!(s.ego.future.len(), FUTURE_FRAMES);
            assert_eq!(s.frames.len(), HISTORY_FRAMES + FUTURE_FRAMES + 1);
        }
    }

    #[test]
    fn generation_is_deterministic() {
        assert_eq!(generate(11, 4).unwrap(), generate(11, 4).unwrap());
        assert_ne!(generate(11, 4).unwrap(), generate(12, 4).unwrap());
    }

    #[test]
    fn the_ego_stops_behind_a_stopped_obstacle_without_touching_it() {
        for i in (4..60).step_by(5) {
            let s = generate(5, i).unwrap();
            let obstacle = &s.agents[0];
            let ox = obstacle.states[0].position[0] - obstacle.size.length / 2.0;
            for p in &s.ego.future {
                assert!(
                    p.position[0] + EGO_LENGTH_M / 2.0 < ox,
                    "{}: ego reaches the obstacle",
                    s.id
                );
            }
        }
    }

    #[test]
    fn idm_brakes_for_a_close_slow_leader_and_accelerates_on_a_free_road() {
        assert!(idm(10.0, 15.0, None) > 0.0);
        assert!(idm(15.0, 15.0, Some((8.0, 5.0))) < -2.0);
    }
}
