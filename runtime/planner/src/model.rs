//! The denoiser D_φ: a small DiT over the 10 waypoint tokens. Each block runs self-attention
//! over the waypoints, cross-attention to the condition tokens, and an MLP. Conditions:
//! - d_s: three tokens (h_lon, h_lat, h_plan) through one projection plus a type embedding; their
//!   mean is also added to every waypoint token with the timestep embedding (the VLM signal
//!   guides the whole refinement);
//! - stage 2 adds the ego-history token, the agent tokens (masked where absent) and the BEV
//!   tokens (8 × 8 cells from a three-layer CNN), all reached through cross-attention.

use candle_core::{DType, Module, Result, Tensor};
use candle_nn::{conv2d, layer_norm, linear, Conv2d, Conv2dConfig, LayerNorm, Linear, VarBuilder};
use serde::{Deserialize, Serialize};

use crate::bev::{BEV_CHANNELS, BEV_SIZE};
use crate::features::{AGENT_FEATURES, EGO_FEATURES, MAX_AGENTS, POSE_DIMS, WAYPOINTS};

/// Which conditions the model reads (the paper's two training stages).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// d_s → trajectory.
    DecisionOnly,
    /// d_s plus BEV, agents and ego history.
    Full,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelConfig {
    pub d_model: usize,
    pub heads: usize,
    pub layers: usize,
    pub ff: usize,
    /// Width of each d_s vector.
    pub decision_width: usize,
}

impl ModelConfig {
    pub fn small(decision_width: usize) -> Self {
        Self {
            d_model: 64,
            heads: 4,
            layers: 2,
            ff: 128,
            decision_width,
        }
    }
}

/// One batch of conditions, as tensors.
pub struct Conditions {
    /// `[B, 3, W]`
    pub decision: Tensor,
    /// `[B, C, H, W]`
    pub bev: Tensor,
    /// `[B, N, F]`
    pub agents: Tensor,
    /// `[B, N]`, 1 present, 0 padding
    pub agent_mask: Tensor,
    /// `[B, E]`
    pub ego: Tensor,
}

struct Attention {
    q: Linear,
    k: Linear,
    v: Linear,
    o: Linear,
    heads: usize,
}

impl Attention {
    fn new(d: usize, heads: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            q: linear(d, d, vb.pp("q"))?,
            k: linear(d, d, vb.pp("k"))?,
            v: linear(d, d, vb.pp("v"))?,
            o: linear(d, d, vb.pp("o"))?,
            heads,
        })
    }

    /// `bias`: additive `[B, 1, 1, K]` (0 keep, −1e9 drop) or none.
    fn forward(&self, x: &Tensor, mem: &Tensor, bias: Option<&Tensor>) -> Result<Tensor> {
        let (b, q_len, d) = x.dims3()?;
        let k_len = mem.dim(1)?;
        let hd = d / self.heads;
        let split = |t: Tensor, len: usize| -> Result<Tensor> {
            t.reshape((b, len, self.heads, hd))?
                .transpose(1, 2)?
                .contiguous()
        };
        let q = split(self.q.forward(x)?, q_len)?;
        let k = split(self.k.forward(mem)?, k_len)?;
        let v = split(self.v.forward(mem)?, k_len)?;
        let mut scores = (q.matmul(&k.t()?)? / (hd as f64).sqrt())?;
        if let Some(bias) = bias {
            scores = scores.broadcast_add(bias)?;
        }
        let attn = candle_nn::ops::softmax_last_dim(&scores)?;
        let out = attn.matmul(&v)?.transpose(1, 2)?.reshape((b, q_len, d))?;
        self.o.forward(&out)
    }
}

struct Block {
    ln1: LayerNorm,
    self_attn: Attention,
    ln2: LayerNorm,
    cross_attn: Attention,
    ln3: LayerNorm,
    fc1: Linear,
    fc2: Linear,
}

impl Block {
    fn new(cfg: &ModelConfig, vb: VarBuilder) -> Result<Self> {
        let d = cfg.d_model;
        Ok(Self {
            ln1: layer_norm(d, 1e-5, vb.pp("ln1"))?,
            self_attn: Attention::new(d, cfg.heads, vb.pp("self_attn"))?,
            ln2: layer_norm(d, 1e-5, vb.pp("ln2"))?,
            cross_attn: Attention::new(d, cfg.heads, vb.pp("cross_attn"))?,
            ln3: layer_norm(d, 1e-5, vb.pp("ln3"))?,
            fc1: linear(d, cfg.ff, vb.pp("fc1"))?,
            fc2: linear(cfg.ff, d, vb.pp("fc2"))?,
        })
    }

    fn forward(&self, x: &Tensor, mem: &Tensor, bias: Option<&Tensor>) -> Result<Tensor> {
        let h = self.ln1.forward(x)?;
        let x = (x + self.self_attn.forward(&h, &h, None)?)?;
        let h = self.ln2.forward(&x)?;
        let x = (&x + self.cross_attn.forward(&h, mem, bias)?)?;
        let h = self
            .fc2
            .forward(&self.fc1.forward(&self.ln3.forward(&x)?)?.gelu()?)?;
        x + h
    }
}

struct Mlp {
    a: Linear,
    b: Linear,
}

impl Mlp {
    fn new(input: usize, d: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            a: linear(input, d, vb.pp("a"))?,
            b: linear(d, d, vb.pp("b"))?,
        })
    }

    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        self.b.forward(&self.a.forward(x)?.gelu()?)
    }
}

struct BevEncoder {
    c1: Conv2d,
    c2: Conv2d,
    c3: Conv2d,
    pos: Tensor,
}

/// BEV tokens after three stride-2 convolutions: 64 → 8 cells a side.
pub const BEV_TOKENS: usize = (BEV_SIZE / 8) * (BEV_SIZE / 8);

impl BevEncoder {
    fn new(d: usize, vb: VarBuilder) -> Result<Self> {
        let cfg = Conv2dConfig {
            padding: 1,
            stride: 2,
            ..Default::default()
        };
        Ok(Self {
            c1: conv2d(BEV_CHANNELS, 16, 3, cfg, vb.pp("c1"))?,
            c2: conv2d(16, 32, 3, cfg, vb.pp("c2"))?,
            c3: conv2d(32, d, 3, cfg, vb.pp("c3"))?,
            pos: vb.get((BEV_TOKENS, d), "pos")?,
        })
    }

    fn forward(&self, bev: &Tensor) -> Result<Tensor> {
        let x = self.c1.forward(bev)?.relu()?;
        let x = self.c2.forward(&x)?.relu()?;
        let x = self.c3.forward(&x)?;
        let (b, d, h, w) = x.dims4()?;
        x.reshape((b, d, h * w))?
            .transpose(1, 2)?
            .broadcast_add(&self.pos)
    }
}

pub struct Denoiser {
    cfg: ModelConfig,
    traj_in: Linear,
    traj_pos: Tensor,
    time_mlp: Mlp,
    decision_in: Linear,
    decision_type: Tensor,
    ego: Mlp,
    agents: Mlp,
    bev: BevEncoder,
    blocks: Vec<Block>,
    ln_out: LayerNorm,
    out: Linear,
}

fn timestep_embedding(t: &Tensor, d: usize) -> Result<Tensor> {
    // t: [B] in [0, 1] → [B, d] sinusoids over t·1000.
    let half = d / 2;
    let freqs: Vec<f32> = (0..half)
        .map(|i| (-(10000f32).ln() * i as f32 / half as f32).exp())
        .collect();
    let freqs = Tensor::from_vec(freqs, (1, half), t.device())?;
    let args = (t.unsqueeze(1)? * 1000.0)?.broadcast_mul(&freqs)?;
    Tensor::cat(&[args.sin()?, args.cos()?], 1)
}

impl Denoiser {
    pub fn new(cfg: ModelConfig, vb: VarBuilder) -> Result<Self> {
        let d = cfg.d_model;
        Ok(Self {
            traj_in: linear(POSE_DIMS, d, vb.pp("traj_in"))?,
            traj_pos: vb.get((WAYPOINTS, d), "traj_pos")?,
            time_mlp: Mlp::new(d, d, vb.pp("time_mlp"))?,
            decision_in: linear(cfg.decision_width, d, vb.pp("decision_in"))?,
            decision_type: vb.get((3, d), "decision_type")?,
            ego: Mlp::new(EGO_FEATURES, d, vb.pp("ego"))?,
            agents: Mlp::new(AGENT_FEATURES, d, vb.pp("agents"))?,
            bev: BevEncoder::new(d, vb.pp("bev"))?,
            blocks: (0..cfg.layers)
                .map(|i| Block::new(&cfg, vb.pp(format!("blocks.{i}"))))
                .collect::<Result<_>>()?,
            ln_out: layer_norm(d, 1e-5, vb.pp("ln_out"))?,
            out: linear(d, POSE_DIMS, vb.pp("out"))?,
            cfg,
        })
    }

    pub fn config(&self) -> &ModelConfig {
        &self.cfg
    }

    /// The condition tokens and their attention bias for a stage.
    pub fn encode(&self, c: &Conditions, stage: Stage) -> Result<(Tensor, Option<Tensor>)> {
        let b = c.decision.dim(0)?;
        let dec = self
            .decision_in
            .forward(&c.decision)?
            .broadcast_add(&self.decision_type)?;
        match stage {
            Stage::DecisionOnly => Ok((dec, None)),
            Stage::Full => {
                let ego = self.ego.forward(&c.ego)?.unsqueeze(1)?;
                let agents = self.agents.forward(&c.agents)?;
                let bev = self.bev.forward(&c.bev)?;
                let mem = Tensor::cat(&[&dec, &ego, &agents, &bev], 1)?;
                let dev = c.decision.device();
                let keep_dec = Tensor::ones((b, 4), DType::F32, dev)?;
                let keep_bev = Tensor::ones((b, BEV_TOKENS), DType::F32, dev)?;
                let keep = Tensor::cat(&[&keep_dec, &c.agent_mask, &keep_bev], 1)?;
                // 1 → 0, 0 → −1e9
                let bias =
                    ((keep - 1.0)? * 1e9)?.reshape((b, 1, 1, 4 + MAX_AGENTS + BEV_TOKENS))?;
                Ok((mem, Some(bias)))
            }
        }
    }

    /// Predict the clean (normalised) waypoints from `x_t` `[B, 10, 3]` at noise level `t` `[B]`.
    pub fn forward(
        &self,
        x_t: &Tensor,
        t: &Tensor,
        memory: &Tensor,
        bias: Option<&Tensor>,
    ) -> Result<Tensor> {
        let d = self.cfg.d_model;
        let temb = self.time_mlp.forward(&timestep_embedding(t, d)?)?;
        // memory's first three tokens are d_s
        let dec_global = memory.narrow(1, 0, 3)?.mean(1)?;
        let global = (temb + dec_global)?.unsqueeze(1)?;
        let mut x = self
            .traj_in
            .forward(x_t)?
            .broadcast_add(&self.traj_pos)?
            .broadcast_add(&global)?;
        for block in &self.blocks {
            x = block.forward(&x, memory, bias)?;
        }
        self.out.forward(&self.ln_out.forward(&x)?)
    }
}

/// Number of trainable values, for reports.
pub fn parameter_count(vars: &[candle_core::Var]) -> usize {
    vars.iter().map(|v| v.elem_count()).sum()
}
