//! The noise schedule and the few-step deterministic DDIM sampler. The denoiser predicts the
//! clean trajectory x̂₀; noise levels are continuous t ∈ (0, 1] with the cosine schedule
//! ᾱ(t) = cos²(((t + s)/(1 + s))·π/2), s = 0.008.
//!
//! The diffused variable is the trajectory's residual from an anchor — driving straight on at the
//! current speed — normalised per dimension, so that unit noise is of the size of real
//! manoeuvres rather than of the distance travelled.

use crate::features::{POSE_DIMS, WAYPOINTS, WAYPOINT_DT_S};

/// Residual normalisation (x, y, yaw): the denoiser works on values of order one.
pub const NORM: [f32; 3] = [10.0, 3.0, 0.3];

/// The anchor: constant speed along the current heading, `[WAYPOINTS, 3]` in metres/radians.
pub fn anchor(speed: f64) -> Vec<f32> {
    (1..=WAYPOINTS)
        .flat_map(|k| [(speed * k as f64 * WAYPOINT_DT_S) as f32, 0.0, 0.0])
        .collect()
}

/// Metres/radians → the diffused variable.
pub fn encode(traj: &[f32], speed: f64) -> Vec<f32> {
    let a = anchor(speed);
    traj.iter()
        .zip(&a)
        .enumerate()
        .map(|(i, (v, a))| (v - a) / NORM[i % POSE_DIMS])
        .collect()
}

/// The diffused variable → metres/radians.
pub fn decode(x: &[f32], speed: f64) -> Vec<f32> {
    let a = anchor(speed);
    x.iter()
        .zip(&a)
        .enumerate()
        .map(|(i, (v, a))| v * NORM[i % POSE_DIMS] + a)
        .collect()
}
/// Training draws t from [T_MIN, 1].
pub const T_MIN: f64 = 0.02;
/// Default number of sampling steps.
pub const SAMPLE_STEPS: usize = 5;

pub fn alpha_bar(t: f64) -> f64 {
    let s = 0.008;
    let a = (((t + s) / (1.0 + s)) * std::f64::consts::FRAC_PI_2)
        .cos()
        .powi(2);
    a.clamp(1e-4, 0.9999)
}

/// Noise a clean sample: x_t = √ᾱ·x₀ + √(1−ᾱ)·ε.
pub fn add_noise(x0: &[f32], eps: &[f32], t: f64) -> Vec<f32> {
    let a = alpha_bar(t);
    let (sa, sn) = (a.sqrt() as f32, (1.0 - a).sqrt() as f32);
    x0.iter().zip(eps).map(|(x, e)| sa * x + sn * e).collect()
}

/// The sampler's noise levels, from 1 down to 0 (exclusive): `steps` evenly spaced values.
pub fn sample_times(steps: usize) -> Vec<f64> {
    (0..steps).map(|i| 1.0 - i as f64 / steps as f64).collect()
}

/// One deterministic DDIM update from level `t` to `t_next` (0 means "return x̂₀").
pub fn ddim_step(x_t: &[f32], x0_hat: &[f32], t: f64, t_next: f64) -> Vec<f32> {
    if t_next <= 0.0 {
        return x0_hat.to_vec();
    }
    let (a, an) = (alpha_bar(t), alpha_bar(t_next));
    let (sa, sn) = (a.sqrt() as f32, (1.0 - a).sqrt() as f32);
    let (san, snn) = (an.sqrt() as f32, (1.0 - an).sqrt() as f32);
    x_t.iter()
        .zip(x0_hat)
        .map(|(x, x0)| {
            let eps = (x - sa * x0) / sn;
            san * x0 + snn * eps
        })
        .collect()
}

pub fn normalise(traj: &[f32]) -> Vec<f32> {
    traj.iter()
        .enumerate()
        .map(|(i, v)| v / NORM[i % 3])
        .collect()
}

pub fn denormalise(traj: &[f32]) -> Vec<f32> {
    traj.iter()
        .enumerate()
        .map(|(i, v)| v * NORM[i % 3])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_runs_from_clean_to_noise() {
        assert!(alpha_bar(0.0) > 0.999);
        assert!(alpha_bar(1.0) < 1e-3);
        assert!(alpha_bar(0.3) > alpha_bar(0.6));
    }

    #[test]
    fn a_perfect_denoiser_recovers_the_sample_in_any_number_of_steps() {
        let x0 = vec![0.5f32, -1.0, 2.0];
        let eps = vec![0.3f32, 0.1, -0.7];
        let times = sample_times(4);
        let mut x = add_noise(&x0, &eps, times[0]);
        for (i, &t) in times.iter().enumerate() {
            let next = times.get(i + 1).copied().unwrap_or(0.0);
            x = ddim_step(&x, &x0, t, next);
            if next > 0.0 {
                // the deterministic update keeps the same ε: x equals the noised x0 at `next`
                let expect = add_noise(&x0, &eps, next);
                for (a, b) in x.iter().zip(&expect) {
                    assert!((a - b).abs() < 1e-4);
                }
            }
        }
        assert_eq!(x, x0);
    }

    #[test]
    fn encoding_round_trips_and_constant_speed_encodes_to_zero() {
        let straight = anchor(12.0);
        assert!(encode(&straight, 12.0).iter().all(|v| v.abs() < 1e-6));
        let t: Vec<f32> = (0..WAYPOINTS * POSE_DIMS)
            .map(|i| i as f32 * 0.7 - 3.0)
            .collect();
        let back = decode(&encode(&t, 8.0), 8.0);
        for (a, b) in t.iter().zip(&back) {
            assert!((a - b).abs() < 1e-4);
        }
    }
}
