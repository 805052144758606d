//! CommonRoad XML (formats 2018b and 2020a) → scene.
//!
//! Lanelets become lanes, dynamic obstacles agents with their trajectories, static obstacles
//! one-state agents. The ego is the dynamic obstacle that the planning problem's initial state
//! describes (same id, or the same position at the same time step); its trajectory gives the
//! ego's history and logged future. When no obstacle is the ego, the ego is the planning
//! problem's initial state alone and the current frame is that state's time step.

use crate::error::SceneError;
use crate::format::*;
use roxmltree::{Document, Node};
use std::collections::BTreeMap;

/// Options of the CommonRoad importer.
#[derive(Debug, Clone, Default)]
pub struct CommonRoadOptions {
    /// Time step of the current frame; by default 2 s after the ego track's first step (so that
    /// four history frames at 2 Hz exist), or its last step if the track is shorter.
    pub current_step: Option<i64>,
    /// The obstacle id to use as the ego instead of matching the planning problem.
    pub ego_id: Option<u64>,
}

/// Reads one CommonRoad XML document.
pub fn import_commonroad(
    text: &str,
    file: &str,
    opts: &CommonRoadOptions,
) -> Result<Scene, SceneError> {
    let doc = Document::parse(text)
        .map_err(|e| SceneError::import(file, format!("XML {}", e.pos()), e.to_string()))?;
    let root = doc.root_element();
    if root.tag_name().name() != "commonRoad" {
        return Err(SceneError::import(
            file,
            format!("<{}>", root.tag_name().name()),
            "the root element is not <commonRoad>; is this a CommonRoad scenario?",
        ));
    }
    let cx = Ctx { file };
    let version = root
        .attribute("commonRoadVersion")
        .unwrap_or("unknown")
        .to_string();
    let dt: f64 = match root.attribute("timeStepSize") {
        Some(v) => cx.parse_num(v, "<commonRoad timeStepSize>")?,
        None => 0.1,
    };
    if dt <= 0.0 {
        return Err(cx.err(
            "<commonRoad timeStepSize>",
            format!("time step {dt} is not positive"),
        ));
    }
    // The file name, not the benchmark id: several converted scenarios share one benchmark id.
    let benchmark = root.attribute("benchmarkID").unwrap_or("none");
    let id = file_stem(file);

    let signs = cx.traffic_signs(root)?;
    let light_positions = cx.light_positions(root)?;
    let mut map = cx.lanelets(root, &signs)?;
    cx.intersections(root, &mut map)?;

    let mut obstacles = Vec::new();
    for node in root.children().filter(Node::is_element) {
        match node.tag_name().name() {
            "dynamicObstacle" => obstacles.push(cx.obstacle(node, false)?),
            "staticObstacle" => obstacles.push(cx.obstacle(node, true)?),
            // 2018b: one element with a role.
            "obstacle" => {
                let role = child_text(node, "role").unwrap_or("dynamic");
                obstacles.push(cx.obstacle(node, role == "static")?)
            }
            _ => {}
        }
    }
    let problem = cx.planning_problem(root)?;

    // Which obstacle is the ego.
    let ego_index = match opts.ego_id {
        Some(want) => Some(obstacles.iter().position(|o| o.id == want).ok_or_else(|| {
            cx.err(
                format!("obstacle {want}"),
                "no obstacle has this id (--ego)",
            )
        })?),
        None => problem.as_ref().and_then(|p| {
            obstacles.iter().position(|o| o.id == p.id).or_else(|| {
                obstacles.iter().position(|o| {
                    o.states.iter().any(|s| {
                        s.step == p.state.step
                            && (s.position[0] - p.state.position[0])
                                .hypot(s.position[1] - p.state.position[1])
                                < 0.5
                    })
                })
            })
        }),
    };
    let (ego_size, ego_states) = match (ego_index, &problem) {
        (Some(i), _) => {
            let o = obstacles.remove(i);
            (o.size, o.states)
        }
        (None, Some(p)) => {
            // Without an ego track, the planning problem's vehicle: a typical car footprint.
            let size = Size {
                length: 4.5,
                width: 1.8,
                height: None,
            };
            (size, vec![p.state])
        }
        (None, None) => {
            return Err(cx.err(
                "<planningProblem>",
                "no planning problem and no --ego obstacle: the scene has no ego vehicle",
            ))
        }
    };
    let first = ego_states.first().map(|s| s.step).unwrap_or(0);
    let last = ego_states.last().map(|s| s.step).unwrap_or(0);
    let steps_2s = (2.0 / dt).round() as i64;
    let current = opts.current_step.unwrap_or((first + steps_2s).min(last));
    if !ego_states.iter().any(|s| s.step == current) {
        return Err(cx.err(
            "--at",
            format!("the ego has no state at time step {current} (it has steps {first}..={last})"),
        ));
    }

    let mut steps: Vec<i64> = ego_states
        .iter()
        .map(|s| s.step)
        .filter(|&s| s <= current)
        .collect();
    for o in &obstacles {
        steps.extend(o.states.iter().map(|s| s.step));
    }
    steps.retain(|&s| s <= current);
    steps.sort_unstable();
    steps.dedup();
    let frames: Vec<Frame> = steps
        .iter()
        .map(|&s| Frame {
            id: s,
            t: s as f64 * dt,
        })
        .collect();

    let to_state = |s: &ObsState| State {
        frame: s.step,
        position: s.position,
        heading: s.orientation,
        velocity: [
            s.velocity * s.orientation.cos(),
            s.velocity * s.orientation.sin(),
        ],
        acceleration: s
            .acceleration
            .map(|a| [a * s.orientation.cos(), a * s.orientation.sin()]),
    };
    let ego = EgoTrack {
        size: ego_size,
        states: ego_states
            .iter()
            .filter(|s| s.step <= current)
            .map(to_state)
            .collect(),
        future: ego_states
            .iter()
            .filter(|s| s.step > current)
            .map(|s| FuturePose {
                t: s.step as f64 * dt,
                position: s.position,
                heading: s.orientation,
                velocity: Some(to_state(s).velocity),
            })
            .collect(),
    };
    let agents = obstacles
        .iter()
        .filter_map(|o| {
            let states: Vec<State> = o
                .states
                .iter()
                .filter(|s| s.step <= current)
                .map(to_state)
                .collect();
            (!states.is_empty()).then_some(AgentTrack {
                id: o.id,
                category: o.category,
                size: o.size,
                states,
            })
        })
        .collect();
    let cycles = cx.light_cycles(root);
    for l in &mut map.traffic_lights {
        l.position = light_positions.get(&l.id).copied().flatten();
        l.states = steps
            .iter()
            .filter_map(|&s| {
                light_colour_at(&l.id, &cycles, s).map(|c| LightState { frame: s, state: c })
            })
            .collect();
    }
    map.traffic_lights.retain(|l| !l.lanes.is_empty());
    let driving_side = driving_side_of_benchmark(benchmark).or(driving_side_of_benchmark(&id));
    let scene = Scene {
        version: FORMAT_VERSION,
        id,
        source: Some(SourceInfo {
            dataset: "commonroad".into(),
            file: Some(file.to_string()),
            note: Some(format!(
                "CommonRoad {version}, benchmark {benchmark}, time step {dt} s"
            )),
        }),
        frames,
        current_frame: current,
        ego,
        agents,
        map,
        route: None,
        driving_side,
    };
    crate::io::check(scene, file)
}

/// ISO 3166-1 alpha-3 codes of the countries and territories that drive on the left, as
/// CommonRoad benchmark ids begin with them (`GBR_...`, `JPN_...`).
pub const LEFT_HAND_TRAFFIC_COUNTRIES: &[&str] = &[
    "AIA", "ATG", "AUS", "BGD", "BHS", "BMU", "BRB", "BRN", "BTN", "BWA", "CYM", "CYP", "DMA",
    "FJI", "FLK", "GBR", "GGY", "GRD", "GUY", "HKG", "IDN", "IMN", "IND", "IRL", "JAM", "JEY",
    "JPN", "KEN", "KIR", "KNA", "LCA", "LKA", "LSO", "MAC", "MDV", "MLT", "MOZ", "MSR", "MUS",
    "MWI", "MYS", "NAM", "NPL", "NRU", "NZL", "PAK", "PNG", "SGP", "SLB", "SUR", "SWZ", "SYC",
    "TCA", "THA", "TLS", "TON", "TTO", "TUV", "TZA", "UGA", "VCT", "VGB", "VIR", "WSM", "ZAF",
    "ZMB", "ZWE",
];

/// The driving side a CommonRoad benchmark id states through its country code (the part
/// before the first `_`, ISO 3166-1 alpha-3: `GBR_...` is the UK): left for the countries of
/// [`LEFT_HAND_TRAFFIC_COUNTRIES`], none otherwise (`DEU_...`, the fictional `ZAM_...`, the
/// converted `OSC_...`), which the format reads as right-hand traffic. CommonRoad XML has no
/// other location field the side could come from (2020a's `<location>` holds a GeoNames id and
/// GPS coordinates, not a country); `import::override_driving_side` overrides.
pub fn driving_side_of_benchmark(id: &str) -> Option<DrivingSide> {
    let code = id.split('_').next()?;
    LEFT_HAND_TRAFFIC_COUNTRIES
        .contains(&code)
        .then_some(DrivingSide::Left)
}

fn file_stem(file: &str) -> String {
    std::path::Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "commonroad".into())
}

fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    n.children().find(|c| c.has_tag_name(name))
}

fn children<'a, 'i: 'a>(n: Node<'a, 'i>, name: &'a str) -> impl Iterator<Item = Node<'a, 'i>> + 'a {
    n.children().filter(move |c| c.has_tag_name(name))
}

fn child_text<'a>(n: Node<'a, '_>, name: &str) -> Option<&'a str> {
    child(n, name).and_then(|c| c.text()).map(str::trim)
}

/// An obstacle state at an integer time step.
#[derive(Debug, Clone, Copy)]
struct ObsState {
    step: i64,
    position: Point,
    orientation: f64,
    velocity: f64,
    acceleration: Option<f64>,
}

struct Obstacle {
    id: u64,
    category: Category,
    size: Size,
    states: Vec<ObsState>,
}

struct Problem {
    id: u64,
    state: ObsState,
}

/// Light id → (offset, [(duration, colour)]), in time steps.
type LightCycles = BTreeMap<String, (i64, Vec<(i64, LightColor)>)>;

struct Ctx<'f> {
    file: &'f str,
}

impl Ctx<'_> {
    fn err(&self, place: impl Into<String>, problem: impl Into<String>) -> SceneError {
        SceneError::import(self.file, place, problem)
    }

    fn parse_num(&self, text: &str, place: &str) -> Result<f64, SceneError> {
        let v: f64 = text
            .trim()
            .parse()
            .map_err(|_| self.err(place, format!("`{}` is not a number", text.trim())))?;
        if !v.is_finite() {
            return Err(self.err(place, format!("{v} is not a finite number")));
        }
        Ok(v)
    }

    fn place(&self, n: Node) -> String {
        let pos = n.document().text_pos_at(n.range().start);
        let id = n
            .attribute("id")
            .map(|i| format!(" id=\"{i}\""))
            .unwrap_or_default();
        format!("line {}, <{}{}>", pos.row, n.tag_name().name(), id)
    }

    fn num_child(&self, n: Node, name: &str) -> Result<f64, SceneError> {
        let c =
            child(n, name).ok_or_else(|| self.err(self.place(n), format!("missing <{name}>")))?;
        self.parse_num(c.text().unwrap_or(""), &self.place(c))
    }

    /// A value given as `<exact>` or as an interval (its midpoint).
    fn value(&self, n: Node) -> Result<f64, SceneError> {
        if let Some(e) = child(n, "exact") {
            return self.parse_num(e.text().unwrap_or(""), &self.place(e));
        }
        if child(n, "intervalStart").is_some() {
            let a = self.num_child(n, "intervalStart")?;
            let b = self.num_child(n, "intervalEnd")?;
            return Ok((a + b) / 2.0);
        }
        self.parse_num(n.text().unwrap_or(""), &self.place(n))
    }

    fn point(&self, n: Node) -> Result<Point, SceneError> {
        Ok([self.num_child(n, "x")?, self.num_child(n, "y")?])
    }

    fn points(&self, n: Node) -> Result<Vec<Point>, SceneError> {
        children(n, "point").map(|p| self.point(p)).collect()
    }

    /// A position: a point, or the centre of a shape (rectangle, circle, polygon).
    fn position(&self, n: Node) -> Result<Point, SceneError> {
        if let Some(p) = child(n, "point") {
            return self.point(p);
        }
        for shape in ["rectangle", "circle"] {
            if let Some(s) = child(n, shape) {
                return self.point(child(s, "center").ok_or_else(|| {
                    self.err(self.place(s), "a position shape without <center>")
                })?);
            }
        }
        if let Some(poly) = child(n, "polygon") {
            let pts = self.points(poly)?;
            if !pts.is_empty() {
                let k = pts.len() as f64;
                let sx: f64 = pts.iter().map(|p| p[0]).sum();
                let sy: f64 = pts.iter().map(|p| p[1]).sum();
                return Ok([sx / k, sy / k]);
            }
        }
        Err(self.err(self.place(n), "a position without a point or a shape"))
    }

    fn state(&self, n: Node) -> Result<ObsState, SceneError> {
        let need = |name: &str| {
            child(n, name).ok_or_else(|| self.err(self.place(n), format!("missing <{name}>")))
        };
        let step = self.value(need("time")?)?;
        Ok(ObsState {
            step: step.round() as i64,
            position: self.position(need("position")?)?,
            orientation: child(n, "orientation")
                .map(|o| self.value(o))
                .transpose()?
                .unwrap_or(0.0),
            velocity: child(n, "velocity")
                .map(|o| self.value(o))
                .transpose()?
                .unwrap_or(0.0),
            acceleration: child(n, "acceleration")
                .map(|o| self.value(o))
                .transpose()?,
        })
    }

    fn shape_size(&self, n: Node) -> Result<Size, SceneError> {
        let shape = child(n, "shape").ok_or_else(|| self.err(self.place(n), "missing <shape>"))?;
        if let Some(r) = child(shape, "rectangle") {
            return Ok(Size {
                length: self.num_child(r, "length")?,
                width: self.num_child(r, "width")?,
                height: None,
            });
        }
        if let Some(c) = child(shape, "circle") {
            let d = 2.0 * self.num_child(c, "radius")?;
            return Ok(Size {
                length: d,
                width: d,
                height: None,
            });
        }
        if let Some(p) = child(shape, "polygon") {
            let pts = self.points(p)?;
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for q in &pts {
                x0 = x0.min(q[0]);
                x1 = x1.max(q[0]);
                y0 = y0.min(q[1]);
                y1 = y1.max(q[1]);
            }
            if pts.len() >= 3 {
                return Ok(Size {
                    length: x1 - x0,
                    width: y1 - y0,
                    height: None,
                });
            }
        }
        Err(self.err(
            self.place(shape),
            "unsupported shape (expected rectangle, circle or polygon)",
        ))
    }

    fn category(&self, n: Node) -> Result<Category, SceneError> {
        let t = child_text(n, "type").unwrap_or("unknown");
        Ok(match t {
            "car" | "taxi" => Category::Car,
            "truck" => Category::Truck,
            "bus" => Category::Bus,
            "motorcycle" => Category::Motorcycle,
            "bicycle" => Category::Bicycle,
            "pedestrian" => Category::Pedestrian,
            "priorityVehicle" | "unknown" | "train" => Category::Vehicle,
            "parkedVehicle" | "building" | "pillar" | "median_strip" | "roadBoundary" => {
                Category::StaticObstacle
            }
            "constructionZone" => Category::ConstructionSign,
            other => {
                return Err(self.err(
                    self.place(n),
                    format!("unknown obstacle type `{other}` (expected a CommonRoad ObstacleType such as car, truck, bus, pedestrian, bicycle, parkedVehicle)"),
                ))
            }
        })
    }

    fn obstacle(&self, n: Node, is_static: bool) -> Result<Obstacle, SceneError> {
        let id = self.id(n)?;
        let mut category = self.category(n)?;
        if is_static
            && !category.is_static()
            && matches!(category, Category::Vehicle | Category::Car)
        {
            category = Category::StaticObstacle;
        }
        let size = self.shape_size(n)?;
        let mut states = Vec::new();
        match child(n, "initialState") {
            Some(init) => states.push(self.state(init)?),
            None if is_static => {
                // 2018b static obstacles may carry their pose in the shape alone.
                let shape = child(n, "shape").expect("checked by shape_size");
                let orientation = child(shape, "rectangle")
                    .and_then(|r| child_text(r, "orientation"))
                    .map(|t| self.parse_num(t, &self.place(shape)))
                    .transpose()?
                    .unwrap_or(0.0);
                let position = self.position(shape)?;
                states.push(ObsState {
                    step: 0,
                    position,
                    orientation,
                    velocity: 0.0,
                    acceleration: None,
                });
            }
            None => return Err(self.err(self.place(n), "missing <initialState>")),
        }
        if let Some(traj) = child(n, "trajectory") {
            for s in children(traj, "state") {
                states.push(self.state(s)?);
            }
        }
        states.sort_by_key(|s| s.step);
        states.dedup_by_key(|s| s.step);
        Ok(Obstacle {
            id,
            category,
            size,
            states,
        })
    }

    fn id(&self, n: Node) -> Result<u64, SceneError> {
        let raw = n
            .attribute("id")
            .ok_or_else(|| self.err(self.place(n), "missing id attribute"))?;
        raw.trim().parse().map_err(|_| {
            self.err(
                self.place(n),
                format!("id `{raw}` is not a non-negative integer"),
            )
        })
    }

    fn planning_problem(&self, root: Node) -> Result<Option<Problem>, SceneError> {
        let Some(pp) = children(root, "planningProblem").next() else {
            return Ok(None);
        };
        let init = child(pp, "initialState")
            .ok_or_else(|| self.err(self.place(pp), "missing <initialState>"))?;
        Ok(Some(Problem {
            id: self.id(pp)?,
            state: self.state(init)?,
        }))
    }

    /// Traffic signs by id: what they mean for the lanes that reference them.
    fn traffic_signs(&self, root: Node) -> Result<BTreeMap<String, TrafficSign>, SceneError> {
        let mut out = BTreeMap::new();
        for s in children(root, "trafficSign") {
            let id = s.attribute("id").unwrap_or_default().to_string();
            let position = child(s, "position").map(|p| self.position(p)).transpose()?;
            for e in children(s, "trafficSignElement") {
                let code = child_text(e, "trafficSignID").unwrap_or("");
                let value = child_text(e, "additionalValue")
                    .map(|v| self.parse_num(v, &self.place(e)))
                    .transpose()?;
                // German codes (the data's); US codes map by their MUTCD names.
                let kind = match code {
                    "274" | "R2-1" => SignKind::SpeedLimit,
                    "206" | "R1-1" => SignKind::Stop,
                    "205" | "R1-2" => SignKind::Yield,
                    // 306 priority road; 301 priority at the next intersection only, which
                    // is what an approach's priority means to the adapter.
                    "306" | "301" => SignKind::PriorityRoad,
                    "276" => SignKind::NoOvertaking,
                    "350" => SignKind::PedestrianCrossing,
                    _ => SignKind::Other,
                };
                let key = if out.contains_key(&id) {
                    format!("{id}_{code}")
                } else {
                    id.clone()
                };
                out.insert(
                    key.clone(),
                    TrafficSign {
                        id: key,
                        kind,
                        value: if kind == SignKind::SpeedLimit {
                            value
                        } else {
                            None
                        },
                        lanes: vec![],
                        position,
                    },
                );
            }
        }
        Ok(out)
    }

    fn light_positions(&self, root: Node) -> Result<BTreeMap<String, Option<Point>>, SceneError> {
        let mut out = BTreeMap::new();
        for l in children(root, "trafficLight") {
            let id = l.attribute("id").unwrap_or_default().to_string();
            out.insert(
                id,
                child(l, "position").map(|p| self.position(p)).transpose()?,
            );
        }
        Ok(out)
    }

    /// Light cycles by light id: (offset, [(duration, colour)]), in time steps.
    fn light_cycles(&self, root: Node) -> LightCycles {
        let mut out = BTreeMap::new();
        for l in children(root, "trafficLight") {
            let id = l.attribute("id").unwrap_or_default().to_string();
            let Some(cycle) = child(l, "cycle") else {
                continue;
            };
            let offset = child_text(cycle, "timeOffset")
                .and_then(|t| t.parse::<f64>().ok())
                .unwrap_or(0.0) as i64;
            let elems = children(cycle, "cycleElement")
                .filter_map(|e| {
                    let d = child_text(e, "duration")?.parse::<f64>().ok()? as i64;
                    let c = match child_text(e, "color")? {
                        "red" => LightColor::Red,
                        "yellow" => LightColor::Yellow,
                        "redYellow" => LightColor::RedYellow,
                        "green" => LightColor::Green,
                        "inactive" => LightColor::Off,
                        _ => LightColor::Unknown,
                    };
                    Some((d, c))
                })
                .collect();
            out.insert(id, (offset, elems));
        }
        out
    }

    fn lanelets(
        &self,
        root: Node,
        signs: &BTreeMap<String, TrafficSign>,
    ) -> Result<Map, SceneError> {
        let mut map = Map::default();
        let mut sign_lanes: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut light_lanes: BTreeMap<String, Vec<String>> = BTreeMap::new();
        for n in children(root, "lanelet") {
            let id = n.attribute("id").unwrap_or_default().to_string();
            let place = self.place(n);
            let left = self.points(
                child(n, "leftBound").ok_or_else(|| self.err(&place, "missing <leftBound>"))?,
            )?;
            let right = self.points(
                child(n, "rightBound").ok_or_else(|| self.err(&place, "missing <rightBound>"))?,
            )?;
            if left.len() < 2 || right.len() < 2 {
                return Err(self.err(&place, "a lanelet bound needs at least two points"));
            }
            let types: Vec<&str> = children(n, "laneletType")
                .filter_map(|t| t.text())
                .map(str::trim)
                .collect();
            if types.contains(&"crosswalk") {
                let mut polygon = left.clone();
                polygon.extend(right.iter().rev());
                map.crosswalks.push(Crosswalk { id, polygon });
                continue;
            }
            let (centerline, width) = centre_and_width(&left, &right);
            let refs = |name: &str| {
                children(n, name)
                    .filter_map(|c| c.attribute("ref").map(str::to_string))
                    .collect::<Vec<_>>()
            };
            let neighbour = |name: &str| {
                child(n, name).and_then(|c| {
                    Some(Neighbour {
                        lane: c.attribute("ref")?.to_string(),
                        same_direction: c.attribute("drivingDir") != Some("opposite"),
                    })
                })
            };
            let kind = if types.contains(&"sidewalk") {
                LaneKind::Sidewalk
            } else if types.contains(&"shoulder") {
                LaneKind::Shoulder
            } else if types.contains(&"bicycleLane") {
                LaneKind::Bike
            } else if types.contains(&"busLane") {
                LaneKind::Bus
            } else {
                LaneKind::Driving
            };
            // 2018b: <speedLimit>; 2020a: speed-limit traffic signs.
            let mut speed_limit = child_text(n, "speedLimit")
                .map(|v| self.parse_num(v, &place))
                .transpose()?;
            for r in refs("trafficSignRef") {
                if let Some(s) = signs.get(&r) {
                    if s.kind == SignKind::SpeedLimit && speed_limit.is_none() {
                        speed_limit = s.value;
                    }
                }
                sign_lanes.entry(r).or_default().push(id.clone());
            }
            for r in refs("trafficLightRef") {
                light_lanes.entry(r).or_default().push(id.clone());
            }
            if let Some(sl) = child(n, "stopLine") {
                let pts = self.points(sl)?;
                let points = if pts.len() >= 2 {
                    [pts[0], pts[1]]
                } else {
                    [
                        *left.last().expect("two points"),
                        *right.last().expect("two points"),
                    ]
                };
                map.stop_lines.push(StopLine {
                    id: format!("{id}_stop"),
                    lane: id.clone(),
                    points,
                });
                for r in children(sl, "trafficLightRef").filter_map(|c| c.attribute("ref")) {
                    light_lanes
                        .entry(r.to_string())
                        .or_default()
                        .push(id.clone());
                }
                // A stop or yield sign may be referenced by the stop line alone (2020a).
                for r in children(sl, "trafficSignRef").filter_map(|c| c.attribute("ref")) {
                    sign_lanes
                        .entry(r.to_string())
                        .or_default()
                        .push(id.clone());
                }
            }
            map.lanes.push(Lane {
                left_boundary: Some(left),
                right_boundary: Some(right),
                successors: refs("successor"),
                predecessors: refs("predecessor"),
                left: neighbour("adjacentLeft"),
                right: neighbour("adjacentRight"),
                speed_limit,
                kind,
                ..Lane::new(id, centerline, width)
            });
        }
        // References to crosswalk lanelets are not lane references.
        let lane_ids: std::collections::HashSet<String> =
            map.lanes.iter().map(|l| l.id.clone()).collect();
        for l in &mut map.lanes {
            l.successors.retain(|r| lane_ids.contains(r));
            l.predecessors.retain(|r| lane_ids.contains(r));
            if l.left.as_ref().is_some_and(|n| !lane_ids.contains(&n.lane)) {
                l.left = None;
            }
            if l.right
                .as_ref()
                .is_some_and(|n| !lane_ids.contains(&n.lane))
            {
                l.right = None;
            }
        }
        for (id, sign) in signs {
            let mut s = sign.clone();
            // A sign element of a multi-element sign is keyed `<id>_<code>`: the lanes refer
            // to `<id>`.
            let base = id.split('_').next().unwrap_or(id);
            s.lanes = sign_lanes
                .get(id)
                .or_else(|| sign_lanes.get(base))
                .cloned()
                .unwrap_or_default();
            s.lanes.sort();
            s.lanes.dedup();
            s.lanes.retain(|r| lane_ids.contains(r));
            map.traffic_signs.push(s);
        }
        for (id, lanes) in light_lanes {
            let mut lanes = lanes;
            lanes.sort();
            lanes.dedup();
            map.traffic_lights.push(TrafficLight {
                id,
                lanes,
                position: None,
                states: vec![],
            });
        }
        Ok(map)
    }

    fn intersections(&self, root: Node, map: &mut Map) -> Result<(), SceneError> {
        for n in children(root, "intersection") {
            let id = n.attribute("id").unwrap_or_default().to_string();
            let mut lanes = Vec::new();
            for inc in children(n, "incoming") {
                for (tag, turn) in [
                    ("successorsLeft", Turn::Left),
                    ("successorsRight", Turn::Right),
                    ("successorsStraight", Turn::Straight),
                ] {
                    for r in children(inc, tag).filter_map(|c| c.attribute("ref")) {
                        if let Some(l) = map.lanes.iter_mut().find(|l| l.id == r) {
                            l.intersection = Some(id.clone());
                            l.turn = Some(turn);
                            lanes.push(r.to_string());
                        }
                    }
                }
            }
            map.intersections.push(Intersection {
                id,
                lanes,
                polygon: None,
            });
        }
        Ok(())
    }
}

/// The colour of light `id` at time step `step`, from its cycle.
fn light_colour_at(id: &str, cycles: &LightCycles, step: i64) -> Option<LightColor> {
    let (offset, elems) = cycles.get(id)?;
    let period: i64 = elems.iter().map(|e| e.0).sum();
    if period <= 0 {
        return None;
    }
    let mut t = (step - offset).rem_euclid(period);
    for (d, c) in elems {
        if t < *d {
            return Some(*c);
        }
        t -= d;
    }
    None
}

/// The centreline as the mean of the two bounds (resampled to the longer one's point count)
/// and the mean distance between them.
fn centre_and_width(left: &[Point], right: &[Point]) -> (Vec<Point>, f64) {
    let n = left.len().max(right.len()).max(2);
    let l = resample(left, n);
    let r = resample(right, n);
    let centre: Vec<Point> = l
        .iter()
        .zip(&r)
        .map(|(a, b)| [(a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0])
        .collect();
    let width = l
        .iter()
        .zip(&r)
        .map(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]))
        .sum::<f64>()
        / n as f64;
    (centre, width.max(0.1))
}

/// `n` points evenly spaced by arc length along the polyline.
fn resample(pts: &[Point], n: usize) -> Vec<Point> {
    let mut cum = vec![0.0];
    for w in pts.windows(2) {
        cum.push(cum.last().unwrap() + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
    }
    let total = *cum.last().unwrap();
    (0..n)
        .map(|i| {
            let target = total * i as f64 / (n - 1) as f64;
            let k = cum.partition_point(|&c| c < target).clamp(1, pts.len() - 1);
            let seg = cum[k] - cum[k - 1];
            let u = if seg > 0.0 {
                (target - cum[k - 1]) / seg
            } else {
                0.0
            };
            let (a, b) = (pts[k - 1], pts[k]);
            [a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]
        })
        .collect()
}
