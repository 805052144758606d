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

/// Every scene file (`*.json`, sidecars skipped) under `dir`, recursively, sorted; an error
/// naming the folder when it cannot be listed.
pub fn scene_files(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    let mut files = files_with_extension(dir, "json").map_err(|source| SceneError::Io {
        file: dir.display().to_string(),
        source,
    })?;
    files.retain(|f| !drkl_scene::is_sidecar(f));
    Ok(files)
}

/// Every CommonRoad scenario (`*.xml`) under `dir`, recursively, sorted.
pub fn commonroad_files(dir: &Path) -> Result<Vec<PathBuf>, SceneError> {
    files_with_extension(dir, "xml").map_err(|source| SceneError::Io {
        file: dir.display().to_string(),
        source,
    })
}

/// Reads scene files; a file that fails is an error naming it.
pub fn read_scene_files(files: &[PathBuf]) -> Result<Vec<Scene>, SceneError> {
    files.iter().map(|f| drkl_scene::read_scene(f)).collect()
}

/// Reads CommonRoad scenarios through the scene crate's importer.
pub fn read_commonroad_files(files: &[PathBuf]) -> Result<Vec<Scene>, SceneError> {
    files.iter().map(|f| read_commonroad_file(f)).collect()
}

/// Reads one CommonRoad scenario (the default ego and current step) through the importer.
pub fn read_commonroad_file(path: &Path) -> Result<Scene, SceneError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
        file: name.clone(),
        source,
    })?;
    import_commonroad(&text, &name, &CommonRoadOptions::default())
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
