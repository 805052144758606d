//! Trajectories as the benchmark sees them: poses on the 0.1-s grid from t = 0 to 5 s.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Grid step of the scored trajectory, seconds.
pub const GRID_DT_S: f64 = 0.1;
/// Poses on the scored grid: t = 0.0, 0.1, …, 5.0 s.
pub const GRID_STEPS: usize = 51;
/// Tolerances for deciding that a trajectory's first pose is already the current pose.
const CURRENT_POSE_TOL_M: f64 = 0.25;
const CURRENT_POSE_TOL_RAD: f64 = 0.25;

/// A planar pose: position (m) and heading (rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl Pose {
    pub const fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// Express `local` (given in this pose's frame) in the frame this pose lives in.
    pub fn compose(&self, local: &Pose) -> Pose {
        let (s, c) = self.yaw.sin_cos();
        Pose::new(
            self.x + c * local.x - s * local.y,
            self.y + s * local.x + c * local.y,
            wrap_to_pi(self.yaw + local.yaw),
        )
    }

    /// Express `global` in this pose's frame (inverse of [`Pose::compose`]).
    pub fn relative(&self, global: &Pose) -> Pose {
        let (s, c) = self.yaw.sin_cos();
        let (dx, dy) = (global.x - self.x, global.y - self.y);
        Pose::new(
            c * dx + s * dy,
            -s * dx + c * dy,
            wrap_to_pi(global.yaw - self.yaw),
        )
    }

    pub fn dist(&self, o: &Pose) -> f64 {
        (self.x - o.x).hypot(self.y - o.y)
    }
}

pub fn wrap_to_pi(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    (a + std::f64::consts::PI).rem_euclid(two_pi) - std::f64::consts::PI
}

/// Remove 2π jumps so consecutive headings differ by at most π.
pub fn unwrap_angles(a: &[f64]) -> Vec<f64> {
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut out = Vec::with_capacity(a.len());
    let mut shift = 0.0;
    for (i, &v) in a.iter().enumerate() {
        if i > 0 {
            shift += ((v - a[i - 1]) / two_pi).round();
        }
        out.push(v - two_pi * shift);
    }
    out
}

#[derive(Debug, Error, PartialEq)]
pub enum TrajectoryError {
    #[error("the trajectory is empty; give at least one pose")]
    Empty,
    #[error("pose {index} has a non-finite value; every x, y and yaw must be a finite number")]
    NonFinite { index: usize },
}

/// Map a trajectory onto t = 0, 0.1, …, 5.0 s as the devkit does before scoring.
///
/// If the first pose is within 0.25 m / 0.25 rad of `current`, the poses are taken as evenly
/// spaced from t = 0 to 5 s; otherwise `current` is prepended and the given poses are spaced
/// evenly over (0, 5] s. Positions and unwrapped headings are interpolated linearly.
pub fn normalize_to_grid(traj: &[Pose], current: &Pose) -> Result<Vec<Pose>, TrajectoryError> {
    if traj.is_empty() {
        return Err(TrajectoryError::Empty);
    }
    if let Some(index) = traj
        .iter()
        .position(|p| !(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite()))
    {
        return Err(TrajectoryError::NonFinite { index });
    }
    let horizon = GRID_DT_S * (GRID_STEPS - 1) as f64;
    let includes_current = traj[0].dist(current) < CURRENT_POSE_TOL_M
        && wrap_to_pi(traj[0].yaw - current.yaw).abs() < CURRENT_POSE_TOL_RAD;
    let (times, poses): (Vec<f64>, Vec<Pose>) = if includes_current {
        let n = traj.len();
        let times = (0..n)
            .map(|i| {
                if n == 1 {
                    0.0
                } else {
                    horizon * i as f64 / (n - 1) as f64
                }
            })
            .collect();
        (times, traj.to_vec())
    } else {
        let dt = horizon / traj.len() as f64;
        let mut times = vec![0.0];
        times.extend((1..=traj.len()).map(|i| i as f64 * dt));
        let mut poses = vec![*current];
        poses.extend_from_slice(traj);
        (times, poses)
    };
    if times.len() < 2 {
        return Ok(vec![*current; GRID_STEPS]);
    }
    let xs: Vec<f64> = poses.iter().map(|p| p.x).collect();
    let ys: Vec<f64> = poses.iter().map(|p| p.y).collect();
    let yaws = unwrap_angles(&poses.iter().map(|p| p.yaw).collect::<Vec<_>>());
    Ok((0..GRID_STEPS)
        .map(|i| {
            let t = i as f64 * GRID_DT_S;
            Pose::new(
                interp(t, &times, &xs),
                interp(t, &times, &ys),
                wrap_to_pi(interp(t, &times, &yaws)),
            )
        })
        .collect())
}

/// Piecewise-linear interpolation with end clamping (numpy's `interp`).
pub fn interp(t: f64, ts: &[f64], vs: &[f64]) -> f64 {
    if t <= ts[0] {
        return vs[0];
    }
    let last = ts.len() - 1;
    if t >= ts[last] {
        return vs[last];
    }
    let k = ts.partition_point(|&x| x <= t) - 1;
    let span = ts[k + 1] - ts[k];
    if span <= 0.0 {
        return vs[k + 1];
    }
    vs[k] + (vs[k + 1] - vs[k]) * (t - ts[k]) / span
}

/// Which points an ADE averages over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AdeConvention {
    /// The devkit's: the mean L2 error over all 51 grid poses, t = 0 included (so it reads lower).
    Grid51,
    /// The 10-point variant at t = 0.5, 1.0, …, 5.0 s (as `nuvla.evaluate` reports it).
    HalfSecond10,
}

/// Average displacement error between a plan and the GT, both on the 51-pose grid.
pub fn ade(plan: &[Pose], gt: &[Pose], convention: AdeConvention) -> f64 {
    let n = plan.len().min(gt.len());
    let idx: Vec<usize> = match convention {
        AdeConvention::Grid51 => (0..n).collect(),
        AdeConvention::HalfSecond10 => (5..n).step_by(5).collect(),
    };
    if idx.is_empty() {
        return f64::INFINITY;
    }
    idx.iter().map(|&i| plan[i].dist(&gt[i])).sum::<f64>() / idx.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_half_second_poses_get_the_current_pose_prepended() {
        // 10 poses at 0.5-s spacing, 1 m apart, starting 1 m ahead: not the current pose.
        let traj: Vec<Pose> = (1..=10).map(|i| Pose::new(i as f64, 0.0, 0.0)).collect();
        let grid = normalize_to_grid(&traj, &Pose::new(0.0, 0.0, 0.0)).unwrap();
        assert_eq!(grid.len(), 51);
        assert_eq!(grid[0].x, 0.0);
        // t = 0.5 s → the first given pose; t = 0.25 s halfway to it
        assert!((grid[5].x - 1.0).abs() < 1e-12);
        assert!((grid[50].x - 10.0).abs() < 1e-12);
        assert!((grid[2].x - 0.4).abs() < 1e-12);
    }

    #[test]
    fn a_trajectory_starting_at_the_current_pose_spans_the_horizon() {
        let traj: Vec<Pose> = (0..=10)
            .map(|i| Pose::new(2.0 * i as f64, 0.0, 0.0))
            .collect();
        let grid = normalize_to_grid(&traj, &Pose::new(0.1, 0.0, 0.1)).unwrap();
        assert_eq!(grid[0].x, 0.0);
        assert!((grid[25].x - 10.0).abs() < 1e-12);
        assert!((grid[50].x - 20.0).abs() < 1e-12);
    }

    #[test]
    fn headings_interpolate_across_the_branch_cut() {
        let traj = vec![Pose::new(0.0, 0.0, 3.1), Pose::new(1.0, 0.0, -3.1)];
        let grid = normalize_to_grid(&traj, &Pose::new(0.0, 0.0, 3.1)).unwrap();
        // halfway between 3.1 and 2π − 3.1 is π, not 0
        assert!(grid[25].yaw.abs() > 3.0);
    }

    #[test]
    fn bad_trajectories_are_reported() {
        assert_eq!(
            normalize_to_grid(&[], &Pose::new(0.0, 0.0, 0.0)),
            Err(TrajectoryError::Empty)
        );
        let bad = vec![Pose::new(f64::NAN, 0.0, 0.0)];
        assert_eq!(
            normalize_to_grid(&bad, &Pose::new(0.0, 0.0, 0.0)),
            Err(TrajectoryError::NonFinite { index: 0 })
        );
    }

    #[test]
    fn ade_conventions_differ_as_documented() {
        // error grows linearly 0.1 m per step: e_i = 0.1·i
        let gt: Vec<Pose> = (0..51).map(|_| Pose::new(0.0, 0.0, 0.0)).collect();
        let plan: Vec<Pose> = (0..51)
            .map(|i| Pose::new(0.1 * i as f64, 0.0, 0.0))
            .collect();
        // 51-point mean of 0.1·i for i = 0..50 is 2.5
        assert!((ade(&plan, &gt, AdeConvention::Grid51) - 2.5).abs() < 1e-12);
        // 10-point mean of 0.5, 1.0, …, 5.0 is 2.75
        assert!((ade(&plan, &gt, AdeConvention::HalfSecond10) - 2.75).abs() < 1e-12);
    }

    #[test]
    fn compose_and_relative_are_inverse() {
        let origin = Pose::new(3.0, -2.0, 0.7);
        let local = Pose::new(1.5, 0.5, 0.2);
        let back = origin.relative(&origin.compose(&local));
        assert!((back.x - local.x).abs() < 1e-12 && (back.y - local.y).abs() < 1e-12);
        assert!((back.yaw - local.yaw).abs() < 1e-12);
    }
}
