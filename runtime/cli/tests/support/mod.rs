//! Helpers of the property tests that run `drkl` in process (`fuzz_scenes.rs`, `fuzz_rules.rs`).

use std::path::{Path, PathBuf};

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// How many cases a property runs: `DRKL_FUZZ_CASES`, else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("DRKL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `drkl ARGS` in process; its status, which must be 0 (done) or 1 (a clear error):
/// 2 would be a usage error, and a panic fails the test.
pub fn drkl(args: &[&str]) -> i32 {
    let mut all = vec!["drkl"];
    all.extend_from_slice(args);
    let code = drkl::main_with(all);
    assert!(code == 0 || code == 1, "drkl {args:?} exited with {code}");
    code
}
