//! drkl-evidence
