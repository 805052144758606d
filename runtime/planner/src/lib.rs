//! drkl-planner
