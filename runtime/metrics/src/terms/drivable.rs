//! DA: drivable-area compliance.

use crate::clip::ego_corners;
use crate::geometry::BufferedRegion;
use crate::trajectory::Pose;

/// 1 iff all four ego corners lie in the buffered drivable area at every evaluated step. Steps
/// whose whole box lies outside the map's bounding box are skipped; no map scores 1.
pub fn score(plan: &[Pose], drivable: Option<&BufferedRegion>) -> f64 {
    let Some(region) = drivable.filter(|r| !r.is_empty()) else {
        return 1.0;
    };
    let Some(bounds) = region.bounds() else {
        return 1.0;
    };
    let compliant = plan.iter().all(|pose| {
        let corners = ego_corners(pose);
        let in_map = corners.iter().any(|&c| bounds.contains(c));
        !in_map || corners.iter().all(|&c| region.contains(c))
    });
    if compliant {
        1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Point, Polygon};

    fn road() -> BufferedRegion {
        // A 3.5-m-wide lane along x from 0 to 100, buffered by 0.5 m.
        let lane = Polygon::new(vec![
            Point::new(0.0, -1.75),
            Point::new(100.0, -1.75),
            Point::new(100.0, 1.75),
            Point::new(0.0, 1.75),
        ]);
        BufferedRegion::new(vec![lane], 0.5)
    }

    #[test]
    fn staying_in_lane_complies() {
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(5.0 + i as f64, 0.0, 0.0))
            .collect();
        assert_eq!(score(&plan, Some(&road())), 1.0);
    }

    #[test]
    fn the_buffer_tolerates_half_a_metre() {
        // Ego half-width 1.088: at y = 1.1 the left corners sit at 2.188 < 1.75 + 0.5.
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(5.0 + i as f64, 1.1, 0.0))
            .collect();
        assert_eq!(score(&plan, Some(&road())), 1.0);
        // At y = 1.2 they sit at 2.288 > 2.25: a violation.
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(5.0 + i as f64, 1.2, 0.0))
            .collect();
        assert_eq!(score(&plan, Some(&road())), 0.0);
    }

    #[test]
    fn steps_wholly_outside_the_map_are_skipped() {
        // Beyond x = 100.5 + rear overhang the whole box leaves the map's extent.
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(90.0 + 2.0 * i as f64, 0.0, 0.0))
            .collect();
        assert_eq!(
            score(&plan, Some(&road())),
            0.0,
            "the steps straddling the map end fail"
        );
        let mut plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(110.0 + i as f64, 0.0, 0.0))
            .collect();
        plan[0] = Pose::new(50.0, 0.0, 0.0);
        assert_eq!(score(&plan, Some(&road())), 1.0);
    }

    #[test]
    fn no_map_complies() {
        let plan = vec![Pose::new(1e3, 1e3, 0.0); 51];
        assert_eq!(score(&plan, None), 1.0);
    }
}
