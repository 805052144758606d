//! CF: comfort. The plan is subsampled at 0.5 s and differentiated with Savitzky–Golay filters;
//! six bounds must hold over the whole horizon.

use crate::savgol::derivative;
use crate::trajectory::{unwrap_angles, Pose, GRID_DT_S};

const COMFORT_DT_S: f64 = 0.5;
const MAX_LON_ACCEL: f64 = 2.40;
const MIN_LON_ACCEL: f64 = -4.05;
const MAX_ABS_LAT_ACCEL: f64 = 4.89;
const MAX_ABS_MAG_JERK: f64 = 8.37;
const MAX_ABS_LON_JERK: f64 = 4.13;
const MAX_ABS_YAW_ACCEL: f64 = 1.93;
const MAX_ABS_YAW_RATE: f64 = 0.95;

/// The extreme values of each comfort signal, and which bounds held.
#[derive(Debug, Clone, PartialEq)]
pub struct ComfortResult {
    pub score: f64,
    pub max_lon_accel: f64,
    pub min_lon_accel: f64,
    pub max_abs_lat_accel: f64,
    pub max_abs_mag_jerk: f64,
    pub max_abs_lon_jerk: f64,
    pub max_abs_yaw_rate: f64,
    pub max_abs_yaw_accel: f64,
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

pub fn score(plan: &[Pose]) -> ComfortResult {
    let stride = ((COMFORT_DT_S / GRID_DT_S).round() as usize).max(1);
    let mut sub: Vec<Pose> = plan.iter().step_by(stride).copied().collect();
    if let (Some(last), Some(tail)) = (plan.last(), sub.last()) {
        if last != tail {
            sub.push(*last);
        }
    }
    let dt = GRID_DT_S * stride as f64;
    if sub.len() < 3 {
        return ComfortResult {
            score: 1.0,
            max_lon_accel: 0.0,
            min_lon_accel: 0.0,
            max_abs_lat_accel: 0.0,
            max_abs_mag_jerk: 0.0,
            max_abs_lon_jerk: 0.0,
            max_abs_yaw_rate: 0.0,
            max_abs_yaw_accel: 0.0,
        };
    }
    let x: Vec<f64> = sub.iter().map(|p| p.x).collect();
    let y: Vec<f64> = sub.iter().map(|p| p.y).collect();
    let yaw = unwrap_angles(&sub.iter().map(|p| p.yaw).collect::<Vec<_>>());
    let ax = derivative(&x, dt, 2, 2, 8);
    let ay = derivative(&y, dt, 2, 2, 8);
    let lon: Vec<f64> = (0..sub.len())
        .map(|i| ax[i] * yaw[i].cos() + ay[i] * yaw[i].sin())
        .collect();
    let lat: Vec<f64> = (0..sub.len())
        .map(|i| -ax[i] * yaw[i].sin() + ay[i] * yaw[i].cos())
        .collect();
    let mag: Vec<f64> = (0..sub.len()).map(|i| ax[i].hypot(ay[i])).collect();
    let mag_jerk = derivative(&mag, dt, 1, 2, 15);
    let lon_jerk = derivative(&lon, dt, 1, 2, 15);
    let yaw_rate = derivative(&yaw, dt, 1, 2, 15);
    let yaw_accel = derivative(&yaw, dt, 2, 3, 15);

    let within = |v: &[f64], lo: f64, hi: f64| v.iter().all(|&a| a > lo && a < hi);
    let ok = within(&lon, MIN_LON_ACCEL, MAX_LON_ACCEL)
        && within(&lat, -MAX_ABS_LAT_ACCEL, MAX_ABS_LAT_ACCEL)
        && within(&mag_jerk, -MAX_ABS_MAG_JERK, MAX_ABS_MAG_JERK)
        && within(&lon_jerk, -MAX_ABS_LON_JERK, MAX_ABS_LON_JERK)
        && within(&yaw_accel, -MAX_ABS_YAW_ACCEL, MAX_ABS_YAW_ACCEL)
        && within(&yaw_rate, -MAX_ABS_YAW_RATE, MAX_ABS_YAW_RATE);
    ComfortResult {
        score: if ok { 1.0 } else { 0.0 },
        max_lon_accel: lon.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        min_lon_accel: lon.iter().copied().fold(f64::INFINITY, f64::min),
        max_abs_lat_accel: max_abs(&lat),
        max_abs_mag_jerk: max_abs(&mag_jerk),
        max_abs_lon_jerk: max_abs(&lon_jerk),
        max_abs_yaw_rate: max_abs(&yaw_rate),
        max_abs_yaw_accel: max_abs(&yaw_accel),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant acceleration `a` from speed `v0` along the heading `yaw`.
    fn accelerating(v0: f64, a: f64) -> Vec<Pose> {
        (0..51)
            .map(|i| {
                let t = i as f64 * GRID_DT_S;
                Pose::new(v0 * t + 0.5 * a * t * t, 0.0, 0.0)
            })
            .collect()
    }

    #[test]
    fn gentle_acceleration_is_comfortable() {
        let r = score(&accelerating(10.0, 2.0));
        assert_eq!(r.score, 1.0);
        assert!((r.max_lon_accel - 2.0).abs() < 1e-9 && (r.min_lon_accel - 2.0).abs() < 1e-9);
        assert!(r.max_abs_lon_jerk < 1e-9);
    }

    #[test]
    fn the_acceleration_bounds_are_strict() {
        assert_eq!(score(&accelerating(5.0, 2.5)).score, 0.0, "2.5 > 2.40");
        assert_eq!(score(&accelerating(20.0, -4.0)).score, 1.0, "-4.0 > -4.05");
        assert_eq!(score(&accelerating(20.0, -4.2)).score, 0.0, "-4.2 < -4.05");
    }

    #[test]
    fn turning_too_fast_breaks_the_yaw_rate_bound() {
        // A circle at 10 m/s with yaw rate 1.0 rad/s (radius 10 m; lateral accel 10 m/s²).
        let arc = |w: f64| -> Vec<Pose> {
            (0..51)
                .map(|i| {
                    let t = i as f64 * GRID_DT_S;
                    let r = 10.0 / w;
                    Pose::new(r * (w * t).sin(), r * (1.0 - (w * t).cos()), w * t)
                })
                .collect()
        };
        let fast = score(&arc(1.0));
        assert!((fast.max_abs_yaw_rate - 1.0).abs() < 1e-9);
        assert_eq!(fast.score, 0.0);
        // Yaw rate 0.3 rad/s at 10 m/s: lateral 3 m/s², inside every bound.
        let slow = score(&arc(0.3));
        assert!((slow.max_abs_yaw_rate - 0.3).abs() < 1e-9);
        assert!(slow.max_abs_lat_accel < 3.1 && slow.max_abs_lat_accel > 2.9);
        assert_eq!(slow.score, 1.0);
    }

    #[test]
    fn jerk_follows_the_documented_windows() {
        // x = 10t + j·t³/6 with j = 0.5 m/s³, subsampled at 0.5 s (11 poses). The window-7
        // quadratic fit gives the exact acceleration j·t at samples 3..=7 and holds the window-centre
        // value at the edges: a clipped ramp. The window-11 (whole-signal) quadratic fit of that
        // odd-symmetric ramp has slope j·Σu·clip(u,±2)/Σu² = j·58/110 everywhere.
        let j = 0.5;
        let plan: Vec<Pose> = (0..51)
            .map(|i| {
                let t = i as f64 * GRID_DT_S;
                Pose::new(10.0 * t + j * t.powi(3) / 6.0, 0.0, 0.0)
            })
            .collect();
        let r = score(&plan);
        let expected = j * 58.0 / 110.0;
        assert!(
            (r.max_abs_lon_jerk - expected).abs() < 1e-9,
            "{}",
            r.max_abs_lon_jerk
        );
        assert!((r.max_abs_mag_jerk - expected).abs() < 1e-9);
        assert!(
            (r.max_lon_accel - j * 3.5).abs() < 1e-9 && (r.min_lon_accel - j * 1.5).abs() < 1e-9
        );
        assert_eq!(r.score, 1.0);
    }
}
