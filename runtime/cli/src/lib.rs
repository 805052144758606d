//! drkl
