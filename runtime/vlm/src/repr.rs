//! The decision representation d_s = (h_lon, h_lat, h_plan) that conditions the planner, the
//! fallback embedding for backends without hidden states, and d_s files (JSON or safetensors).

use crate::answer::Decision;
use crate::atomic::write_atomically;
use crate::backend::DecisionStates;
use crate::vocab::{LatAction, LonAction};
use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// The width of the fallback embedding unless another is asked for.
pub const DEFAULT_FALLBACK_WIDTH: usize = 64;

/// The widest fallback embedding made: 65 536, eight times the hidden size of the largest
/// open VLMs (8192), so any width a planner is trained on fits, while a mistyped width cannot
/// ask for gigabytes (35 rows × width floats).
pub const MAX_FALLBACK_WIDTH: usize = 65_536;

/// d_s: three vectors of one width, in the order longitudinal, lateral, plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecisionRepr {
    pub lon: Vec<f32>,
    pub lat: Vec<f32>,
    pub plan: Vec<f32>,
    pub source: ReprSource,
}

/// Where d_s came from; the planner may refuse to mix sources within one checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReprSource {
    /// Final-layer hidden states of the three decision tokens.
    HiddenStates {
        backend: String,
        tokens: [String; 3],
    },
    /// The fallback: rows of a token-embedding table (`table` says which: `seed:N` or a file).
    TokenEmbedding { table: String, tokens: [String; 3] },
}

#[derive(Debug, thiserror::Error)]
pub enum ReprError {
    #[error("{path}: {detail}")]
    File { path: String, detail: String },
    #[error("invalid decision representation: {0}")]
    Invalid(String),
}

impl DecisionRepr {
    /// The width every vector shares.
    pub fn width(&self) -> usize {
        self.lon.len()
    }

    /// The three vectors concatenated (lon, lat, plan): the planner's conditioning input.
    pub fn concat(&self) -> Vec<f32> {
        [self.lon.as_slice(), &self.lat, &self.plan].concat()
    }

    pub fn from_hidden(
        states: DecisionStates,
        backend: impl Into<String>,
    ) -> Result<Self, ReprError> {
        let repr = DecisionRepr {
            lon: states.lon,
            lat: states.lat,
            plan: states.plan,
            source: ReprSource::HiddenStates {
                backend: backend.into(),
                tokens: states.tokens,
            },
        };
        repr.validate()?;
        Ok(repr)
    }

    /// Equal, non-zero widths and finite values.
    pub fn validate(&self) -> Result<(), ReprError> {
        let w = self.lon.len();
        if w == 0 || self.lat.len() != w || self.plan.len() != w {
            return Err(ReprError::Invalid(format!(
                "widths {}, {}, {} (lon, lat, plan) must be equal and non-zero",
                self.lon.len(),
                self.lat.len(),
                self.plan.len()
            )));
        }
        for (name, v) in [("lon", &self.lon), ("lat", &self.lat), ("plan", &self.plan)] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(ReprError::Invalid(format!("{name}[{i}] is {}", v[i])));
            }
        }
        Ok(())
    }

    /// Write d_s; the extension picks the format: `.safetensors` (one F32 tensor `d_s` of shape
    /// [3, width], the source as metadata) or anything else as JSON.
    /// The file is written atomically ([`write_atomically`]): a failed save leaves no part of
    /// it, and an older file of that name as it was.
    pub fn save(&self, path: &Path) -> Result<(), ReprError> {
        let bytes = self.to_bytes(path)?;
        write_atomically(path, &bytes).map_err(|e| ReprError::File {
            path: path.display().to_string(),
            detail: e.to_string(),
        })
    }

    /// The file [`DecisionRepr::save`] writes to `path` (its extension picks the format), as
    /// bytes.
    pub fn to_bytes(&self, path: &Path) -> Result<Vec<u8>, ReprError> {
        let file_err = |detail: String| ReprError::File {
            path: path.display().to_string(),
            detail,
        };
        Ok(if is_safetensors(path) {
            let data: Vec<u8> = self.concat().iter().flat_map(|x| x.to_le_bytes()).collect();
            let view = TensorView::new(Dtype::F32, vec![3, self.width()], &data)
                .map_err(|e| file_err(e.to_string()))?;
            let source =
                serde_json::to_string(&self.source).map_err(|e| file_err(e.to_string()))?;
            let meta = HashMap::from([
                ("source".to_string(), source),
                ("order".to_string(), "lon,lat,plan".to_string()),
            ]);
            safetensors::serialize([("d_s", view)], Some(meta))
                .map_err(|e| file_err(e.to_string()))?
        } else {
            let mut s = serde_json::to_string_pretty(self).map_err(|e| file_err(e.to_string()))?;
            s.push('\n');
            s.into_bytes()
        })
    }

    /// Read a d_s file written by [`DecisionRepr::save`].
    pub fn load(path: &Path) -> Result<Self, ReprError> {
        let file_err = |detail: String| ReprError::File {
            path: path.display().to_string(),
            detail,
        };
        let bytes = std::fs::read(path).map_err(|e| file_err(e.to_string()))?;
        let repr = if is_safetensors(path) {
            let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes)
                .map_err(|e| file_err(e.to_string()))?;
            let source = meta
                .metadata()
                .as_ref()
                .and_then(|m| m.get("source"))
                .ok_or_else(|| file_err("no `source` metadata".to_string()))?;
            let source: ReprSource = serde_json::from_str(source)
                .map_err(|e| file_err(format!("metadata `source`: {e}")))?;
            let rows = read_f32_matrix(&bytes, "d_s").map_err(file_err)?;
            let [lon, lat, plan]: [Vec<f32>; 3] =
                rows.try_into().map_err(|rows: Vec<Vec<f32>>| {
                    file_err(format!("tensor `d_s` has {} rows, expected 3", rows.len()))
                })?;
            DecisionRepr {
                lon,
                lat,
                plan,
                source,
            }
        } else {
            serde_json::from_slice(&bytes).map_err(|e| file_err(e.to_string()))?
        };
        repr.validate().map_err(|e| file_err(e.to_string()))?;
        Ok(repr)
    }
}

fn is_safetensors(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "safetensors")
}

/// The rows of a 2-D F32 tensor `name` in a safetensors buffer.
fn read_f32_matrix(bytes: &[u8], name: &str) -> Result<Vec<Vec<f32>>, String> {
    let tensors = safetensors::SafeTensors::deserialize(bytes).map_err(|e| e.to_string())?;
    let t = tensors
        .tensor(name)
        .map_err(|_| format!("no tensor `{name}`"))?;
    if t.dtype() != Dtype::F32 || t.shape().len() != 2 {
        return Err(format!(
            "tensor `{name}` is {:?} of shape {:?}, expected F32 [rows, width]",
            t.dtype(),
            t.shape()
        ));
    }
    let width = t.shape()[1];
    let values: Vec<f32> = t
        .data()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if width == 0 {
        return Err(format!("tensor `{name}` has width 0"));
    }
    Ok(values.chunks(width).map(<[f32]>::to_vec).collect())
}

/// The fallback for backends without hidden states: a table with one row per longitudinal
/// action, one per lateral action, and one plan row per (lon, lat) pair — in a causal model the
/// plan token's state has seen both meta-actions before it, and the pair row mirrors that.
/// Rows are seeded (splitmix64, unit length) or loaded from a table the planner learned.
#[derive(Debug, Clone, PartialEq)]
pub struct TokenEmbedding {
    width: usize,
    /// 5 lon rows, 5 lat rows, then 25 plan rows in (lon, lat) order.
    rows: Vec<Vec<f32>>,
    table: String,
}

const LON_ROWS: usize = LonAction::ALL.len();
const LAT_ROWS: usize = LatAction::ALL.len();
/// Rows in a fallback table.
pub const EMBEDDING_ROWS: usize = LON_ROWS + LAT_ROWS + LON_ROWS * LAT_ROWS;

impl TokenEmbedding {
    /// A deterministic table: the same seed and width give the same rows on every machine.
    pub fn seeded(seed: u64, width: usize) -> Result<Self, ReprError> {
        if width == 0 {
            return Err(ReprError::Invalid(
                "the fallback embedding needs a width above 0".to_string(),
            ));
        }
        if width > MAX_FALLBACK_WIDTH {
            return Err(ReprError::Invalid(format!(
                "the fallback embedding is at most {MAX_FALLBACK_WIDTH} wide, not {width}"
            )));
        }
        let mut state = seed;
        let rows = (0..EMBEDDING_ROWS)
            .map(|_| {
                let raw: Vec<f64> = (0..width)
                    .map(|_| {
                        // Uniform in [-1, 1) from the top 53 bits.
                        (splitmix64(&mut state) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
                    })
                    .collect();
                let norm = raw
                    .iter()
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt()
                    .max(f64::MIN_POSITIVE);
                raw.iter().map(|x| (x / norm) as f32).collect()
            })
            .collect();
        Ok(TokenEmbedding {
            width,
            rows,
            table: format!("seed:{seed}"),
        })
    }

    /// Load a table: a safetensors file with one F32 tensor `embedding` of shape [35, width].
    pub fn load(path: &Path) -> Result<Self, ReprError> {
        let file_err = |detail: String| ReprError::File {
            path: path.display().to_string(),
            detail,
        };
        let bytes = std::fs::read(path).map_err(|e| file_err(e.to_string()))?;
        let rows = read_f32_matrix(&bytes, "embedding").map_err(file_err)?;
        if rows.len() != EMBEDDING_ROWS {
            return Err(file_err(format!(
                "tensor `embedding` has {} rows, expected {EMBEDDING_ROWS} (5 lon, 5 lat, 25 plan)",
                rows.len()
            )));
        }
        Ok(TokenEmbedding {
            width: rows[0].len(),
            rows,
            table: path.display().to_string(),
        })
    }

    /// Save the table in the form [`TokenEmbedding::load`] reads, atomically
    /// ([`write_atomically`]).
    pub fn save(&self, path: &Path) -> Result<(), ReprError> {
        let file_err = |detail: String| ReprError::File {
            path: path.display().to_string(),
            detail,
        };
        let data: Vec<u8> = self
            .rows
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let view = TensorView::new(Dtype::F32, vec![EMBEDDING_ROWS, self.width], &data)
            .map_err(|e| file_err(e.to_string()))?;
        let bytes = safetensors::serialize([("embedding", view)], None)
            .map_err(|e| file_err(e.to_string()))?;
        write_atomically(path, &bytes).map_err(|e| file_err(e.to_string()))
    }

    pub fn width(&self) -> usize {
        self.width
    }

    /// d_s for a decision, from the table rows of its three tokens.
    pub fn embed(&self, decision: &Decision) -> DecisionRepr {
        let lon = decision.lon.index();
        let lat = decision.lat.index();
        DecisionRepr {
            lon: self.rows[lon].clone(),
            lat: self.rows[LON_ROWS + lat].clone(),
            plan: self.rows[LON_ROWS + LAT_ROWS + lon * LAT_ROWS + lat].clone(),
            source: ReprSource::TokenEmbedding {
                table: self.table.clone(),
                tokens: decision_tokens(decision),
            },
        }
    }
}

/// The three decision tokens of a decision, in order.
pub fn decision_tokens(decision: &Decision) -> [String; 3] {
    [
        decision.lon.token(),
        decision.lat.token(),
        crate::vocab::PLAN_TOKEN.to_string(),
    ]
}

fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}
