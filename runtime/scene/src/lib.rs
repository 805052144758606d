//! drkl-scene
