//! drkl-owl
