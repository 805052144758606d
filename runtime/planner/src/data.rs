//! Where scenes come from: directories of drkl-scene JSON files, CommonRoad XML through the
//! scene crate's importer, and the bundled generator; and the fixed train/validation/test split.

use std::path::{Path, PathBuf};

use drkl_scene::import::{import_commonroad, CommonRoadOptions};
use drkl_scene::{Scene, SceneError};

/// Which part of a data set a scene belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    Train,
    Validation,
    Test,
}

/// A stable split by scene id (FNV-1a of the id): 75 % train, 10 % validation, 15 % test, as the
/// paper's split of nuReasoning.
pub fn split_of(id: &str) -> Split {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in id.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    match h % 100 {
        0..=74 => Split::Train,
        75..=84 => Split::Validation,
        _ => Split::Test,
    }
}

/// Files under `dir` (recursively) with extension `ext`, sorted.
pub fn files_with_extension(dir: &Path, ext: &str) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d)? {
            let path = entry?.path();
            if path.is_dir() {
                stack.push(path);
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case(ext))
            {
                out.push(path);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Every scene file (`*.json`, sidecars skipped) under `dir`. A file that fails is an error
/// naming it.
pub fn read_scene_dir(dir: &Path) -> Result<Vec<Scene>, SceneError> {
    let files = files_with_extension(dir, "json").map_err(|source| SceneError::Io {
        file: dir.display().to_string(),
        source,
    })?;
    files
        .iter()
        .filter(|f| !drkl_scene::is_sidecar(f))
        .map(|f| drkl_scene::read_scene(f))
        .collect()
}

/// Every CommonRoad scenario (`*.xml`) under `dir`, through the scene crate's importer.
pub fn read_commonroad_dir(dir: &Path) -> Result<Vec<Scene>, SceneError> {
    let files = files_with_extension(dir, "xml").map_err(|source| SceneError::Io {
        file: dir.display().to_string(),
        source,
    })?;
    files
        .iter()
        .map(|f| {
            let name = f.display().to_string();
            let text = std::fs::read_to_string(f).map_err(|source| SceneError::Io {
                file: name.clone(),
                source,
            })?;
            import_commonroad(&text, &name, &CommonRoadOptions::default())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_split_is_stable_and_roughly_proportioned() {
        assert_eq!(split_of("scene-1"), split_of("scene-1"));
        let ids: Vec<String> = (0..2000).map(|i| format!("s{i}")).collect();
        let test = ids.iter().filter(|i| split_of(i) == Split::Test).count();
        assert!((200..400).contains(&test), "{test}");
    }
}
