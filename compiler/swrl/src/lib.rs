//! drkl-swrl
