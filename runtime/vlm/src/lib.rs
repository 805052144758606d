//! drkl-vlm
