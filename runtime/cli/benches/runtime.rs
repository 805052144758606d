//! The per-scene runtime path and batch throughput, printed as figures for BENCHMARKS.md:
//! adapter g (scene → IR facts), generated reasoner (closure with full provenance), evidence
//! extraction, on synthetic scenes of 30 agents × 5 frames; then `drkl batch` over 200 scene
//! files. Run: `cargo bench -p drkl --bench runtime`.

use drkl::commands::batch::batch;
use drkl::Pipeline;
use drkl_evidence::{extract, ExtractOptions, Naming};
use drkl_ir::closure::ProvenanceLevel;
use drkl_scene::*;
use std::time::Instant;

/// A deterministic pseudo-random stream (no dependency needed for a benchmark scene).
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
        id: id.into(),
        centerline: vec![a, [150.0, y], b],
        width: 3.5,
        left_boundary: None,
        right_boundary: None,
        successors: vec![],
        predecessors: vec![],
        left: left.map(|(l, s)| Neighbour {
            lane: l.into(),
            same_direction: s,
        }),
        right: right.map(|(l, s)| Neighbour {
            lane: l.into(),
            same_direction: s,
        }),
        speed_limit: Some(13.9),
        kind: LaneKind::Driving,
        intersection: None,
        turn: None,
        merges_into: None,
        yields_to: vec![],
    }
}

/// 30 agents (22 vehicles, 4 pedestrians, 2 cyclists, 2 static obstacles) around the ego on
/// a three-lane road with an oncoming lane, a crosswalk and a signalised stop line.
pub fn synthetic_scene(seed: u64, agents: usize) -> Scene {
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
        id: format!("bench-{seed:04}"),
        source: Some(SourceInfo {
            dataset: "synthetic".into(),
            file: None,
            note: Some("runtime benchmark".into()),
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
    }
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let p = Pipeline::generated();
    let rb = p.rule_base();
    let scenes: Vec<Scene> = (0..50)
        .map(|s| check(synthetic_scene(s, 30), "bench").expect("valid bench scene"))
        .collect();
    let (mut ta, mut tr, mut te, mut tt) = (vec![], vec![], vec![], vec![]);
    let (mut facts_n, mut closure_n, mut risks_n) = (0usize, 0usize, 0usize);
    for round in 0..6 {
        for s in &scenes {
            let t0 = Instant::now();
            let loaded = p.load(s, "bench").unwrap();
            let t1 = Instant::now();
            let closed = p.run(loaded, drkl::EVIDENCE_PROVENANCE, "bench");
            let t2 = Instant::now();
            let z = p.extract(&closed, &s.id);
            let t3 = Instant::now();
            if round > 0 {
                ta.push((t1 - t0).as_secs_f64() * 1e3);
                tr.push((t2 - t1).as_secs_f64() * 1e3);
                te.push((t3 - t2).as_secs_f64() * 1e3);
                tt.push((t3 - t0).as_secs_f64() * 1e3);
            }
            closure_n += closed.closure.len();
            risks_n += z.risks.len();
        }
    }
    let n = (scenes.len() * 6) as f64;
    for s in &scenes {
        facts_n += p.facts(s, "bench").unwrap().1.len();
    }
    println!(
        "per scene (30 agents x 5 frames, {} scenes x 5 timed rounds, median ms):",
        scenes.len()
    );
    println!(
        "  adapter g        {:8.3} ms   ({:.0} initial facts, straight into the engine)",
        median(ta),
        facts_n as f64 / scenes.len() as f64
    );
    println!(
        "  reasoner (FirstPerRule) {:8.3} ms   ({:.0} closure facts)",
        median(tr),
        closure_n as f64 / n
    );
    println!(
        "  evidence         {:8.3} ms   ({:.1} risk pairs)",
        median(te),
        risks_n as f64 / n
    );
    println!("  total            {:8.3} ms", median(tt));
    // The name-based path `Pipeline::reason` keeps for the prompt context: adapter g into
    // SceneFacts, then IR facts, then the engine.
    let mut t = vec![];
    for s in &scenes {
        let t0 = Instant::now();
        let (facts, ir, _) = p.facts(s, "bench").unwrap();
        let mut r = drkl_reasoner::Reasoner::new();
        for f in &ir {
            drkl_ir::closure::Engine::insert_fact(&mut r, f).unwrap();
        }
        t.push(t0.elapsed().as_secs_f64() * 1e3);
        let c = drkl_ir::closure::Engine::run(r, drkl::EVIDENCE_PROVENANCE);
        let z = extract(
            rb,
            &c,
            &Naming::from_facts(&facts),
            &s.id,
            &ExtractOptions::default(),
        );
        assert!(!z.events.is_empty());
    }
    println!(
        "  adapter g via SceneFacts + IR facts (Pipeline::reason) {:8.3} ms",
        median(t)
    );
    // The reasoner alone at each provenance level, interleaved in rotating order so that a
    // slow phase of a shared machine does not fall on one level.
    let levels = ProvenanceLevel::ALL;
    let mut t = vec![Vec::new(); levels.len()];
    for round in 0..3 {
        for (i, s) in scenes.iter().enumerate() {
            for k in 0..levels.len() {
                let l = (i + round + k) % levels.len();
                let loaded = p.load(s, "bench").unwrap();
                let t0 = Instant::now();
                let c = p.run(loaded, levels[l], "bench");
                t[l].push(t0.elapsed().as_secs_f64() * 1e3);
                assert!(!c.closure.is_empty());
            }
        }
    }
    for (level, t) in levels.iter().zip(t) {
        println!("  reasoner alone ({level:?}) {:8.3} ms", median(t));
    }

    let dir = std::env::temp_dir().join(format!("drkl-bench-{}", std::process::id()));
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let files: Vec<_> = (0..200)
        .map(|i| {
            let f = input.join(format!("s{i:03}.json"));
            std::fs::write(&f, to_json(&synthetic_scene(1000 + i, 30))).unwrap();
            f
        })
        .collect();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = dir.join(format!("out{threads}"));
        std::fs::create_dir_all(&out).unwrap();
        let bar = indicatif::ProgressBar::hidden();
        let summary = pool.install(|| batch(&p, &files, &out, &bar));
        assert_eq!(summary.ok, files.len());
        println!(
            "batch: {} scene files (read + validate + reason + write), {threads} thread(s): {:.2} s, {:.0} scenes/s",
            files.len(),
            summary.seconds,
            summary.scenes_per_second
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
