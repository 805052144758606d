//! HL: human likeness, a smoothstep on the 5-s endpoint error.

use crate::trajectory::Pose;

const FULL_SCORE_FDE_M: f64 = 1.0;
const ZERO_SCORE_FDE_M: f64 = 8.0;

/// The final-displacement error between plan and GT (both on the grid, compared up to the shorter).
pub fn fde(plan: &[Pose], gt: &[Pose]) -> f64 {
    let n = plan.len().min(gt.len());
    if n == 0 {
        return f64::INFINITY;
    }
    plan[n - 1].dist(&gt[n - 1])
}

/// 1 at FDE ≤ 1 m, 0 at FDE ≥ 8 m, `1 − (3u² − 2u³)` with u = (FDE − 1)/7 between.
pub fn score_from_fde(fde: f64) -> f64 {
    if fde <= FULL_SCORE_FDE_M {
        1.0
    } else if fde >= ZERO_SCORE_FDE_M {
        0.0
    } else {
        let u = (fde - FULL_SCORE_FDE_M) / (ZERO_SCORE_FDE_M - FULL_SCORE_FDE_M);
        1.0 - u * u * (3.0 - 2.0 * u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_values() {
        assert_eq!(score_from_fde(0.5), 1.0);
        assert_eq!(score_from_fde(1.0), 1.0);
        assert_eq!(score_from_fde(8.0), 0.0);
        // midpoint FDE 4.5 m: u = 0.5 → 1 − 0.5 = 0.5
        assert!((score_from_fde(4.5) - 0.5).abs() < 1e-12);
        // FDE 2.4 m: u = 0.2 → 1 − (0.12 − 0.016) = 0.896
        assert!((score_from_fde(2.4) - 0.896).abs() < 1e-12);
    }

    #[test]
    fn fde_is_the_last_pose_distance() {
        let plan = vec![Pose::new(0.0, 0.0, 0.0), Pose::new(3.0, 4.0, 0.0)];
        let gt = vec![Pose::new(0.0, 0.0, 0.0), Pose::new(0.0, 0.0, 0.0)];
        assert_eq!(fde(&plan, &gt), 5.0);
    }
}
