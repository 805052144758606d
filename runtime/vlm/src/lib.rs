//! drkl-vlm: the VLM link of the DRKL runtime.
//!
//! (frames O_s, prompt p_s) ─ [`backend::Vlm`] → answer text ─ [`parse`] → [`answer::FourLevelAnswer`]
//! and the decision representation [`repr::DecisionRepr`] d_s = (h_lon, h_lat, h_plan), from the
//! backend's final-layer hidden states or, without them, from [`repr::TokenEmbedding`].
//! [`decide::Decider`] runs one step with a bounded retry on malformed answers; [`bev`] renders
//! the visual stand-in for scenes without camera images. `docs/vlm.md` is the reference.

pub mod answer;
pub mod atomic;
pub mod backend;
pub mod bev;
pub mod cli;
pub mod decide;
pub mod parse;
pub mod repr;
pub mod request;
pub mod vocab;

pub use answer::{instructions, Decision, FourLevelAnswer};
pub use backend::{HiddenOutcome, Vlm, VlmError, VlmReply};
pub use decide::{DecideError, Decided, Decider};
pub use parse::{parse_answer, ParseError};
pub use repr::{DecisionRepr, ReprSource, TokenEmbedding};
pub use request::{Frame, Image, VlmRequest};
pub use vocab::{LatAction, LonAction, PLAN_TOKEN};
