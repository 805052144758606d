//! Planar geometry the metrics need: oriented boxes, simple polygons, overlap areas, point
//! containment and distances. Written here rather than pulled from a GIS crate because the terms
//! only need convex–convex clipping and point queries on simple polygons. The primitives the
//! scene adapter computes too (the cross product, box corners) come from `drkl-geometry`.

use serde::{Deserialize, Serialize};

/// A point in the plane, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

impl Point {
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    pub fn dist(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    fn sub(self, o: Point) -> Point {
        Point::new(self.x - o.x, self.y - o.y)
    }

    fn cross(self, o: Point) -> f64 {
        drkl_geometry::cross(self.into(), o.into())
    }

    fn dot(self, o: Point) -> f64 {
        self.x * o.x + self.y * o.y
    }
}

impl From<Point> for [f64; 2] {
    #[inline]
    fn from(p: Point) -> [f64; 2] {
        [p.x, p.y]
    }
}

impl From<[f64; 2]> for Point {
    #[inline]
    fn from([x, y]: [f64; 2]) -> Point {
        Point::new(x, y)
    }
}

/// A simple polygon (no holes), vertices in either orientation, not closed (the last vertex is not
/// a repeat of the first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Polygon {
    pub vertices: Vec<Point>,
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    pub min_x: f64,
    pub min_y: f64,
    pub max_x: f64,
    pub max_y: f64,
}

impl Bounds {
    pub fn contains(&self, p: Point) -> bool {
        self.min_x <= p.x && p.x <= self.max_x && self.min_y <= p.y && p.y <= self.max_y
    }

    pub fn expanded(self, by: f64) -> Bounds {
        Bounds {
            min_x: self.min_x - by,
            min_y: self.min_y - by,
            max_x: self.max_x + by,
            max_y: self.max_y + by,
        }
    }

    pub fn union(self, o: Bounds) -> Bounds {
        Bounds {
            min_x: self.min_x.min(o.min_x),
            min_y: self.min_y.min(o.min_y),
            max_x: self.max_x.max(o.max_x),
            max_y: self.max_y.max(o.max_y),
        }
    }
}

impl Polygon {
    pub fn new(vertices: Vec<Point>) -> Self {
        Self { vertices }
    }

    /// A polygon needs three vertices and a non-zero area to count (the devkit drops the rest).
    pub fn is_usable(&self) -> bool {
        self.vertices.len() >= 3 && self.area() > 0.0
    }

    fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |i| (self.vertices[i], self.vertices[(i + 1) % n]))
    }

    /// Signed area (positive when counter-clockwise).
    pub fn signed_area(&self) -> f64 {
        self.edges().map(|(a, b)| a.cross(b)).sum::<f64>() / 2.0
    }

    pub fn area(&self) -> f64 {
        self.signed_area().abs()
    }

    pub fn centroid(&self) -> Point {
        let a = self.signed_area();
        if a == 0.0 {
            let n = self.vertices.len().max(1) as f64;
            let (sx, sy) = self
                .vertices
                .iter()
                .fold((0.0, 0.0), |(x, y), p| (x + p.x, y + p.y));
            return Point::new(sx / n, sy / n);
        }
        let (mut cx, mut cy) = (0.0, 0.0);
        for (p, q) in self.edges() {
            let c = p.cross(q);
            cx += (p.x + q.x) * c;
            cy += (p.y + q.y) * c;
        }
        Point::new(cx / (6.0 * a), cy / (6.0 * a))
    }

    pub fn bounds(&self) -> Option<Bounds> {
        let first = self.vertices.first()?;
        let mut b = Bounds {
            min_x: first.x,
            min_y: first.y,
            max_x: first.x,
            max_y: first.y,
        };
        for p in &self.vertices {
            b.min_x = b.min_x.min(p.x);
            b.min_y = b.min_y.min(p.y);
            b.max_x = b.max_x.max(p.x);
            b.max_y = b.max_y.max(p.y);
        }
        Some(b)
    }

    /// Strict interior containment (a point on the boundary is not contained, as in shapely).
    pub fn contains(&self, p: Point) -> bool {
        if self.vertices.len() < 3 || self.boundary_distance(p) < 1e-12 {
            return false;
        }
        let mut inside = false;
        for (a, b) in self.edges() {
            if (a.y > p.y) != (b.y > p.y) {
                let x_at = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
                if p.x < x_at {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the polygon's boundary.
    pub fn boundary_distance(&self, p: Point) -> f64 {
        self.edges()
            .map(|(a, b)| point_segment_distance(p, a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance from `p` to the polygon as a filled region (0 inside).
    pub fn distance(&self, p: Point) -> f64 {
        if self.contains(p) {
            0.0
        } else {
            self.boundary_distance(p)
        }
    }

    /// Counter-clockwise copy, for the clipping routine.
    fn ccw(&self) -> Vec<Point> {
        let mut v = self.vertices.clone();
        if self.signed_area() < 0.0 {
            v.reverse();
        }
        v
    }

    /// Whether the closed segment `a`–`b` touches the closed polygon.
    pub fn intersects_segment(&self, a: Point, b: Point) -> bool {
        if self.contains(a) || self.contains(b) {
            return true;
        }
        self.edges().any(|(p, q)| segments_intersect(a, b, p, q))
    }
}

/// Area of the intersection of two convex polygons (Sutherland–Hodgman clipping).
pub fn convex_overlap_area(subject: &Polygon, clip: &Polygon) -> f64 {
    let clip_v = clip.ccw();
    let mut out = subject.ccw();
    let n = clip_v.len();
    for i in 0..n {
        if out.is_empty() {
            break;
        }
        let (a, b) = (clip_v[i], clip_v[(i + 1) % n]);
        let edge = b.sub(a);
        let inside = |p: Point| edge.cross(p.sub(a)) >= 0.0;
        let input = std::mem::take(&mut out);
        for j in 0..input.len() {
            let cur = input[j];
            let prev = input[(j + input.len() - 1) % input.len()];
            let (cur_in, prev_in) = (inside(cur), inside(prev));
            if cur_in {
                if !prev_in {
                    out.push(line_intersection(prev, cur, a, b));
                }
                out.push(cur);
            } else if prev_in {
                out.push(line_intersection(prev, cur, a, b));
            }
        }
    }
    if out.len() < 3 {
        0.0
    } else {
        Polygon::new(out).area()
    }
}

fn line_intersection(p: Point, q: Point, a: Point, b: Point) -> Point {
    let r = q.sub(p);
    let s = b.sub(a);
    let denom = r.cross(s);
    if denom == 0.0 {
        return q;
    }
    let t = a.sub(p).cross(s) / denom;
    Point::new(p.x + t * r.x, p.y + t * r.y)
}

/// Distance from `p` to the segment `a`–`b`. Not shared with the scene adapter's
/// `point_segment_distance`: this one measures with `hypot`, that one with the square root of
/// the squared norm, and the two differ in the last bits.
pub fn point_segment_distance(p: Point, a: Point, b: Point) -> f64 {
    let ab = b.sub(a);
    let len2 = ab.dot(ab);
    if len2 == 0.0 {
        return p.dist(a);
    }
    let t = (p.sub(a).dot(ab) / len2).clamp(0.0, 1.0);
    p.dist(Point::new(a.x + t * ab.x, a.y + t * ab.y))
}

fn orient(a: Point, b: Point, c: Point) -> f64 {
    b.sub(a).cross(c.sub(a))
}

fn on_segment(a: Point, b: Point, p: Point) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

/// Closed-segment intersection test, touching included.
pub fn segments_intersect(a: Point, b: Point, c: Point, d: Point) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on_segment(c, d, a))
        || (d2 == 0.0 && on_segment(c, d, b))
        || (d3 == 0.0 && on_segment(a, b, c))
        || (d4 == 0.0 && on_segment(a, b, d))
}

/// The four corners of a box centred at (`cx`, `cy`) with heading `yaw`, in the devkit's order:
/// front-left, front-right, rear-right, rear-left ([`drkl_geometry::box_corners`], with the
/// heading as an angle).
pub fn box_corners(cx: f64, cy: f64, half_l: f64, half_w: f64, yaw: f64) -> [Point; 4] {
    let (s, c) = yaw.sin_cos();
    drkl_geometry::box_corners([cx, cy], [c, s], half_l, half_w).map(Point::from)
}

pub fn box_polygon(cx: f64, cy: f64, half_l: f64, half_w: f64, yaw: f64) -> Polygon {
    Polygon::new(box_corners(cx, cy, half_l, half_w, yaw).to_vec())
}

/// A union of polygons grown by a buffer distance, queried point by point. A point lies in the
/// buffered union iff it lies within `buffer` of some member, so no union needs building.
#[derive(Debug, Clone)]
pub struct BufferedRegion {
    members: Vec<Polygon>,
    buffer: f64,
    bounds: Option<Bounds>,
}

impl BufferedRegion {
    pub fn new(members: Vec<Polygon>, buffer: f64) -> Self {
        let members: Vec<Polygon> = members.into_iter().filter(Polygon::is_usable).collect();
        let bounds = members
            .iter()
            .filter_map(Polygon::bounds)
            .reduce(Bounds::union)
            .map(|b| b.expanded(buffer));
        Self {
            members,
            buffer,
            bounds,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// Bounding box of the buffered region.
    pub fn bounds(&self) -> Option<Bounds> {
        self.bounds
    }

    pub fn contains(&self, p: Point) -> bool {
        self.members.iter().any(|m| {
            if self.buffer > 0.0 {
                m.distance(p) < self.buffer
            } else {
                m.contains(p)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square(x0: f64, y0: f64, side: f64) -> Polygon {
        Polygon::new(vec![
            Point::new(x0, y0),
            Point::new(x0 + side, y0),
            Point::new(x0 + side, y0 + side),
            Point::new(x0, y0 + side),
        ])
    }

    #[test]
    fn overlap_of_offset_squares_is_the_shared_rectangle() {
        let a = unit_square(0.0, 0.0, 2.0);
        let b = unit_square(1.0, 0.5, 2.0);
        assert!((convex_overlap_area(&a, &b) - 1.5).abs() < 1e-12);
        // touching along an edge has zero area
        let c = unit_square(2.0, 0.0, 2.0);
        assert_eq!(convex_overlap_area(&a, &c), 0.0);
    }

    #[test]
    fn rotated_box_overlap_matches_hand_value() {
        // A 2×2 square rotated 45° about the origin against the axis-aligned one: an octagon of
        // area 8(√2 − 1).
        let a = box_polygon(0.0, 0.0, 1.0, 1.0, 0.0);
        let b = box_polygon(0.0, 0.0, 1.0, 1.0, std::f64::consts::FRAC_PI_4);
        let expected = 8.0 * (2f64.sqrt() - 1.0);
        assert!((convex_overlap_area(&a, &b) - expected).abs() < 1e-9);
    }

    #[test]
    fn containment_is_strict_and_handles_concave_polygons() {
        // An L shape.
        let l = Polygon::new(vec![
            Point::new(0.0, 0.0),
            Point::new(2.0, 0.0),
            Point::new(2.0, 1.0),
            Point::new(1.0, 1.0),
            Point::new(1.0, 2.0),
            Point::new(0.0, 2.0),
        ]);
        assert!(l.contains(Point::new(0.5, 1.5)));
        assert!(!l.contains(Point::new(1.5, 1.5)));
        assert!(!l.contains(Point::new(2.0, 0.5)), "boundary is outside");
        assert!((l.area() - 3.0).abs() < 1e-12);
    }

    #[test]
    fn buffered_region_grows_by_the_buffer() {
        let r = BufferedRegion::new(vec![unit_square(0.0, 0.0, 1.0)], 0.5);
        assert!(r.contains(Point::new(1.4, 0.5)));
        assert!(!r.contains(Point::new(1.6, 0.5)));
        // corner rounding: distance to (1,1) is √(0.3²+0.3²) ≈ 0.424 < 0.5
        assert!(r.contains(Point::new(1.3, 1.3)));
        assert!(!r.contains(Point::new(1.4, 1.4)));
        let b = r.bounds().unwrap();
        assert_eq!((b.min_x, b.max_x), (-0.5, 1.5));
    }

    #[test]
    fn box_corners_follow_the_devkit_order() {
        let c = box_corners(0.0, 0.0, 2.0, 1.0, std::f64::consts::FRAC_PI_2);
        assert!((c[0].x + 1.0).abs() < 1e-12 && (c[0].y - 2.0).abs() < 1e-12);
        assert!((c[1].x - 1.0).abs() < 1e-12 && (c[1].y - 2.0).abs() < 1e-12);
    }

    #[test]
    fn segment_polygon_intersection_counts_touching() {
        let sq = unit_square(0.0, 0.0, 1.0);
        assert!(sq.intersects_segment(Point::new(-1.0, 0.5), Point::new(0.0, 0.5)));
        assert!(!sq.intersects_segment(Point::new(-1.0, 0.5), Point::new(-0.1, 0.5)));
        assert!(sq.intersects_segment(Point::new(-1.0, -1.0), Point::new(2.0, 2.0)));
    }
}
