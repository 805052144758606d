//! Reading scenes from JSON, with errors that name the field path.

use crate::error::SceneError;
use crate::format::Scene;
use crate::validate::validate;
use std::path::Path;

/// Parses and validates a scene from JSON text; `file` names it in errors.
pub fn parse_scene(text: &str, file: &str) -> Result<Scene, SceneError> {
    // A byte-order mark is ignored, as RFC 8259 §8.1 allows (Windows editors write one);
    // it stands before the first line's text, so lines and columns keep their meaning.
    let text = text.strip_prefix('\u{FEFF}').unwrap_or(text);
    let de = &mut serde_json::Deserializer::from_str(text);
    let scene: Scene = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        SceneError::Json {
            file: file.to_string(),
            path: if path == "." || path == "?" {
                String::new()
            } else {
                path
            },
            line: inner.line(),
            column: inner.column(),
            message: explain(&strip_position(&inner.to_string())),
        }
    })?;
    check(scene, file)
}

/// Validates a scene built in memory (by an importer); `file` names it in errors.
pub fn check(scene: Scene, file: &str) -> Result<Scene, SceneError> {
    let issues = validate(&scene);
    if issues.is_empty() {
        Ok(scene)
    } else {
        Err(SceneError::Invalid {
            file: file.to_string(),
            issues,
        })
    }
}

/// Reads, parses and validates a scene file.
pub fn read_scene(path: &Path) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: file.clone(),
        source,
    })?;
    parse_scene(&text, &file)
}

/// Whether a `.json` file beside scenes is a sidecar rather than a scene: the expectations of
/// an example scene (`*.expect.json`), evidence an earlier `drkl batch` wrote
/// (`*.evidence.json`), or a batch's `summary.json`. Every command that reads a folder of
/// scenes skips them through this one test.
pub fn is_sidecar(path: &Path) -> bool {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy())
        .unwrap_or_default();
    name.ends_with(".expect.json") || name.ends_with(".evidence.json") || name == "summary.json"
}

/// The scene as pretty JSON (the canonical written form).
pub fn to_json(scene: &Scene) -> String {
    let mut s = serde_json::to_string_pretty(scene).expect("a scene always serializes");
    s.push('\n');
    s
}

/// Adds the likely fix to serde_json's terser messages.
fn explain(msg: &str) -> String {
    match msg {
        "expected value" => {
            "expected a JSON value (NaN and Infinity are not JSON numbers; write a finite number)"
                .to_string()
        }
        "number out of range" => "number out of range (numbers must be finite doubles)".to_string(),
        _ => msg.to_string(),
    }
}

/// serde_json appends " at line L column C", which the error already reports.
fn strip_position(msg: &str) -> String {
    match msg.rfind(" at line ") {
        Some(i) => msg[..i].to_string(),
        None => msg.to_string(),
    }
}

/// `line N, at PATH`, leaving out a path serde could not name.
pub(crate) fn place(line: &str, path: &str) -> String {
    if path.is_empty() || path == "?" || path == "." {
        line.to_string()
    } else {
        format!("{line}, at {path}")
    }
}
