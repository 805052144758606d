//! What the CLI tests share: the repository root and throwaway projects on the starter
//! ontology.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A project in a temp dir: the starter ontology plus the given rule files.
pub fn temp_project(rules: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(dir.path().join("ontology")).expect("mkdir");
    std::fs::create_dir_all(dir.path().join("rules")).expect("mkdir");
    std::fs::copy(
        repo().join("examples/starter/ontology/starter.ofn"),
        dir.path().join("ontology/starter.ofn"),
    )
    .expect("copy ontology");
    std::fs::write(
        dir.path().join("drkl.toml"),
        "[project]\nname = \"t\"\nontology = \"ontology\"\nrules = \"rules\"\n",
    )
    .expect("write drkl.toml");
    for (name, text) in rules {
        std::fs::write(dir.path().join("rules").join(name), text).expect("write rule file");
    }
    dir
}
