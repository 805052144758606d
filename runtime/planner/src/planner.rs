//! The planner at inference: weights + configuration, and few-step sampling of trajectories.

use std::path::Path;

use candle_core::{DType, Device, Tensor};
use candle_nn::{VarBuilder, VarMap};
use drkl_metrics::Pose;
use drkl_vlm::repr::{DecisionRepr, ReprSource};

use crate::batch::{stack, Sample};
use crate::checkpoint::{self, CheckpointMeta};
use crate::diffusion::{ddim_step, decode, sample_times};
use crate::features::{POSE_DIMS, WAYPOINTS, WAYPOINT_DT_S};
use crate::model::{Denoiser, ModelConfig, Stage};
use crate::rng::Rng;
use crate::PlannerError;

/// A planned trajectory in the current base-link (ego) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedTrajectory {
    /// The denoiser's 10 waypoints at t = 0.5 … 5 s.
    pub waypoints: Vec<Pose>,
}

impl PlannedTrajectory {
    /// 51 poses at 0.1 s from t = 0 (the current pose, the origin) to 5 s, linearly
    /// interpolated between the origin and the waypoints (as the devkit's grid normaliser would).
    pub fn grid(&self) -> Vec<Pose> {
        let mut with_origin = vec![Pose::new(0.0, 0.0, 0.0)];
        with_origin.extend(&self.waypoints);
        drkl_metrics::normalize_to_grid(&with_origin, &Pose::new(0.0, 0.0, 0.0))
            .unwrap_or_else(|_| vec![Pose::new(0.0, 0.0, 0.0); drkl_metrics::GRID_STEPS])
    }

    pub fn horizon_s(&self) -> f64 {
        self.waypoints.len() as f64 * WAYPOINT_DT_S
    }
}

pub struct Planner {
    pub(crate) vars: VarMap,
    pub(crate) model: Denoiser,
    pub meta: CheckpointMeta,
}

impl Planner {
    /// A freshly initialised planner; the same seed gives the same weights.
    pub fn new(model: ModelConfig, seed: u64) -> Result<Planner, PlannerError> {
        let vars = VarMap::new();
        let vb = VarBuilder::from_varmap(&vars, DType::F32, &Device::Cpu);
        let denoiser = Denoiser::new(model.clone(), vb)?;
        seeded_init(&vars, seed)?;
        Ok(Planner {
            vars,
            model: denoiser,
            meta: CheckpointMeta {
                format: 1,
                model,
                stage: Stage::DecisionOnly,
                decision_table: None,
                seed,
                sample_steps: crate::diffusion::SAMPLE_STEPS,
                training_samples: 0,
            },
        })
    }

    pub fn load(path: &Path) -> Result<Planner, PlannerError> {
        let (meta, tensors) = checkpoint::load(path)?;
        let planner = Planner::new(meta.model.clone(), meta.seed)?;
        {
            let data = planner
                .vars
                .data()
                .lock()
                .map_err(|_| PlannerError::Poisoned)?;
            for (name, var) in data.iter() {
                let t = tensors.get(name).ok_or_else(|| PlannerError::Checkpoint {
                    path: path.display().to_string(),
                    detail: format!("tensor `{name}` is missing"),
                })?;
                if t.dims() != var.dims() {
                    return Err(PlannerError::Checkpoint {
                        path: path.display().to_string(),
                        detail: format!(
                            "tensor `{name}` has shape {:?}, the model needs {:?}",
                            t.dims(),
                            var.dims()
                        ),
                    });
                }
                var.set(t)?;
            }
        }
        Ok(Planner { meta, ..planner })
    }

    /// The checkpoint file's bytes ([`checkpoint::to_bytes`]), for [`Planner::load`]; the
    /// caller writes them (`drkl train-planner` writes them atomically, with its other
    /// outputs).
    pub fn to_bytes(&self) -> Result<Vec<u8>, PlannerError> {
        checkpoint::to_bytes(&self.vars, &self.meta)
    }

    pub fn decision_width(&self) -> usize {
        self.meta.model.decision_width
    }

    /// Refuses d_s the checkpoint was not trained on: another width, or rows of another
    /// fallback table (same width, other seed: the planner would run on vectors it never saw
    /// and plan something else without a word).
    pub fn check_decision(&self, scene: &str, repr: &DecisionRepr) -> Result<(), PlannerError> {
        if repr.width() != self.decision_width() {
            return Err(PlannerError::DecisionWidth {
                scene: scene.to_string(),
                expected: self.decision_width(),
                found: repr.width(),
            });
        }
        if let (ReprSource::TokenEmbedding { table, .. }, Some(trained)) =
            (&repr.source, &self.meta.decision_table)
        {
            if table != trained {
                let fix = match trained.strip_prefix("seed:") {
                    Some(seed) => format!("--embedding-seed {seed}"),
                    None => format!("--embedding {trained}"),
                };
                return Err(PlannerError::DecisionTable {
                    scene: scene.to_string(),
                    expected: trained.clone(),
                    found: table.clone(),
                    fix,
                });
            }
        }
        Ok(())
    }

    /// Plan every sample (their `command` is not read). Noise is seeded by the checkpoint seed and
    /// the scene id, so a scene always gets the same plan.
    pub fn plan(&self, samples: &[&Sample]) -> Result<Vec<PlannedTrajectory>, PlannerError> {
        for s in samples {
            for v in &s.decision {
                if v.len() != self.decision_width() {
                    return Err(PlannerError::DecisionWidth {
                        scene: s.features.id.clone(),
                        expected: self.decision_width(),
                        found: v.len(),
                    });
                }
            }
        }
        if samples.is_empty() {
            return Ok(Vec::new());
        }
        let dev = Device::Cpu;
        let batch = stack(samples, &dev)?;
        let (memory, bias) = self.model.encode(&batch.conditions, self.meta.stage)?;
        let n = WAYPOINTS * POSE_DIMS;
        let mut x: Vec<f32> = samples
            .iter()
            .flat_map(|s| {
                let mut rng = Rng::derived(self.meta.seed, &s.features.id);
                (0..n).map(move |_| rng.normal() as f32).collect::<Vec<_>>()
            })
            .collect();
        let times = sample_times(self.meta.sample_steps.max(1));
        let b = samples.len();
        for (i, &t) in times.iter().enumerate() {
            let next = times.get(i + 1).copied().unwrap_or(0.0);
            let x_t = Tensor::from_vec(x.clone(), (b, WAYPOINTS, POSE_DIMS), &dev)?;
            let t_vec = Tensor::from_vec(vec![t as f32; b], b, &dev)?;
            let x0 = self.model.forward(&x_t, &t_vec, &memory, bias.as_ref())?;
            let x0: Vec<f32> = x0.flatten_all()?.to_vec1()?;
            x = ddim_step(&x, &x0, t, next);
        }
        Ok(x.chunks(n)
            .zip(samples)
            .map(|(c, s)| {
                let m = decode(c, s.features.speed);
                PlannedTrajectory {
                    waypoints: m
                        .chunks(POSE_DIMS)
                        .map(|p| Pose::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])))
                        .collect(),
                }
            })
            .collect())
    }
}

/// Seeded initial weights: matrices and kernels uniform in ±1/√fan_in, embeddings N(0, 0.02²),
/// biases zero, layer-norm gains one. Independent of the order the model created them in.
fn seeded_init(vars: &VarMap, seed: u64) -> Result<(), PlannerError> {
    let data = vars.data().lock().map_err(|_| PlannerError::Poisoned)?;
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    for name in names {
        let var = &data[name];
        let dims = var.dims().to_vec();
        let count: usize = dims.iter().product();
        let last = name.rsplit('.').next().unwrap_or(name);
        let is_norm = name.split('.').any(|p| p.starts_with("ln"));
        let mut rng = Rng::derived(seed, name);
        let values: Vec<f32> = if is_norm {
            continue;
        } else if last == "bias" {
            vec![0.0; count]
        } else if last.ends_with("pos") || last.ends_with("type") {
            (0..count).map(|_| (rng.normal() * 0.02) as f32).collect()
        } else {
            let fan_in: usize = dims.iter().skip(1).product::<usize>().max(1);
            let bound = 1.0 / (fan_in as f64).sqrt();
            (0..count)
                .map(|_| rng.range(-bound, bound) as f32)
                .collect()
        };
        var.set(&Tensor::from_vec(values, dims, &Device::Cpu)?)?;
    }
    Ok(())
}
