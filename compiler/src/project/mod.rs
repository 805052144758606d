//! The project: `drkl.toml`, the files it names, and the driver that runs every stage.

pub mod descriptions;
pub mod driver;
pub mod statistics;

use serde::Deserialize;
use std::path::{Path, PathBuf};

pub const PROJECT_FILE: &str = "drkl.toml";

/// A usage or I/O problem (exit status 2), as opposed to a diagnostic about the sources.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ProjectError {
    pub message: String,
}

impl std::fmt::Display for ProjectError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ProjectError {}

fn err(message: impl Into<String>) -> ProjectError {
    ProjectError {
        message: message.into(),
    }
}

#[derive(Debug, Deserialize)]
struct ConfigFile {
    project: ProjectSection,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ProjectSection {
    name: Option<String>,
    ontology: Option<String>,
    rules: Option<String>,
    descriptions: Option<String>,
    /// Measured predicate sizes for the join planner (`drkl statistics` writes the file).
    statistics: Option<String>,
}

/// Where a rule base's files are.
#[derive(Debug, Clone, PartialEq)]
pub struct Project {
    /// The folder of `drkl.toml` (or the checked path's folder when there is none).
    pub root: PathBuf,
    pub name: String,
    /// The `drkl.toml` in force, if any.
    pub config: Option<PathBuf>,
    /// Folder of `*.ofn` files (every one is loaded), if any.
    pub ontology: Option<PathBuf>,
    /// Rule files or folders (searched recursively for `*.drkl`).
    pub rules: Vec<PathBuf>,
    pub descriptions: Option<PathBuf>,
    /// The join planner's statistics file, if the project names one.
    pub statistics: Option<PathBuf>,
}

/// The texts of a project, read: `(path, text)` pairs in a fixed order.
#[derive(Debug, Clone, Default)]
pub struct Inputs {
    pub ontology: Vec<(String, String)>,
    pub rules: Vec<(String, String)>,
    /// The statistics file, `(path, text)`.
    pub statistics: Option<(String, String)>,
}

impl Project {
    /// Opens a project from a `drkl.toml`, a folder holding one, or a rule folder or file
    /// (then the nearest `drkl.toml` above it supplies the ontology).
    pub fn load(path: impl AsRef<Path>) -> Result<Project, ProjectError> {
        let path = path.as_ref();
        if !path.exists() {
            return Err(err(format!("`{}` does not exist", path.display())));
        }
        if path.is_file() && path.extension().is_some_and(|e| e == "toml") {
            return Self::from_config(path);
        }
        if path.is_dir() && path.join(PROJECT_FILE).is_file() {
            return Self::from_config(&path.join(PROJECT_FILE));
        }
        // A rule folder or file inside a project: take the ontology from the project.
        let start = if path.is_dir() {
            path.to_path_buf()
        } else {
            path.parent().map(Path::to_path_buf).unwrap_or_default()
        };
        if let Some(config) = find_config_above(&start) {
            let mut p = Self::from_config(&config)?;
            p.rules = vec![path.to_path_buf()];
            return Ok(p);
        }
        Ok(Project {
            root: start.clone(),
            name: String::new(),
            config: None,
            ontology: Some(start.join("ontology")).filter(|o| o.is_dir()),
            rules: vec![path.to_path_buf()],
            descriptions: None,
            statistics: None,
        })
    }

    fn from_config(path: &Path) -> Result<Project, ProjectError> {
        let text = read_text(path)?;
        Self::from_config_text(path, &text)
    }

    /// Opens the project of the `drkl.toml` at `path` from `text`, its contents: an editor's
    /// unsaved version of the file. Paths in it are relative to `path`'s folder, as on disk.
    pub fn from_config_text(path: &Path, text: &str) -> Result<Project, ProjectError> {
        let cfg: ConfigFile = toml::from_str(text).map_err(|e| {
            err(format!(
                "`{}` is not a valid project file: {e}",
                path.display()
            ))
        })?;
        let root = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let join = |p: &str| {
            if root.as_os_str().is_empty() {
                PathBuf::from(p)
            } else {
                root.join(p)
            }
        };
        let p = cfg.project;
        Ok(Project {
            name: p.name.unwrap_or_default(),
            config: Some(path.to_path_buf()),
            ontology: Some(join(p.ontology.as_deref().unwrap_or("ontology"))),
            rules: vec![join(p.rules.as_deref().unwrap_or("rules-src"))],
            descriptions: Some(join(p.descriptions.as_deref().unwrap_or("descriptions"))),
            statistics: p.statistics.as_deref().map(join),
            root,
        })
    }

    /// Every `*.ofn` file of the ontology folder, sorted.
    pub fn ontology_files(&self) -> Result<Vec<PathBuf>, ProjectError> {
        match &self.ontology {
            Some(dir) if dir.is_dir() => {
                let mut out = Vec::new();
                collect(dir, "ofn", false, &mut out)?;
                Ok(out)
            }
            Some(dir) => Err(err(format!(
                "ontology folder `{}` does not exist",
                dir.display()
            ))),
            None => Ok(Vec::new()),
        }
    }

    /// Every `*.drkl` file under the rule paths, sorted.
    pub fn rule_files(&self) -> Result<Vec<PathBuf>, ProjectError> {
        let mut out = Vec::new();
        for r in &self.rules {
            if r.is_file() {
                out.push(r.clone());
            } else if r.is_dir() {
                collect(r, "drkl", true, &mut out)?;
            } else {
                return Err(err(format!("rule folder `{}` does not exist", r.display())));
            }
        }
        Ok(out)
    }

    /// [`Project::rule_files`], refusing a project with none, or with a file that is not a
    /// rule file (a path given straight to a `.json`): checking it would find nothing and
    /// look clean. `given` is the path the user passed, for the message.
    pub fn rule_files_checked(&self, given: &Path) -> Result<Vec<PathBuf>, ProjectError> {
        let files = self.rule_files()?;
        if let Some(other) = files
            .iter()
            .find(|f| f.extension().is_none_or(|x| x != "drkl"))
        {
            return Err(err(format!(
                "`{}` is not a rule file (*.drkl)",
                other.display()
            )));
        }
        if files.is_empty() {
            let folders: Vec<String> = self
                .rules
                .iter()
                .map(|r| format!("`{}`", r.display()))
                .collect();
            let of = match &self.config {
                Some(c) if self.rules.iter().all(|r| r != given) => {
                    format!(" (the rule folder of `{}`)", c.display())
                }
                _ => String::new(),
            };
            return Err(err(format!(
                "no rule files: {}{of} holds no .drkl file (subfolders included)",
                folders.join(", ")
            )));
        }
        Ok(files)
    }

    /// Whether `path` is one of the project's source files by the rules [`Project::rule_files`]
    /// and [`Project::ontology_files`] follow (rule folders searched recursively, the ontology
    /// folder not), whether or not it exists yet.
    pub fn includes(&self, path: &Path) -> bool {
        let has = |ext: &str| path.extension().is_some_and(|x| x == ext);
        let rule = has("drkl")
            && self
                .rules
                .iter()
                .any(|r| path == r.as_path() || (r.is_dir() && path.starts_with(r)));
        let ontology = has("ofn")
            && self
                .ontology
                .as_ref()
                .is_some_and(|o| path.parent() == Some(o.as_path()));
        rule || ontology
    }

    /// Reads every file of the project.
    pub fn read(&self) -> Result<Inputs, ProjectError> {
        let read = |p: &PathBuf| read_text(p).map(|t| (display(p), t));
        Ok(Inputs {
            ontology: self
                .ontology_files()?
                .iter()
                .map(read)
                .collect::<Result<_, _>>()?,
            rules: self
                .rule_files()?
                .iter()
                .map(read)
                .collect::<Result<_, _>>()?,
            statistics: self.statistics.as_ref().map(read).transpose()?,
        })
    }
}

/// The nearest `drkl.toml` in `start` or a folder above it, as a path relative to the working
/// directory when it lies below it.
fn find_config_above(start: &Path) -> Option<PathBuf> {
    let start_abs = std::fs::canonicalize(if start.as_os_str().is_empty() {
        Path::new(".")
    } else {
        start
    })
    .ok()?;
    let cwd = std::env::current_dir()
        .ok()
        .and_then(|c| std::fs::canonicalize(c).ok());
    for dir in start_abs.ancestors() {
        let candidate = dir.join(PROJECT_FILE);
        if candidate.is_file() {
            if let Some(rel) = cwd.as_ref().and_then(|c| dir.strip_prefix(c).ok()) {
                return Some(rel.join(PROJECT_FILE));
            }
            return Some(candidate);
        }
    }
    None
}

/// A path as users see it: without a leading `./`.
/// A project file's text. A file that is not UTF-8 (saved in Latin-1 or UTF-16, or not text at
/// all) is named with the line and column of its first bad byte and how to fix it, where the
/// standard library says only "stream did not contain valid UTF-8".
fn read_text(path: &Path) -> Result<String, ProjectError> {
    let bytes =
        std::fs::read(path).map_err(|e| err(format!("cannot read `{}`: {e}", path.display())))?;
    String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = 1 + good.iter().filter(|&&b| b == b'\n').count();
        let line_start = good.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        // Characters, not bytes, as an editor counts columns.
        let column = 1 + String::from_utf8_lossy(&good[line_start..]).chars().count();
        let byte = e.as_bytes()[good.len()];
        err(format!(
            "cannot read `{}`: it is not UTF-8 text (byte 0x{byte:02X} at line {line}, column \
             {column}); DRKL reads UTF-8 only: save the file as UTF-8",
            path.display()
        ))
    })
}

fn display(p: &Path) -> String {
    let s = p.to_string_lossy().replace('\\', "/");
    let mut s = s.as_str();
    while let Some(rest) = s.strip_prefix("./") {
        s = rest;
    }
    s.to_string()
}

fn collect(
    dir: &Path,
    ext: &str,
    recursive: bool,
    out: &mut Vec<PathBuf>,
) -> Result<(), ProjectError> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| err(format!("cannot read folder `{}`: {e}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        if p.is_dir() {
            if recursive {
                collect(&p, ext, recursive, out)?;
            }
        } else if p.extension().is_some_and(|e| e == ext) {
            out.push(p);
        }
    }
    Ok(())
}

#[cfg(test)]
mod includes_tests {
    use super::*;

    /// The files `includes` accepts are the ones `rule_files` and `ontology_files` read:
    /// rule folders recursively, the ontology folder alone, by extension.
    #[test]
    fn includes_follows_the_files_the_project_reads() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
        let project = Project::load(&root).unwrap();
        for f in project
            .rule_files()
            .unwrap()
            .iter()
            .chain(&project.ontology_files().unwrap())
        {
            assert!(project.includes(f), "{}", f.display());
        }
        let rules = &project.rules[0];
        let ontology = project.ontology.clone().unwrap();
        assert!(project.includes(&rules.join("deeper/new.drkl")));
        assert!(!project.includes(&rules.join("notes.json")));
        assert!(!project.includes(&ontology.join("sub/extra.ofn")));
        assert!(!project.includes(&root.join("elsewhere.drkl")));
    }

    #[test]
    fn a_project_without_rule_files_is_refused() {
        let dir = std::env::temp_dir().join(format!("drklc-empty-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let project = Project::load(&dir).unwrap();
        let e = project.rule_files_checked(&dir).unwrap_err();
        assert!(e.message.starts_with("no rule files:"), "{}", e.message);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
