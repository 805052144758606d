//! Checkpoints: every weight in one safetensors file, with the model configuration and the
//! training facts in its metadata (`drkl.planner` → JSON).

use std::collections::HashMap;
use std::path::Path;

use candle_core::{Device, Tensor};
use candle_nn::VarMap;
use serde::{Deserialize, Serialize};

use crate::model::{ModelConfig, Stage};
use crate::PlannerError;

const META_KEY: &str = "drkl.planner";

/// What a checkpoint says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub format: u32,
    pub model: ModelConfig,
    /// The stage the weights finished (inference uses the conditions of that stage).
    pub stage: Stage,
    /// The fallback embedding table the training d_s came from (`seed:N`), if any.
    pub decision_table: Option<String>,
    pub seed: u64,
    pub sample_steps: usize,
    pub training_samples: usize,
}

/// The checkpoint file's bytes, for a caller that writes it with other files as one step.
pub fn to_bytes(vars: &VarMap, meta: &CheckpointMeta) -> Result<Vec<u8>, PlannerError> {
    let err = |detail: String| PlannerError::Checkpoint {
        path: "<checkpoint>".into(),
        detail,
    };
    let data = vars
        .data()
        .lock()
        .map_err(|_| err("the weight table is poisoned".into()))?;
    let mut names: Vec<&String> = data.keys().collect();
    names.sort();
    let tensors: Vec<(String, Tensor)> = names
        .into_iter()
        .map(|n| (n.clone(), data[n].as_tensor().clone()))
        .collect();
    let json = serde_json::to_string(meta).map_err(|e| err(e.to_string()))?;
    let metadata = HashMap::from([(META_KEY.to_string(), json)]);
    safetensors::serialize(tensors, Some(metadata)).map_err(|e| err(e.to_string()))
}

/// Read the metadata and the tensors.
pub fn load(path: &Path) -> Result<(CheckpointMeta, HashMap<String, Tensor>), PlannerError> {
    let err = |detail: String| PlannerError::Checkpoint {
        path: path.display().to_string(),
        detail,
    };
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)
        .map_err(|e| err(format!("not a safetensors file: {e}")))?;
    let json = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(META_KEY))
        .ok_or_else(|| err(format!("no `{META_KEY}` metadata: not a drkl planner checkpoint (write one with `drkl train-planner`)")))?;
    let meta: CheckpointMeta =
        serde_json::from_str(json).map_err(|e| err(format!("metadata: {e}")))?;
    let tensors = candle_core::safetensors::load_buffer(&bytes, &Device::Cpu)
        .map_err(|e| err(e.to_string()))?;
    Ok((meta, tensors))
}
