//! The scene adapter g: a validated [`Scene`] → the initial facts F_s, exactly as
//! `docs/scene-facts.md` specifies. It measures (positions, speeds, lanes, gaps, visibility,
//! shadows, path crossings); it never interprets hazards, which are the rules' conclusions.

pub mod facts;
pub mod geometry;
pub mod topology;

use crate::error::{Issue, SceneError};
use crate::format::*;
use facts::{FactSink, Named, SceneFacts};
use geometry::*;
use rustc_hash::FxHashMap;
use std::collections::{BTreeMap, HashMap};

/// How the adapter samples and measures.
#[derive(Debug, Clone)]
pub struct AdapterConfig {
    /// History frames before the current one.
    pub history: usize,
    /// Sampling rate of the asserted frames, Hz (the rules assume 2 Hz).
    pub rate_hz: f64,
    /// Sensing horizon around the ego, m; look-ahead measurements are capped at it.
    pub horizon: f64,
    /// Range of occlusion shadows from the ego, m.
    pub occlusion_range: f64,
    /// Prediction horizon of path conflicts, s.
    pub conflict_time: f64,
}

impl Default for AdapterConfig {
    fn default() -> Self {
        AdapterConfig {
            history: 4,
            rate_hz: 2.0,
            horizon: 150.0,
            occlusion_range: 40.0,
            conflict_time: 6.0,
        }
    }
}

/// Interaction neighbourhood of non-ego pairs (docs/scene-facts.md §4): the longitudinal
/// bumper-to-bumper gap bound, m. The rule base relates two non-ego states over at most 20 m
/// (approach from behind), 15 m (queue gaps), 10 m (same-point avoidance) or 2·v·1 s + 5 m
/// (a visible cause ahead of a braking participant); 50 m covers the fixed ones with margin.
pub const INTERACTION_GAP_S: f64 = 50.0;
/// The speed term of the longitudinal bound, s: the gap may reach this time at the fastest
/// speed of the pair and the ego, so that the 4 s windows of the rule base (cut-out TTC, the
/// visible-cause range at highway speed) stay inside the neighbourhood.
pub const INTERACTION_TIME_S: f64 = 4.0;
/// The lateral side-to-side gap bound, m: adjacent lanes up to 4 m wide edge to edge
/// (near-path uses 2 m). States in the same or neighbouring lanes by the map are also within
/// it, whatever their gap in the route frame.
pub const INTERACTION_GAP_D: f64 = 7.5;

/// The near-path band of `visible_vru_distance_ahead`, m: rules-src/lanes.drkl's
/// `near_path_lateral` (RISK_CATALOGUE §4.4 B1(b)), which `near_path_of` and with it
/// `visible_cause_vru_near_path` use.
pub const NEAR_PATH_LATERAL: f64 = 2.0;

/// Look-ahead of a vehicle outside every lane polygon (docs/scene-facts.md §3): its footprint
/// centre may lie this far outside the polygon's edge of a lane of its direction (within a
/// quarter turn of its heading), m, beside the lane's length, and its map distances (stop
/// line, intersection, crosswalk) are then measured along that lane: a bus in a bus bay or
/// at the curb, a car on a parking strip, both up to 3 m wide beside the lane.
pub const OFF_LANE_TOLERANCE: f64 = 3.0;

/// Curvature below which a centreline counts as straight, 1/m (radius 1000 km): the rounding
/// noise of a straight polyline's vertex angles, not a curve. Even at the highest speed scene
/// validation admits (1000 m/s) it makes a lateral acceleration v²κ of 1 m/s², so no
/// `CurvaturePoint` a rule could need is left out (docs/scene-facts.md §3).
pub const CURVATURE_RESOLUTION: f64 = 1e-6;

/// Whether a longitudinal gap (|Δs| less half lengths) lies within the neighbourhood, where
/// `speed` is the fastest of the pair and the ego.
pub fn within_longitudinal(gap_s: f64, speed: f64) -> bool {
    gap_s <= INTERACTION_GAP_S.max(INTERACTION_TIME_S * speed)
}

/// Runs g on a scene; `file` names it in errors.
pub fn scene_facts(
    scene: &Scene,
    cfg: &AdapterConfig,
    file: &str,
) -> Result<SceneFacts, SceneError> {
    scene_facts_into(scene, cfg, file, SceneFacts::default())
}

/// Runs g on a scene, writing into `sink` (e.g. [`facts::EngineFacts`], straight into a
/// reasoning engine); returns the sink.
pub fn scene_facts_into<S: FactSink>(
    scene: &Scene,
    cfg: &AdapterConfig,
    file: &str,
    sink: S,
) -> Result<S, SceneError> {
    let sink = Adapter::new(scene, cfg, file, sink)?.run()?;
    // A number that is not finite breaks the contract of docs/scene-facts.md: one report for
    // every sink, rather than a fact silently missing.
    match sink.not_finite() {
        Some((pred, value)) => Err(SceneError::NotFinite {
            file: file.to_string(),
            pred: pred.to_string(),
            value,
        }),
        None => Ok(sink),
    }
}

/// `parts` end to end in one allocation: the names the adapter gives its individuals (a few
/// hundred a scene), where `format!` went through the formatting machinery for each.
fn joined(parts: &[&str]) -> String {
    let mut s = String::with_capacity(parts.iter().map(|p| p.len()).sum());
    for p in parts {
        s.push_str(p);
    }
    s
}

/// One participant (ego or agent) as the adapter sees it.
struct Entity<'s> {
    name: Named,
    class: &'static str,
    size: Size,
    states: &'s [State],
    is_ego: bool,
    category: Option<Category>,
}

impl Entity<'_> {
    fn is_vehicle(&self) -> bool {
        self.is_ego
            || matches!(
                self.category,
                Some(
                    Category::Car
                        | Category::Truck
                        | Category::Bus
                        | Category::Motorcycle
                        | Category::Vehicle
                )
            )
    }
    fn is_static(&self) -> bool {
        self.category.is_some_and(Category::is_static)
    }
    fn is_vru(&self) -> bool {
        matches!(
            self.category,
            Some(Category::Pedestrian | Category::Bicycle)
        )
    }
}

/// A lane prepared for measurement.
struct LaneGeo<'s> {
    lane: &'s Lane,
    name: Named,
    centre: Polyline,
    polygon: Vec<V2>,
    /// The polygon's box (lane membership is tested for every state).
    bbox: Aabb,
    listed: bool,
}

/// One asserted frame: its individual, the scene frame it samples, its offset from now.
#[derive(Clone)]
struct Sample {
    name: Named,
    frame: i64,
    offset: f64,
}

/// The measured state of one entity at one sampled frame.
#[derive(Clone)]
struct Obs {
    entity: usize,
    name: Named,
    pos: V2,
    heading: f64,
    /// The unit vector of `heading`, and the footprint it turns: worked out once per state,
    /// where the sight rays, the shadows, the crosswalks and the predictions each took a sine
    /// and a cosine again (several hundred a scene).
    dir: V2,
    footprint: [V2; 4],
    speed: f64,
    vel: V2,
    lane: Option<usize>,
    /// The lane the lane-relative quantities refer to (own, or nearest).
    ref_lane: Option<usize>,
    route: Frenet,
    visible: bool,
}

/// [`Adapter::pair_relations`]'s bits for an ordered pair of states: `ahead_of`, `left_of`.
const AHEAD: u8 = 1;
const LEFT: u8 = 2;

/// What [`Adapter::pair_relations`] reads of a state: its route coordinates and speed, its
/// entity's size and whether it is the ego, and its lane.
#[derive(Debug, Clone, Copy)]
struct PairProbe {
    s: f64,
    d: f64,
    speed: f64,
    length: f64,
    width: f64,
    ego: bool,
    lane: Option<usize>,
}

/// A driving path: lanes in order and their joined centreline.
struct Path {
    lanes: Vec<usize>,
    line: Polyline,
    /// Arc length where each lane of `lanes` starts.
    starts: Vec<f64>,
}

/// What the look-ahead reads off a path whatever the vehicle on it, in map order: computed
/// once per path, which the vehicles of one lane share.
struct PathAhead {
    /// Arc length of the midpoint of each listed stop line on the path, and the line's index.
    stop_lines: Vec<(f64, usize)>,
    /// The arc lengths of the nearest and farthest corners of each crosswalk the path runs
    /// through, and the crosswalk's index.
    crosswalks: Vec<(f64, f64, usize)>,
    /// Curvature at each inner vertex: (arc length, curvature).
    curvatures: Vec<(f64, f64)>,
    /// Per lane of the map, whether the path runs along it (the lead search asks for every
    /// pair of states).
    on_path: Vec<bool>,
}

/// The map features ahead of a vehicle state ([`Adapter::map_ahead`]): the next stop line
/// (index in the map), the next one that controls the state in its frame
/// ([`Adapter::stop_lines_controlling`]) and crosswalk (index), the next intersection (id),
/// each with its distance, m.
struct MapAhead<'s> {
    stop: Option<(f64, usize)>,
    controlling_stop: Option<(f64, usize)>,
    inter: Option<(f64, &'s str)>,
    cross: Option<(f64, usize)>,
}

/// The traffic ahead of a vehicle state ([`Adapter::traffic_ahead`]): the lead and the nearest
/// visible entity ahead (each its gap, m, and its index in the frame), and
/// `visible_vru_distance_ahead` (the horizon when there is none).
struct TrafficAhead {
    lead: Option<(f64, usize)>,
    visible_lead: Option<(f64, usize)>,
    visible_vru: f64,
}

/// The look-ahead's paths, made on first use: the route's features, and per lane the path
/// that follows it with its features.
struct LookAheadPaths {
    route: Option<PathAhead>,
    lanes: Vec<Option<(Path, PathAhead)>>,
}

struct Adapter<'s, S> {
    scene: &'s Scene,
    cfg: &'s AdapterConfig,
    file: &'s str,
    entities: Vec<Entity<'s>>,
    lanes: Vec<LaneGeo<'s>>,
    lane_index: HashMap<&'s str, usize>,
    /// Per lane, the total width of the lanes beyond it on the [right, left] (a property of
    /// the map, asked for each state).
    side_width: Vec<[f64; 2]>,
    /// Per lane, the indices of its left and right neighbours (of either direction) in the
    /// map: side by side is asked for thousands of pairs of states a scene, where resolving
    /// the map's lane ids would cost a string comparison each.
    neighbours: Vec<[Option<usize>; 2]>,
    /// Per lane, the lanes it merges into and gives way to, stated or measured
    /// ([`topology::map_relations`]).
    merges: Vec<Vec<usize>>,
    yields: Vec<Vec<usize>>,
    /// Per lane, the approach lanes that enter its unsigned, unlit intersection from its right.
    from_right: Vec<Vec<usize>>,
    /// Each crosswalk's polygon (`scene.map.crosswalks` order).
    crosswalk_polys: Vec<Vec<V2>>,
    /// Each intersection's outline where the map gives one (`scene.map.intersections` order).
    intersection_polys: Vec<Option<Vec<V2>>>,
    /// The individuals of the map's crosswalks and stop lines (map order) and intersections
    /// (by id, those of the map's list and of its lanes), named once: states refer to them
    /// in hundreds of facts a scene, and naming one each time formatted and looked up a
    /// new string.
    crosswalk_names: Vec<Named>,
    stop_line_names: Vec<Named>,
    intersection_names: FxHashMap<&'s str, Named>,
    samples: Vec<Sample>,
    route: Path,
    out: S,
}

fn kind_name(c: Category) -> &'static str {
    match c {
        Category::Car => "car",
        Category::Truck => "truck",
        Category::Bus => "bus",
        Category::Motorcycle => "moto",
        Category::Bicycle => "cyclist",
        Category::Pedestrian => "ped",
        Category::Vehicle => "veh",
        Category::Animal => "animal",
        _ => "obst",
    }
}

/// The ontology class of each category (every category has one).
fn class_of(c: Category) -> &'static str {
    match c {
        Category::Car => "Car",
        Category::Truck => "Truck",
        Category::Bus => "Bus",
        Category::Motorcycle => "Motorcycle",
        Category::Bicycle => "Cyclist",
        Category::Pedestrian => "Pedestrian",
        Category::Vehicle => "Vehicle",
        Category::StaticObstacle => "GenericObstacle",
        Category::TrafficCone => "TrafficCone",
        Category::Barrier => "Barrier",
        Category::ConstructionSign => "ConstructionSign",
        Category::Animal => "Animal",
    }
}

impl<'s, S: FactSink> Adapter<'s, S> {
    fn new(
        scene: &'s Scene,
        cfg: &'s AdapterConfig,
        file: &'s str,
        out: S,
    ) -> Result<Self, SceneError> {
        let cur = scene
            .frame(scene.current_frame)
            .ok_or_else(|| SceneError::Invalid {
                file: file.into(),
                issues: vec![Issue {
                    path: "current_frame".into(),
                    problem: "not among `frames`".into(),
                }],
            })?;
        // Frames: the current one and `history` earlier ones at the configured rate, each the
        // nearest scene frame within a quarter period.
        let period = 1.0 / cfg.rate_hz;
        let mut samples = Vec::new();
        for k in 0..=cfg.history {
            let target = cur.t - k as f64 * period;
            let best = scene
                .frames
                .iter()
                .filter(|f| f.t <= cur.t + 1e-9)
                .min_by(|a, b| (a.t - target).abs().total_cmp(&(b.t - target).abs()));
            if let Some(f) = best.filter(|f| (f.t - target).abs() <= period / 4.0 + 1e-9) {
                if samples.iter().all(|s: &Sample| s.frame != f.id) {
                    let name = if k == 0 {
                        Named::new("f0")
                    } else {
                        Named::new(&format!("f_{k}"))
                    };
                    samples.push(Sample {
                        name,
                        frame: f.id,
                        // `0.0 - x` keeps the current frame's offset at +0.
                        offset: 0.0 - k as f64 * period,
                    });
                }
            }
        }
        let ego_now = scene
            .ego
            .states
            .iter()
            .find(|s| s.frame == scene.current_frame)
            .ok_or_else(|| SceneError::Invalid {
                file: file.into(),
                issues: vec![Issue {
                    path: "ego.states".into(),
                    problem: format!(
                        "the ego has no state at the current frame {}",
                        scene.current_frame
                    ),
                }],
            })?;
        let ego_pos = v(ego_now.position);

        let mut entities = vec![Entity {
            name: Named::new("ego"),
            class: "EgoVehicle",
            size: scene.ego.size,
            states: &scene.ego.states,
            is_ego: true,
            category: None,
        }];
        for a in &scene.agents {
            let class = class_of(a.category);
            // Within the sensing horizon at some sampled frame.
            let near = samples.iter().any(|smp| {
                let ego_at = scene
                    .ego
                    .states
                    .iter()
                    .find(|s| s.frame == smp.frame)
                    .map_or(ego_pos, |s| v(s.position));
                a.states
                    .iter()
                    .any(|s| s.frame == smp.frame && (v(s.position) - ego_at).norm() <= cfg.horizon)
            });
            if near {
                let prefix = if a.category.is_static() {
                    "obst"
                } else {
                    kind_name(a.category)
                };
                entities.push(Entity {
                    name: Named::new(&joined(&[prefix, "_", itoa::Buffer::new().format(a.id)])),
                    class,
                    size: a.size,
                    states: &a.states,
                    is_ego: false,
                    category: Some(a.category),
                });
            }
        }
        let lanes: Vec<LaneGeo> = scene
            .map
            .lanes
            .iter()
            .map(|l| {
                let centre = Polyline::new(l.centerline.iter().map(|&p| v(p)).collect());
                let polygon = lane_polygon(l, &centre);
                let dist = centre.project(ego_pos);
                let inside_span = dist.s >= 0.0 && dist.s <= centre.length();
                let near = if inside_span {
                    dist.d.abs()
                } else {
                    centre
                        .points()
                        .iter()
                        .map(|p| (p - ego_pos).norm())
                        .fold(f64::INFINITY, f64::min)
                };
                let kind = if l.kind == LaneKind::Sidewalk {
                    "walk_"
                } else {
                    "lane_"
                };
                let name = Named::new(&joined(&[kind, &l.id]));
                LaneGeo {
                    lane: l,
                    name,
                    centre,
                    bbox: Aabb::of(&polygon),
                    polygon,
                    listed: near <= cfg.horizon,
                }
            })
            .collect();
        let lane_index = scene
            .map
            .lanes
            .iter()
            .enumerate()
            .map(|(i, l)| (l.id.as_str(), i))
            .collect();
        let mut a = Adapter {
            scene,
            cfg,
            file,
            entities,
            lanes,
            lane_index,
            side_width: Vec::new(),
            neighbours: Vec::new(),
            merges: vec![Vec::new(); scene.map.lanes.len()],
            yields: vec![Vec::new(); scene.map.lanes.len()],
            from_right: vec![Vec::new(); scene.map.lanes.len()],
            crosswalk_polys: scene
                .map
                .crosswalks
                .iter()
                .map(|c| c.polygon.iter().map(|&p| v(p)).collect())
                .collect(),
            intersection_polys: scene
                .map
                .intersections
                .iter()
                .map(|x| {
                    x.polygon
                        .as_ref()
                        .map(|poly| poly.iter().map(|&p| v(p)).collect())
                })
                .collect(),
            crosswalk_names: scene
                .map
                .crosswalks
                .iter()
                .map(|c| Named::new(&format!("cw_{}", c.id)))
                .collect(),
            stop_line_names: scene
                .map
                .stop_lines
                .iter()
                .map(|sl| Named::new(&format!("sl_{}", sl.id)))
                .collect(),
            intersection_names: scene
                .map
                .intersections
                .iter()
                .map(|x| x.id.as_str())
                .chain(
                    scene
                        .map
                        .lanes
                        .iter()
                        .filter_map(|l| l.intersection.as_deref()),
                )
                .map(|x| (x, Named::new(&format!("int_{x}"))))
                .collect(),
            samples,
            route: Path {
                lanes: vec![],
                line: Polyline::new(vec![]),
                starts: vec![],
            },
            out,
        };
        a.side_width = (0..a.lanes.len())
            .map(|i| [a.widths_beyond(i, false), a.widths_beyond(i, true)])
            .collect();
        a.neighbours = a
            .lanes
            .iter()
            .map(|g| {
                [&g.lane.left, &g.lane.right].map(|n| {
                    n.as_ref()
                        .and_then(|n| a.lane_index.get(n.lane.as_str()).copied())
                })
            })
            .collect();
        let rel = topology::map_relations(&scene.map);
        for (l, m) in rel.merges_into {
            a.merges[l].push(m);
        }
        for (l, y) in rel.yields_to {
            a.yields[l].push(y);
        }
        for (r, l) in rel.approaches_from_right_of {
            a.from_right[l].push(r);
        }
        a.out.current_frame("f0");
        a.route = a.ego_route(ego_now);
        Ok(a)
    }

    fn run(mut self) -> Result<S, SceneError> {
        self.frames();
        self.map_facts();
        let observations = self.observe();
        let names = self.out.names();
        names
            .states
            .reserve(observations.iter().map(Vec::len).sum());
        names.display.reserve(self.entities.len());
        self.entity_facts(&observations);
        // A vehicle's look-ahead path depends only on its lane (the ego's: the route), so
        // every frame shares them.
        let mut paths = LookAheadPaths {
            route: None,
            lanes: (0..self.lanes.len()).map(|_| None).collect(),
        };
        for (k, obs) in observations.iter().enumerate() {
            self.state_facts(k, obs);
            self.pair_relations(obs);
            self.look_ahead(k, obs, &mut paths);
        }
        if let Some(now) = observations.first() {
            self.occlusion(now);
            self.conflicts(now);
        }
        let _ = self.file;
        Ok(self.out)
    }

    // ----- frames -----

    fn frames(&mut self) {
        // The scene's driving side, on every frame: the rules' kerb-side turns read it.
        let side = match self.scene.driving_side() {
            DrivingSide::Right => "RightHandTrafficFrame",
            DrivingSide::Left => "LeftHandTrafficFrame",
        };
        for (i, s) in self.samples.iter().enumerate() {
            self.out.class("Frame", &s.name);
            if i == 0 {
                self.out.class("CurrentFrame", &s.name);
            }
            self.out.class(side, &s.name);
            self.out.data("time_offset", &s.name, s.offset);
        }
        // next_frame between samples exactly one period apart.
        let period = 1.0 / self.cfg.rate_hz;
        for a in &self.samples {
            for b in &self.samples {
                if ((b.offset - a.offset) - period).abs() < 1e-6 {
                    self.out.object("next_frame", &a.name, &b.name);
                }
            }
        }
    }

    // ----- map -----

    fn has_light(&self, lane: usize) -> Option<&'s TrafficLight> {
        self.lights_of(lane).next()
    }

    /// Every traffic light that controls `lane`, in map order (the lights
    /// [`Self::stop_lines_controlling`] reads for a stop line of the lane).
    fn lights_of(&self, lane: usize) -> impl Iterator<Item = &'s TrafficLight> + 's {
        let id = self.lanes[lane].lane.id.as_str();
        self.scene
            .map
            .traffic_lights
            .iter()
            .filter(move |t| t.lanes.iter().any(|l| l == id))
    }

    /// Per stop line of the map, whether it controls the traffic on its lane at scene frame
    /// `frame`: every line does except a signal line all of whose lights show green then. A
    /// light with no state at the frame, or one off or unknown, is not green, so its line
    /// controls: the ego cannot tell that the way is open.
    fn stop_lines_controlling(&self, frame: i64) -> Vec<bool> {
        self.scene
            .map
            .stop_lines
            .iter()
            .map(|sl| {
                let mut lights = self
                    .scene
                    .map
                    .traffic_lights
                    .iter()
                    .filter(|t| t.lanes.contains(&sl.lane))
                    .peekable();
                let signalised = lights.peek().is_some();
                let all_green = lights.all(|t| {
                    t.states
                        .iter()
                        .find(|s| s.frame == frame)
                        .is_some_and(|s| s.state == LightColor::Green)
                });
                !(signalised && all_green)
            })
            .collect()
    }

    fn has_sign(&self, lane: usize, kind: SignKind) -> bool {
        let id = &self.lanes[lane].lane.id;
        self.scene
            .map
            .traffic_signs
            .iter()
            .any(|t| t.kind == kind && t.lanes.iter().any(|l| l == id))
    }

    fn map_facts(&mut self) {
        let listed: Vec<usize> = (0..self.lanes.len())
            .filter(|&i| self.lanes[i].listed)
            .collect();
        for &i in &listed {
            let g = &self.lanes[i];
            let l = g.lane;
            let name = g.name.clone();
            let class = match (l.kind, l.intersection.is_some(), l.turn) {
                (LaneKind::Sidewalk, _, _) => "Sidewalk",
                (LaneKind::Bike, _, _) => "BikeLane",
                (_, true, Some(Turn::Left)) => "LeftTurnConnector",
                (_, true, Some(Turn::Right)) => "RightTurnConnector",
                (_, true, Some(Turn::Straight)) => "StraightConnector",
                (_, true, None) => "LaneConnector",
                _ => "Lane",
            };
            self.out.class(class, &name);
            if l.kind == LaneKind::Sidewalk {
                continue;
            }
            self.out.data("lane_width", &name, l.width);
            if let Some(v) = l.speed_limit {
                self.out.data("speed_limit", &name, v);
            }
            let lane_ref = |id: &str| {
                self.lane_index.get(id).copied().filter(|&j| {
                    self.lanes[j].listed && self.lanes[j].lane.kind != LaneKind::Sidewalk
                })
            };
            let mut rels: Vec<(&'static str, Named, Named)> = Vec::new();
            for s in &l.successors {
                if let Some(j) = lane_ref(s) {
                    rels.push(("lane_successor", name.clone(), self.lanes[j].name.clone()));
                }
            }
            for (n, left) in [(&l.left, true), (&l.right, false)] {
                let Some(n) = n else { continue };
                let Some(j) = lane_ref(&n.lane) else { continue };
                let other = self.lanes[j].name.clone();
                if !n.same_direction {
                    rels.push(("opposite_lane", name.clone(), other));
                } else if left {
                    rels.push(("left_neighbour_lane", name.clone(), other));
                } else if self.lanes[j]
                    .lane
                    .left
                    .as_ref()
                    .is_none_or(|m| m.lane != l.id)
                {
                    // Only stated on this side: the left-neighbour fact seen from the other lane.
                    rels.push(("left_neighbour_lane", other, name.clone()));
                }
            }
            let listed_lane =
                |j: usize| self.lanes[j].listed && self.lanes[j].lane.kind != LaneKind::Sidewalk;
            for &m in self.merges[i].iter().filter(|&&m| listed_lane(m)) {
                rels.push(("merges_into", name.clone(), self.lanes[m].name.clone()));
            }
            for &j in self.yields[i].iter().filter(|&&j| listed_lane(j)) {
                rels.push(("yields_to", name.clone(), self.lanes[j].name.clone()));
            }
            if listed_lane(i) {
                for &j in self.from_right[i].iter().filter(|&&j| listed_lane(j)) {
                    let other = self.lanes[j].name.clone();
                    rels.push(("approaches_from_right_of", other.clone(), name.clone()));
                    rels.push(("approaches_from_left_of", name.clone(), other));
                }
            }
            if let Some(x) = &l.intersection {
                rels.push((
                    "part_of_intersection",
                    name.clone(),
                    self.intersection_names[x.as_str()].clone(),
                ));
            }
            for (p, a, b) in rels {
                self.out.object(p, &a, &b);
            }
        }
        // Connectors whose paths cross or converge.
        for (ai, &a) in listed.iter().enumerate() {
            for &b in &listed[ai + 1..] {
                let (la, lb) = (self.lanes[a].lane, self.lanes[b].lane);
                if la.intersection.is_none()
                    || lb.intersection.is_none()
                    || la.intersection != lb.intersection
                {
                    continue;
                }
                let same_start = la.predecessors.iter().any(|p| lb.predecessors.contains(p));
                let converge = la.successors.iter().any(|s| lb.successors.contains(s));
                let crossing =
                    first_crossing(&self.lanes[a].centre, &self.lanes[b].centre).is_some();
                if converge || (crossing && !same_start) {
                    let (na, nb) = (self.lanes[a].name.clone(), self.lanes[b].name.clone());
                    self.out.object("conflicts_with", &na, &nb);
                }
            }
        }
        // Intersections.
        for x in &self.scene.map.intersections {
            let members: Vec<usize> = x
                .lanes
                .iter()
                .filter_map(|l| self.lane_index.get(l.as_str()).copied())
                .collect();
            if !members.iter().any(|&m| self.lanes[m].listed) {
                continue;
            }
            let signalised = members.iter().any(|&m| {
                self.has_light(m).is_some()
                    || self.lanes[m].lane.predecessors.iter().any(|p| {
                        self.lane_index
                            .get(p.as_str())
                            .is_some_and(|&q| self.has_light(q).is_some())
                    })
            });
            let class = if signalised {
                "SignalisedIntersection"
            } else {
                "UnsignalisedIntersection"
            };
            self.out
                .class(class, &self.intersection_names[x.id.as_str()]);
        }
        // Crosswalks and the lanes they cross.
        for (poly, name) in self.crosswalk_polys.iter().zip(&self.crosswalk_names) {
            let bbox = Aabb::of(poly);
            let mut crossed = Vec::new();
            for &i in &listed {
                let g = &self.lanes[i];
                if g.lane.kind != LaneKind::Sidewalk
                    && g.centre
                        .points()
                        .windows(2)
                        .any(|w| segment_meets_boxed_polygon(w[0], w[1], poly, &bbox))
                {
                    crossed.push(g.name.clone());
                }
            }
            let near = poly
                .iter()
                .any(|p| (p - v(self.ego_now().position)).norm() <= self.cfg.horizon);
            if near || !crossed.is_empty() {
                self.out.class("Crosswalk", name);
                for l in crossed {
                    self.out.object("crosses_lane", name, &l);
                }
            }
        }
        // Stop lines and traffic lights.
        for (sl, name) in self.scene.map.stop_lines.iter().zip(&self.stop_line_names) {
            let Some(&li) = self.lane_index.get(sl.lane.as_str()) else {
                continue;
            };
            if !self.lanes[li].listed {
                continue;
            }
            let lights: Vec<&TrafficLight> = self.lights_of(li).collect();
            let class = if !lights.is_empty() {
                "SignalStopLine"
            } else if self.has_sign(li, SignKind::Stop) {
                "StopSignLine"
            } else if self.has_sign(li, SignKind::Yield) {
                "YieldLine"
            } else {
                "StopLine"
            };
            self.out.class(class, name);
            let lane = self.lanes[li].name.clone();
            self.out.object("stop_line_of", name, &lane);
            // Every light of the lane, as the controlling-stop-line measure reads them.
            for t in lights {
                self.out
                    .object("controlled_by_signal", name, &format!("tl_{}", t.id));
            }
        }
        for t in &self.scene.map.traffic_lights {
            if !t.lanes.iter().any(|l| {
                self.lane_index
                    .get(l.as_str())
                    .is_some_and(|&i| self.lanes[i].listed)
            }) {
                continue;
            }
            let name = format!("tl_{}", t.id);
            self.out.class("TrafficLight", &name);
            for smp in &self.samples {
                let st = format!("{name}_at_{}", smp.name);
                self.out.state_of(&name, &st, &smp.name);
                let colour = t
                    .states
                    .iter()
                    .find(|s| s.frame == smp.frame)
                    .and_then(|s| match s.state {
                        LightColor::Red | LightColor::RedYellow => Some("red"),
                        LightColor::Yellow => Some("yellow"),
                        LightColor::Green => Some("green"),
                        LightColor::Off | LightColor::Unknown => None,
                    });
                if let Some(c) = colour {
                    self.out.object("light_colour", &st, c);
                }
            }
        }
    }

    fn ego_now(&self) -> &'s State {
        self.scene
            .ego
            .states
            .iter()
            .find(|s| s.frame == self.scene.current_frame)
            .expect("checked in new")
    }

    // ----- lanes and paths -----

    /// The lane a state is in: among the lanes whose polygon holds the centre, the one whose
    /// direction fits the heading best (for the ego, a route lane first).
    fn lane_of(&self, pos: V2, heading: f64, prefer: &[usize], sidewalks: bool) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for (i, g) in self.lanes.iter().enumerate() {
            if !g.listed
                || (g.lane.kind == LaneKind::Sidewalk) != sidewalks
                || !point_in_boxed_polygon(pos, &g.polygon, &g.bbox)
            {
                continue;
            }
            let f = g.centre.project(pos);
            let mut score = wrap(heading - f.heading()).abs() * 10.0 + f.d.abs();
            if prefer.contains(&i) {
                score -= 1000.0;
            }
            if best.is_none_or(|(b, _)| score < b) {
                best = Some((score, i));
            }
        }
        best.map(|b| b.1)
    }

    /// The listed driving lane from whose centreline `pos` lies the least far sideways
    /// (|d| of its projection; the first of equals).
    fn nearest_lane(&self, pos: V2) -> Option<usize> {
        // Each lane projected once, not once per comparison it takes part in.
        (0..self.lanes.len())
            .filter(|&i| self.lanes[i].listed && self.lanes[i].lane.kind != LaneKind::Sidewalk)
            .map(|i| (i, self.lanes[i].centre.project(pos).d.abs()))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }

    /// The lane sequence from `start` forward (the preferred successor: the route's, else the
    /// one going straight, else the first) and back through first predecessors.
    fn path_from(&self, start: usize, prefer: &[usize], ahead: f64, behind: f64) -> Path {
        let mut lanes = vec![start];
        let mut back = 0.0;
        while back < behind {
            let first = self.lanes[lanes[0]]
                .lane
                .predecessors
                .iter()
                .filter_map(|p| self.lane_index.get(p.as_str()).copied())
                .find(|p| !lanes.contains(p));
            let Some(p) = first else { break };
            back += self.lanes[p].centre.length();
            lanes.insert(0, p);
        }
        let mut fwd = self.lanes[start].centre.length();
        while fwd < ahead {
            let last = *lanes.last().expect("non-empty");
            let succ: Vec<usize> = self.lanes[last]
                .lane
                .successors
                .iter()
                .filter_map(|s| self.lane_index.get(s.as_str()).copied())
                .filter(|s| !lanes.contains(s))
                .collect();
            let next = succ
                .iter()
                .copied()
                .find(|s| prefer.contains(s))
                .or_else(|| {
                    succ.iter()
                        .copied()
                        .find(|&s| self.lanes[s].lane.turn == Some(Turn::Straight))
                })
                .or_else(|| succ.first().copied());
            let Some(n) = next else { break };
            fwd += self.lanes[n].centre.length();
            lanes.push(n);
        }
        let mut pts: Vec<V2> = Vec::new();
        let mut starts = Vec::new();
        let mut s = 0.0;
        for &l in &lanes {
            starts.push(s);
            let c = &self.lanes[l].centre;
            if let Some(&last) = pts.last() {
                // Skip a duplicated joint.
                let first = c.points()[0];
                if (first - last).norm() < 0.5 {
                    pts.extend(c.points().iter().skip(1));
                } else {
                    pts.extend(c.points().iter());
                }
            } else {
                pts.extend(c.points().iter());
            }
            s += c.length();
        }
        let line = Polyline::new(pts);
        // Recompute lane starts on the joined line.
        let starts = lanes
            .iter()
            .zip(starts)
            .map(|(&l, approx)| {
                let p0 = self.lanes[l].centre.points()[0];
                let f = line.project(p0);
                if (f.s - approx).abs() < 5.0 {
                    f.s
                } else {
                    approx
                }
            })
            .collect();
        Path {
            lanes,
            line,
            starts,
        }
    }

    fn ego_route(&self, now: &State) -> Path {
        let prefer: Vec<usize> = self
            .scene
            .route
            .as_ref()
            .map(|r| {
                r.lanes
                    .iter()
                    .filter_map(|l| self.lane_index.get(l.as_str()).copied())
                    .collect()
            })
            .unwrap_or_default();
        let pos = v(now.position);
        let lane = self
            .lane_of(pos, now.heading, &prefer, false)
            .or_else(|| self.nearest_lane(pos));
        match lane {
            Some(l) => self.path_from(l, &prefer, self.cfg.horizon + 50.0, 100.0),
            None => {
                // No map: a straight reference line along the ego's heading.
                let dir = V2::new(now.heading.cos(), now.heading.sin());
                Path {
                    lanes: vec![],
                    line: Polyline::new(vec![
                        pos - dir * 100.0,
                        pos + dir * (self.cfg.horizon + 50.0),
                    ]),
                    starts: vec![],
                }
            }
        }
    }

    // ----- observations -----

    fn observe(&self) -> Vec<Vec<Obs>> {
        let prefer_route = self.route.lanes.clone();
        let mut frames = Vec::new();
        // Each state's name is written here and copied once into its shared string.
        let mut name = String::new();
        for smp in &self.samples {
            let mut obs = Vec::new();
            for (ei, e) in self.entities.iter().enumerate() {
                let Some(st) = e.states.iter().find(|s| s.frame == smp.frame) else {
                    continue;
                };
                let pos = v(st.position);
                let prefer: &[usize] = if e.is_ego { &prefer_route } else { &[] };
                let lane = self.lane_of(pos, st.heading, prefer, false);
                let ref_lane = lane.or_else(|| self.nearest_lane(pos));
                name.clear();
                for part in [e.name.as_str(), "_at_", smp.name.as_str()] {
                    name.push_str(part);
                }
                let heading = wrap(st.heading);
                let dir = V2::new(heading.cos(), heading.sin());
                obs.push(Obs {
                    entity: ei,
                    name: Named::new(&name),
                    pos,
                    heading,
                    dir,
                    footprint: footprint_along(pos, dir, e.size.length, e.size.width),
                    speed: if e.is_static() { 0.0 } else { st.speed() },
                    vel: v(st.velocity),
                    lane,
                    ref_lane,
                    route: self.route.line.project(pos),
                    visible: true,
                });
            }
            self.visibility(&mut obs);
            frames.push(obs);
        }
        frames
    }

    /// Ray casting from the ego camera (the ego's front centre) to the centre and corners of
    /// each footprint; a participant is visible when one ray reaches it unblocked.
    fn visibility(&self, obs: &mut [Obs]) {
        let Some(ego) = obs.iter().find(|o| self.entities[o.entity].is_ego) else {
            return;
        };
        let ego_e = &self.entities[ego.entity];
        let cam = ego.pos + ego.dir * (ego_e.size.length / 2.0);
        // The footprints that can block a ray, with their boxes, nearest first by a lower
        // bound on their distance from the camera (the centre's distance less the farthest
        // corner's): a ray to a point nearer than a footprint's bound cannot reach it, so the
        // search for a blocker stops there. Whether a ray is blocked does not depend on the
        // order, so the result is that of testing every footprint.
        let mut blockers: Vec<(usize, f64, Aabb)> = obs
            .iter()
            .enumerate()
            .filter(|(_, o)| {
                let e = &self.entities[o.entity];
                self.occludes(e) && !e.is_ego
            })
            .map(|(i, o)| {
                let fp = &o.footprint;
                let reach = fp.iter().map(|c| (c - o.pos).norm()).fold(0.0, f64::max);
                // A margin far above rounding, so the bound never exceeds the true distance.
                let near = (o.pos - cam).norm() - reach - 1e-6;
                (i, near, Aabb::of(fp))
            })
            .collect();
        blockers.sort_by(|a, b| a.1.total_cmp(&b.1));
        let vis: Vec<bool> = obs
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let e = &self.entities[o.entity];
                if e.is_ego {
                    return true;
                }
                let fp = &o.footprint;
                let targets = [o.pos, fp[0], fp[1], fp[2], fp[3]];
                // The footprint that blocked the last ray to this participant is tried first
                // for the next one (its corners are usually behind the same car); a ray is
                // blocked by any of them, so the order changes no answer.
                let mut last: Option<usize> = None;
                targets.iter().any(|&t| {
                    // Pull the target point slightly towards the camera so that its own edge
                    // does not count as a blocker.
                    let t = t + (cam - t) * 1e-3;
                    let reach = (t - cam).norm();
                    let ray = SegmentProbe::new(cam, t);
                    let blocks = |&(j, near, ref bbox): &(usize, f64, Aabb)| {
                        near <= reach && j != i && ray.meets_boxed_polygon(&obs[j].footprint, bbox)
                    };
                    if last.is_some_and(|k| blocks(&blockers[k])) {
                        return false;
                    }
                    let hit = blockers
                        .iter()
                        .enumerate()
                        .take_while(|(_, (_, near, _))| *near <= reach)
                        .find(|&(k, b)| Some(k) != last && blocks(b));
                    last = hit.map(|(k, _)| k).or(last);
                    hit.is_none()
                })
            })
            .collect();
        for (o, v) in obs.iter_mut().zip(vis) {
            o.visible = v;
        }
    }

    /// Whether an entity's footprint blocks sight: vehicles, and static objects taller than
    /// 1 m (or of unknown height, except cones).
    fn occludes(&self, e: &Entity) -> bool {
        if e.is_vehicle() {
            return true;
        }
        if e.is_static() {
            return e
                .size
                .height
                .map_or(!matches!(e.category, Some(Category::TrafficCone)), |h| {
                    h > 1.0
                });
        }
        false
    }

    // ----- entity and state facts -----

    fn entity_facts(&mut self, frames: &[Vec<Obs>]) {
        let listed: Vec<bool> = (0..self.entities.len())
            .map(|i| frames.iter().any(|f| f.iter().any(|o| o.entity == i)))
            .collect();
        for (i, e) in self.entities.iter().enumerate() {
            if !listed[i] {
                continue;
            }
            self.out.class(e.class, &e.name);
            self.out.data("length", &e.name, e.size.length);
            self.out.data("width", &e.name, e.size.width);
            if let Some(h) = e.size.height {
                self.out.data("height", &e.name, h);
            }
            let display = match e.name.split_once('_') {
                Some((k, id)) => joined(&[
                    match k {
                        "ped" => "pedestrian",
                        "moto" => "motorcycle",
                        "veh" => "vehicle",
                        "obst" => "obstacle",
                        other => other,
                    },
                    " ",
                    id,
                ]),
                None => e.name.to_string(),
            };
            self.out.display(&e.name, display);
        }
    }

    /// The entity's raw states before and after the one at `frame`, for finite differences.
    fn neighbours(
        &self,
        e: &Entity<'s>,
        frame: i64,
    ) -> (Option<&'s State>, &'s State, Option<&'s State>) {
        let states: &'s [State] = e.states;
        let i = states
            .iter()
            .position(|s| s.frame == frame)
            .expect("observed");
        (
            i.checked_sub(1).map(|j| &states[j]),
            &states[i],
            states.get(i + 1),
        )
    }

    fn frame_t(&self, id: i64) -> f64 {
        self.scene.frame(id).map_or(0.0, |f| f.t)
    }

    fn state_facts(&mut self, k: usize, obs: &[Obs]) {
        let smp = self.samples[k].clone();
        for o in obs {
            let e = &self.entities[o.entity];
            let (is_static, is_vru) = (e.is_static(), e.is_vru());
            let size = e.size;
            self.out.state_of(&e.name, &o.name, &smp.name);
            if !e.is_ego {
                self.out.class(
                    if o.visible {
                        "VisibleFromEgo"
                    } else {
                        "OccludedFromEgo"
                    },
                    &o.name,
                );
            }
            self.out.data("speed", &o.name, o.speed);
            self.out.data("position_x", &o.name, o.pos.x);
            self.out.data("position_y", &o.name, o.pos.y);
            self.out.data("heading", &o.name, o.heading);
            self.out.data("route_s", &o.name, o.route.s);
            self.out.data("route_d", &o.name, o.route.d);
            let dir = o.dir;
            if !is_static {
                self.out
                    .data("longitudinal_velocity", &o.name, o.vel.dot(&dir));
                let (prev, st, next) = self.neighbours(&self.entities[o.entity], smp.frame);
                // Finite differences: backward where an earlier state exists. The state's own
                // speed is the observation's (it is not static).
                let pair = prev.map(|p| (p, st)).or(next.map(|n| (st, n)));
                let dt = pair.map(|(a, b)| self.frame_t(b.frame) - self.frame_t(a.frame));
                let speed_of = |x: &State| {
                    if std::ptr::eq(x, st) {
                        o.speed
                    } else {
                        x.speed()
                    }
                };
                let acc = match (st.acceleration, pair, dt) {
                    (Some(a), _, _) => Some(v(a).dot(&dir)),
                    (None, Some((a, b)), Some(dt)) if dt > 0.0 => {
                        Some((speed_of(b) - speed_of(a)) / dt)
                    }
                    _ => None,
                };
                if let Some(a) = acc {
                    self.out.data("acceleration", &o.name, a);
                }
                if let (Some((a, b)), Some(dt)) = (pair, dt) {
                    if dt > 0.0 {
                        self.out
                            .data("yaw_rate", &o.name, wrap(b.heading - a.heading) / dt);
                    }
                }
            }
            if let Some(li) = o.ref_lane {
                let g = &self.lanes[li];
                let f = g.centre.project(o.pos);
                let lane_heading = f.heading();
                let normal = V2::new(-lane_heading.sin(), lane_heading.cos());
                let w = g.lane.width;
                let left_extra = self.side_widths(li, true);
                let right_extra = self.side_widths(li, false);
                let keep_left = self.scene.driving_side() == DrivingSide::Left;
                if !is_static {
                    let lateral = o.vel.dot(&normal);
                    self.out.data("lateral_velocity", &o.name, lateral);
                    // Positive towards the offside: the left in right-hand traffic.
                    self.out.data(
                        "offside_lateral_velocity",
                        &o.name,
                        if keep_left { -lateral } else { lateral },
                    );
                }
                self.out
                    .data("heading_to_lane", &o.name, wrap(o.heading - lane_heading));
                self.out.data("lane_offset", &o.name, f.d);
                let half = size.width / 2.0;
                self.out.data(
                    "distance_to_left_lane_boundary",
                    &o.name,
                    w / 2.0 - f.d - half,
                );
                self.out.data(
                    "distance_to_right_lane_boundary",
                    &o.name,
                    w / 2.0 + f.d - half,
                );
                let to_left_edge = w / 2.0 - f.d - half + left_extra;
                let to_right_edge = w / 2.0 + f.d - half + right_extra;
                self.out
                    .data("distance_to_left_road_edge", &o.name, to_left_edge);
                self.out
                    .data("distance_to_right_road_edge", &o.name, to_right_edge);
                // The kerb is on the right in right-hand traffic, on the left in left-hand.
                let (kerb, offside) = if keep_left {
                    (to_left_edge, to_right_edge)
                } else {
                    (to_right_edge, to_left_edge)
                };
                self.out
                    .data("distance_to_kerb_side_road_edge", &o.name, kerb);
                self.out
                    .data("distance_to_offside_road_edge", &o.name, offside);
                if o.lane.is_some() {
                    self.out.object("in_lane", &o.name, &self.lanes[li].name);
                }
                let off = if o.lane.is_some() {
                    0.0
                } else {
                    (f.d.abs() - w / 2.0).max(0.0)
                };
                self.out.data("distance_to_drivable_area", &o.name, off);
            }
            // Inside an intersection: by its connector lane, or by its outline when known.
            let mut inside: Vec<&str> = Vec::new();
            if let Some(x) = o
                .lane
                .and_then(|l| self.lanes[l].lane.intersection.as_deref())
            {
                inside.push(x);
            }
            for (x, poly) in self
                .scene
                .map
                .intersections
                .iter()
                .zip(&self.intersection_polys)
            {
                if let Some(poly) = poly {
                    if !inside.contains(&x.id.as_str()) && point_in_polygon(o.pos, poly) {
                        inside.push(&x.id);
                    }
                }
            }
            for x in inside {
                self.out
                    .object("in_intersection", &o.name, &self.intersection_names[x]);
            }
            if !self.entities[o.entity].is_ego {
                if let Some(w) = self.lane_of(o.pos, o.heading, &[], true) {
                    let n = self.lanes[w].name.clone();
                    self.out.object("on_sidewalk", &o.name, &n);
                }
            }
            let fp = o.footprint;
            let mut nearest_crosswalk = self.cfg.horizon;
            for (poly, c) in self.crosswalk_polys.iter().zip(&self.crosswalk_names) {
                if polygons_overlap(&fp, poly) {
                    self.out.object("on_crosswalk", &o.name, c);
                    nearest_crosswalk = 0.0;
                } else if is_vru {
                    // Only vulnerable road users are given the distance.
                    nearest_crosswalk = nearest_crosswalk.min(polygon_distance(&fp, poly));
                }
            }
            if is_vru {
                self.out
                    .data("distance_to_nearest_crosswalk", &o.name, nearest_crosswalk);
            }
            if self.entities[o.entity].is_ego && k == 0 {
                if let Some(r) = &self.scene.route {
                    let c = match r.command {
                        RouteCommand::FollowLane => "follow_lane",
                        RouteCommand::GoStraight => "go_straight",
                        RouteCommand::TurnLeft => "turn_left",
                        RouteCommand::TurnRight => "turn_right",
                        RouteCommand::ChangeLaneLeft => "change_lane_left",
                        RouteCommand::ChangeLaneRight => "change_lane_right",
                        RouteCommand::Stop => "stop",
                    };
                    self.out.object("route_command", &o.name, c);
                }
            }
        }
    }

    /// Total width of the lanes beyond `lane` on one side (both directions), up to the edge.
    fn side_widths(&self, lane: usize, left: bool) -> f64 {
        self.side_width[lane][left as usize]
    }

    /// [`Adapter::side_widths`], walked through the map's neighbours (once per lane).
    fn widths_beyond(&self, lane: usize, left: bool) -> f64 {
        let mut total = 0.0;
        let mut cur = lane;
        let mut seen = vec![lane];
        let mut flipped = false;
        loop {
            let l = self.lanes[cur].lane;
            // Crossing onto an opposite lane swaps what its left and right mean.
            let side = if left != flipped { &l.left } else { &l.right };
            let Some(n) = side else { break };
            let Some(&j) = self.lane_index.get(n.lane.as_str()) else {
                break;
            };
            if seen.contains(&j) || self.lanes[j].lane.kind == LaneKind::Sidewalk {
                break;
            }
            if !n.same_direction {
                flipped = !flipped;
            }
            total += self.lanes[j].lane.width;
            seen.push(j);
            cur = j;
        }
        total
    }

    /// `ahead_of` and `left_of` between the states of one frame: every pair with the ego's state,
    /// and other pairs inside the interaction neighbourhood; `kerb_side_of` for the pairs with
    /// the ego's state (docs/scene-facts.md §4).
    fn pair_relations(&mut self, obs: &[Obs]) {
        let ego_speed = obs
            .iter()
            .find(|o| self.entities[o.entity].is_ego)
            .map_or(0.0, |o| o.speed);
        // What the test reads of each state, side by side: the loop visits every pair of the
        // frame's states (~450), and reading them through each observation and its entity
        // cost more than the test.
        let probes: Vec<PairProbe> = obs
            .iter()
            .map(|o| {
                let e = &self.entities[o.entity];
                PairProbe {
                    s: o.route.s,
                    d: o.route.d,
                    speed: o.speed,
                    length: e.size.length,
                    width: e.size.width,
                    ego: e.is_ego,
                    lane: o.lane,
                }
            })
            .collect();
        // A frame observes each entity once, so a pair of distinct states is a pair of
        // distinct entities. The relations (row i, column j: of obs[i] to obs[j]) are worked
        // out first, with no branch but the map's lanes (the outcomes are as good as random:
        // one branch each missed often), then asserted row by row. The neighbourhood is
        // symmetric and b.s − a.s is exactly −(a.s − b.s) (likewise d), so each unordered
        // pair is measured once for both its entries; the diagonal stays 0.
        let n = probes.len();
        let mut relations = vec![0u8; n * n];
        let keep_left = self.scene.driving_side() == DrivingSide::Left;
        for (i, a) in probes.iter().enumerate() {
            for (j, b) in probes.iter().enumerate().skip(i + 1) {
                let half_l = (a.length + b.length) / 2.0;
                let half_w = (a.width + b.width) / 2.0;
                let (ds, dd) = (a.s - b.s, a.d - b.d);
                let speed = a.speed.max(b.speed).max(ego_speed);
                let within = within_longitudinal(ds.abs() - half_l, speed);
                let beside = dd.abs() - half_w <= INTERACTION_GAP_D;
                let mut near = a.ego | b.ego | (within & beside);
                if within && !near {
                    near = self.side_by_side(a.lane, b.lane);
                }
                let near = u8::from(near);
                relations[i * n + j] = near * (u8::from(ds > half_l) | u8::from(dd > half_w) << 1);
                relations[j * n + i] =
                    near * (u8::from(-ds > half_l) | u8::from(-dd > half_w) << 1);
            }
        }
        for (i, row) in relations.chunks_exact(n.max(1)).enumerate() {
            for (j, &r) in row.iter().enumerate() {
                if r & AHEAD != 0 {
                    self.out.object("ahead_of", &obs[i].name, &obs[j].name);
                }
                if r & LEFT != 0 {
                    self.out.object("left_of", &obs[i].name, &obs[j].name);
                    // The state on the left is on the kerb side in left-hand traffic, on the
                    // offside in right-hand traffic (offside_of is kerb_side_of's inverse).
                    // Measured against the ego only: the rules ask where a road user is from
                    // the ego, and every pair would double the frame's pairwise facts.
                    if probes[i].ego || probes[j].ego {
                        let (kerb, off) = if keep_left { (i, j) } else { (j, i) };
                        self.out
                            .object("kerb_side_of", &obs[kerb].name, &obs[off].name);
                    }
                }
            }
        }
    }

    /// Whether two lanes are the same or neighbours (either direction), by the map: the
    /// lateral test of the neighbourhood in lane terms, which the route frame distorts on
    /// lanes that curve away from the ego route.
    fn side_by_side(&self, a: Option<usize>, b: Option<usize>) -> bool {
        let (Some(a), Some(b)) = (a, b) else {
            return false;
        };
        a == b || self.neighbours[a].contains(&Some(b)) || self.neighbours[b].contains(&Some(a))
    }

    // ----- look-ahead along each vehicle's path -----

    fn look_ahead(&mut self, k: usize, obs: &[Obs], paths: &mut LookAheadPaths) {
        let cap = self.cfg.horizon;
        let controlling = self.stop_lines_controlling(self.samples[k].frame);
        // The vehicles of one lane share its path (`paths`) and, in this frame, the
        // projections of every observation onto it; the ego's path is the route, onto which
        // `observe` has projected them already.
        let route_proj: Vec<Frenet> = obs.iter().map(|p| p.route).collect();
        if paths.route.is_none() {
            paths.route = Some(self.path_ahead(&self.route));
        }
        // The lane each vehicle looks along: its own, or for one outside every lane, the lane
        // beside it within OFF_LANE_TOLERANCE (map distances only).
        let look_lane: Vec<Option<usize>> = obs
            .iter()
            .map(|o| {
                let e = &self.entities[o.entity];
                if !e.is_vehicle() || e.is_ego {
                    return None;
                }
                o.lane.or_else(|| self.lane_beside(o.pos, o.heading))
            })
            .collect();
        for (o, &look) in obs.iter().zip(&look_lane) {
            let e = &self.entities[o.entity];
            match look {
                Some(l) if e.is_vehicle() && !e.is_ego && paths.lanes[l].is_none() => {
                    // Follow the lane in the vehicle's direction of travel.
                    let path = self.path_from(l, &[], cap + 20.0, 0.0);
                    let ahead = self.path_ahead(&path);
                    paths.lanes[l] = Some((path, ahead));
                }
                _ => {}
            }
        }
        let mut lane_proj: Vec<Option<Vec<Frenet>>> = Vec::new();
        lane_proj.resize_with(self.lanes.len(), || None);
        for (i, o) in obs.iter().enumerate() {
            let e = &self.entities[o.entity];
            if !e.is_vehicle() {
                continue;
            }
            let (path, proj, ahead): (&Path, &[Frenet], &PathAhead) = if e.is_ego {
                let ahead = paths.route.as_ref().expect("made above");
                (&self.route, &route_proj, ahead)
            } else {
                match look_lane[i].and_then(|l| Some((l, paths.lanes[l].as_ref()?))) {
                    Some((l, (path, ahead))) => {
                        let proj = lane_proj[l].get_or_insert_with(|| {
                            obs.iter().map(|p| path.line.project(p.pos)).collect()
                        });
                        (path, proj, ahead)
                    }
                    None => continue,
                }
            };
            let me = proj[i];
            let front = me.s + e.size.length / 2.0;
            let name = &o.name;
            let clamp = |x: f64| x.clamp(0.0, cap);
            // Off every lane: only what the map holds ahead (its stop lines, intersections
            // and crosswalks), not the traffic or the lane's shape, which are another lane's.
            // Either way the facts come in one order: traffic, map, shape.
            let in_lane = e.is_ego || o.lane.is_some();
            if in_lane {
                let t = self.traffic_ahead(i, obs, proj, path, ahead);
                if let Some((gap, j)) = t.lead {
                    self.out.object("directly_ahead_of", &obs[j].name, name);
                    self.out.data("gap_to_lead", name, gap);
                }
                self.out.data(
                    "free_distance_ahead",
                    name,
                    clamp(t.visible_lead.map_or(cap, |(gap, _)| gap)),
                );
                // What free_distance_ahead measures to: visible_cause_lead reads it, so that
                // the lead cause holds exactly when ClearPathAhead does not, also where an
                // occluded entity lies between (directly_ahead_of names that one).
                if let Some((_, j)) = t.visible_lead {
                    self.out
                        .object("nearest_visible_ahead_of", &obs[j].name, name);
                }
                // The same look along the lane, counting what the ego cannot see too: in a
                // queue the cars hidden behind its tail are still ahead of one another.
                self.out.data(
                    "clear_distance_ahead",
                    name,
                    clamp(t.lead.map_or(cap, |(gap, _)| gap)),
                );
                self.out
                    .data("visible_vru_distance_ahead", name, t.visible_vru);
            }
            let m = self.map_ahead(&me, front, e.size.length, path, ahead, &controlling);
            Self::emit_map_ahead(
                &mut self.out,
                (
                    &self.stop_line_names,
                    &self.intersection_names,
                    &self.crosswalk_names,
                ),
                cap,
                name,
                m,
            );
            if !in_lane {
                continue;
            }
            // Lane end: the path ends without successor, or at a lane that merges away.
            let mut end = path.line.length();
            for (pi, &l) in path.lanes.iter().enumerate() {
                if !self.merges[l].is_empty()
                    && path.starts[pi] + self.lanes[l].centre.length() > me.s
                {
                    end = end.min(path.starts[pi] + self.lanes[l].centre.length());
                }
            }
            let ends = path
                .lanes
                .last()
                .is_some_and(|&l| self.lanes[l].lane.successors.is_empty())
                || end < path.line.length();
            let d_end = if ends { clamp(end - front) } else { cap };
            self.out.data("distance_to_lane_end", name, d_end);
            // A dead end: the path ends at a lane without successor (a lane drop beside a
            // lane that goes on is one too), unlike a lane that merges on into a successor
            // it shares with the lane it joins (a zip merge, an on-ramp), which
            // distance_to_lane_end also counts.
            let dead_end = path
                .lanes
                .last()
                .is_some_and(|&l| self.lanes[l].lane.successors.is_empty());
            let d_dead = if dead_end {
                clamp(path.line.length() - front)
            } else {
                cap
            };
            self.out.data("distance_to_dead_end", name, d_dead);
            // The shape ahead as points: each vertex whose curvature exceeds that of every
            // nearer one, and each lane narrower than every nearer one, so that a nearer
            // curve or narrowing is never hidden by a sharper or narrower one farther on.
            let mut kmax = CURVATURE_RESOLUTION;
            let mut n = 0;
            for &(s, k) in &ahead.curvatures {
                if s > me.s && s - me.s <= cap && k > kmax {
                    kmax = k;
                    n += 1;
                    let p = joined(&[name.as_str(), "_curve_", itoa::Buffer::new().format(n)]);
                    self.out.class("CurvaturePoint", &p);
                    self.out.object("look_ahead_point_of", &p, name);
                    self.out.data("point_distance", &p, s - me.s);
                    self.out.data("point_curvature", &p, k);
                }
            }
            let mut wmin = f64::INFINITY;
            let mut n = 0;
            for (pi, &l) in path.lanes.iter().enumerate() {
                let start = path.starts[pi];
                let stop_s = start + self.lanes[l].centre.length();
                if stop_s < me.s || start - me.s > cap {
                    continue;
                }
                let w = self.lanes[l].lane.width;
                if w < wmin {
                    wmin = w;
                    n += 1;
                    let p = joined(&[name.as_str(), "_width_", itoa::Buffer::new().format(n)]);
                    self.out.class("LaneWidthPoint", &p);
                    self.out.object("look_ahead_point_of", &p, name);
                    self.out.data("point_distance", &p, (start - me.s).max(0.0));
                    self.out.data("point_lane_width", &p, w);
                }
            }
        }
    }

    /// What lies ahead of the vehicle state `obs[i]` among the frame's other states, in one
    /// scan of them: along `path` (onto which `proj` projects every state) the nearest entity
    /// and the nearest visible one, and in the route frame the nearest visible VRU.
    fn traffic_ahead(
        &self,
        i: usize,
        obs: &[Obs],
        proj: &[Frenet],
        path: &Path,
        ahead: &PathAhead,
    ) -> TrafficAhead {
        let (o, me) = (&obs[i], proj[i]);
        let e = &self.entities[o.entity];
        let cap = self.cfg.horizon;
        let half_w =
            |lane_idx: Option<usize>| lane_idx.map_or(1.75, |l| self.lanes[l].lane.width / 2.0);
        // What the path test of each other state reads of this one and of the path, made once.
        let no_lanes = path.lanes.is_empty();
        let (default_half_w, own_half_w) = (half_w(None), half_w(o.lane) * 0.8);
        let beyond = path.line.length() + 1.0;
        let mut t = TrafficAhead {
            lead: None,
            visible_lead: None,
            visible_vru: cap,
        };
        for (j, p) in obs.iter().enumerate() {
            // A frame observes each entity once: j == i is the state's own entity.
            if j == i {
                continue;
            }
            let pe = &self.entities[p.entity];
            // Before the path tests below, which it does not depend on: a VRU beside the lane
            // counts.
            if p.visible && pe.is_vru() {
                match vru_ahead_in_band(o, e.size, p, pe.size.length) {
                    Some(ds) if ds < t.visible_vru => t.visible_vru = ds,
                    _ => {}
                }
            }
            let f = proj[j];
            let on_path = p.lane.is_some_and(|l| ahead.on_path[l])
                || (no_lanes && f.d.abs() < default_half_w)
                || f.d.abs() < own_half_w;
            if !on_path || f.s <= me.s || f.s > beyond {
                continue;
            }
            let gap = f.s - me.s - (e.size.length + pe.size.length) / 2.0;
            if gap > cap {
                continue;
            }
            if t.lead.is_none_or(|(g, _)| gap < g) {
                t.lead = Some((gap, j));
            }
            if p.visible && t.visible_lead.is_none_or(|(g, _)| gap < g) {
                t.visible_lead = Some((gap, j));
            }
        }
        t
    }

    /// The map features ahead of a vehicle state along `path`: the next stop line (index),
    /// the next one that `controlling` (per stop line of the map) says controls it,
    /// intersection (id) and crosswalk (index), each with its distance, within the horizon.
    fn map_ahead(
        &self,
        me: &Frenet,
        front: f64,
        length: f64,
        path: &Path,
        ahead: &PathAhead,
        controlling: &[bool],
    ) -> MapAhead<'s> {
        let cap = self.cfg.horizon;
        // Stop lines on the path: the nearest, and the nearest that controls (the causes read
        // it, so that a line whose lights all show green does not explain a braking).
        let mut stop: Option<(f64, usize)> = None;
        let mut controlling_stop: Option<(f64, usize)> = None;
        for &(s, sl) in &ahead.stop_lines {
            let d = s - front;
            if !(0.0..=cap).contains(&d) {
                continue;
            }
            if stop.is_none_or(|(x, _)| d < x) {
                stop = Some((d, sl));
            }
            if controlling[sl] && controlling_stop.is_none_or(|(x, _)| d < x) {
                controlling_stop = Some((d, sl));
            }
        }
        // Next intersection: the first path lane inside one, from the vehicle on.
        let mut inter: Option<(f64, &'s str)> = None;
        for (pi, &l) in path.lanes.iter().enumerate() {
            let Some(x) = &self.lanes[l].lane.intersection else {
                continue;
            };
            let start = path.starts[pi];
            let end = path
                .starts
                .get(pi + 1)
                .copied()
                .unwrap_or(path.line.length());
            if end < me.s {
                continue;
            }
            let d = if start <= front { 0.0 } else { start - front };
            if d <= cap {
                inter = Some((d, x.as_str()));
            }
            break;
        }
        // Next crosswalk the path runs through.
        let mut cross: Option<(f64, usize)> = None;
        for &(near, far, c) in &ahead.crosswalks {
            if far < front - length {
                continue;
            }
            let d = (near - front).max(0.0);
            if d <= cap && cross.is_none_or(|(x, _)| d < x) {
                cross = Some((d, c));
            }
        }
        MapAhead {
            stop,
            controlling_stop,
            inter,
            cross,
        }
    }

    /// Asserts [`Adapter::map_ahead`]'s findings for state `name`: the distances (the cap
    /// when there is none) and the `next_*` relations. It takes the fields it needs, not
    /// `self`: the look-ahead's path may be the route, borrowed from `self` meanwhile.
    fn emit_map_ahead(
        out: &mut S,
        names: (&[Named], &FxHashMap<&'s str, Named>, &[Named]),
        cap: f64,
        name: &Named,
        m: MapAhead<'s>,
    ) {
        let (stop_lines, intersections, crosswalks) = names;
        out.data("distance_to_stop_line", name, m.stop.map_or(cap, |s| s.0));
        if let Some((_, sl)) = m.stop {
            out.object("next_stop_line", name, &stop_lines[sl]);
        }
        out.data(
            "distance_to_controlling_stop_line",
            name,
            m.controlling_stop.map_or(cap, |s| s.0),
        );
        if let Some((_, sl)) = m.controlling_stop {
            out.object("next_controlling_stop_line", name, &stop_lines[sl]);
        }
        out.data(
            "distance_to_intersection",
            name,
            m.inter.as_ref().map_or(cap, |x| x.0),
        );
        if let Some((_, x)) = m.inter {
            out.object("next_intersection", name, &intersections[x]);
        }
        out.data("distance_to_crosswalk", name, m.cross.map_or(cap, |x| x.0));
        if let Some((_, c)) = m.cross {
            out.object("next_crosswalk", name, &crosswalks[c]);
        }
    }

    /// The lane beside a position outside every lane polygon: of the listed driving lanes
    /// whose direction lies within a quarter turn of `heading`, and beside whose length the
    /// position lies at most [`OFF_LANE_TOLERANCE`] outside the lane's edge, the nearest.
    fn lane_beside(&self, pos: V2, heading: f64) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        for (i, g) in self.lanes.iter().enumerate() {
            if !g.listed || !matches!(g.lane.kind, LaneKind::Driving | LaneKind::Bus) {
                continue;
            }
            let f = g.centre.project(pos);
            let outside = f.d.abs() - g.lane.width / 2.0;
            if f.s < 0.0
                || f.s > g.centre.length()
                || outside > OFF_LANE_TOLERANCE
                || wrap(heading - f.heading()).abs() >= std::f64::consts::FRAC_PI_2
            {
                continue;
            }
            if best.is_none_or(|(b, _)| outside < b) {
                best = Some((outside, i));
            }
        }
        best.map(|b| b.1)
    }

    /// The stop lines, crosswalks and curvatures along `path` ([`PathAhead`]).
    fn path_ahead(&self, path: &Path) -> PathAhead {
        let stop_lines = self
            .scene
            .map
            .stop_lines
            .iter()
            .enumerate()
            .filter_map(|(i, sl)| {
                let &li = self.lane_index.get(sl.lane.as_str())?;
                if !path.lanes.contains(&li) || !self.lanes[li].listed {
                    return None;
                }
                let mid = (v(sl.points[0]) + v(sl.points[1])) / 2.0;
                Some((path.line.project(mid).s, i))
            })
            .collect();
        let crosswalks = self
            .crosswalk_polys
            .iter()
            .enumerate()
            .filter(|(_, poly)| {
                let bbox = Aabb::of(poly);
                path.line
                    .points()
                    .windows(2)
                    .any(|w| segment_meets_boxed_polygon(w[0], w[1], poly, &bbox))
            })
            .map(|(c, poly)| {
                let (mut near, mut far) = (f64::INFINITY, f64::NEG_INFINITY);
                for q in poly {
                    let s = path.line.project(*q).s;
                    near = near.min(s);
                    far = far.max(s);
                }
                (near, far, c)
            })
            .collect();
        let mut on_path = vec![false; self.lanes.len()];
        for &l in &path.lanes {
            on_path[l] = true;
        }
        PathAhead {
            stop_lines,
            crosswalks,
            curvatures: path.line.curvatures(),
            on_path,
        }
    }

    // ----- occlusion shadows (current frame) -----

    fn occlusion(&mut self, now: &[Obs]) {
        let Some(ego) = now.iter().find(|o| self.entities[o.entity].is_ego) else {
            return;
        };
        let ego_e = &self.entities[ego.entity];
        let cam = ego.pos + ego.dir * (ego_e.size.length / 2.0);
        let range = self.cfg.occlusion_range;
        let mut n = 0;
        for occ in now {
            let e = &self.entities[occ.entity];
            if e.is_ego || !(e.is_vehicle() || (e.is_static() && self.occludes(e))) {
                continue;
            }
            if (occ.pos - ego.pos).norm() > range {
                continue;
            }
            let fp = occ.footprint;
            let to_c = occ.pos - cam;
            let base = to_c.y.atan2(to_c.x);
            // The two corners of extreme bearing, relative to the bearing of the centre.
            let mut lo = (f64::INFINITY, fp[0]);
            let mut hi = (f64::NEG_INFINITY, fp[0]);
            for &c in &fp {
                let d = c - cam;
                let a = wrap(d.y.atan2(d.x) - base);
                if a < lo.0 {
                    lo = (a, c);
                }
                if a > hi.0 {
                    hi = (a, c);
                }
            }
            let far = |a: f64| cam + V2::new((base + a).cos(), (base + a).sin()) * range;
            if (lo.1 - cam).norm() >= range
                || (hi.1 - cam).norm() >= range
                || hi.0 - lo.0 >= std::f64::consts::PI
            {
                continue;
            }
            let mid = (lo.0 + hi.0) / 2.0;
            let shadow = vec![lo.1, hi.1, far(hi.0), far(mid), far(lo.0)];
            n += 1;
            let r = format!("occ_{n}");
            self.out.class("OccludedRegion", &r);
            self.out.object("occluded_by", &r, &e.name.clone());
            let (mut s0, mut s1, mut d0, mut d1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for p in &shadow {
                let f = self.route.line.project(*p);
                s0 = s0.min(f.s);
                s1 = s1.max(f.s);
                d0 = d0.min(f.d);
                d1 = d1.max(f.d);
            }
            self.out.data("region_s_min", &r, s0);
            self.out.data("region_s_max", &r, s1);
            self.out.data("region_d_min", &r, d0);
            self.out.data("region_d_max", &r, d1);
            // The shadow's box once, and the lanes' kept ones: it is tested against every
            // listed lane, crosswalk and state.
            let shadow_box = Aabb::of(&shadow);
            let covered: Vec<&Named> = self
                .lanes
                .iter()
                .filter(|g| {
                    g.listed && polygons_overlap_boxed(&shadow, &shadow_box, &g.polygon, &g.bbox)
                })
                .map(|g| &g.name)
                .chain(
                    self.crosswalk_polys
                        .iter()
                        .zip(&self.crosswalk_names)
                        .filter(|(poly, _)| {
                            polygons_overlap_boxed(&shadow, &shadow_box, poly, &Aabb::of(poly))
                        })
                        .map(|(_, name)| name),
                )
                .collect();
            for c in covered {
                self.out.object("covers", &r, c);
            }
            for o in now {
                if o.entity == occ.entity || self.entities[o.entity].is_ego {
                    continue;
                }
                let fp = &o.footprint;
                if polygons_overlap_boxed(fp, &Aabb::of(fp), &shadow, &shadow_box) {
                    self.out.object("in_region", &o.name, &r);
                }
            }
        }
    }

    // ----- path conflicts with the ego (current frame) -----

    fn predicted(&self, o: &Obs) -> Option<Polyline> {
        let e = &self.entities[o.entity];
        if e.is_static() {
            return None;
        }
        let t = self.cfg.conflict_time;
        let dir = o.dir;
        let front = o.pos + dir * (e.size.length / 2.0);
        if e.is_vru() || o.lane.is_none() {
            let dist = if e.is_vru() {
                (o.speed * t).max(6.0)
            } else {
                o.speed * t
            };
            if dist < 0.5 {
                return None;
            }
            return Some(Polyline::new(vec![front, front + dir * dist]));
        }
        let dist = o.speed * t;
        if dist < 0.5 {
            return None;
        }
        let path = if e.is_ego {
            None
        } else {
            Some(self.path_from(o.lane.expect("checked"), &[], dist + 10.0, 0.0))
        };
        let line = path.as_ref().map_or(&self.route.line, |p| &p.line);
        let s = line.project(front).s;
        Some(line.slice(s, s + dist))
    }

    fn conflicts(&mut self, now: &[Obs]) {
        let Some(ego) = now.iter().find(|o| self.entities[o.entity].is_ego) else {
            return;
        };
        let ego_speed_dist = (ego.speed * self.cfg.conflict_time).max(6.0);
        let ego_front =
            self.route.line.project(ego.pos).s + self.entities[ego.entity].size.length / 2.0;
        let ego_path = self.route.line.slice(ego_front, ego_front + ego_speed_dist);
        let mut n = 0;
        for p in now {
            let e = &self.entities[p.entity];
            if e.is_ego || e.is_static() {
                continue;
            }
            // Traffic in the ego's own lanes follows or leads; it does not cross.
            if p.lane.is_some_and(|l| self.route.lanes.contains(&l)) && !e.is_vru() {
                continue;
            }
            let Some(pred) = self.predicted(p) else {
                continue;
            };
            let Some((sp, se)) = first_crossing(&pred, &ego_path) else {
                continue;
            };
            n += 1;
            let c = format!("conflict_{n}");
            let (point, _) = ego_path.at(se);
            self.out.class("PathConflict", &c);
            self.out.object("conflict_subject", &c, &p.name);
            self.out.object("conflict_object", &c, &ego.name);
            self.out.data("subject_distance_to_conflict", &c, sp);
            self.out.data("object_distance_to_conflict", &c, se);
            let mut at: Vec<&Named> = Vec::new();
            for (poly, name) in self.crosswalk_polys.iter().zip(&self.crosswalk_names) {
                if point_in_polygon(point, poly) {
                    at.push(name);
                }
            }
            for g in self
                .lanes
                .iter()
                .filter(|g| g.listed && point_in_boxed_polygon(point, &g.polygon, &g.bbox))
            {
                at.push(&g.name);
                if let Some(x) = &g.lane.intersection {
                    at.push(&self.intersection_names[x.as_str()]);
                }
            }
            at.sort_by(|a, b| a.as_str().cmp(b.as_str()));
            at.dedup_by(|a, b| a.as_str() == b.as_str());
            for e in at {
                self.out.object("conflict_at", &c, e);
            }
        }
    }
}

/// One candidate of `visible_vru_distance_ahead` (docs/scene-facts.md §3) for the vehicle
/// state `s` of size `s_size`: route_s(p) − route_s(s) when the pedestrian or cyclist state `p`
/// (of length `p_length`) is ahead of s (`ahead_of`: the difference exceeds half their
/// lengths) and within the near-path band beside it (|route_d(p) − route_d(s)| − W_s/2 < 2 m).
/// The same numbers, in the same order of operations, as the conditions of `near_path` and
/// `visible_cause_vru_near_path` (rules-src/lanes.drkl, causes.drkl), so that a measure above
/// the visible-cause reach rules that cause out exactly. The caller keeps the smallest, capped
/// at the horizon, over the VRUs the ego sees.
fn vru_ahead_in_band(s: &Obs, s_size: Size, p: &Obs, p_length: f64) -> Option<f64> {
    let ds = p.route.s - s.route.s;
    let ahead = ds > (p_length + s_size.length) / 2.0;
    let near = (p.route.d - s.route.d).abs() - s_size.width / 2.0 < NEAR_PATH_LATERAL;
    (ahead && near).then_some(ds)
}

/// The lane polygon: both boundaries when given, else the centreline widened by width/2.
fn lane_polygon(l: &Lane, centre: &Polyline) -> Vec<V2> {
    if let (Some(left), Some(right)) = (&l.left_boundary, &l.right_boundary) {
        let mut poly: Vec<V2> = left.iter().map(|&p| v(p)).collect();
        poly.extend(right.iter().rev().map(|&p| v(p)));
        return poly;
    }
    let half = l.width / 2.0;
    let mut left = Vec::new();
    let mut right = Vec::new();
    let pts = centre.points();
    let n = pts.len();
    for i in 0..n {
        let a = pts[i.saturating_sub(1).min(n - 2)];
        let b = pts[(i.max(1)).min(n - 1)];
        let t = (b - a).normalize();
        let nrm = V2::new(-t.y, t.x);
        left.push(pts[i] + nrm * half);
        right.push(pts[i] - nrm * half);
    }
    right.reverse();
    left.extend(right);
    left
}

/// Names entity individuals by kind and id, for callers that map names back to tracks.
pub fn entity_names(scene: &Scene) -> BTreeMap<u64, String> {
    scene
        .agents
        .iter()
        .map(|a| {
            let prefix = if a.category.is_static() {
                "obst"
            } else {
                kind_name(a.category)
            };
            (a.id, format!("{prefix}_{}", a.id))
        })
        .collect()
}
