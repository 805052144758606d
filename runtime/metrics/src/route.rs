//! The route line: the mission's route path, PCHIP-interpolated at about 1 m along its chord
//! length, and projection of points onto it (shapely's `project`/`distance`/`length`).

use crate::geometry::{point_segment_distance, Point};

const SPACING_M: f64 = 1.0;
const MIN_SAMPLES: usize = 64;
const MAX_SAMPLES: usize = 3000;
const DEDUPE_M: f64 = 1e-4;

/// A polyline with cumulative arc lengths.
#[derive(Debug, Clone)]
pub struct RouteLine {
    points: Vec<Point>,
    cumulative: Vec<f64>,
}

impl RouteLine {
    /// Build the interpolated route from the raw route path; `None` when fewer than two distinct
    /// points remain.
    pub fn from_route_path(path: &[Point]) -> Option<RouteLine> {
        let mut xy: Vec<Point> = Vec::with_capacity(path.len());
        for &p in path {
            if xy.last().is_none_or(|q: &Point| q.dist(p) >= DEDUPE_M) {
                xy.push(p);
            }
        }
        if xy.len() < 2 {
            return None;
        }
        let mut chord = vec![0.0];
        for w in xy.windows(2) {
            chord.push(chord.last().unwrap() + w[0].dist(w[1]));
        }
        let length = *chord.last().unwrap();
        if length < 1e-6 {
            return Some(RouteLine::new(xy));
        }
        let samples = ((length / SPACING_M).ceil() as usize + 1).clamp(MIN_SAMPLES, MAX_SAMPLES);
        let xs: Vec<f64> = xy.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = xy.iter().map(|p| p.y).collect();
        let px = Pchip::new(&chord, &xs);
        let py = Pchip::new(&chord, &ys);
        let pts = (0..samples)
            .map(|i| {
                let s = length * i as f64 / (samples - 1) as f64;
                Point::new(px.eval(s), py.eval(s))
            })
            .collect();
        Some(RouteLine::new(pts))
    }

    fn new(points: Vec<Point>) -> RouteLine {
        let mut cumulative = vec![0.0];
        for w in points.windows(2) {
            cumulative.push(cumulative.last().unwrap() + w[0].dist(w[1]));
        }
        RouteLine { points, cumulative }
    }

    pub fn length(&self) -> f64 {
        *self.cumulative.last().unwrap_or(&0.0)
    }

    /// Arc length of the nearest point on the line (the first one on ties).
    pub fn project(&self, p: Point) -> f64 {
        let mut best = (f64::INFINITY, 0.0);
        for (k, w) in self.points.windows(2).enumerate() {
            let (a, b) = (w[0], w[1]);
            let len = a.dist(b);
            let t = if len == 0.0 {
                0.0
            } else {
                (((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / (len * len))
                    .clamp(0.0, 1.0)
            };
            let d = point_segment_distance(p, a, b);
            if d < best.0 {
                best = (d, self.cumulative[k] + t * len);
            }
        }
        best.1
    }

    pub fn distance(&self, p: Point) -> f64 {
        self.points
            .windows(2)
            .map(|w| point_segment_distance(p, w[0], w[1]))
            .fold(f64::INFINITY, f64::min)
    }
}

/// Monotone piecewise-cubic Hermite interpolation (Fritsch–Carlson slopes, scipy's end rule).
pub struct Pchip {
    x: Vec<f64>,
    y: Vec<f64>,
    d: Vec<f64>,
}

impl Pchip {
    /// Knots `x` must be strictly increasing, at least two.
    pub fn new(x: &[f64], y: &[f64]) -> Pchip {
        let n = x.len();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let m: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
        let mut d = vec![0.0; n];
        if n == 2 {
            d = vec![m[0], m[0]];
        } else {
            for k in 1..n - 1 {
                let (m0, m1) = (m[k - 1], m[k]);
                if m0 == 0.0 || m1 == 0.0 || m0.signum() != m1.signum() {
                    d[k] = 0.0;
                } else {
                    let w1 = 2.0 * h[k] + h[k - 1];
                    let w2 = h[k] + 2.0 * h[k - 1];
                    d[k] = (w1 + w2) / (w1 / m0 + w2 / m1);
                }
            }
            d[0] = end_slope(h[0], h[1], m[0], m[1]);
            d[n - 1] = end_slope(h[n - 2], h[n - 3], m[n - 2], m[n - 3]);
        }
        Pchip {
            x: x.to_vec(),
            y: y.to_vec(),
            d,
        }
    }

    pub fn eval(&self, t: f64) -> f64 {
        let n = self.x.len();
        let k = (self.x.partition_point(|&v| v <= t).max(1) - 1).min(n - 2);
        let h = self.x[k + 1] - self.x[k];
        let s = (t - self.x[k]) / h;
        let (h00, h10) = (
            2.0 * s.powi(3) - 3.0 * s * s + 1.0,
            s.powi(3) - 2.0 * s * s + s,
        );
        let (h01, h11) = (-2.0 * s.powi(3) + 3.0 * s * s, s.powi(3) - s * s);
        h00 * self.y[k] + h10 * h * self.d[k] + h01 * self.y[k + 1] + h11 * h * self.d[k + 1]
    }
}

/// One-sided three-point slope at an end, kept shape-preserving.
fn end_slope(h0: f64, h1: f64, m0: f64, m1: f64) -> f64 {
    let d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if d.signum() != m0.signum() || m0 == 0.0 {
        0.0
    } else if m0.signum() != m1.signum() && d.abs() > 3.0 * m0.abs() {
        3.0 * m0
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_routes_stay_straight_and_project_to_arc_length() {
        let r =
            RouteLine::from_route_path(&[Point::new(0.0, 0.0), Point::new(100.0, 0.0)]).unwrap();
        assert!((r.length() - 100.0).abs() < 1e-9);
        assert!((r.project(Point::new(37.5, 4.0)) - 37.5).abs() < 1e-9);
        assert!((r.distance(Point::new(37.5, 4.0)) - 4.0).abs() < 1e-9);
        assert_eq!(r.project(Point::new(-5.0, 0.0)), 0.0);
    }

    #[test]
    fn pchip_reproduces_knots_and_stays_monotone() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 1.0, 1.0, 3.0];
        let p = Pchip::new(&x, &y);
        for (a, b) in x.iter().zip(y) {
            assert!((p.eval(*a) - b).abs() < 1e-12);
        }
        // flat between the equal knots: no overshoot
        assert!((p.eval(1.5) - 1.0).abs() < 1e-12);
        let mut prev = f64::NEG_INFINITY;
        for i in 0..=300 {
            let v = p.eval(i as f64 / 100.0);
            assert!(v >= prev - 1e-12);
            prev = v;
        }
    }

    #[test]
    fn degenerate_paths_have_no_route() {
        assert!(RouteLine::from_route_path(&[Point::new(1.0, 1.0)]).is_none());
        assert!(
            RouteLine::from_route_path(&[Point::new(1.0, 1.0), Point::new(1.0, 1.0)]).is_none()
        );
    }
}
