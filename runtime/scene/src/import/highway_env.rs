//! highway-env logs (JSON lines written by `tools/highway_env/export.py`) → scenes.
//!
//! A log is one simulation run: a header with the road's lanes, then one record per policy
//! step. Each scene takes one step as its current frame, the earlier steps as history and the
//! ego's later steps as its logged future.

use crate::error::SceneError;
use crate::format::*;
use crate::import::StepOptions;
use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    format: String,
    version: u32,
    env: String,
    seed: i64,
    dt: f64,
    lanes: Vec<LogLane>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LogLane {
    id: String,
    centerline: Vec<Point>,
    width: f64,
    speed_limit: Option<f64>,
    successors: Vec<String>,
    predecessors: Vec<String>,
    left: Option<String>,
    right: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Step {
    step: i64,
    t: f64,
    ego_id: u64,
    vehicles: Vec<LogVehicle>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LogVehicle {
    id: u64,
    category: Category,
    length: f64,
    width: f64,
    position: Point,
    heading: f64,
    velocity: Point,
    #[allow(dead_code)]
    lane: Option<String>,
    #[allow(dead_code)]
    crashed: bool,
}

/// The ego's record in a step.
fn ego_of(s: &Step) -> Option<&LogVehicle> {
    s.vehicles.iter().find(|v| v.id == s.ego_id)
}

fn parse_line<'a, T: Deserialize<'a>>(
    line: &'a str,
    file: &str,
    n: usize,
) -> Result<T, SceneError> {
    let de = &mut serde_json::Deserializer::from_str(line);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        SceneError::import(
            file,
            crate::io::place(&format!("line {n}"), &path),
            e.into_inner().to_string(),
        )
    })
}

/// Reads a log and returns its scenes.
pub fn import_highway_env(
    text: &str,
    file: &str,
    opts: &StepOptions,
) -> Result<Vec<Scene>, SceneError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, first)) = lines.next() else {
        return Err(SceneError::import(file, "line 1", "the log is empty"));
    };
    let header: Header = parse_line(first, file, 1)?;
    if header.format != "drkl-highway-env-log" || header.version != 1 {
        return Err(SceneError::import(
            file,
            "line 1",
            format!(
                "not a version-1 drkl highway-env log (format `{}`, version {}); write it with tools/highway_env/export.py",
                header.format, header.version
            ),
        ));
    }
    let mut steps: Vec<Step> = Vec::new();
    for (i, line) in lines {
        let s: Step = parse_line(line, file, i + 1)?;
        if steps.last().is_some_and(|p| s.step <= p.step) {
            return Err(SceneError::import(
                file,
                format!("line {}", i + 1),
                format!(
                    "step {} does not follow step {}",
                    s.step,
                    steps.last().unwrap().step
                ),
            ));
        }
        steps.push(s);
    }
    if steps.is_empty() {
        return Err(SceneError::import(file, "line 2", "the log has no steps"));
    }
    let map = Map {
        lanes: header
            .lanes
            .iter()
            .map(|l| Lane {
                successors: l.successors.clone(),
                predecessors: l.predecessors.clone(),
                left: l.left.clone().map(|lane| Neighbour {
                    lane,
                    same_direction: true,
                }),
                right: l.right.clone().map(|lane| Neighbour {
                    lane,
                    same_direction: true,
                }),
                speed_limit: l.speed_limit,
                ..Lane::new(l.id.clone(), l.centerline.clone(), l.width)
            })
            .collect(),
        ..Map::default()
    };
    let history = (2.0 / header.dt).round().max(0.0) as usize;
    let first_idx = history.min(steps.len() - 1);
    let currents: Vec<usize> = match (opts.at, opts.every) {
        (Some(at), _) => vec![steps.iter().position(|s| s.step == at).ok_or_else(|| {
            SceneError::import(
                file,
                "--at",
                format!(
                    "the log has no step {at} (steps {}..={})",
                    steps[0].step,
                    steps.last().unwrap().step
                ),
            )
        })?],
        (None, Some(every)) => (first_idx..steps.len()).step_by(every.max(1)).collect(),
        (None, None) => vec![first_idx],
    };
    let stem = std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "highway".into());
    currents
        .into_iter()
        .map(|c| {
            let cur = &steps[c];
            let window = &steps[c.saturating_sub(history)..=c];
            let state = |v: &LogVehicle, step: i64| State {
                frame: step,
                position: v.position,
                heading: v.heading,
                velocity: v.velocity,
                acceleration: None,
            };
            let ego_now = ego_of(cur).ok_or_else(|| {
                SceneError::import(
                    file,
                    format!("step {}", cur.step),
                    format!("no vehicle has the ego id {}", cur.ego_id),
                )
            })?;
            let mut agents: Vec<AgentTrack> = Vec::new();
            for s in window {
                for v in s.vehicles.iter().filter(|v| v.id != s.ego_id) {
                    match agents.iter_mut().find(|a| a.id == v.id) {
                        Some(a) => a.states.push(state(v, s.step)),
                        None => agents.push(AgentTrack {
                            id: v.id,
                            category: v.category,
                            size: Size {
                                length: v.length,
                                width: v.width,
                                height: None,
                            },
                            states: vec![state(v, s.step)],
                        }),
                    }
                }
            }
            let scene = Scene {
                version: FORMAT_VERSION,
                // highway-env simulates right-hand traffic only: the default.
                driving_side: None,
                id: format!("{stem}-{:04}", cur.step),
                source: Some(SourceInfo {
                    dataset: "highway-env".into(),
                    file: Some(file.to_string()),
                    note: Some(format!(
                        "{} seed {}, step {}",
                        header.env, header.seed, cur.step
                    )),
                }),
                frames: window
                    .iter()
                    .map(|s| Frame { id: s.step, t: s.t })
                    .collect(),
                current_frame: cur.step,
                ego: EgoTrack {
                    size: Size {
                        length: ego_now.length,
                        width: ego_now.width,
                        height: None,
                    },
                    states: window
                        .iter()
                        .filter_map(|s| ego_of(s).map(|v| state(v, s.step)))
                        .collect(),
                    future: steps[c + 1..]
                        .iter()
                        .filter_map(|s| {
                            ego_of(s).map(|v| FuturePose {
                                t: s.t,
                                position: v.position,
                                heading: v.heading,
                                velocity: Some(v.velocity),
                            })
                        })
                        .collect(),
                },
                agents,
                map: map.clone(),
                // highway-env has no navigation command.
                route: None,
            };
            crate::io::check(scene, file)
        })
        .collect()
}
