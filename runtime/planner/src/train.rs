//! The two training stages of the paper. Stage 1 trains the denoiser on d_s alone
//! (d_s → trajectory); stage 2 adds the BEV, agent and ego-history conditions and fine-tunes the
//! whole model. Each step draws a noise level and noise per sample (seeded), predicts x̂₀ and
//! takes an AdamW step on the planner loss.

use std::time::Instant;

use candle_core::{Device, Tensor};
use candle_nn::{AdamW, Optimizer, ParamsAdamW};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::batch::{stack, Sample};
use crate::diffusion::{add_noise, alpha_bar, anchor, encode, NORM, T_MIN};
use crate::features::{POSE_DIMS, WAYPOINTS};
use crate::loss::{planner_loss, LossWeights};
use crate::model::{parameter_count, ModelConfig, Stage};
use crate::planner::Planner;
use crate::rng::Rng;
use crate::PlannerError;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    pub seed: u64,
    pub batch_size: usize,
    pub stage1_steps: usize,
    pub stage2_steps: usize,
    pub learning_rate: f64,
    /// Stage 2 fine-tunes at this fraction of the learning rate.
    pub stage2_lr_scale: f64,
    pub weights: LossWeights,
    pub show_progress: bool,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 7,
            batch_size: 32,
            stage1_steps: 300,
            stage2_steps: 900,
            learning_rate: 2e-3,
            stage2_lr_scale: 0.5,
            weights: LossWeights::default(),
            show_progress: true,
        }
    }
}

/// One logged optimisation step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    pub stage: Stage,
    pub step: usize,
    pub total: f32,
    pub traj: f32,
    pub cmd: f32,
    pub comf: f32,
    pub coll: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainLog {
    pub records: Vec<StepRecord>,
    pub seconds: f64,
    pub samples_per_s: f64,
    pub parameters: usize,
}

/// Train a fresh planner on `samples` (all must carry targets and share one d_s width).
pub fn train(
    samples: &[Sample],
    cfg: &TrainConfig,
    decision_table: Option<String>,
) -> Result<(Planner, TrainLog), PlannerError> {
    let usable: Vec<&Sample> = samples
        .iter()
        .filter(|s| s.features.target.is_some())
        .collect();
    let width = usable.first().ok_or(PlannerError::NoTrainingData)?.decision[0].len();
    if let Some(bad) = usable
        .iter()
        .find(|s| s.decision.iter().any(|v| v.len() != width))
    {
        return Err(PlannerError::DecisionWidth {
            scene: bad.features.id.clone(),
            expected: width,
            found: bad.decision[0].len(),
        });
    }
    let mut planner = Planner::new(ModelConfig::small(width), cfg.seed)?;
    planner.meta.decision_table = decision_table;
    planner.meta.training_samples = usable.len();
    let mut opt = AdamW::new(
        planner.vars.all_vars(),
        ParamsAdamW {
            lr: cfg.learning_rate,
            weight_decay: 1e-4,
            ..Default::default()
        },
    )?;
    let total_steps = cfg.stage1_steps + cfg.stage2_steps;
    let bar = if cfg.show_progress {
        ProgressBar::with_draw_target(Some(total_steps as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    let dev = Device::Cpu;
    let mut rng = Rng::new(cfg.seed ^ 0x0074_7261_696e);
    let mut order: Vec<usize> = (0..usable.len()).collect();
    let mut cursor = order.len();
    let mut records = Vec::with_capacity(total_steps);
    let start = Instant::now();
    let mut seen = 0usize;
    for step in 0..total_steps {
        let stage = if step < cfg.stage1_steps {
            Stage::DecisionOnly
        } else {
            Stage::Full
        };
        if step == cfg.stage1_steps {
            opt.set_learning_rate(cfg.learning_rate * cfg.stage2_lr_scale);
        }
        bar.set_prefix(match stage {
            Stage::DecisionOnly => "stage 1 (d_s)",
            Stage::Full => "stage 2 (+BEV, agents, ego)",
        });
        let mut picked = Vec::with_capacity(cfg.batch_size);
        for _ in 0..cfg.batch_size.min(usable.len()) {
            if cursor == order.len() {
                rng.shuffle(&mut order);
                cursor = 0;
            }
            picked.push(usable[order[cursor]]);
            cursor += 1;
        }
        let b = picked.len();
        let batch = stack(&picked, &dev)?;
        let n = WAYPOINTS * POSE_DIMS;
        let mut noisy = Vec::with_capacity(b * n);
        let mut levels = Vec::with_capacity(b);
        for s in &picked {
            let x0 = encode(
                s.features.target.as_deref().unwrap_or_default(),
                s.features.speed,
            );
            let eps: Vec<f32> = (0..n).map(|_| rng.normal() as f32).collect();
            let t = rng.range(T_MIN, 1.0);
            noisy.extend(add_noise(&x0, &eps, t));
            levels.push(t as f32);
        }
        debug_assert!(levels.iter().all(|&t| alpha_bar(f64::from(t)) > 0.0));
        let x_t = Tensor::from_vec(noisy, (b, WAYPOINTS, POSE_DIMS), &dev)?;
        let t = Tensor::from_vec(levels, b, &dev)?;
        let (memory, bias) = planner.model.encode(&batch.conditions, stage)?;
        let x0_hat = planner.model.forward(&x_t, &t, &memory, bias.as_ref())?;
        let scale = Tensor::from_vec(NORM.to_vec(), (1, 1, POSE_DIMS), &dev)?;
        let anchors: Vec<f32> = picked
            .iter()
            .flat_map(|s| anchor(s.features.speed))
            .collect();
        let anchors = Tensor::from_vec(anchors, (b, WAYPOINTS, POSE_DIMS), &dev)?;
        let pred = (x0_hat.broadcast_mul(&scale)? + anchors)?;
        let parts = planner_loss(&pred, &batch, &cfg.weights)?;
        opt.backward_step(&parts.total)?;
        let total: f32 = parts.total.to_scalar()?;
        if !total.is_finite() {
            return Err(PlannerError::Tensor(candle_core::Error::Msg(format!(
                "the loss diverged at step {step} ({total}); lower the learning rate"
            ))));
        }
        seen += b;
        records.push(StepRecord {
            stage,
            step,
            total,
            traj: parts.traj,
            cmd: parts.cmd,
            comf: parts.comf,
            coll: parts.coll,
        });
        bar.set_message(format!("loss {total:.3}"));
        bar.inc(1);
    }
    bar.finish_and_clear();
    planner.meta.stage = if cfg.stage2_steps > 0 {
        Stage::Full
    } else {
        Stage::DecisionOnly
    };
    let seconds = start.elapsed().as_secs_f64();
    let log = TrainLog {
        records,
        seconds,
        samples_per_s: seen as f64 / seconds.max(1e-9),
        parameters: parameter_count(&planner.vars.all_vars()),
    };
    Ok((planner, log))
}
