//! What the `drkl` integration tests share: the repository's root and its minimal scene, and
//! running `drkl`, either the built binary (through `assert_cmd`, whose failure messages give the
//! command, its exit status, stdout and stderr) or in process (the property tests,
//! `fuzz_scenes.rs` and `fuzz_rules.rs`).
//!
//! The helpers that assert are `#[track_caller]`: a failure names the test's line.
//!
//! A module of `tests/`, not of `drkl-test-support`: the binary's path is only known to this
//! package's own integration tests. Each test file is a crate of its own and uses some of these.
#![allow(dead_code)]

use assert_cmd::Command;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Output;

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The scene format's minimal fixture: current frame at 1 s, frames every 0.5 s (1 s of
/// history).
pub fn minimal() -> PathBuf {
    root().join("runtime/scene/tests/fixtures/minimal.json")
}

/// Copies the folder `from` to `to`, subfolders included.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.path().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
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
#[track_caller]
pub fn drkl(args: &[&str]) -> i32 {
    let mut all = vec!["drkl"];
    all.extend_from_slice(args);
    let code = drkl::main_with(all);
    assert!(code == 0 || code == 1, "drkl {args:?} exited with {code}");
    code
}

/// The `drkl` binary, to be given its arguments (and stdin, environment, …).
pub fn drkl_cmd() -> Command {
    Command::cargo_bin("drkl").unwrap()
}

/// Runs `cmd`, which must succeed; its output.
#[track_caller]
pub fn succeeds(cmd: &mut Command) -> Output {
    cmd.assert().success().get_output().clone()
}

/// Runs `cmd`, which must fail with status 1 (bad input); its error output.
#[track_caller]
pub fn fails(cmd: &mut Command) -> String {
    let out = cmd.assert().code(1).get_output().clone();
    String::from_utf8(out.stderr).expect("stderr is UTF-8")
}

/// `drkl ARGS…` through the binary, whatever its status.
pub fn run<S: AsRef<OsStr>>(args: &[S]) -> Output {
    drkl_cmd().args(args).output().unwrap()
}

/// `drkl ARGS…`, which must succeed; its output.
#[track_caller]
pub fn drkl_ok<S: AsRef<OsStr>>(args: &[S]) -> Output {
    succeeds(drkl_cmd().args(args))
}

/// `drkl ARGS…`, which must succeed; its standard output.
#[track_caller]
pub fn stdout_of<S: AsRef<OsStr>>(args: &[S]) -> String {
    String::from_utf8(drkl_ok(args).stdout).expect("stdout is UTF-8")
}

/// `drkl ARGS…`, which must fail with status 1 (bad input); its error output.
#[track_caller]
pub fn stderr_of_failure<S: AsRef<OsStr>>(args: &[S]) -> String {
    fails(drkl_cmd().args(args))
}
