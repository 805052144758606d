//! Lane polygons from the scene map: the left and right boundaries when given, otherwise the
//! centreline offset by half the width on each side.

use drkl_metrics::{Point, Polygon};
use drkl_scene::{Lane, Map};

fn offset_polyline(line: &[[f64; 2]], offset: f64) -> Vec<Point> {
    let n = line.len();
    (0..n)
        .map(|i| {
            let (a, b) = (line[i.saturating_sub(1)], line[(i + 1).min(n - 1)]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = dx.hypot(dy).max(1e-9);
            // left normal of the driving direction
            Point::new(
                line[i][0] - dy / len * offset,
                line[i][1] + dx / len * offset,
            )
        })
        .collect()
}

pub fn lane_polygon(lane: &Lane) -> Option<Polygon> {
    let (left, right): (Vec<Point>, Vec<Point>) = match (&lane.left_boundary, &lane.right_boundary)
    {
        (Some(l), Some(r)) if l.len() >= 2 && r.len() >= 2 => (
            l.iter().map(|p| Point::new(p[0], p[1])).collect(),
            r.iter().map(|p| Point::new(p[0], p[1])).collect(),
        ),
        _ if lane.centerline.len() >= 2 => (
            offset_polyline(&lane.centerline, lane.width / 2.0),
            offset_polyline(&lane.centerline, -lane.width / 2.0),
        ),
        _ => return None,
    };
    let mut ring = right;
    ring.extend(left.into_iter().rev());
    let poly = Polygon::new(ring);
    poly.is_usable().then_some(poly)
}

/// Driving-surface lane polygons (sidewalks and bike lanes are not drivable).
pub fn drivable_lane_polygons(map: &Map) -> Vec<Polygon> {
    use drkl_scene::LaneKind;
    map.lanes
        .iter()
        .filter(|l| !matches!(l.kind, LaneKind::Sidewalk | LaneKind::Bike))
        .filter_map(lane_polygon)
        .collect()
}

pub fn intersection_polygons(map: &Map) -> Vec<Polygon> {
    map.intersections
        .iter()
        .filter_map(|i| i.polygon.as_ref())
        .map(|p| Polygon::new(p.iter().map(|q| Point::new(q[0], q[1])).collect()))
        .filter(Polygon::is_usable)
        .collect()
}
