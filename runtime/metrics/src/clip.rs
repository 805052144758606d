//! The metric inputs for one clip, as plain data (no dependency on the scene crate): the ego's
//! current state, the logged future, the GT object boxes per 0.1-s step, the map polygons and the
//! route. Everything is in one map frame.

use serde::{Deserialize, Serialize};

use crate::geometry::{box_corners, box_polygon, Point, Polygon};
use crate::trajectory::Pose;

/// Ego box length (m).
pub const EGO_LENGTH_M: f64 = 4.640;
/// Ego box width (m).
pub const EGO_WIDTH_M: f64 = 2.176;
/// Distance from the rear axle (the pose's reference point) back to the rear bumper (m).
pub const EGO_REAR_OVERHANG_M: f64 = 0.79;

/// The ego box centre for a base-link (rear-axle) pose: l/2 − 0.79 m ahead along the heading.
pub fn ego_box_centre(p: &Pose) -> Point {
    let offset = EGO_LENGTH_M / 2.0 - EGO_REAR_OVERHANG_M;
    Point::new(p.x + p.yaw.cos() * offset, p.y + p.yaw.sin() * offset)
}

pub fn ego_corners(p: &Pose) -> [Point; 4] {
    let c = ego_box_centre(p);
    box_corners(c.x, c.y, EGO_LENGTH_M / 2.0, EGO_WIDTH_M / 2.0, p.yaw)
}

pub fn ego_polygon(p: &Pose) -> Polygon {
    let c = ego_box_centre(p);
    box_polygon(c.x, c.y, EGO_LENGTH_M / 2.0, EGO_WIDTH_M / 2.0, p.yaw)
}

/// A logged object at one step: an oriented box with its velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectBox {
    /// Stable track id; an empty id is never remembered across steps (as in the devkit).
    pub track: String,
    /// Category string as the dataset names it ("vehicle.car", "pedestrian", "traffic_cone"...).
    pub category: String,
    /// Box centre and heading.
    pub centre: Pose,
    pub length: f64,
    pub width: f64,
    pub vx: f64,
    pub vy: f64,
}

impl ObjectBox {
    pub fn polygon(&self) -> Polygon {
        box_polygon(
            self.centre.x,
            self.centre.y,
            self.length / 2.0,
            self.width / 2.0,
            self.centre.yaw,
        )
    }

    pub fn speed(&self) -> f64 {
        self.vx.hypot(self.vy)
    }
}

/// How the collision term treats an object category.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectClass {
    /// Vehicles, pedestrians, bicycles: an at-fault collision scores 0.
    Agent,
    /// Cones, barriers, generic objects: an at-fault collision scores 0.5.
    Static,
    /// "other…" and empty categories are not scored.
    Ignore,
}

/// The devkit's category rule (substring matches on the lower-cased name).
pub fn classify_category(category: &str) -> ObjectClass {
    let cat = category.to_lowercase();
    if cat.is_empty() || cat == "other" || cat.starts_with("other.") {
        return ObjectClass::Ignore;
    }
    let any = |words: &[&str]| words.iter().any(|w| cat.contains(w));
    if any(&["vehicle", "car", "truck", "bus", "motorcycle"])
        || cat.contains("pedestrian")
        || cat == "human"
        || any(&["bicycle", "bike", "cycle"])
    {
        ObjectClass::Agent
    } else {
        ObjectClass::Static
    }
}

/// Map polygons that make up the drivable surface.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricMap {
    pub lanes: Vec<Polygon>,
    pub intersections: Vec<Polygon>,
    pub road_blocks: Vec<Polygon>,
}

/// Everything the five NPS terms read about one clip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClipInput {
    /// Ego base-link pose at the key frame.
    pub current: Pose,
    /// Ego speed at the key frame (m/s).
    pub current_speed: f64,
    /// Logged ego future (the human's), any spacing the grid normaliser accepts.
    pub gt_future: Vec<Pose>,
    /// Object boxes per step: index 0 is the key frame, index k is k·0.1 s later. Steps beyond the
    /// last entry reuse the last one.
    pub objects: Vec<Vec<ObjectBox>>,
    /// No map means DA = 1 and no multi-lane test.
    pub map: Option<MetricMap>,
    /// The mission route path; `None` falls back to Euclidean progress.
    pub route: Option<Vec<Point>>,
}
