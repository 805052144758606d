//! drkl-scene: the DRKL scene format (structured perception of one driving scene), its
//! validation, importers from other formats, and the scene adapter g that turns a scene into
//! the initial facts F_s of the reasoner (ARCHITECTURE §1, §5).
//!
//! Stages, one module each:
//! - [`format`](mod@format): the versioned serde types (`docs/scene-format.md`).
//! - [`validate`] / [`io`]: parsing with field-path errors, and the format's rules.
//! - [`import`]: CommonRoad XML, highway-env logs, nuReasoning JSON exports → [`Scene`].

pub mod adapter;
pub mod error;
pub mod format;
pub mod import;
pub mod io;
pub mod synthetic;
pub mod validate;

pub use error::{Issue, SceneError};
pub use format::*;
pub use io::{check, is_sidecar, parse_scene, read_scene, to_json};

/// The JSON Schema of the scene format, as pretty JSON (`docs/scene.schema.json`).
pub fn json_schema() -> String {
    let schema = schemars::schema_for!(Scene);
    let mut s = serde_json::to_string_pretty(&schema).expect("schema serializes");
    s.push('\n');
    s
}
