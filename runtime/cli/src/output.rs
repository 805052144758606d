//! Writing outputs: to stdout, or atomically to a file (a temporary file in the same folder,
//! then a rename), so that no half-written file is ever left behind.

use crate::error::{CliError, CliResult};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult {
    stage(path, bytes)?.commit()
}

/// Writes several files as one step: each is written in full beside its target first, and
/// only when all of them are does any take its place. If a write fails, no target has changed;
/// if putting one in place fails, the ones already put in place are rolled back (an older file
/// of the same name is restored). So a failed run leaves every target as it found it.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)]) -> CliResult {
    let staged = files
        .iter()
        .map(|(path, bytes)| stage(path, bytes))
        .collect::<CliResult<Vec<Staged>>>()?;
    place_all(staged)
}

/// Puts every staged file in place, or none: a failure rolls back those already placed.
fn place_all(staged: Vec<Staged>) -> CliResult {
    let mut placed: Vec<Placed> = Vec::with_capacity(staged.len());
    for file in staged {
        match file.replace_keeping_old() {
            Ok(p) => placed.push(p),
            Err(e) => {
                for p in placed.into_iter().rev() {
                    p.roll_back();
                }
                return Err(e);
            }
        }
    }
    for p in placed {
        p.forget_old();
    }
    Ok(())
}

/// A file written in full under a temporary name beside its target, not yet in place.
/// Dropping it without putting it in place removes the temporary file.
struct Staged {
    tmp: PathBuf,
    path: PathBuf,
    done: bool,
}

/// A staged file put in place, with the file it replaced (if any) kept under a temporary
/// name until the whole group is in place.
struct Placed {
    path: PathBuf,
    old: Option<PathBuf>,
}

/// A name beside `path` for a temporary file, unique to this process and thread.
fn beside(path: &Path, what: &str) -> PathBuf {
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

fn write_error(path: &Path) -> impl Fn(std::io::Error) -> CliError + '_ {
    move |source| CliError::Write {
        path: path.display().to_string(),
        source,
    }
}

/// Writes `bytes` under a temporary name beside `path`. A folder where the file should go is
/// refused here, before anything takes a target's place.
fn stage(path: &Path, bytes: &[u8]) -> CliResult<Staged> {
    refuse_a_folder(path)?;
    let mut staged = Staged {
        tmp: beside(path, "tmp"),
        path: path.to_path_buf(),
        done: false,
    };
    let written = (|| {
        let mut f = std::fs::File::create(&staged.tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = written {
        staged.done = true;
        let _ = std::fs::remove_file(&staged.tmp);
        return Err(write_error(path)(e));
    }
    Ok(staged)
}

fn refuse_a_folder(path: &Path) -> CliResult {
    if path.is_dir() {
        return Err(CliError::msg(format!(
            "{}: cannot write: a folder of that name is in the way; move it or choose another output",
            path.display()
        )));
    }
    Ok(())
}

impl Staged {
    /// Puts the file in place (a rename over the target).
    fn commit(mut self) -> CliResult {
        std::fs::rename(&self.tmp, &self.path).map_err(write_error(&self.path))?;
        self.done = true;
        Ok(())
    }

    /// Puts the file in place, first moving a file already there to a temporary name.
    fn replace_keeping_old(mut self) -> CliResult<Placed> {
        // Checked again: a folder made since staging would be moved aside, not refused.
        refuse_a_folder(&self.path)?;
        let old = if self.path.exists() {
            let old = beside(&self.path, "old");
            std::fs::rename(&self.path, &old).map_err(write_error(&self.path))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = std::fs::rename(&self.tmp, &self.path) {
            if let Some(old) = &old {
                let _ = std::fs::rename(old, &self.path);
            }
            return Err(write_error(&self.path)(e));
        }
        self.done = true;
        Ok(Placed {
            path: self.path.clone(),
            old,
        })
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl Placed {
    /// Undoes the placing: the older file comes back, or the new one goes.
    fn roll_back(self) {
        match &self.old {
            Some(old) => {
                let _ = std::fs::rename(old, &self.path);
            }
            None => {
                let _ = std::fs::remove_file(&self.path);
            }
        }
    }

    /// The group is in place: the older file is no longer needed.
    fn forget_old(self) {
        if let Some(old) = &self.old {
            let _ = std::fs::remove_file(old);
        }
    }
}

/// Writes to `out` when given, else to stdout.
pub fn emit(out: Option<&Path>, text: &str) -> CliResult {
    match out {
        Some(p) => write_atomic(p, text.as_bytes()),
        None => {
            let mut stdout = std::io::stdout().lock();
            stdout
                .write_all(text.as_bytes())
                .and_then(|_| stdout.flush())
                .map_err(|source| CliError::Write {
                    path: "<stdout>".into(),
                    source,
                })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names_in(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// A group write replaces older files of the same names, and leaves no temporary file.
    #[test]
    fn a_group_write_replaces_older_files() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
        std::fs::write(&a, "older a").unwrap();
        write_all_atomic(&[
            (a.clone(), b"new a".to_vec()),
            (b.clone(), b"new b".to_vec()),
        ])
        .unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(names_in(dir.path()), ["a.json", "b.json"]);
    }

    /// Placing the second file fails after the first is in place: the first's older version
    /// comes back, and no temporary file is left.
    #[test]
    fn a_failure_while_placing_rolls_back_the_files_placed() {
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
        std::fs::write(&a, "older a").unwrap();
        let staged = vec![stage(&a, b"new a").unwrap(), stage(&b, b"new b").unwrap()];
        // A folder appears where b goes after b was staged.
        std::fs::create_dir(&b).unwrap();
        let err = place_all(staged).unwrap_err().to_string();
        assert!(
            err.contains("b.json: cannot write: a folder of that name is in the way"),
            "{err}"
        );
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "older a");
        assert!(b.is_dir());
        assert_eq!(names_in(dir.path()), ["a.json", "b.json"]);
    }

    /// A write that fails while staging changes no target.
    #[test]
    fn a_failure_while_staging_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.json");
        std::fs::write(&a, "older a").unwrap();
        let missing = dir.path().join("no/such/folder/b.json");
        let err = write_all_atomic(&[(a.clone(), b"new a".to_vec()), (missing, b"b".to_vec())])
            .unwrap_err()
            .to_string();
        assert!(err.contains("b.json: cannot write"), "{err}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "older a");
        assert_eq!(names_in(dir.path()), ["a.json"]);
    }
}
