//! drkl-metrics
