//! Synthetic scenes with many participants, for benchmarks and for measuring the join
//! planner's statistics (`drkl statistics --synthetic N`) on the load the runtime targets
//! (30 agents × 5 frames). Deterministic: a seed names a scene.

use crate::format::*;

/// A deterministic pseudo-random stream (an LCG: no dependency, and the same on every machine).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn lane(
    id: &str,
    y: f64,
    left: Option<(&str, bool)>,
    right: Option<(&str, bool)>,
    reverse: bool,
) -> Lane {
    let (a, b) = if reverse {
        ([400.0, y], [-100.0, y])
    } else {
        ([-100.0, y], [400.0, y])
    };
    Lane {
        left: left.map(|(l, s)| Neighbour {
            lane: l.into(),
            same_direction: s,
        }),
        right: right.map(|(l, s)| Neighbour {
            lane: l.into(),
            same_direction: s,
        }),
        speed_limit: Some(13.9),
        ..Lane::new(id, vec![a, [150.0, y], b], 3.5)
    }
}

/// `agents` participants around the ego on a three-lane road with an oncoming lane, a
/// crosswalk and a signalised stop line, over 5 frames at 2 Hz; with 30 agents: 22 vehicles,
/// 4 pedestrians, 2 cyclists and 2 traffic cones. The same `seed` gives the same scene.
pub fn busy_road(seed: u64, agents: usize) -> Scene {
    let mut r = Lcg(seed.wrapping_add(1));
    let frames: Vec<Frame> = (0..5)
        .map(|i| Frame {
            id: i,
            t: i as f64 * 0.5,
        })
        .collect();
    let track = |x0: f64, y: f64, v: f64, a: f64, heading: f64| -> Vec<State> {
        (0..5)
            .map(|i| {
                let t = (i as f64 - 4.0) * 0.5;
                let s = v * t + 0.5 * a * t * t;
                let vi = (v + a * t).max(0.0);
                State {
                    frame: i,
                    position: [x0 + s * heading.cos(), y + s * heading.sin()],
                    heading,
                    velocity: [vi * heading.cos(), vi * heading.sin()],
                    acceleration: None,
                }
            })
            .collect()
    };
    let mut out = Vec::new();
    for i in 0..agents {
        let id = i as u64 + 1;
        let (category, size, states) = match i % 15 {
            0 | 1 => {
                let c = if i % 2 == 0 {
                    Category::Pedestrian
                } else {
                    Category::Bicycle
                };
                let (l, w) = if c == Category::Pedestrian {
                    (0.6, 0.6)
                } else {
                    (1.8, 0.6)
                };
                (
                    c,
                    Size {
                        length: l,
                        width: w,
                        height: Some(1.7),
                    },
                    track(
                        r.range(20.0, 120.0),
                        r.range(-3.0, 9.0),
                        r.range(0.5, 5.0),
                        0.0,
                        r.range(-3.1, 3.1),
                    ),
                )
            }
            2 if i < 20 => (
                Category::TrafficCone,
                Size {
                    length: 0.4,
                    width: 0.4,
                    height: Some(0.7),
                },
                track(r.range(30.0, 140.0), r.range(-1.0, 1.0), 0.0, 0.0, 0.0),
            ),
            _ => {
                let lane_y = [0.0, 3.5, -3.5, 7.0][i % 4];
                let heading = if lane_y == 7.0 {
                    std::f64::consts::PI
                } else {
                    0.0
                };
                let c = if i % 7 == 0 {
                    Category::Truck
                } else {
                    Category::Car
                };
                let size = if c == Category::Truck {
                    Size {
                        length: 10.0,
                        width: 2.5,
                        height: Some(3.5),
                    }
                } else {
                    Size {
                        length: 4.5,
                        width: 1.8,
                        height: Some(1.5),
                    }
                };
                (
                    c,
                    size,
                    track(
                        r.range(-40.0, 150.0),
                        lane_y + r.range(-0.4, 0.4),
                        r.range(3.0, 16.0),
                        r.range(-5.0, 1.0),
                        heading,
                    ),
                )
            }
        };
        out.push(AgentTrack {
            id,
            category,
            size,
            states,
        });
    }
    Scene {
        version: FORMAT_VERSION,
        id: format!("busy-road-{seed:04}"),
        source: Some(SourceInfo {
            dataset: "synthetic".into(),
            file: None,
            note: Some("drkl_scene::synthetic::busy_road".into()),
        }),
        frames,
        current_frame: 4,
        ego: EgoTrack {
            size: Size {
                length: 4.5,
                width: 1.8,
                height: Some(1.5),
            },
            states: track(0.0, 0.0, 12.0, 0.0, 0.0),
            future: vec![],
        },
        agents: out,
        map: Map {
            lanes: vec![
                lane("l0", 0.0, Some(("l1", true)), Some(("r1", true)), false),
                lane("l1", 3.5, Some(("o1", false)), Some(("l0", true)), false),
                lane("r1", -3.5, Some(("l0", true)), None, false),
                lane("o1", 7.0, Some(("l1", false)), None, true),
            ],
            crosswalks: vec![Crosswalk {
                id: "c1".into(),
                polygon: vec![[90.0, -6.0], [94.0, -6.0], [94.0, 9.0], [90.0, 9.0]],
            }],
            stop_lines: vec![StopLine {
                id: "s1".into(),
                lane: "l0".into(),
                points: [[88.0, -1.75], [88.0, 1.75]],
            }],
            traffic_lights: vec![TrafficLight {
                id: "t1".into(),
                lanes: vec!["l0".into()],
                position: None,
                states: (0..5)
                    .map(|f| LightState {
                        frame: f,
                        state: LightColor::Green,
                    })
                    .collect(),
            }],
            ..Map::default()
        },
        route: Some(Route {
            command: RouteCommand::FollowLane,
            lanes: vec!["l0".into()],
        }),
        driving_side: None,
    }
}
