//! The runtime's one atomic writer: a file is written in full under a temporary name beside
//! its target, synced, then renamed into place, so that a reader never sees half a file and a
//! failed write leaves none. d_s files and embedding tables ([`crate::repr`]) use it, and,
//! through [`StagedFile`], every output of the `drkl` binary (which adds its input and group
//! checks on top). It lives in this crate because `drkl` depends on it, not the other way
//! round.

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically: in full under a temporary name beside it, then renamed
/// into its place.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    StagedFile::write(path, bytes)?.place()
}

/// A file written in full under a temporary name beside its target, not yet in place.
/// Dropping it without [`StagedFile::place`] removes the temporary file, so a failure on the
/// way (a full disk, a folder in the target's place) leaves nothing behind.
#[derive(Debug)]
pub struct StagedFile {
    tmp: PathBuf,
    target: PathBuf,
    placed: bool,
}

impl StagedFile {
    /// Writes `bytes` (synced to disk) under a temporary name beside `target`.
    pub fn write(target: &Path, bytes: &[u8]) -> std::io::Result<StagedFile> {
        StagedFile::write_with(target, |f| f.write_all(bytes))
    }

    /// As [`StagedFile::write`], with `fill` writing the content.
    fn write_with(
        target: &Path,
        fill: impl FnOnce(&mut std::fs::File) -> std::io::Result<()>,
    ) -> std::io::Result<StagedFile> {
        // Made before the file, so that a failure below removes what was created.
        let staged = StagedFile {
            tmp: temporary_beside(target, "tmp"),
            target: target.to_path_buf(),
            placed: false,
        };
        let mut f = std::fs::File::create(&staged.tmp)?;
        fill(&mut f)?;
        f.sync_all()?;
        Ok(staged)
    }

    /// The path the file is written for.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Puts the file in place: a rename over the target, which replaces an older file whole.
    pub fn place(mut self) -> std::io::Result<()> {
        std::fs::rename(&self.tmp, &self.target)?;
        self.placed = true;
        Ok(())
    }
}

impl Drop for StagedFile {
    fn drop(&mut self) {
        if !self.placed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// A name beside `path` for a temporary file (`.<name>.<what>-<process>-<thread>`): in the
/// same folder, so that the rename into place never crosses file systems, hidden, and unique
/// to this process and thread, so that two writers of one path never share it.
pub fn temporary_beside(path: &Path, what: &str) -> PathBuf {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    dir.join(
        format!(
            ".{name}.{what}-{}-{:?}",
            std::process::id(),
            std::thread::current().id()
        )
        .replace(['(', ')'], ""),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, empty folder under the system's temporary folder, removed when dropped.
    struct Folder(PathBuf);

    impl Folder {
        fn new(name: &str) -> Folder {
            let dir = std::env::temp_dir().join(format!(
                "drkl-vlm-{name}-{}-{:?}",
                std::process::id(),
                std::thread::current().id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            std::fs::create_dir_all(&dir).unwrap();
            Folder(dir)
        }

        fn names(&self) -> Vec<String> {
            let mut names: Vec<String> = std::fs::read_dir(&self.0)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        }
    }

    impl Drop for Folder {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// A write that fails halfway (as on a full disk) leaves the older file whole and no
    /// partial or temporary file.
    #[test]
    fn a_write_failing_halfway_leaves_no_half_file() {
        let dir = Folder::new("halfway");
        let target = dir.0.join("ds.json");
        std::fs::write(&target, "older").unwrap();
        let err = StagedFile::write_with(&target, |f| {
            f.write_all(b"{\"lon\": [0.1, ")?;
            Err(std::io::Error::other("no space left on device"))
        })
        .unwrap_err();
        assert_eq!(err.to_string(), "no space left on device");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "older");
        assert_eq!(dir.names(), ["ds.json"]);
    }

    /// A staged file is not in place until placed, and dropping it unplaced removes it.
    #[test]
    fn a_staged_file_is_invisible_until_placed() {
        let dir = Folder::new("staged");
        let target = dir.0.join("table.safetensors");
        let staged = StagedFile::write(&target, b"new").unwrap();
        assert_eq!(staged.target(), target);
        assert!(!target.exists());
        assert_eq!(dir.names().len(), 1, "only the temporary file");
        drop(staged);
        assert!(dir.names().is_empty());
        StagedFile::write(&target, b"new").unwrap().place().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        assert_eq!(dir.names(), ["table.safetensors"]);
    }
}
