//! EP: ego progress along the route relative to the human's.

use crate::geometry::Point;
use crate::route::RouteLine;
use crate::trajectory::Pose;

const MIN_GT_PROGRESS_M: f64 = 0.1;

/// How the progress was measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    Route,
    EuclideanNoRoute,
    /// The route ends before the GT end and the GT leaves it: Euclidean displacements instead.
    EuclideanRouteCoverage,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProgressResult {
    pub score: f64,
    pub planned_m: f64,
    pub gt_m: f64,
    pub mode: ProgressMode,
}

fn pt(p: &Pose) -> Point {
    Point::new(p.x, p.y)
}

pub fn score(plan: &[Pose], gt: &[Pose], route: Option<&RouteLine>) -> ProgressResult {
    let (start, end) = (pt(&plan[0]), pt(&plan[plan.len() - 1]));
    let euclidean = || {
        let planned = start.dist(end);
        let gt_m = if gt.len() >= 2 {
            pt(&gt[0]).dist(pt(&gt[gt.len() - 1]))
        } else {
            planned
        };
        (planned, gt_m)
    };
    let (planned_m, gt_m, mode) = match route {
        None => {
            let (p, g) = euclidean();
            (p, g, ProgressMode::EuclideanNoRoute)
        }
        Some(route) => {
            let s0 = route.project(start);
            let planned = (route.project(end) - s0).max(0.0);
            if gt.len() >= 2 {
                let gt_end = pt(&gt[gt.len() - 1]);
                let s_gt = route.project(gt_end);
                let gt_progress = (s_gt - s0).max(0.0);
                let gt_euclid = gt_end.dist(pt(&gt[0]));
                let coverage_failure = route.length() - s_gt <= 1.0
                    && route.distance(gt_end) > 2.0
                    && gt_euclid > gt_progress + 2.0;
                if coverage_failure {
                    let (p, g) = euclidean();
                    (p, g, ProgressMode::EuclideanRouteCoverage)
                } else {
                    (planned, gt_progress, ProgressMode::Route)
                }
            } else {
                (planned, planned, ProgressMode::Route)
            }
        }
    };
    let score = if gt_m < MIN_GT_PROGRESS_M {
        1.0
    } else {
        (planned_m / gt_m).clamp(0.0, 1.0)
    };
    ProgressResult {
        score,
        planned_m,
        gt_m,
        mode,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(n: usize, step: f64) -> Vec<Pose> {
        (0..n)
            .map(|i| Pose::new(i as f64 * step, 0.0, 0.0))
            .collect()
    }

    fn straight_route() -> RouteLine {
        RouteLine::from_route_path(&[Point::new(-10.0, 0.0), Point::new(200.0, 0.0)]).unwrap()
    }

    #[test]
    fn half_the_human_progress_scores_half() {
        let r = score(&line(51, 0.5), &line(51, 1.0), Some(&straight_route()));
        assert_eq!(r.mode, ProgressMode::Route);
        assert!((r.planned_m - 25.0).abs() < 1e-9 && (r.gt_m - 50.0).abs() < 1e-9);
        assert!((r.score - 0.5).abs() < 1e-9);
    }

    #[test]
    fn more_than_the_human_is_clipped_to_one_and_lateral_motion_does_not_count() {
        let r = score(&line(51, 2.0), &line(51, 1.0), Some(&straight_route()));
        assert_eq!(r.score, 1.0);
        // moving sideways makes no route progress
        let side: Vec<Pose> = (0..51)
            .map(|i| Pose::new(0.0, i as f64 * 0.2, 0.0))
            .collect();
        let r = score(&side, &line(51, 1.0), Some(&straight_route()));
        assert!(r.score.abs() < 1e-9);
    }

    #[test]
    fn a_standing_human_gives_full_progress() {
        let r = score(&line(51, 0.0), &line(51, 0.001), Some(&straight_route()));
        assert_eq!(r.score, 1.0);
    }

    #[test]
    fn no_route_uses_euclidean_displacement() {
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(0.3 * i as f64, 0.4 * i as f64, 0.0))
            .collect();
        let r = score(&plan, &line(51, 1.0), None);
        assert_eq!(r.mode, ProgressMode::EuclideanNoRoute);
        // planned 25 m, GT 50 m
        assert!((r.score - 0.5).abs() < 1e-9);
    }

    #[test]
    fn a_route_that_stops_short_of_the_gt_falls_back() {
        // Route ends at x = 20 but the GT turns off it and reaches (30, 20).
        let route =
            RouteLine::from_route_path(&[Point::new(0.0, 0.0), Point::new(20.0, 0.0)]).unwrap();
        let gt: Vec<Pose> = (0..51)
            .map(|i| Pose::new(0.6 * i as f64, 0.4 * i as f64, 0.0))
            .collect();
        let r = score(&line(51, 0.5), &gt, Some(&route));
        assert_eq!(r.mode, ProgressMode::EuclideanRouteCoverage);
        let gt_len = (30f64.powi(2) + 20f64.powi(2)).sqrt();
        assert!((r.score - 25.0 / gt_len).abs() < 1e-9);
    }
}
