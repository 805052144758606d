//! Planar geometry for the adapter: polylines with Frenet projection, polygons, oriented
//! footprints and segment intersection. The primitives the planning metrics compute too (the
//! cross product, box corners) come from `drkl-geometry`.

use crate::format::Point;
use nalgebra::Vector2;

pub type V2 = Vector2<f64>;

pub fn v(p: Point) -> V2 {
    V2::new(p[0], p[1])
}

/// Wraps an angle to (−π, π].
pub fn wrap(a: f64) -> f64 {
    // An angle in [0, π] is its own wrap (the division below returns it unchanged; only a
    // negative one is moved by a rounded addition and back), and most are.
    if (0.0..=std::f64::consts::PI).contains(&a) {
        return a;
    }
    let mut x = a.rem_euclid(std::f64::consts::TAU);
    if x > std::f64::consts::PI {
        x -= std::f64::consts::TAU;
    }
    x
}

/// 2-D cross product (z component): [`drkl_geometry::cross`].
#[inline]
pub fn cross(a: V2, b: V2) -> f64 {
    drkl_geometry::cross([a.x, a.y], [b.x, b.y])
}

/// A polyline with cumulative arc length, for Frenet coordinates. Its points are fixed when
/// it is made, so what [`Polyline::project`] needs of each segment is computed once: a lane's
/// centreline or path is projected on hundreds of times a scene.
#[derive(Debug, Clone)]
pub struct Polyline {
    pts: Vec<V2>,
    /// Arc length at each point.
    s: Vec<f64>,
    /// Segment `i` runs from `pts[i]` to `pts[i + 1]`.
    segs: Vec<Segment>,
}

/// A polyline's segment as [`Polyline::project`] uses it.
#[derive(Debug, Clone, Copy)]
struct Segment {
    /// From its start to its end.
    ab: V2,
    /// Its squared length.
    len2: f64,
    /// Its length, at least 1e-12.
    len: f64,
    /// Its unit direction.
    tangent: V2,
}

/// A point's Frenet coordinates along a polyline.
#[derive(Debug, Clone, Copy)]
pub struct Frenet {
    pub s: f64,
    /// Signed lateral offset, left positive.
    pub d: f64,
    /// Unit direction of the polyline at the projection (its angle is [`Frenet::heading`],
    /// computed only by the callers that need it: most read `s` and `d` only).
    pub tangent: V2,
}

impl Frenet {
    /// Direction of the polyline at the projection, rad.
    pub fn heading(&self) -> f64 {
        self.tangent.y.atan2(self.tangent.x)
    }
}

impl Polyline {
    pub fn new(pts: Vec<V2>) -> Self {
        let mut clean: Vec<V2> = Vec::with_capacity(pts.len());
        for p in pts {
            if clean.last().is_none_or(|q: &V2| (p - q).norm() > 1e-6) {
                clean.push(p);
            }
        }
        if clean.len() == 1 {
            let p = clean[0];
            clean.push(p + V2::new(1e-3, 0.0));
        }
        let mut s = vec![0.0; clean.len()];
        let mut segs = Vec::with_capacity(clean.len().saturating_sub(1));
        for i in 1..clean.len() {
            let ab = clean[i] - clean[i - 1];
            let norm = ab.norm();
            s[i] = s[i - 1] + norm;
            let len = norm.max(1e-12);
            segs.push(Segment {
                ab,
                len2: ab.norm_squared(),
                len,
                tangent: ab / len,
            });
        }
        Polyline {
            pts: clean,
            s,
            segs,
        }
    }

    /// The points: two or more, unless it was made from none (a placeholder that is never
    /// projected on).
    pub fn points(&self) -> &[V2] {
        &self.pts
    }

    /// The arc length at each point.
    pub fn arc_lengths(&self) -> &[f64] {
        &self.s
    }

    pub fn length(&self) -> f64 {
        *self.s.last().unwrap_or(&0.0)
    }

    /// Projects `p` onto the nearest segment; beyond the ends the first/last segment is
    /// extended, so s may be negative or exceed the length.
    pub fn project(&self, p: V2) -> Frenet {
        let n = self.segs.len();
        let mut best = (f64::INFINITY, 0usize, 0.0f64);
        for (i, (seg, &a)) in self.segs.iter().zip(&self.pts).enumerate() {
            let (ab, len2) = (seg.ab, seg.len2);
            let (first, last) = (i == 0, i + 1 == n);
            // u = (p − a)·ab / |ab|², clamped to [0, 1] except where the first or last
            // segment extends. Most segments of a polyline clamp, and the sign of the dot
            // product settles that without the division: the same u either way.
            let u = if len2 > 0.0 {
                let dot = (p - a).dot(&ab);
                if dot <= 0.0 && !first {
                    0.0
                } else if dot >= len2 && !last {
                    1.0
                } else {
                    let u = dot / len2;
                    let extends = (first && u < 0.0) || (last && u > 1.0);
                    if extends {
                        u
                    } else {
                        u.clamp(0.0, 1.0)
                    }
                }
            } else {
                0.0
            };
            let dist = (a + ab * u - p).norm_squared();
            if dist < best.0 {
                best = (dist, i, u);
            }
        }
        let (_, i, u) = best;
        let seg = &self.segs[i];
        let foot = self.pts[i] + seg.ab * u;
        Frenet {
            s: self.s[i] + u * seg.len,
            d: cross(seg.tangent, p - foot),
            tangent: seg.tangent,
        }
    }

    /// The point and direction at arc length `s` (clamped to the ends).
    pub fn at(&self, s: f64) -> (V2, f64) {
        let k = self
            .s
            .partition_point(|&x| x < s)
            .clamp(1, self.pts.len() - 1);
        let (a, b) = (self.pts[k - 1], self.pts[k]);
        let seg = self.s[k] - self.s[k - 1];
        let u = if seg > 0.0 {
            ((s - self.s[k - 1]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let t = b - a;
        (a + t * u, t.y.atan2(t.x))
    }

    /// Unsigned curvature at each interior vertex (turning angle over the mean adjacent
    /// segment length), with its arc length.
    pub fn curvatures(&self) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        for i in 1..self.pts.len().saturating_sub(1) {
            let a = self.pts[i] - self.pts[i - 1];
            let b = self.pts[i + 1] - self.pts[i];
            let turn = wrap(b.y.atan2(b.x) - a.y.atan2(a.x)).abs();
            let mean = (a.norm() + b.norm()) / 2.0;
            if mean > 1e-6 {
                out.push((self.s[i], turn / mean));
            }
        }
        out
    }

    /// The sub-polyline from arc length `from` to `to`.
    pub fn slice(&self, from: f64, to: f64) -> Polyline {
        let (p0, _) = self.at(from);
        let (p1, _) = self.at(to);
        let mut pts = vec![p0];
        for (i, &s) in self.s.iter().enumerate() {
            if s > from && s < to {
                pts.push(self.pts[i]);
            }
        }
        pts.push(p1);
        Polyline::new(pts)
    }
}

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn point_in_polygon(p: V2, poly: &[V2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n.wrapping_sub(1);
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// [`point_in_polygon`] with the polygon's box computed once by the caller (a lane polygon
/// tested against every state). A point above or below the box crosses no edge; beside it, it
/// is outside by more than the crossing test's rounding (`BOX_MARGIN`), so the answer is the
/// same as without the box.
pub fn point_in_boxed_polygon(p: V2, poly: &[V2], bbox: &Aabb) -> bool {
    const BOX_MARGIN: f64 = 1e-6;
    if p.y < bbox.lo.y
        || p.y > bbox.hi.y
        || p.x < bbox.lo.x - BOX_MARGIN
        || p.x > bbox.hi.x + BOX_MARGIN
    {
        return false;
    }
    point_in_polygon(p, poly)
}

/// The parameter `t` along `p→q` where it meets segment `a→b`, if they intersect
/// (touching counts).
pub fn segment_hit(p: V2, q: V2, a: V2, b: V2) -> Option<f64> {
    let r = q - p;
    let s = b - a;
    let den = cross(r, s);
    if den.abs() < 1e-12 {
        return None;
    }
    let t = cross(a - p, s) / den;
    let u = cross(a - p, r) / den;
    const EPS: f64 = 1e-9;
    (-EPS..=1.0 + EPS).contains(&t).then_some(())?;
    (-EPS..=1.0 + EPS).contains(&u).then_some(t)
}

/// An axis-aligned bounding box.
#[derive(Debug, Clone, Copy)]
pub struct Aabb {
    lo: V2,
    hi: V2,
}

impl Aabb {
    pub fn of(points: &[V2]) -> Aabb {
        let (mut lo, mut hi) = (
            V2::new(f64::INFINITY, f64::INFINITY),
            -V2::new(f64::INFINITY, f64::INFINITY),
        );
        for v in points {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        Aabb { lo, hi }
    }

    /// Whether the two boxes share no point.
    #[inline]
    pub fn misses(&self, other: &Aabb) -> bool {
        other.hi.x < self.lo.x
            || other.lo.x > self.hi.x
            || other.hi.y < self.lo.y
            || other.lo.y > self.hi.y
    }

    /// The box of segment p→q.
    #[inline]
    pub fn of_segment(p: V2, q: V2) -> Aabb {
        Aabb {
            lo: p.inf(&q),
            hi: p.sup(&q),
        }
    }

    /// Whether segment p→q's box misses this one.
    #[inline]
    pub fn misses_segment(&self, p: V2, q: V2) -> bool {
        self.misses(&Aabb::of_segment(p, q))
    }
}

/// Whether segment p→q crosses any edge of the polygon or lies inside it.
pub fn segment_meets_polygon(p: V2, q: V2, poly: &[V2]) -> bool {
    segment_meets_boxed_polygon(p, q, poly, &Aabb::of(poly))
}

/// [`segment_meets_polygon`] with the polygon's box computed once by the caller (a polygon
/// tested against many segments, such as a footprint against every sight ray).
pub fn segment_meets_boxed_polygon(p: V2, q: V2, poly: &[V2], bbox: &Aabb) -> bool {
    SegmentProbe::new(p, q).meets_boxed_polygon(poly, bbox)
}

/// A segment to test against many polygons (a sight ray against every footprint that may
/// block it), with what the tests compute of the segment alone made once: its box, its
/// direction and that direction's scale.
#[derive(Debug, Clone, Copy)]
pub struct SegmentProbe {
    p: V2,
    q: V2,
    d: V2,
    scale: f64,
    bbox: Aabb,
}

impl SegmentProbe {
    pub fn new(p: V2, q: V2) -> Self {
        let d = q - p;
        SegmentProbe {
            p,
            q,
            d,
            scale: d.x.abs() + d.y.abs(),
            bbox: Aabb::of_segment(p, q),
        }
    }

    /// [`segment_meets_boxed_polygon`] for this segment.
    #[inline]
    pub fn meets_boxed_polygon(&self, poly: &[V2], bbox: &Aabb) -> bool {
        // Bounding boxes first: most segments (sight rays, edges) pass far from the polygon.
        if bbox.misses(&self.bbox) || self.line_passes_beside(poly) {
            return false;
        }
        meets_polygon_exactly(self.p, self.q, poly)
    }

    /// Whether every vertex of `poly` lies on one side of the segment's line, clear of it by
    /// far more than rounding: then the polygon (inside its vertices' hull) and the segment
    /// (on the line) share no point. A sight ray that passes beside a car whose box it
    /// crosses is the common case; four cross products settle it. Near the line the answer is
    /// "not shown", and the exact test decides.
    #[inline]
    fn line_passes_beside(&self, poly: &[V2]) -> bool {
        let (mut left, mut right) = (true, true);
        for &c in poly {
            let r = c - self.p;
            // A cross product of these magnitudes is exact to about 1e-16 of them.
            let margin = 1e-9 * self.scale * (r.x.abs() + r.y.abs());
            let side = cross(self.d, r);
            left &= side > margin;
            right &= side < -margin;
        }
        !poly.is_empty() && (left || right)
    }
}

/// [`segment_meets_polygon`] without the shortcuts: an end inside, or an edge crossed.
fn meets_polygon_exactly(p: V2, q: V2, poly: &[V2]) -> bool {
    // Edges first: a sight ray through a car crosses two of them, and most rays that get this
    // far do; an end inside is the rare case (the answer is the same in either order).
    // Each vertex with the next, the last with the first (by index: a cycled iterator paid
    // for its skip on every test).
    let n = poly.len();
    (0..n).any(|i| segment_hit(p, q, poly[i], poly[if i + 1 == n { 0 } else { i + 1 }]).is_some())
        || point_in_polygon(p, poly)
        || point_in_polygon(q, poly)
}

/// Whether two polygons overlap (a vertex inside the other, or crossing edges).
pub fn polygons_overlap(a: &[V2], b: &[V2]) -> bool {
    polygons_overlap_boxed(a, &Aabb::of(a), b, &Aabb::of(b))
}

/// [`polygons_overlap`] with the polygons' boxes computed once by the caller (an occlusion
/// shadow tested against every lane polygon, whose box the adapter keeps).
pub fn polygons_overlap_boxed(a: &[V2], box_a: &Aabb, b: &[V2], box_b: &Aabb) -> bool {
    // Disjoint boxes first: most pairs (a footprint and a crosswalk, a shadow and a lane) are
    // far apart.
    if box_a.misses(box_b) {
        return false;
    }
    if a.iter().any(|&p| point_in_polygon(p, b)) || b.iter().any(|&p| point_in_polygon(p, a)) {
        return true;
    }
    (0..a.len()).any(|i| segment_meets_boxed_polygon(a[i], a[(i + 1) % a.len()], b, box_b))
}

/// Distance from point `p` to segment a→b. Not shared with the metrics'
/// `point_segment_distance`: this one takes the square root of the squared norm, that one
/// `hypot`, and the two differ in the last bits.
pub fn point_segment_distance(p: V2, a: V2, b: V2) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let u = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * u - p).norm()
}

/// Distance between two polygons' outlines (0 when they overlap).
pub fn polygon_distance(a: &[V2], b: &[V2]) -> f64 {
    if polygons_overlap(a, b) {
        return 0.0;
    }
    // Each polygon's points against the other's edges.
    let to_edges = |p: V2, poly: &[V2]| {
        (0..poly.len())
            .map(|i| point_segment_distance(p, poly[i], poly[(i + 1) % poly.len()]))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = f64::INFINITY;
    for &p in a {
        best = best.min(to_edges(p, b));
    }
    for &p in b {
        best = best.min(to_edges(p, a));
    }
    best
}

/// The four corners of an oriented rectangle (front-left, front-right, rear-right, rear-left).
pub fn footprint(centre: V2, heading: f64, length: f64, width: f64) -> [V2; 4] {
    footprint_along(centre, V2::new(heading.cos(), heading.sin()), length, width)
}

/// [`footprint`] with the heading given as its unit vector `dir` (one the caller keeps):
/// [`drkl_geometry::box_corners`].
#[inline]
pub fn footprint_along(centre: V2, dir: V2, length: f64, width: f64) -> [V2; 4] {
    drkl_geometry::box_corners(
        [centre.x, centre.y],
        [dir.x, dir.y],
        length / 2.0,
        width / 2.0,
    )
    .map(|[x, y]| V2::new(x, y))
}

/// The first crossing of the polyline `a` with the polyline `b`: arc lengths along each.
pub fn first_crossing(a: &Polyline, b: &Polyline) -> Option<(f64, f64)> {
    for i in 0..a.pts.len() - 1 {
        let mut best: Option<(f64, f64)> = None;
        for j in 0..b.pts.len() - 1 {
            let (p, q) = (a.pts[i], a.pts[i + 1]);
            if let Some(t) = segment_hit(p, q, b.pts[j], b.pts[j + 1]) {
                let sa = a.s[i] + t * (q - p).norm();
                let hit = p + (q - p) * t;
                let sb = b.s[j] + (hit - b.pts[j]).norm();
                if best.is_none_or(|(x, _)| sa < x) {
                    best = Some((sa, sb));
                }
            }
        }
        if best.is_some() {
            return best;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frenet_along_an_l_shaped_line() {
        let pl = Polyline::new(vec![
            V2::new(0.0, 0.0),
            V2::new(10.0, 0.0),
            V2::new(10.0, 10.0),
        ]);
        let f = pl.project(V2::new(5.0, 1.0));
        assert!((f.s - 5.0).abs() < 1e-9 && (f.d - 1.0).abs() < 1e-9);
        let g = pl.project(V2::new(11.0, 5.0));
        assert!(
            (g.s - 15.0).abs() < 1e-9 && (g.d + 1.0).abs() < 1e-9,
            "{g:?}"
        );
        let before = pl.project(V2::new(-3.0, 0.5));
        assert!((before.s + 3.0).abs() < 1e-9);
        assert_eq!(pl.curvatures().len(), 1);
    }

    #[test]
    fn polygons_and_segments() {
        let sq = [
            V2::new(0.0, 0.0),
            V2::new(2.0, 0.0),
            V2::new(2.0, 2.0),
            V2::new(0.0, 2.0),
        ];
        assert!(point_in_polygon(V2::new(1.0, 1.0), &sq));
        assert!(!point_in_polygon(V2::new(3.0, 1.0), &sq));
        assert!(segment_meets_polygon(
            V2::new(-1.0, 1.0),
            V2::new(3.0, 1.0),
            &sq
        ));
        assert!(!segment_meets_polygon(
            V2::new(-1.0, 3.0),
            V2::new(3.0, 3.0),
            &sq
        ));
        let fp = footprint(V2::new(1.0, 1.0), 0.0, 4.0, 2.0);
        assert!(polygons_overlap(&fp, &sq));
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-9);
    }

    #[test]
    fn a_footprint_along_the_heading_vector_is_the_same_to_the_bit() {
        // The adapter keeps each state's heading vector and turns its footprint from it; the
        // corners must be those `footprint` gives from the angle, bit for bit.
        for k in 0..64 {
            let h = -3.2 + 0.1 * k as f64;
            let c = V2::new(512.25 - k as f64, -87.5 + 0.3 * k as f64);
            let (l, w) = (4.6 + 0.01 * k as f64, 1.9);
            let a = footprint(c, h, l, w);
            let b = footprint_along(c, V2::new(h.cos(), h.sin()), l, w);
            for (p, q) in a.iter().zip(&b) {
                assert_eq!(
                    (p.x.to_bits(), p.y.to_bits()),
                    (q.x.to_bits(), q.y.to_bits())
                );
            }
        }
    }

    #[test]
    fn boxes_reject_only_what_cannot_meet() {
        let sq = |x: f64, y: f64| {
            [
                V2::new(x, y),
                V2::new(x + 2.0, y),
                V2::new(x + 2.0, y + 2.0),
                V2::new(x, y + 2.0),
            ]
        };
        let a = sq(0.0, 0.0);
        // Touching at a corner or along an edge still counts as meeting.
        assert!(polygons_overlap(&a, &sq(2.0, 2.0)));
        assert!(polygons_overlap(&a, &sq(2.0, 0.5)));
        assert!(!polygons_overlap(&a, &sq(2.5, 0.0)));
        assert!((polygon_distance(&a, &sq(5.0, 0.0)) - 3.0).abs() < 1e-12);
        assert!((polygon_distance(&a, &sq(5.0, 6.0)) - 5.0).abs() < 1e-12);
        assert_eq!(polygon_distance(&a, &sq(1.0, 1.0)), 0.0);
        // A diamond whose box overlaps the square's but whose outline stays clear of it.
        let diamond = [
            V2::new(3.0, 1.5),
            V2::new(4.5, 3.0),
            V2::new(3.0, 4.5),
            V2::new(1.5, 3.0),
        ];
        assert!(!polygons_overlap(&a, &diamond));
        // A ray past a box, one ending on its edge, one through it.
        let bbox = Aabb::of(&a);
        assert!(bbox.misses_segment(V2::new(-1.0, 3.0), V2::new(3.0, 3.5)));
        assert!(segment_meets_boxed_polygon(
            V2::new(-1.0, 1.0),
            V2::new(0.0, 1.0),
            &a,
            &bbox
        ));
        assert!(segment_meets_boxed_polygon(
            V2::new(1.0, -1.0),
            V2::new(1.0, 3.0),
            &a,
            &bbox
        ));
    }

    #[test]
    fn the_shortcuts_change_no_answer_of_the_segment_test() {
        // A rotated car footprint far from the origin, and segments from camera positions
        // around it to targets on a grid that runs through it, along its edges, through its
        // corners and past it on both sides.
        let fp = footprint(V2::new(512.25, -87.5), 0.37, 4.6, 1.9);
        let bbox = Aabb::of(&fp);
        let mut cams: Vec<V2> = (0..16)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 16.0;
                V2::new(512.25, -87.5) + V2::new(a.cos(), a.sin()) * (3.0 + k as f64)
            })
            .collect();
        // Rays along an edge's line and through corners: the near-line cases.
        cams.push(fp[0] + (fp[0] - fp[1]) * 3.0);
        cams.push(fp[2] + (fp[2] - fp[3]) * 2.5);
        let mut targets: Vec<V2> = (0..=40)
            .flat_map(|i| {
                (0..=40).map(move |j| V2::new(505.0 + i as f64 * 0.37, -95.0 + j as f64 * 0.37))
            })
            .collect();
        targets.extend(fp);
        let (mut hits, mut tested, mut beside) = (0, 0, 0);
        for &c in &cams {
            for &t in &targets {
                let want = meets_polygon_exactly(c, t, &fp);
                beside += usize::from(
                    !bbox.misses_segment(c, t) && SegmentProbe::new(c, t).line_passes_beside(&fp),
                );
                assert_eq!(
                    segment_meets_boxed_polygon(c, t, &fp, &bbox),
                    want,
                    "{c:?} -> {t:?}"
                );
                hits += usize::from(want);
                tested += 1;
            }
        }
        // Both answers are common, and the line test settles many the boxes leave open.
        assert!(hits > 1000 && hits < tested - 1000, "{hits} of {tested}");
        assert!(beside > 1000, "{beside}");
    }

    #[test]
    fn a_box_changes_no_answer_of_the_point_test() {
        // A slanted lane-like polygon far from the origin (map coordinates), and points on a
        // grid that runs through its box, its edges and beyond.
        let poly: Vec<V2> = [
            (1000.3, 250.1),
            (1040.7, 262.9),
            (1039.2, 267.4),
            (998.6, 254.8),
        ]
        .iter()
        .map(|&(x, y)| V2::new(x, y))
        .collect();
        let bbox = Aabb::of(&poly);
        let (mut inside, mut tested) = (0, 0);
        for i in 0..=120 {
            for j in 0..=60 {
                let p = V2::new(995.0 + i as f64 * 0.4, 248.0 + j as f64 * 0.35);
                let want = point_in_polygon(p, &poly);
                assert_eq!(point_in_boxed_polygon(p, &poly, &bbox), want, "{p:?}");
                inside += usize::from(want);
                tested += 1;
            }
        }
        // The grid has points on both sides.
        assert!(
            inside > 100 && inside < tested - 100,
            "{inside} of {tested}"
        );
        // The polygon's own corners answer as before too.
        for &c in &poly {
            assert_eq!(
                point_in_boxed_polygon(c, &poly, &bbox),
                point_in_polygon(c, &poly)
            );
        }
    }
}
