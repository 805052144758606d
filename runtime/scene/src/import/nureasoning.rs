//! nuReasoning clips → scenes. The devkit stores a clip as Python pickles (`nuReasoningClip`
//! with per-frame `ego_state` and `annotations` pickles and a map pickle);
//! `tools/nureasoning/export.py` writes one JSON document per clip that mirrors those classes
//! field by field, with the per-frame pickles and the map inlined.
//!
//! The devkit's map has no lane topology: successors are found geometrically (a lane or
//! connector whose start lies within 1.5 m of another's end, in a similar direction) and
//! neighbours from `lane_group` and `lane_index`.

use crate::error::SceneError;
use crate::format::*;
use crate::import::StepOptions;
use serde::Deserialize;
use std::collections::BTreeMap;

/// The driving side of a nuPlan / nuReasoning location: Singapore (`sg-one-north`) drives on
/// the left, the US cities (`us-ma-boston`, `us-nv-las-vegas-strip`, `us-pa-pittsburgh-hazelwood`)
/// on the right; an unknown location states none (right by default).
pub fn driving_side_of_location(location: &str) -> Option<DrivingSide> {
    let l = location.trim().to_ascii_lowercase();
    if l.starts_with("sg-") || l.contains("singapore") {
        Some(DrivingSide::Left)
    } else if l.starts_with("us-")
        || ["boston", "pittsburgh", "las-vegas", "las_vegas"]
            .iter()
            .any(|c| l.contains(c))
    {
        Some(DrivingSide::Right)
    } else {
        None
    }
}

#[derive(Deserialize)]
struct Clip {
    clip_token: String,
    /// The nuPlan location the clip was recorded in (`sg-one-north`, `us-ma-boston`, ...).
    #[serde(default)]
    clip_location: Option<String>,
    #[serde(default)]
    scenario_type: Option<String>,
    #[serde(default)]
    frame_rate_hz: Option<f64>,
    map: StaticMap,
    frames: Vec<ClipFrame>,
}

#[derive(Deserialize, Default)]
struct StaticMap {
    #[serde(default)]
    lanes: Vec<MapLane>,
    #[serde(default)]
    crosswalks: Vec<Area>,
    #[serde(default)]
    intersections: Vec<Area>,
    #[serde(default)]
    stop_polygons: Vec<Area>,
    #[serde(default)]
    lane_connectors: Vec<Connector>,
}

#[derive(Deserialize)]
struct MapLane {
    id: i64,
    polygon: Vec<Vec<f64>>,
    #[serde(default)]
    lane_group: Option<i64>,
    #[serde(default)]
    lane_index: Option<i64>,
    #[serde(default)]
    speed_limit: Option<f64>,
    #[serde(default)]
    centerline: Option<Vec<Vec<f64>>>,
}

#[derive(Deserialize)]
struct Connector {
    id: i64,
    geometry: Vec<Vec<f64>>,
    #[serde(default)]
    intersection_id: Option<i64>,
    #[serde(default)]
    speed_limit: Option<f64>,
}

#[derive(Deserialize)]
struct Area {
    id: i64,
    geometry: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct ClipFrame {
    frame_index: i64,
    relative_time_s: f64,
    ego_state: EgoState,
    annotations: Annotations,
    #[serde(default)]
    mission_goal: Option<MissionGoal>,
}

#[derive(Deserialize)]
struct EgoState {
    pose: BTreeMap<String, f64>,
    /// Ego frame.
    velocity: BTreeMap<String, f64>,
    /// Ego frame.
    #[serde(default)]
    acceleration: BTreeMap<String, f64>,
}

#[derive(Deserialize, Default)]
struct Annotations {
    #[serde(default)]
    objects: Vec<Object>,
    #[serde(default)]
    traffic_light_states: Vec<LightStateRec>,
}

#[derive(Deserialize)]
struct Object {
    track_token: String,
    category: String,
    pose: BTreeMap<String, f64>,
    velocity: BTreeMap<String, f64>,
    dimensions: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
struct LightStateRec {
    id: i64,
    state: String,
    #[serde(default)]
    lane_connector_id: Option<i64>,
}

#[derive(Deserialize)]
struct MissionGoal {
    command: String,
}

/// The nuPlan vehicle (Chrysler Pacifica) that records nuReasoning.
const EGO_SIZE: Size = Size {
    length: 5.176,
    width: 2.297,
    height: Some(1.777),
};

fn get(m: &BTreeMap<String, f64>, k: &str, place: &str, file: &str) -> Result<f64, SceneError> {
    let v = *m
        .get(k)
        .ok_or_else(|| SceneError::import(file, place, format!("missing `{k}`")))?;
    if !v.is_finite() {
        return Err(SceneError::import(
            file,
            format!("{place}.{k}"),
            format!("{v} is not a finite number"),
        ));
    }
    Ok(v)
}

fn points(raw: &[Vec<f64>], place: &str, file: &str) -> Result<Vec<Point>, SceneError> {
    raw.iter()
        .enumerate()
        .map(|(i, p)| match p.as_slice() {
            [x, y, ..] if x.is_finite() && y.is_finite() => Ok([*x, *y]),
            _ => Err(SceneError::import(
                file,
                format!("{place}[{i}]"),
                "a point needs finite x and y",
            )),
        })
        .collect()
}

fn category(c: &str, place: &str, file: &str) -> Result<Category, SceneError> {
    // The devkit's category names (nuPlan's tracked object types).
    Ok(match c.trim_start_matches("vehicle.") {
        "vehicle" | "car" => Category::Vehicle,
        "truck" => Category::Truck,
        "bus" => Category::Bus,
        "motorcycle" => Category::Motorcycle,
        "bicycle" => Category::Bicycle,
        "pedestrian" => Category::Pedestrian,
        "traffic_cone" => Category::TrafficCone,
        "barrier" => Category::Barrier,
        "czone_sign" => Category::ConstructionSign,
        "generic_object" => Category::StaticObstacle,
        "animal" => Category::Animal,
        other => {
            return Err(SceneError::import(
                file,
                place,
                format!("unknown category `{other}` (expected vehicle, bicycle, pedestrian, traffic_cone, barrier, czone_sign, generic_object)"),
            ))
        }
    })
}

fn command(c: &str) -> Option<RouteCommand> {
    Some(match c.to_ascii_uppercase().as_str() {
        "LANE_FOLLOW" | "FOLLOW_LANE" => RouteCommand::FollowLane,
        "STRAIGHT" | "GO_STRAIGHT" => RouteCommand::GoStraight,
        "TURN_LEFT" | "LEFT" => RouteCommand::TurnLeft,
        "TURN_RIGHT" | "RIGHT" => RouteCommand::TurnRight,
        "LEFT_LANE_CHANGE" | "CHANGE_LANE_LEFT" => RouteCommand::ChangeLaneLeft,
        "RIGHT_LANE_CHANGE" | "CHANGE_LANE_RIGHT" => RouteCommand::ChangeLaneRight,
        "STOP" => RouteCommand::Stop,
        _ => return None,
    })
}

fn length(pts: &[Point]) -> f64 {
    pts.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

fn polygon_area(pts: &[Point]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1])
        .sum::<f64>()
        .abs()
        / 2.0
}

fn direction(pts: &[Point], at_end: bool) -> f64 {
    let (a, b) = if at_end {
        (pts[pts.len() - 2], pts[pts.len() - 1])
    } else {
        (pts[0], pts[1])
    };
    (b[1] - a[1]).atan2(b[0] - a[0])
}

/// Reads one exported clip; one scene per chosen frame.
pub fn import_nureasoning(
    text: &str,
    file: &str,
    opts: &StepOptions,
) -> Result<Vec<Scene>, SceneError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let clip: Clip = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SceneError::import(
            file,
            crate::io::place(&format!("line {}", inner.line()), &path),
            inner.to_string(),
        )
    })?;
    if clip.frames.is_empty() {
        return Err(SceneError::import(file, "frames", "the clip has no frames"));
    }
    let map = build_map(&clip, file)?;
    let rate = clip.frame_rate_hz.filter(|r| *r > 0.0).unwrap_or(2.0);
    let history = (2.0 * rate).round() as usize;
    let first = history.min(clip.frames.len() - 1);
    let currents: Vec<usize> = match (opts.at, opts.every) {
        (Some(at), _) => vec![clip
            .frames
            .iter()
            .position(|f| f.frame_index == at)
            .ok_or_else(|| {
                SceneError::import(file, "--at", format!("the clip has no frame index {at}"))
            })?],
        (None, Some(every)) => (first..clip.frames.len()).step_by(every.max(1)).collect(),
        (None, None) => vec![first],
    };
    // Stable numeric ids for track tokens, in order of first appearance.
    let mut track_ids: BTreeMap<&str, u64> = BTreeMap::new();
    for f in &clip.frames {
        for o in &f.annotations.objects {
            let next = track_ids.len() as u64 + 1;
            track_ids.entry(o.track_token.as_str()).or_insert(next);
        }
    }
    let mut out = Vec::new();
    for c in currents {
        let window = &clip.frames[c.saturating_sub(history)..=c];
        let mut ego_states = Vec::new();
        let mut agents: Vec<AgentTrack> = Vec::new();
        let mut lights: BTreeMap<i64, TrafficLight> = BTreeMap::new();
        for (fi, f) in window.iter().enumerate() {
            let place = format!("frames[{}]", c.saturating_sub(history) + fi);
            let p = &f.ego_state.pose;
            let yaw = get(p, "yaw", &format!("{place}.ego_state.pose"), file)?;
            let (cy, sy) = (yaw.cos(), yaw.sin());
            let local =
                |m: &BTreeMap<String, f64>, x: &str, y: &str| -> Result<Point, SceneError> {
                    let vx = get(m, x, &format!("{place}.ego_state"), file)?;
                    let vy = m.get(y).copied().unwrap_or(0.0);
                    Ok([vx * cy - vy * sy, vx * sy + vy * cy])
                };
            ego_states.push(State {
                frame: f.frame_index,
                position: [
                    get(p, "x", &format!("{place}.ego_state.pose"), file)?,
                    get(p, "y", &format!("{place}.ego_state.pose"), file)?,
                ],
                heading: yaw,
                velocity: local(&f.ego_state.velocity, "vx", "vy")?,
                acceleration: if f.ego_state.acceleration.contains_key("ax") {
                    Some(local(&f.ego_state.acceleration, "ax", "ay")?)
                } else {
                    None
                },
            });
            for (oi, o) in f.annotations.objects.iter().enumerate() {
                let op = format!("{place}.annotations.objects[{oi}]");
                let cat = category(&o.category, &format!("{op}.category"), file)?;
                let st = State {
                    frame: f.frame_index,
                    position: [
                        get(&o.pose, "x", &format!("{op}.pose"), file)?,
                        get(&o.pose, "y", &format!("{op}.pose"), file)?,
                    ],
                    heading: get(&o.pose, "yaw", &format!("{op}.pose"), file)?,
                    velocity: [
                        get(&o.velocity, "vx", &format!("{op}.velocity"), file)?,
                        get(&o.velocity, "vy", &format!("{op}.velocity"), file)?,
                    ],
                    acceleration: None,
                };
                let id = track_ids[o.track_token.as_str()];
                match agents.iter_mut().find(|a| a.id == id) {
                    Some(a) => a.states.push(st),
                    None => agents.push(AgentTrack {
                        id,
                        category: cat,
                        size: Size {
                            length: get(&o.dimensions, "l", &format!("{op}.dimensions"), file)?,
                            width: get(&o.dimensions, "w", &format!("{op}.dimensions"), file)?,
                            height: o.dimensions.get("h").copied(),
                        },
                        states: vec![st],
                    }),
                }
            }
            for l in &f.annotations.traffic_light_states {
                let Some(conn) = l.lane_connector_id else {
                    continue;
                };
                let state = match l.state.as_str() {
                    "red" => LightColor::Red,
                    "yellow" => LightColor::Yellow,
                    "green" => LightColor::Green,
                    "off" => LightColor::Off,
                    _ => LightColor::Unknown,
                };
                let key = conn;
                let tl = lights.entry(key).or_insert_with(|| TrafficLight {
                    id: format!("{}_{conn}", l.id),
                    lanes: vec![format!("c{conn}")],
                    position: None,
                    states: vec![],
                });
                if tl.states.iter().all(|s| s.frame != f.frame_index) {
                    tl.states.push(LightState {
                        frame: f.frame_index,
                        state,
                    });
                }
            }
        }
        let cur = &clip.frames[c];
        let mut m = map.clone();
        m.traffic_lights = lights
            .into_values()
            .filter(|l| l.lanes.iter().all(|id| m.lanes.iter().any(|x| &x.id == id)))
            .collect();
        let scene = Scene {
            version: FORMAT_VERSION,
            driving_side: clip
                .clip_location
                .as_deref()
                .and_then(driving_side_of_location),
            id: format!("{}-{:03}", clip.clip_token, cur.frame_index),
            source: Some(SourceInfo {
                dataset: "nureasoning".into(),
                file: Some(file.to_string()),
                note: clip.scenario_type.clone(),
            }),
            frames: window
                .iter()
                .map(|f| Frame {
                    id: f.frame_index,
                    t: f.relative_time_s,
                })
                .collect(),
            current_frame: cur.frame_index,
            ego: EgoTrack {
                size: EGO_SIZE,
                states: ego_states,
                future: clip.frames[c + 1..]
                    .iter()
                    .map(|f| {
                        let p = &f.ego_state.pose;
                        FuturePose {
                            t: f.relative_time_s,
                            position: [
                                p.get("x").copied().unwrap_or(f64::NAN),
                                p.get("y").copied().unwrap_or(f64::NAN),
                            ],
                            heading: p.get("yaw").copied().unwrap_or(f64::NAN),
                            velocity: None,
                        }
                    })
                    .collect(),
            },
            agents,
            map: m,
            route: cur
                .mission_goal
                .as_ref()
                .and_then(|g| command(&g.command))
                .map(|command| Route {
                    command,
                    lanes: vec![],
                }),
        };
        out.push(crate::io::check(scene, file)?);
    }
    Ok(out)
}

fn build_map(clip: &Clip, file: &str) -> Result<Map, SceneError> {
    let mut lanes = Vec::new();
    let mut groups: BTreeMap<i64, Vec<(i64, usize)>> = BTreeMap::new();
    for (i, l) in clip.map.lanes.iter().enumerate() {
        let place = format!("map.lanes[{i}]");
        let polygon = points(&l.polygon, &format!("{place}.polygon"), file)?;
        let centerline = match &l.centerline {
            Some(c) => points(c, &format!("{place}.centerline"), file)?,
            None => return Err(SceneError::import(
                file,
                place,
                "a lane without a centerline (export the lane's baseline path as its centerline)",
            )),
        };
        if centerline.len() < 2 {
            return Err(SceneError::import(
                file,
                format!("{place}.centerline"),
                "needs at least two points",
            ));
        }
        let len = length(&centerline);
        let width = if polygon.len() >= 3 && len > 0.0 {
            (polygon_area(&polygon) / len).clamp(2.0, 6.0)
        } else {
            3.5
        };
        if let (Some(g), Some(ix)) = (l.lane_group, l.lane_index) {
            groups.entry(g).or_default().push((ix, lanes.len()));
        }
        lanes.push(Lane {
            speed_limit: l.speed_limit.filter(|v| v.is_finite() && *v > 0.0),
            ..Lane::new(format!("l{}", l.id), centerline, width)
        });
    }
    for (i, c) in clip.map.lane_connectors.iter().enumerate() {
        let place = format!("map.lane_connectors[{i}]");
        let centerline = points(&c.geometry, &format!("{place}.geometry"), file)?;
        if centerline.len() < 2 {
            return Err(SceneError::import(
                file,
                format!("{place}.geometry"),
                "needs at least two points",
            ));
        }
        let turn = crate::adapter::geometry::wrap(
            direction(&centerline, true) - direction(&centerline, false),
        );
        lanes.push(Lane {
            speed_limit: c.speed_limit.filter(|v| v.is_finite() && *v > 0.0),
            intersection: c.intersection_id.map(|x| format!("i{x}")),
            turn: c.intersection_id.map(|_| {
                if turn > 0.5 {
                    Turn::Left
                } else if turn < -0.5 {
                    Turn::Right
                } else {
                    Turn::Straight
                }
            }),
            ..Lane::new(format!("c{}", c.id), centerline, 3.5)
        });
    }
    // Successors: a start within 1.5 m of an end, heading within 45°.
    let ends: Vec<(Point, f64, Point, f64)> = lanes
        .iter()
        .map(|l| {
            (
                *l.centerline.last().unwrap(),
                direction(&l.centerline, true),
                l.centerline[0],
                direction(&l.centerline, false),
            )
        })
        .collect();
    for a in 0..lanes.len() {
        for b in 0..lanes.len() {
            if a == b {
                continue;
            }
            let (end, dir_end, _, _) = ends[a];
            let (_, _, start, dir_start) = ends[b];
            if (end[0] - start[0]).hypot(end[1] - start[1]) < 1.5
                && crate::adapter::geometry::wrap(dir_end - dir_start).abs() < 0.8
            {
                let (ia, ib) = (lanes[a].id.clone(), lanes[b].id.clone());
                lanes[a].successors.push(ib);
                lanes[b].predecessors.push(ia);
            }
        }
    }
    // Neighbours within a lane group: adjacent indices; which side from the lateral offset.
    for members in groups.values() {
        for &(ix, a) in members {
            for &(jx, b) in members {
                if jx != ix + 1 {
                    continue;
                }
                let pa = crate::adapter::geometry::Polyline::new(
                    lanes[a]
                        .centerline
                        .iter()
                        .map(|&p| crate::adapter::geometry::v(p))
                        .collect(),
                );
                let d = pa
                    .project(crate::adapter::geometry::v(
                        lanes[b].centerline[lanes[b].centerline.len() / 2],
                    ))
                    .d;
                let (left, right) = if d > 0.0 { (b, a) } else { (a, b) };
                let (li, ri) = (lanes[left].id.clone(), lanes[right].id.clone());
                lanes[right].left = Some(Neighbour {
                    lane: li,
                    same_direction: true,
                });
                lanes[left].right = Some(Neighbour {
                    lane: ri,
                    same_direction: true,
                });
            }
        }
    }
    let crosswalks = clip
        .map
        .crosswalks
        .iter()
        .enumerate()
        .map(|(i, c)| {
            Ok(Crosswalk {
                id: format!("{}", c.id),
                polygon: points(&c.geometry, &format!("map.crosswalks[{i}].geometry"), file)?,
            })
        })
        .collect::<Result<Vec<_>, SceneError>>()?;
    let intersections = clip
        .map
        .intersections
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let id = format!("i{}", x.id);
            Ok(Intersection {
                lanes: lanes
                    .iter()
                    .filter(|l| l.intersection.as_deref() == Some(id.as_str()))
                    .map(|l| l.id.clone())
                    .collect(),
                polygon: Some(points(
                    &x.geometry,
                    &format!("map.intersections[{i}].geometry"),
                    file,
                )?),
                id,
            })
        })
        .collect::<Result<Vec<_>, SceneError>>()?;
    // Connectors may name intersections the export left out.
    for l in &mut lanes {
        if l.intersection
            .as_ref()
            .is_some_and(|x| intersections.iter().all(|i| &i.id != x))
        {
            l.intersection = None;
            l.turn = None;
        }
    }
    // Stop polygons: a stop line across the lane that enters each polygon.
    let mut stop_lines = Vec::new();
    for (i, s) in clip.map.stop_polygons.iter().enumerate() {
        let poly = points(
            &s.geometry,
            &format!("map.stop_polygons[{i}].geometry"),
            file,
        )?;
        let pv: Vec<_> = poly
            .iter()
            .map(|&p| crate::adapter::geometry::v(p))
            .collect();
        for l in &lanes {
            let entry = l.centerline.iter().position(|&p| {
                crate::adapter::geometry::point_in_polygon(crate::adapter::geometry::v(p), &pv)
            });
            if let Some(k) = entry.filter(|&k| k > 0 || l.intersection.is_none()) {
                let p = l.centerline[k];
                let q = l.centerline[if k + 1 < l.centerline.len() {
                    k + 1
                } else {
                    k - 1
                }];
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let n = dx.hypot(dy).max(1e-9);
                let (nx, ny) = (-dy / n * l.width / 2.0, dx / n * l.width / 2.0);
                stop_lines.push(StopLine {
                    id: format!("{}_{}", s.id, l.id),
                    lane: l.id.clone(),
                    points: [[p[0] + nx, p[1] + ny], [p[0] - nx, p[1] - ny]],
                });
                break;
            }
        }
    }
    Ok(Map {
        lanes,
        crosswalks,
        intersections,
        stop_lines,
        traffic_lights: vec![],
        traffic_signs: vec![],
    })
}
