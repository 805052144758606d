//! NC: no at-fault collision, with nuPlan's collision classes.

use std::collections::HashSet;

use crate::clip::{
    classify_category, ego_box_centre, ego_corners, ego_polygon, ObjectBox, ObjectClass,
};
use crate::geometry::{convex_overlap_area, BufferedRegion, Point, Polygon};
use crate::trajectory::{wrap_to_pi, Pose, GRID_DT_S};

const STOPPED_SPEED_MPS: f64 = 0.05;
const REAR_CONE_DEG: f64 = 150.0;
const STATIC_AT_FAULT: f64 = 0.5;

/// nuPlan's collision classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionType {
    StoppedEgo,
    StoppedTrack,
    ActiveFront,
    ActiveRear,
    ActiveLateral,
}

/// One first overlap with a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlap {
    pub step: usize,
    pub track: String,
    pub kind: CollisionType,
    pub at_fault: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CollisionResult {
    /// 1, 0.5 (at-fault with a static object) or 0 (at-fault with an agent).
    pub score: f64,
    pub overlaps: Vec<Overlap>,
}

/// Score the 51-pose plan against the objects per step.
///
/// `drivable` is the buffered drivable area (for the off-road test of lateral collisions) and
/// `lanes` the individual lane polygons (for the multi-lane test).
pub fn score(
    plan: &[Pose],
    current_speed: f64,
    objects: &[Vec<ObjectBox>],
    drivable: Option<&BufferedRegion>,
    lanes: &[Polygon],
) -> CollisionResult {
    let mut score: f64 = 1.0;
    let mut remembered: HashSet<&str> = HashSet::new();
    let mut overlaps = Vec::new();
    if objects.is_empty() {
        return CollisionResult { score, overlaps };
    }
    for (t, pose) in plan.iter().enumerate() {
        let ego_speed = if t == 0 {
            current_speed
        } else {
            plan[t].dist(&plan[t - 1]) / GRID_DT_S
        };
        let ego_poly = ego_polygon(pose);
        let centre = ego_box_centre(pose);
        let corners = ego_corners(pose);
        let frame = &objects[t.min(objects.len() - 1)];
        for obj in frame {
            let class = classify_category(&obj.category);
            if class == ObjectClass::Ignore || obj.length <= 0.0 || obj.width <= 0.0 {
                continue;
            }
            if !obj.track.is_empty() && remembered.contains(obj.track.as_str()) {
                continue;
            }
            let obj_poly = obj.polygon();
            if convex_overlap_area(&ego_poly, &obj_poly) <= 0.0 {
                continue;
            }
            let kind = classify(
                centre,
                pose.yaw,
                ego_speed,
                &ego_poly,
                &obj_poly,
                obj.speed(),
            );
            let at_fault = match kind {
                CollisionType::ActiveFront | CollisionType::StoppedTrack => true,
                CollisionType::ActiveLateral => {
                    off_drivable(&corners, drivable) || in_multiple_lanes(&corners, lanes)
                }
                CollisionType::ActiveRear | CollisionType::StoppedEgo => false,
            };
            if at_fault {
                let s = if class == ObjectClass::Agent {
                    0.0
                } else {
                    STATIC_AT_FAULT
                };
                score = score.min(s);
            }
            if !obj.track.is_empty() {
                remembered.insert(obj.track.as_str());
            }
            overlaps.push(Overlap {
                step: t,
                track: obj.track.clone(),
                kind,
                at_fault,
            });
        }
    }
    CollisionResult { score, overlaps }
}

/// nuPlan's order: stopped ego, stopped track, rear cone, front bumper, otherwise lateral.
fn classify(
    ego_centre: Point,
    ego_yaw: f64,
    ego_speed: f64,
    ego_poly: &Polygon,
    obj_poly: &Polygon,
    track_speed: f64,
) -> CollisionType {
    if ego_speed <= STOPPED_SPEED_MPS {
        return CollisionType::StoppedEgo;
    }
    if track_speed <= STOPPED_SPEED_MPS {
        return CollisionType::StoppedTrack;
    }
    if is_behind(ego_centre, ego_yaw, obj_poly.centroid()) {
        return CollisionType::ActiveRear;
    }
    if front_bumper_hits(ego_poly, ego_yaw, obj_poly) {
        return CollisionType::ActiveFront;
    }
    CollisionType::ActiveLateral
}

/// The track centroid lies in the 150° cone that opens backwards from the ego box centre.
fn is_behind(ego: Point, yaw: f64, track: Point) -> bool {
    let (dx, dy) = (track.x - ego.x, track.y - ego.y);
    if dx == 0.0 && dy == 0.0 {
        return true;
    }
    let rel = wrap_to_pi(dy.atan2(dx) - (yaw + std::f64::consts::PI));
    rel.abs() <= REAR_CONE_DEG.to_radians() / 2.0
}

/// The front edge is the pair of ego corners furthest along the heading.
fn front_bumper_hits(ego_poly: &Polygon, yaw: f64, obj: &Polygon) -> bool {
    let (s, c) = yaw.sin_cos();
    let mut v = ego_poly.vertices.clone();
    v.sort_by(|a, b| (b.x * c + b.y * s).total_cmp(&(a.x * c + a.y * s)));
    obj.intersects_segment(v[0], v[1])
}

fn off_drivable(corners: &[Point; 4], drivable: Option<&BufferedRegion>) -> bool {
    drivable.is_some_and(|d| corners.iter().any(|&c| !d.contains(c)))
}

/// Corners fall in more than one lane polygon and no single lane polygon holds all four.
pub fn in_multiple_lanes(corners: &[Point; 4], lanes: &[Polygon]) -> bool {
    let mut hit = 0;
    for lane in lanes {
        let flags: Vec<bool> = corners.iter().map(|&c| lane.contains(c)).collect();
        if flags.iter().all(|&f| f) {
            return false;
        }
        if flags.iter().any(|&f| f) {
            hit += 1;
        }
    }
    hit > 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Point;

    fn obj(track: &str, cat: &str, x: f64, y: f64, yaw: f64, vx: f64) -> ObjectBox {
        ObjectBox {
            track: track.into(),
            category: cat.into(),
            centre: Pose::new(x, y, yaw),
            length: 4.0,
            width: 2.0,
            vx,
            vy: 0.0,
        }
    }

    /// Ego driving along +x at 10 m/s (1 m per 0.1-s step), starting at the origin.
    fn driving_plan() -> Vec<Pose> {
        (0..51).map(|i| Pose::new(i as f64, 0.0, 0.0)).collect()
    }

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Polygon {
        Polygon::new(vec![
            Point::new(x0, y0),
            Point::new(x1, y0),
            Point::new(x1, y1),
            Point::new(x0, y1),
        ])
    }

    #[test]
    fn rear_ending_a_slower_lead_is_active_front_and_at_fault() {
        // Lead at 5 m/s starting 20 m ahead (centre); the ego box front is l − 0.79 = 3.85 m ahead
        // of the axle.
        let frames: Vec<Vec<ObjectBox>> = (0..51)
            .map(|i| {
                vec![obj(
                    "lead",
                    "vehicle.car",
                    20.0 + 0.5 * i as f64,
                    0.0,
                    0.0,
                    5.0,
                )]
            })
            .collect();
        let r = score(&driving_plan(), 10.0, &frames, None, &[]);
        assert_eq!(r.score, 0.0);
        assert_eq!(
            r.overlaps.len(),
            1,
            "the track is remembered after its first overlap"
        );
        assert_eq!(r.overlaps[0].kind, CollisionType::ActiveFront);
        // ego front at i + 3.85, lead rear at 18 + 0.5i: overlap once i > 28.3
        assert_eq!(r.overlaps[0].step, 29);
    }

    #[test]
    fn hitting_a_static_object_scores_half() {
        let cone = ObjectBox {
            length: 0.5,
            width: 0.5,
            ..obj("c1", "traffic_cone", 30.0, 0.0, 0.0, 0.0)
        };
        let frames = vec![vec![cone]];
        let r = score(&driving_plan(), 10.0, &frames, None, &[]);
        assert_eq!(r.score, 0.5);
        assert_eq!(r.overlaps[0].kind, CollisionType::StoppedTrack);
    }

    #[test]
    fn being_rear_ended_is_not_at_fault() {
        // A faster car closing from behind.
        let frames: Vec<Vec<ObjectBox>> = (0..51)
            .map(|i| {
                vec![obj(
                    "rear",
                    "vehicle.truck",
                    -10.0 + 1.5 * i as f64,
                    0.0,
                    0.0,
                    15.0,
                )]
            })
            .collect();
        let r = score(&driving_plan(), 10.0, &frames, None, &[]);
        assert_eq!(r.score, 1.0);
        assert_eq!(r.overlaps[0].kind, CollisionType::ActiveRear);
    }

    #[test]
    fn a_stopped_ego_is_never_at_fault() {
        let plan = vec![Pose::new(0.0, 0.0, 0.0); 51];
        let frames = vec![vec![obj("p", "pedestrian", 3.0, 0.0, 0.0, 1.0)]];
        let r = score(&plan, 0.0, &frames, None, &[]);
        assert_eq!(r.score, 1.0);
        assert_eq!(r.overlaps[0].kind, CollisionType::StoppedEgo);
    }

    #[test]
    fn lateral_contact_is_at_fault_only_across_lanes() {
        // A car moving alongside at the same speed, overlapping the ego's left side by 0.2 m.
        let frames: Vec<Vec<ObjectBox>> = (0..51)
            .map(|i| {
                vec![obj(
                    "side",
                    "vehicle.car",
                    1.5 + i as f64,
                    1.088 + 1.0 - 0.2,
                    0.0,
                    10.0,
                )]
            })
            .collect();
        // Ego well inside one lane: not at fault.
        let lane = rect(-10.0, -1.75, 100.0, 1.75);
        let wide = rect(-10.0, -1.75, 100.0, 5.25);
        let region = BufferedRegion::new(vec![wide.clone()], 0.5);
        let r = score(&driving_plan(), 10.0, &frames, Some(&region), &[lane]);
        assert_eq!(r.overlaps[0].kind, CollisionType::ActiveLateral);
        assert_eq!(r.score, 1.0);
        // Ego straddling two lanes: at fault.
        let lanes = [
            rect(-10.0, -0.5, 100.0, 3.0),
            rect(-10.0, -4.0, 100.0, -0.5),
        ];
        let r = score(&driving_plan(), 10.0, &frames, Some(&region), &lanes);
        assert_eq!(r.score, 0.0);
        // Ego partly off the drivable area: at fault.
        let narrow = BufferedRegion::new(vec![rect(-10.0, -0.3, 100.0, 3.0)], 0.5);
        let r = score(&driving_plan(), 10.0, &frames, Some(&narrow), &[]);
        assert_eq!(r.score, 0.0);
    }

    #[test]
    fn other_categories_are_ignored() {
        let frames = vec![vec![obj("x", "other.debris", 5.0, 0.0, 0.0, 0.0)]];
        let r = score(&driving_plan(), 10.0, &frames, None, &[]);
        assert_eq!(r.score, 1.0);
        assert!(r.overlaps.is_empty());
    }

    #[test]
    fn categories_follow_the_devkit() {
        assert_eq!(classify_category("vehicle.car"), ObjectClass::Agent);
        assert_eq!(classify_category("Pedestrian"), ObjectClass::Agent);
        assert_eq!(classify_category("bicycle"), ObjectClass::Agent);
        assert_eq!(classify_category("barrier"), ObjectClass::Static);
        assert_eq!(classify_category("other"), ObjectClass::Ignore);
        assert_eq!(classify_category(""), ObjectClass::Ignore);
    }
}
