//! The DRKL scene format, version 2 (version 1 scenes stay valid): structured perception of
//! one driving scene. Version 2 adds `driving_side`.
//!
//! Units are SI throughout: metres, seconds, radians, m/s, m/s². Positions are in one planar
//! world frame (x east, y north, as the source gives them); headings are counter-clockwise
//! from +x. `docs/scene-format.md` documents every field; `docs/scene.schema.json` is generated
//! from these types (`drkl schema`), and a test keeps the two in step.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The format version this crate writes (and the newest it reads).
pub const FORMAT_VERSION: u32 = 2;

/// The oldest format version this crate reads. Version 1 has no `driving_side`: its scenes are
/// right-hand traffic.
pub const MIN_FORMAT_VERSION: u32 = 1;

/// The format version that introduced [`Scene::driving_side`].
pub const DRIVING_SIDE_VERSION: u32 = 2;

/// A planar point `[x, y]` in metres.
pub type Point = [f64; 2];

/// One scene: a short window of frames around the current frame, the ego, the other
/// traffic participants, the map and the route command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Format version: 1 or 2 (`driving_side` needs 2).
    pub version: u32,
    /// Scene identifier, unique within a data set (used to name output files).
    pub id: String,
    /// Where the scene came from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<SourceInfo>,
    /// Frames in strictly increasing time; history frames, the current frame and (for
    /// logged data) future frames.
    pub frames: Vec<Frame>,
    /// The id of the current frame (the frame the scene is reasoned about).
    pub current_frame: i64,
    pub ego: EgoTrack,
    #[serde(default)]
    pub agents: Vec<AgentTrack>,
    #[serde(default)]
    pub map: Map,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub route: Option<Route>,
    /// The side of the road traffic keeps to (format version 2): `right` (the default when
    /// absent) or `left` (UK, Japan, Singapore, ...). The adapter measures kerb-side and offside
    /// facts from it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driving_side: Option<DrivingSide>,
}

/// The side of the road traffic keeps to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum DrivingSide {
    /// Right-hand traffic: the kerb is on the right, oncoming traffic passes on the left.
    #[default]
    Right,
    /// Left-hand traffic: the kerb is on the left, oncoming traffic passes on the right.
    Left,
}

impl DrivingSide {
    /// The side's name in the format (`right`, `left`).
    pub fn as_str(self) -> &'static str {
        match self {
            DrivingSide::Right => "right",
            DrivingSide::Left => "left",
        }
    }

    /// Parses `right` / `left` (as a command-line `--driving-side` would take it).
    pub fn parse(text: &str) -> Option<DrivingSide> {
        match text.trim().to_ascii_lowercase().as_str() {
            "right" => Some(DrivingSide::Right),
            "left" => Some(DrivingSide::Left),
            _ => None,
        }
    }
}

impl std::fmt::Display for DrivingSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl std::str::FromStr for DrivingSide {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        DrivingSide::parse(s).ok_or_else(|| format!("unknown driving side `{s}` (right, left)"))
    }
}

/// Provenance of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SourceInfo {
    /// `commonroad`, `highway-env`, `nureasoning`, `synthetic`, ...
    pub dataset: String,
    /// The file it was imported from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// Free text (format version of the source, licence, ...).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// A frame: an id that states refer to, and its timestamp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    pub id: i64,
    /// Timestamp in seconds (any origin; only differences matter).
    pub t: f64,
}

/// The kinematic state of one participant at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// The frame id this state belongs to.
    pub frame: i64,
    /// Centre of the footprint, m.
    pub position: Point,
    /// Yaw, rad, counter-clockwise from +x.
    pub heading: f64,
    /// World-frame velocity `[vx, vy]`, m/s.
    pub velocity: Point,
    /// World-frame acceleration `[ax, ay]`, m/s², when the source measures it; otherwise the
    /// adapter takes finite differences of the velocity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<Point>,
}

/// Footprint size, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Size {
    /// Extent along the heading.
    pub length: f64,
    /// Extent across the heading.
    pub width: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
}

/// What a participant is. Unknown categories are rejected, naming the accepted ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    Car,
    Truck,
    Bus,
    Motorcycle,
    Bicycle,
    Pedestrian,
    /// A vehicle of unknown type.
    Vehicle,
    Animal,
    /// A parked or otherwise static object of unknown type.
    StaticObstacle,
    TrafficCone,
    Barrier,
    ConstructionSign,
}

impl Category {
    pub const ALL: [Category; 12] = [
        Category::Car,
        Category::Truck,
        Category::Bus,
        Category::Motorcycle,
        Category::Bicycle,
        Category::Pedestrian,
        Category::Vehicle,
        Category::Animal,
        Category::StaticObstacle,
        Category::TrafficCone,
        Category::Barrier,
        Category::ConstructionSign,
    ];

    /// The category's name in the format (`traffic_cone`).
    pub fn as_str(self) -> &'static str {
        match self {
            Category::Car => "car",
            Category::Truck => "truck",
            Category::Bus => "bus",
            Category::Motorcycle => "motorcycle",
            Category::Bicycle => "bicycle",
            Category::Pedestrian => "pedestrian",
            Category::Vehicle => "vehicle",
            Category::Animal => "animal",
            Category::StaticObstacle => "static_obstacle",
            Category::TrafficCone => "traffic_cone",
            Category::Barrier => "barrier",
            Category::ConstructionSign => "construction_sign",
        }
    }

    /// Objects that never move by themselves.
    pub fn is_static(self) -> bool {
        matches!(
            self,
            Category::StaticObstacle
                | Category::TrafficCone
                | Category::Barrier
                | Category::ConstructionSign
        )
    }
}

/// The ego vehicle: size, observed states and, in logged data, its future.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EgoTrack {
    pub size: Size,
    /// Observed states, one per frame up to the current one (more are allowed).
    pub states: Vec<State>,
    /// The logged future of the ego after the current frame (the planner's training target).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub future: Vec<FuturePose>,
}

/// A logged future ego pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FuturePose {
    /// Timestamp, s, on the frames' clock (after the current frame's).
    pub t: f64,
    pub position: Point,
    pub heading: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity: Option<Point>,
}

/// Another traffic participant or a static object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AgentTrack {
    /// Stable numeric id, the same in every frame; unique in the scene.
    pub id: u64,
    pub category: Category,
    pub size: Size,
    /// States in frame order; a participant may be missing from some frames.
    pub states: Vec<State>,
}

/// The road map around the scene.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Map {
    #[serde(default)]
    pub lanes: Vec<Lane>,
    #[serde(default)]
    pub crosswalks: Vec<Crosswalk>,
    #[serde(default)]
    pub intersections: Vec<Intersection>,
    #[serde(default)]
    pub stop_lines: Vec<StopLine>,
    #[serde(default)]
    pub traffic_lights: Vec<TrafficLight>,
    #[serde(default)]
    pub traffic_signs: Vec<TrafficSign>,
}

/// A lane: a centreline in the driving direction and a width; its polygon is the left and
/// right boundaries when given, otherwise the centreline widened by `width / 2` each side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Lane {
    pub id: String,
    /// At least two points, in the driving direction.
    pub centerline: Vec<Point>,
    /// Mean width, m.
    pub width: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left_boundary: Option<Vec<Point>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right_boundary: Option<Vec<Point>>,
    #[serde(default)]
    pub successors: Vec<String>,
    #[serde(default)]
    pub predecessors: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub left: Option<Neighbour>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<Neighbour>,
    /// Speed limit, m/s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_limit: Option<f64>,
    #[serde(default)]
    pub kind: LaneKind,
    /// The intersection this lane (a connector) lies in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intersection: Option<String>,
    /// For a connector inside an intersection: where it leads.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turn: Option<Turn>,
    /// The lane this one ends by merging into, when the map says so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merges_into: Option<String>,
    /// Lanes whose traffic this lane gives way to, when the map says so.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub yields_to: Vec<String>,
}

impl Lane {
    /// A driving lane with nothing but its id, centreline and width: no boundaries,
    /// topology, neighbours, speed limit, intersection or signs. Importers and tests fill in
    /// what their source has with `Lane { field, ..Lane::new(..) }`.
    pub fn new(id: impl Into<String>, centerline: Vec<Point>, width: f64) -> Lane {
        Lane {
            id: id.into(),
            centerline,
            width,
            left_boundary: None,
            right_boundary: None,
            successors: vec![],
            predecessors: vec![],
            left: None,
            right: None,
            speed_limit: None,
            kind: LaneKind::Driving,
            intersection: None,
            turn: None,
            merges_into: None,
            yields_to: vec![],
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Turn {
    Left,
    Right,
    Straight,
}

/// A lateral neighbour of a lane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Neighbour {
    pub lane: String,
    /// False when the neighbour carries traffic the opposite way.
    pub same_direction: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LaneKind {
    #[default]
    Driving,
    Bike,
    Bus,
    Shoulder,
    Sidewalk,
    Parking,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Crosswalk {
    pub id: String,
    /// At least three points.
    pub polygon: Vec<Point>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Intersection {
    pub id: String,
    /// The lanes (connectors) inside it.
    #[serde(default)]
    pub lanes: Vec<String>,
    /// Its outline, when the source gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polygon: Option<Vec<Point>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StopLine {
    pub id: String,
    /// The lane it ends.
    pub lane: String,
    /// The line's two end points.
    pub points: [Point; 2],
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrafficLight {
    pub id: String,
    /// The lanes it controls.
    pub lanes: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Point>,
    /// Its state per frame (frames without an entry are unknown).
    #[serde(default)]
    pub states: Vec<LightState>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LightState {
    pub frame: i64,
    pub state: LightColor,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LightColor {
    Red,
    Yellow,
    RedYellow,
    Green,
    Off,
    Unknown,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrafficSign {
    pub id: String,
    pub kind: SignKind,
    /// The sign's value where it has one (a speed limit in m/s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub value: Option<f64>,
    #[serde(default)]
    pub lanes: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<Point>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SignKind {
    Stop,
    Yield,
    SpeedLimit,
    PriorityRoad,
    NoOvertaking,
    PedestrianCrossing,
    Other,
}

/// The navigation command for the ego.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Route {
    pub command: RouteCommand,
    /// The planned lane sequence, when known.
    #[serde(default)]
    pub lanes: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RouteCommand {
    FollowLane,
    GoStraight,
    TurnLeft,
    TurnRight,
    ChangeLaneLeft,
    ChangeLaneRight,
    Stop,
}

impl Scene {
    /// The index into `frames` of the current frame, if it exists.
    pub fn current_index(&self) -> Option<usize> {
        self.frames.iter().position(|f| f.id == self.current_frame)
    }

    pub fn frame(&self, id: i64) -> Option<&Frame> {
        self.frames.iter().find(|f| f.id == id)
    }

    pub fn lane(&self, id: &str) -> Option<&Lane> {
        self.map.lanes.iter().find(|l| l.id == id)
    }

    /// The side traffic keeps to: the stated `driving_side`, right when the scene states none
    /// (every version 1 scene).
    pub fn driving_side(&self) -> DrivingSide {
        self.driving_side.unwrap_or_default()
    }

    /// States the driving side, overriding what an importer found in the source (the importers'
    /// `--driving-side` override), and raises the version to the one that has the field.
    pub fn set_driving_side(&mut self, side: DrivingSide) {
        self.driving_side = Some(side);
        self.version = self.version.max(DRIVING_SIDE_VERSION);
    }
}

impl State {
    pub fn speed(&self) -> f64 {
        self.velocity[0].hypot(self.velocity[1])
    }
}
