//! drkl-tests
