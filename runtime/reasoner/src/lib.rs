//! drkl-reasoner
