//! drkl-codegen
