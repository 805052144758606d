//! The planner objective of the paper:
//! L = (1/N) Σ_s w_s (ω_traj L_traj + ω_cmd L_cmd + ω_comf L_comf + ω_coll L_coll),
//! evaluated on the denoiser's clean-trajectory prediction x̂₀ (in metres and radians).
//! - L_traj: Huber error of every waypoint plus the endpoint again, and the heading error;
//! - L_cmd: the terminal lateral offset outside the command's interval, and the terminal heading
//!   beyond its tolerance (squared hinges);
//! - L_comf: accelerations over 3 m/s² and (× 0.1) jerks over 4 m/s³ (linear hinges, 0.5-s
//!   differences from the current pose);
//! - L_coll: ego box centres closer than 3 m to an agent's centre at the same time (squared hinge).

use candle_core::{Result, Tensor, D};
use serde::{Deserialize, Serialize};

use crate::batch::Batch;
use crate::features::WAYPOINTS;
use crate::track::BASE_LINK_OFFSET_M;

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossWeights {
    pub traj: f64,
    pub cmd: f64,
    pub comf: f64,
    pub coll: f64,
}

impl Default for LossWeights {
    fn default() -> Self {
        Self {
            traj: 1.0,
            cmd: 0.5,
            comf: 1.0,
            coll: 1.0,
        }
    }
}

const ACCEL_LIMIT: f64 = 3.0;
const JERK_LIMIT: f64 = 4.0;
const CLEARANCE_M: f64 = 3.0;
const DT: f64 = 0.5;

/// The total (differentiable) and each term's batch mean.
pub struct LossParts {
    pub total: Tensor,
    pub traj: f32,
    pub cmd: f32,
    pub comf: f32,
    pub coll: f32,
}

/// Huber with δ = 1: ½·min(|x|,1)² + (|x| − min(|x|,1)).
fn huber(x: &Tensor) -> Result<Tensor> {
    let a = x.abs()?;
    let m = a.clamp(0.0, 1.0)?;
    (m.sqr()? * 0.5)? + (a - m)?
}

fn hinge_sq(x: &Tensor) -> Result<Tensor> {
    x.relu()?.sqr()
}

fn diff(t: &Tensor) -> Result<Tensor> {
    let n = t.dim(1)?;
    (t.narrow(1, 1, n - 1)? - t.narrow(1, 0, n - 1)?)? / DT
}

/// `pred`: `[B, 10, 3]` de-normalised x̂₀.
pub fn planner_loss(pred: &Tensor, batch: &Batch, w: &LossWeights) -> Result<LossParts> {
    let target = batch
        .target
        .as_ref()
        .ok_or_else(|| candle_core::Error::Msg("training batch without targets".into()))?;
    let b = pred.dim(0)?;
    let xy = pred.narrow(2, 0, 2)?;
    let yaw = pred.narrow(2, 2, 1)?.squeeze(2)?;

    let err = (&xy - target.narrow(2, 0, 2)?)?;
    let l_points = huber(&err)?.mean(D::Minus1)?.mean(D::Minus1)?;
    let l_end = huber(&err.narrow(1, WAYPOINTS - 1, 1)?)?
        .mean(D::Minus1)?
        .mean(D::Minus1)?;
    let l_yaw = (&yaw - target.narrow(2, 2, 1)?.squeeze(2)?)?
        .abs()?
        .mean(D::Minus1)?;
    let l_traj = ((l_points + l_end)? + (l_yaw * 2.0)?)?;

    let y_end = xy
        .narrow(1, WAYPOINTS - 1, 1)?
        .narrow(2, 1, 1)?
        .reshape(b)?;
    let yaw_end = yaw.narrow(1, WAYPOINTS - 1, 1)?.reshape(b)?;
    let l_cmd = ((hinge_sq(&(&batch.lat_lo - &y_end)?)? + hinge_sq(&(&y_end - &batch.lat_hi)?)?)?
        + hinge_sq(&(yaw_end.abs()? - &batch.yaw_tol)?)?)?;

    let origin = xy.zeros_like()?.narrow(1, 0, 1)?;
    let path = Tensor::cat(&[&origin, &xy], 1)?;
    let acc = diff(&diff(&path)?)?;
    let jerk = diff(&acc)?;
    // Linear hinges: bounded gradients, so a noisy early x̂₀ cannot drown the trajectory term.
    let over = |t: &Tensor, limit: f64| -> Result<Tensor> {
        (t.abs()? - limit)?.relu()?.mean(D::Minus1)?.mean(D::Minus1)
    };
    let l_comf = (over(&acc, ACCEL_LIMIT)? + (over(&jerk, JERK_LIMIT)? * 0.1)?)?;

    let heading = Tensor::stack(&[yaw.cos()?, yaw.sin()?], 2)?;
    let centre = (&xy + (heading * BASE_LINK_OFFSET_M)?)?;
    let gap = batch.agent_future.broadcast_sub(&centre.unsqueeze(1)?)?;
    let dist = (gap.sqr()?.sum(D::Minus1)? + 1e-6)?.sqrt()?;
    let pen =
        hinge_sq(&(dist.neg()? + CLEARANCE_M)?)?.broadcast_mul(&batch.agent_mask.unsqueeze(2)?)?;
    let count = ((batch.agent_mask.sum(D::Minus1)? * WAYPOINTS as f64)? + 1.0)?;
    let l_coll = (pen.sum(D::Minus1)?.sum(D::Minus1)? / count)?;

    let per_scene = ((((&l_traj * w.traj)? + (&l_cmd * w.cmd)?)? + (&l_comf * w.comf)?)?
        + (&l_coll * w.coll)?)?;
    let total = (per_scene * &batch.weight)?.mean_all()?;
    let m = |t: &Tensor| -> Result<f32> { t.mean_all()?.to_scalar::<f32>() };
    Ok(LossParts {
        traj: m(&l_traj)?,
        cmd: m(&l_cmd)?,
        comf: m(&l_comf)?,
        coll: m(&l_coll)?,
        total,
    })
}
