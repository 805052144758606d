//! Writing outputs: to stdout, or atomically to a file (a temporary file in the same folder,
//! then a rename: `drkl_vlm::atomic::StagedFile`, which d_s files share), so that no
//! half-written file is ever left behind.
//!
//! The commands register every file they read ([`register_input`], [`read_scene`]) in the
//! invocation's [`Registry`]; a write here refuses a path that is one of them, since the rename
//! would put the output in the input's place and destroy it (`drkl reason S -o S`).

use crate::error::{CliError, CliResult};
use drkl_vlm::atomic::{temporary_beside, StagedFile};
use std::cell::RefCell;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// What makes two paths one file: device and inode (hard links, symbolic links and `./x`
/// against `x` all agree), or the canonical path where those are not available.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct FileId(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

fn file_id(path: &Path) -> Option<FileId> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(path).ok()?;
        Some(FileId((m.dev(), m.ino())))
    }
    #[cfg(not(unix))]
    {
        std::fs::canonicalize(path).ok().map(FileId)
    }
}

/// The files one invocation of `drkl` has read, by identity, with the path each was given as:
/// a map, so a command that reads or writes thousands of files looks each up at once.
///
/// Each [`crate::main_with`] makes its own and [`enters`](Registry::enter) it on its thread
/// (and `batch` on its workers), so two commands run at once in one process (the in-process
/// tests run in parallel) never see each other's inputs. A thread that has entered none uses a
/// registry of its own, made on first use.
#[derive(Debug, Clone, Default)]
pub struct Registry(Arc<Mutex<HashMap<FileId, PathBuf>>>);

thread_local! {
    /// The registry of the invocation this thread works for.
    static CURRENT: RefCell<Option<Registry>> = const { RefCell::new(None) };
}

/// While alive, its registry is the thread's; dropping it restores the one before.
#[must_use = "the registry is the thread's only while the guard lives"]
pub struct Entered {
    before: Option<Registry>,
}

impl Drop for Entered {
    fn drop(&mut self) {
        let before = self.before.take();
        CURRENT.with(|c| *c.borrow_mut() = before);
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// The registry of the invocation the calling thread works for (one of its own if it has
    /// entered none).
    pub fn current() -> Self {
        CURRENT.with(|c| c.borrow_mut().get_or_insert_with(Registry::new).clone())
    }

    /// Makes this the calling thread's registry until the guard is dropped.
    pub fn enter(&self) -> Entered {
        let before = CURRENT.with(|c| c.borrow_mut().replace(self.clone()));
        Entered { before }
    }

    /// Makes this the calling thread's registry for the rest of the thread's life: for the
    /// worker threads a command starts for itself (`batch`'s pool).
    pub fn adopt(&self) {
        CURRENT.with(|c| *c.borrow_mut() = Some(self.clone()));
    }

    fn map(&self) -> std::sync::MutexGuard<'_, HashMap<FileId, PathBuf>> {
        // A panic elsewhere cannot leave the map half-changed (one insert), so a poisoned lock
        // is fine.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The path an input was read as, if `id` is one.
    fn input(&self, id: &FileId) -> Option<PathBuf> {
        self.map().get(id).cloned()
    }
}

/// Notes that the command reads `path`, so that no output replaces it. A path that does not
/// exist is not noted (reading it fails on its own).
pub fn register_input(path: &Path) {
    if let Some(id) = file_id(path) {
        Registry::current()
            .map()
            .entry(id)
            .or_insert_with(|| path.to_path_buf());
    }
}

/// Reads a scene file, noting it as an input.
pub fn read_scene(path: &Path) -> CliResult<drkl_scene::Scene> {
    register_input(path);
    Ok(drkl_scene::read_scene(path)?)
}

/// Refuses an output path that is a file this command read.
fn refuse_an_input(path: &Path) -> CliResult {
    refuse_an_input_as("", path)
}

/// Refuses an output path that is a file this command read, the message naming the flag the
/// path came from (`""` for none).
pub fn refuse_an_input_as(flag: &str, path: &Path) -> CliResult {
    let Some(id) = file_id(path) else {
        return Ok(());
    };
    let Some(input) = Registry::current().input(&id) else {
        return Ok(());
    };
    let also = if input == path {
        String::new()
    } else {
        format!(" ({})", input.display())
    };
    let flag = if flag.is_empty() {
        String::new()
    } else {
        format!("{flag} ")
    };
    Err(CliError::msg(format!(
        "{flag}{}: cannot write: this output is also an input of the command{also}, and writing \
         it would destroy the input; choose another output path",
        path.display()
    )))
}

/// Where an output's folder comes from: it must exist already, or the missing folders above
/// the output are made when it is written (and removed again if the write fails).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Folders {
    /// The folder must exist; a missing one is an error before any work.
    MustExist,
    /// Missing folders are made by the write; the nearest folder above the output that exists
    /// must be a folder, not a file.
    Made,
}

/// Checks, before any work, that an output file can go to `path` (given by `flag`): not a
/// folder, not an input, and in a folder that exists or, with [`Folders::Made`], can be made.
pub fn check_output(flag: &str, path: &Path, folders: Folders) -> CliResult {
    refuse_a_folder(path)?;
    refuse_an_input_as(flag, path)?;
    let mut dir = path.parent();
    while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
        if d.is_dir() {
            return Ok(());
        }
        if folders == Folders::MustExist {
            let why = if d.exists() {
                "is not a folder"
            } else {
                "does not exist"
            };
            return Err(CliError::msg(format!(
                "{flag} {}: cannot write: the folder {} {why}; create it or choose another output",
                path.display(),
                d.display()
            )));
        }
        if d.exists() {
            return Err(CliError::msg(format!(
                "{flag} {}: cannot write: {} is a file, not a folder; move it or choose another \
                 output",
                path.display(),
                d.display()
            )));
        }
        dir = d.parent();
    }
    Ok(())
}

/// Makes the missing folders above each file; returns the ones made, deepest first (for
/// [`remove_made_folders`] when the write fails).
fn make_parent_folders(files: &[(PathBuf, Vec<u8>)]) -> CliResult<Vec<PathBuf>> {
    let mut made = Vec::new();
    for (path, _) in files {
        let mut missing = Vec::new();
        let mut dir = path.parent();
        while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty() && !d.exists()) {
            missing.push(d.to_path_buf());
            dir = d.parent();
        }
        for d in missing.into_iter().rev() {
            if let Err(e) = std::fs::create_dir(&d) {
                made.reverse();
                remove_made_folders(&made);
                return Err(CliError::msg(format!(
                    "{}: cannot create the folder: {e}",
                    d.display()
                )));
            }
            made.push(d);
        }
    }
    made.reverse();
    Ok(made)
}

/// Removes folders [`make_parent_folders`] made (only while empty: nothing else is lost).
fn remove_made_folders(made: &[PathBuf]) {
    for d in made {
        let _ = std::fs::remove_dir(d);
    }
}

/// Where a path points, for comparing outputs that may not exist yet: the canonical folder
/// and the file name.
fn output_key(path: &Path) -> PathBuf {
    let name = path.file_name().map(PathBuf::from).unwrap_or_default();
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::canonicalize(dir)
        .unwrap_or_else(|_| dir.to_path_buf())
        .join(name)
}

/// Refuses two outputs of one command that name the same file (the second would silently
/// replace the first). `outputs` pairs each path with the flag (or default) it came from.
pub fn refuse_same_outputs(outputs: &[(&str, &Path)]) -> CliResult {
    // Each path's keys are made once (a folder's canonical path, and the file's identity when
    // it exists), so a group of thousands of files costs thousands of lookups, not pairs.
    let mut by_key: HashMap<PathBuf, usize> = HashMap::new();
    let mut by_id: HashMap<FileId, usize> = HashMap::new();
    for (i, (_, p)) in outputs.iter().enumerate() {
        let first = match by_key.entry(output_key(p)) {
            std::collections::hash_map::Entry::Occupied(e) => Some(*e.get()),
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(i);
                None
            }
        }
        .or_else(|| file_id(p).and_then(|id| by_id.insert(id, i)));
        if let Some(j) = first {
            let label = |(flag, p): &(&str, &Path)| match *flag {
                "" => p.display().to_string(),
                f => format!("{f} {}", p.display()),
            };
            return Err(CliError::msg(format!(
                "{} and {} are the same file, so one output would replace the other; give them \
                 different paths",
                label(&outputs[j]),
                label(&outputs[i])
            )));
        }
    }
    Ok(())
}

/// Refuses a file where the output folder `path` (given by `flag`) should be or be made; for
/// the checks made before the work.
pub fn check_folder(flag: &str, path: &Path) -> CliResult {
    if path.exists() && !path.is_dir() {
        return Err(CliError::msg(format!(
            "{flag} {}: a file of that name is in the way, but this must be a folder (created \
             if missing); move the file or choose another folder",
            path.display()
        )));
    }
    Ok(())
}

/// Makes the output folder `path` (given by `flag`) if it is missing; returns whether it was
/// made. A file in its place is refused by name.
pub fn create_folder(flag: &str, path: &Path) -> CliResult<bool> {
    check_folder(flag, path)?;
    if path.is_dir() {
        return Ok(false);
    }
    std::fs::create_dir_all(path).map_err(|e| {
        CliError::msg(format!(
            "{flag} {}: cannot create the folder: {e}; choose a folder that can be created",
            path.display()
        ))
    })?;
    Ok(true)
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CliResult {
    stage(path, bytes)?.commit()
}

/// Writes several files as one step: each is written in full beside its target first, and
/// only when all of them are does any take its place. If a write fails, no target has changed;
/// if putting one in place fails, the ones already put in place are rolled back (an older file
/// of the same name is restored). With [`Folders::Made`] the missing folders above the files
/// are made first and removed again on failure. So a failed run leaves every target, and the
/// folders above them, as it found them.
pub fn write_all_atomic(files: &[(PathBuf, Vec<u8>)], folders: Folders) -> CliResult {
    let named: Vec<(&str, &Path)> = files.iter().map(|(p, _)| ("", p.as_path())).collect();
    refuse_same_outputs(&named)?;
    let made = match folders {
        Folders::MustExist => Vec::new(),
        Folders::Made => make_parent_folders(files)?,
    };
    let written = stage_all(files).and_then(place_all);
    // Every temporary file is gone by now (a `Staged` removes its own when dropped), so the
    // folders made are empty again after a failure.
    written.inspect_err(|_| remove_made_folders(&made))
}

/// How many threads write synced files at once: `batch`'s evidence writers and the staging of
/// a group ([`write_all_atomic`]). Each file is synced to disk before its rename, which takes
/// milliseconds of disk and none of the CPU, and the file system commits concurrent syncs
/// together (measured on this project's 2-core VM: 4.1 ms a file one at a time, 0.3–0.8 ms
/// with 8 at once; BENCHMARKS.md, session 23).
pub const WRITE_THREADS: usize = 8;

/// Stages every file (the checks on the calling thread, whose input registry they read; the
/// writes and syncs on up to [`WRITE_THREADS`] threads), in order. On a failure the files
/// staged so far are removed again, and the error is the first in the group's order.
fn stage_all(files: &[(PathBuf, Vec<u8>)]) -> CliResult<Vec<Staged>> {
    for (path, _) in files {
        refuse_a_folder(path)?;
        refuse_an_input(path)?;
    }
    if files.len() < 2 {
        return files.iter().map(|(p, b)| stage_checked(p, b)).collect();
    }
    let chunk = files.len().div_ceil(WRITE_THREADS);
    let staged: Vec<CliResult<Vec<Staged>>> = std::thread::scope(|s| {
        let workers: Vec<_> = files
            .chunks(chunk)
            .map(|part| {
                s.spawn(move || {
                    part.iter()
                        .map(|(p, b)| stage_checked(p, b))
                        .collect::<CliResult<Vec<Staged>>>()
                })
            })
            .collect();
        workers
            .into_iter()
            .map(|w| w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    let mut all = Vec::with_capacity(files.len());
    for part in staged {
        all.extend(part?);
    }
    Ok(all)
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

/// A file written in full under a temporary name beside its target, not yet in place
/// (`drkl_vlm`'s [`StagedFile`], the runtime's one atomic writer). Dropping it without putting
/// it in place removes the temporary file.
struct Staged(StagedFile);

/// A staged file put in place, with the file it replaced (if any) kept under a temporary
/// name until the whole group is in place.
struct Placed {
    path: PathBuf,
    old: Option<PathBuf>,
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
    refuse_an_input(path)?;
    stage_checked(path, bytes)
}

/// [`stage`] once its checks are done.
fn stage_checked(path: &Path, bytes: &[u8]) -> CliResult<Staged> {
    StagedFile::write(path, bytes)
        .map(Staged)
        .map_err(write_error(path))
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
    fn commit(self) -> CliResult {
        let path = self.0.target().to_path_buf();
        self.0.place().map_err(write_error(&path))
    }

    /// Puts the file in place, first moving a file already there to a temporary name.
    fn replace_keeping_old(self) -> CliResult<Placed> {
        let path = self.0.target().to_path_buf();
        // Checked again: a folder made since staging would be moved aside, not refused.
        refuse_a_folder(&path)?;
        let old = if path.exists() {
            let old = temporary_beside(&path, "old");
            std::fs::rename(&path, &old).map_err(write_error(&path))?;
            Some(old)
        } else {
            None
        };
        if let Err(e) = self.0.place() {
            if let Some(old) = &old {
                let _ = std::fs::rename(old, &path);
            }
            return Err(write_error(&path)(e));
        }
        Ok(Placed { path, old })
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

/// Writes to `out` when given, else to stdout. A reader that closed the pipe early
/// (`drkl facts S | head`) has what it wanted: that ends the output quietly, as drklc's does.
pub fn emit(out: Option<&Path>, text: &str) -> CliResult {
    match out {
        Some(p) => write_atomic(p, text.as_bytes()),
        None => {
            let mut stdout = std::io::stdout().lock();
            match stdout
                .write_all(text.as_bytes())
                .and_then(|_| stdout.flush())
            {
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.map_err(|source| CliError::Write {
                    path: "<stdout>".into(),
                    source,
                }),
            }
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
        write_all_atomic(
            &[
                (a.clone(), b"new a".to_vec()),
                (b.clone(), b"new b".to_vec()),
            ],
            Folders::MustExist,
        )
        .unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(&b).unwrap(), "new b");
        assert_eq!(names_in(dir.path()), ["a.json", "b.json"]);
    }

    /// A large group is staged on several threads: all of it lands in order; when two of its
    /// writes fail, nothing is placed, no temporary file is left, and the error names the
    /// first failing file in the group's order.
    #[test]
    fn a_large_group_is_staged_concurrently_and_fails_whole() {
        let dir = tempfile::tempdir().unwrap();
        let files: Vec<(PathBuf, Vec<u8>)> = (0..40)
            .map(|i| {
                (
                    dir.path().join(format!("f{i:02}.json")),
                    format!("{i}").into_bytes(),
                )
            })
            .collect();
        write_all_atomic(&files, Folders::MustExist).unwrap();
        for (i, (path, _)) in files.iter().enumerate() {
            assert_eq!(std::fs::read_to_string(path).unwrap(), format!("{i}"));
        }
        let bad = tempfile::tempdir().unwrap();
        let mut group: Vec<(PathBuf, Vec<u8>)> = (0..40)
            .map(|i| (bad.path().join(format!("g{i:02}.json")), b"new".to_vec()))
            .collect();
        // No such folder (and MustExist): their writes fail, the 13th's first in order.
        group[13].0 = bad.path().join("missing/g13.json");
        group[31].0 = bad.path().join("missing/g31.json");
        let err = write_all_atomic(&group, Folders::MustExist)
            .unwrap_err()
            .to_string();
        assert!(err.contains("g13.json"), "{err}");
        assert!(
            names_in(bad.path()).is_empty(),
            "{:?}",
            names_in(bad.path())
        );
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

    /// An input, by its own name or another (a symbolic link), is never replaced; other
    /// files still are.
    #[test]
    fn an_input_is_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.json");
        std::fs::write(&input, "input").unwrap();
        register_input(&input);
        let link = dir.path().join("link.json");
        #[cfg(unix)]
        std::os::unix::fs::symlink(&input, &link).unwrap();
        #[cfg(not(unix))]
        std::fs::hard_link(&input, &link).unwrap();
        for target in [&input, &link] {
            let err = write_atomic(target, b"output").unwrap_err().to_string();
            assert!(err.contains("also an input"), "{err}");
            let err = emit(Some(target), "output").unwrap_err().to_string();
            assert!(err.contains("choose another output path"), "{err}");
        }
        assert_eq!(std::fs::read_to_string(&input).unwrap(), "input");
        let other = dir.path().join("out.json");
        write_atomic(&other, b"output").unwrap();
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "output");
    }

    /// Two outputs of one group naming one file (by different spellings) write nothing.
    #[test]
    fn a_group_with_one_path_twice_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.json");
        let again = dir.path().join(".").join("a.json");
        let err = write_all_atomic(
            &[(a.clone(), b"1".to_vec()), (again, b"2".to_vec())],
            Folders::MustExist,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("are the same file"), "{err}");
        assert!(!a.exists());
        let err = refuse_same_outputs(&[("-o", &a), ("--png", &a)])
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("-o ") && err.contains(" and --png "),
            "{err}"
        );
    }

    /// A write that fails while staging changes no target.
    #[test]
    fn a_failure_while_staging_changes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("a.json");
        std::fs::write(&a, "older a").unwrap();
        let missing = dir.path().join("no/such/folder/b.json");
        let err = write_all_atomic(
            &[(a.clone(), b"new a".to_vec()), (missing, b"b".to_vec())],
            Folders::MustExist,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("b.json: cannot write"), "{err}");
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "older a");
        assert_eq!(names_in(dir.path()), ["a.json"]);
    }

    /// A registry entered on one thread is not another's; the guard restores the one before.
    #[test]
    fn registries_are_per_invocation() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.json");
        std::fs::write(&input, "input").unwrap();
        let first = Registry::new();
        {
            let _entered = first.enter();
            register_input(&input);
            assert!(refuse_an_input(&input).is_err());
            // A second invocation on this thread starts empty, and ends.
            {
                let _inner = Registry::new().enter();
                assert!(refuse_an_input(&input).is_ok());
            }
            assert!(refuse_an_input(&input).is_err());
            // Another thread has its own.
            std::thread::scope(|s| {
                s.spawn(|| assert!(refuse_an_input(&input).is_ok()))
                    .join()
                    .unwrap();
                // A worker that adopts the registry shares it.
                s.spawn(|| {
                    first.adopt();
                    assert!(refuse_an_input(&input).is_err());
                })
                .join()
                .unwrap();
            });
        }
        // The thread's registry before `enter` is back: it never saw the input.
        assert!(refuse_an_input(&input).is_ok());
    }

    /// `check_output` with [`Folders::MustExist`] refuses a missing folder; with
    /// [`Folders::Made`] it accepts one, but not a file in a folder's place.
    #[test]
    fn output_checks_by_folder_policy() {
        let dir = tempfile::tempdir().unwrap();
        let deep = dir.path().join("a/b/c.json");
        let err = check_output("-o", &deep, Folders::MustExist)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("a does not exist") || err.contains("b does not exist"),
            "{err}"
        );
        check_output("-o", &deep, Folders::Made).unwrap();
        std::fs::write(dir.path().join("a"), "a file").unwrap();
        let err = check_output("-o", &deep, Folders::Made)
            .unwrap_err()
            .to_string();
        assert!(err.contains("is a file, not a folder"), "{err}");
        let err = check_output("-o", &deep, Folders::MustExist)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("-o "), "{err}");
    }

    /// A group write with [`Folders::Made`] makes the missing folders, and removes them again
    /// when a file of the group cannot be written.
    #[test]
    fn made_folders_go_when_the_write_fails() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("new/deeper/a.json");
        let b = dir.path().join("new/b.json");
        write_all_atomic(
            &[(a.clone(), b"a".to_vec()), (b.clone(), b"b".to_vec())],
            Folders::Made,
        )
        .unwrap();
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "a");
        assert_eq!(names_in(&dir.path().join("new")), ["b.json", "deeper"]);
        // A folder in the way of the second file: nothing is left of the first's new folder.
        let c = dir.path().join("other/c.json");
        let blocked = dir.path().join("new/b.json.d");
        std::fs::create_dir(&blocked).unwrap();
        let err = write_all_atomic(
            &[(c.clone(), b"c".to_vec()), (blocked.clone(), b"x".to_vec())],
            Folders::Made,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("a folder of that name is in the way"), "{err}");
        assert!(!dir.path().join("other").exists());
        assert!(blocked.is_dir());
    }
}
