//! The server's state: the project's files (open documents override the disk), the cached
//! vocabulary, and the latest analysis.
//!
//! A change to a rule file re-checks the rule texts against the cached vocabulary — no file is
//! re-read and the ontology is not re-parsed; only the changed file is parsed again, and only
//! it and the files that read what the change changed are type-checked again
//! ([`drklc::ParseCache`]). A change to an ontology file reloads the
//! vocabulary from the in-memory ontology texts.

use crate::index::{self, Occurrence};
use crate::line_index::Lines;
use drkl_vocab::Vocabulary;
use drklc::source::{FileKind, SourceFile};
use drklc::CheckOutput;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Revisions come from one counter for the whole process, so that no two texts ever share
/// one, not even across project reloads (which make a new [`World`]).
static NEXT_REVISION: AtomicU64 = AtomicU64::new(1);

fn next_revision() -> u64 {
    NEXT_REVISION.fetch_add(1, Ordering::Relaxed)
}

pub struct World {
    /// Ontology files by path, each with its line table.
    pub ontology: BTreeMap<String, SourceFile>,
    /// Rule files by path, each with its line table.
    pub rules: BTreeMap<String, SourceFile>,
    pub vocabulary: Vocabulary,
    /// Diagnostics about ontology files (from the last vocabulary load), by path.
    ontology_diagnostics: BTreeMap<String, Vec<drklc::Diagnostic>>,
    pub analysis: Option<CheckOutput>,
    /// Identifier occurrences of each rule file, from the latest analysis.
    pub occurrences: BTreeMap<String, Vec<Occurrence>>,
    /// A message about the project, shown once (no drkl.toml found, unreadable files).
    pub project_note: Option<String>,
    /// Parses of unchanged rule files, reused by the next analysis.
    parse_cache: drklc::ParseCache,
    /// The project, its folders made canonical, when a drkl.toml was found: only its files
    /// join the analysis ([`drklc::Project::includes`]).
    project: Option<drklc::Project>,
    /// The open documents that joined the analysis: canonical path → the URI the client
    /// opened it under (which may go through a symlink). Diagnostics are published, and
    /// locations answered, under that URI.
    pub open: BTreeMap<String, lsp_types::Url>,
    /// The revision of each input file's text: new whenever the text is set. A test run
    /// remembers them, and places its results only in files still at that revision.
    revisions: BTreeMap<String, u64>,
    /// The newest revision of the inputs as a whole: it moves whenever any rule or ontology
    /// text is set or a file leaves, so a test run is current while it stands still.
    inputs_revision: u64,
}

impl World {
    pub fn empty() -> Self {
        World {
            ontology: BTreeMap::new(),
            rules: BTreeMap::new(),
            vocabulary: Vocabulary::default(),
            ontology_diagnostics: BTreeMap::new(),
            analysis: None,
            occurrences: BTreeMap::new(),
            project_note: None,
            parse_cache: drklc::ParseCache::default(),
            project: None,
            open: BTreeMap::new(),
            revisions: BTreeMap::new(),
            inputs_revision: 0,
        }
    }

    /// Loads the project whose drkl.toml is at or above `root`.
    pub fn load(root: &Path) -> Self {
        let project = find_project(root).map(|p| drklc::Project::load(&p));
        World::from_project(root, project)
    }

    /// Loads the project of the drkl.toml at `config` from `text`, the client's unsaved
    /// version of that file.
    pub fn load_with_config_text(root: &Path, config: &Path, text: &str) -> Self {
        let project = drklc::Project::from_config_text(config, text);
        World::from_project(root, Some(project))
    }

    fn from_project(
        root: &Path,
        project: Option<Result<drklc::Project, drklc::ProjectError>>,
    ) -> Self {
        let mut world = World::empty();
        match project {
            Some(Ok(project)) => {
                let canonical = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or(p.clone());
                world.project = Some(drklc::Project {
                    rules: project.rules.iter().map(canonical).collect(),
                    ontology: project.ontology.as_ref().map(canonical),
                    config: project.config.as_ref().map(canonical),
                    ..project.clone()
                });
                match project.read() {
                    Ok(inputs) => {
                        let files = |inputs: Vec<(String, String)>, kind| {
                            inputs
                                .into_iter()
                                .map(|(p, t)| (abs(&p), SourceFile::new(abs(&p), t, kind)))
                                .collect()
                        };
                        world.ontology = files(inputs.ontology, FileKind::Ontology);
                        world.rules = files(inputs.rules, FileKind::Rules);
                        let paths: Vec<String> =
                            world.ontology.keys().chain(world.rules.keys()).cloned().collect();
                        for path in paths {
                            world.touch(&path);
                        }
                    }
                    Err(e) => world.project_note = Some(e.message),
                }
            }
            Some(Err(e)) => world.project_note = Some(e.message),
            None => {
                world.project_note = Some(format!(
                    "no drkl.toml found at or above {}: only open files are checked, without an ontology",
                    root.display()
                ))
            }
        }
        world.reload_vocabulary();
        world
    }

    /// Whether a document at `path` (canonical) belongs to the analysis: one of the project's
    /// files, as `drklc check` would read them. Without a project, any `.drkl` or `.ofn` file
    /// is checked on its own.
    pub fn accepts(&self, path: &Path) -> bool {
        match &self.project {
            Some(project) => project.includes(path),
            None => path.extension().is_some_and(|e| e == "drkl" || e == "ofn"),
        }
    }

    /// Whether a drkl.toml was found (and so files on disk belong to the analysis).
    pub fn has_project(&self) -> bool {
        self.project.is_some()
    }

    /// The project, when a drkl.toml was found.
    pub fn project(&self) -> Option<&drklc::Project> {
        self.project.as_ref()
    }

    /// The project's drkl.toml (canonical), if one was found.
    pub fn config(&self) -> Option<&Path> {
        self.project.as_ref()?.config.as_deref()
    }

    /// The URI to answer with for a file: the client's own for an open document, else the
    /// file's.
    pub fn uri(&self, path: &str) -> Option<lsp_types::Url> {
        match self.open.get(path) {
            Some(uri) => Some(uri.clone()),
            None => lsp_types::Url::from_file_path(path).ok(),
        }
    }

    /// Takes a file out of the analysis (a closed document that is not on disk).
    pub fn remove(&mut self, path: &str) {
        if self.ontology.remove(path).is_some() {
            self.reload_vocabulary();
        }
        self.rules.remove(path);
        self.revisions.remove(path);
        self.inputs_revision = next_revision();
    }

    /// Gives `path`'s text a new revision (and so the inputs too).
    fn touch(&mut self, path: &str) {
        let revision = next_revision();
        self.revisions.insert(path.to_string(), revision);
        self.inputs_revision = revision;
    }

    /// The parses of the latest analysis, for a check of the same texts on another thread
    /// (a test run) to reuse.
    pub fn parses(&self) -> drklc::ParseCache {
        self.parse_cache.clone()
    }

    /// The revision of an input file's current text.
    pub fn revision(&self, path: &str) -> Option<u64> {
        self.revisions.get(path).copied()
    }

    /// The revision of all the inputs together (see [`World::revision`]).
    pub fn inputs_revision(&self) -> u64 {
        self.inputs_revision
    }

    /// The revision of every input file.
    pub fn revisions(&self) -> &BTreeMap<String, u64> {
        &self.revisions
    }

    /// Whether the ontology or the latest analysis of the rules has an error: the rule base
    /// then has no meaning to test, as `drklc test` refuses it.
    pub fn has_errors(&self) -> bool {
        self.ontology_diagnostics
            .values()
            .flatten()
            .any(|d| d.is_error())
            || self.analysis.as_ref().is_some_and(|a| a.has_errors())
    }

    /// The positions of a file's current text.
    pub fn lines(&self, path: &str) -> Option<Lines<'_>> {
        self.file(path).map(Lines::new)
    }

    /// The range of a byte span in a file's current text, or `Range::default()` for a file
    /// that is not there.
    pub fn range(&self, path: &str, start: usize, end: usize) -> lsp_types::Range {
        self.lines(path)
            .map_or_else(lsp_types::Range::default, |l| l.range(start, end))
    }

    pub fn is_ontology(path: &str) -> bool {
        path.ends_with(".ofn")
    }

    /// Sets a file's text (open or changed document).
    pub fn set_text(&mut self, path: &str, text: String) {
        if self.text(path) != Some(text.as_str()) {
            // The same text (a file opened as it is on disk) keeps its revision, and so the
            // test results placed in it.
            self.touch(path);
        }
        if Self::is_ontology(path) {
            let file = SourceFile::new(path.to_string(), text, FileKind::Ontology);
            self.ontology.insert(path.to_string(), file);
            self.reload_vocabulary();
        } else {
            let file = SourceFile::new(path.to_string(), text, FileKind::Rules);
            self.rules.insert(path.to_string(), file);
        }
    }

    fn file(&self, path: &str) -> Option<&SourceFile> {
        self.rules.get(path).or_else(|| self.ontology.get(path))
    }

    pub fn text(&self, path: &str) -> Option<&str> {
        self.file(path).map(|f| f.text.as_str())
    }

    fn reload_vocabulary(&mut self) {
        let ontology: Vec<(String, String)> = self
            .ontology
            .iter()
            .map(|(p, f)| (p.clone(), f.text.clone()))
            .collect();
        let out = drklc::check_sources(&ontology, &[]);
        self.ontology_diagnostics.clear();
        for d in &out.diagnostics {
            let path = d
                .primary
                .as_ref()
                .map(|l| out.sources.get(l.file).path.clone())
                .unwrap_or_default();
            self.ontology_diagnostics
                .entry(path)
                .or_default()
                .push(d.clone());
        }
        self.vocabulary = out.vocabulary;
        // Checked against the old vocabulary; `analyse` must not take that one back.
        self.analysis = None;
    }

    /// Re-checks every rule text against the cached vocabulary.
    /// Drops the analysis and what was made from it, after a failed one: requests then
    /// answer from no analysis rather than from one of other texts.
    pub fn forget_analysis(&mut self) {
        self.analysis = None;
        self.occurrences.clear();
        self.parse_cache = drklc::ParseCache::default();
    }

    pub fn analyse(&mut self) {
        let rules: Vec<(String, String)> = self
            .rules
            .iter()
            .map(|(p, f)| (p.clone(), f.text.clone()))
            .collect();
        // The last analysis holds a copy of the current vocabulary (a reload drops it): take
        // that back rather than cloning the vocabulary on every change.
        let vocabulary = match self.analysis.take() {
            Some(previous) => previous.vocabulary,
            None => self.vocabulary.clone(),
        };
        let out = drklc::check_rules_cached(vocabulary, &rules, &mut self.parse_cache);
        self.occurrences = out
            .files
            .iter()
            .map(|f| {
                (
                    out.sources.get(f.file).path.clone(),
                    index::occurrences(&f.parsed.ast),
                )
            })
            .collect();
        self.analysis = Some(out);
    }

    /// Diagnostics per file path (every rule and ontology file present, empty lists included,
    /// so that fixed files get cleared).
    pub fn diagnostics_by_file(&self) -> BTreeMap<String, Vec<(drklc::Diagnostic, String)>> {
        let mut map: BTreeMap<String, Vec<(drklc::Diagnostic, String)>> = BTreeMap::new();
        for (path, text) in self.rules.iter().chain(self.ontology.iter()) {
            let _ = text;
            map.entry(path.clone()).or_default();
        }
        for (path, diags) in &self.ontology_diagnostics {
            for d in diags {
                map.entry(path.clone())
                    .or_default()
                    .push((d.clone(), path.clone()));
            }
        }
        if let Some(out) = &self.analysis {
            for d in &out.diagnostics {
                let path = match &d.primary {
                    Some(l) => out.sources.get(l.file).path.clone(),
                    None => continue,
                };
                map.entry(path.clone()).or_default().push((d.clone(), path));
            }
        }
        map
    }
}

fn abs(p: &str) -> String {
    std::fs::canonicalize(p).map_or_else(|_| p.to_string(), |pb| pb.display().to_string())
}

/// The drkl.toml at or above `start`.
pub fn find_project(start: &Path) -> Option<PathBuf> {
    let mut dir = if start.is_file() {
        start.parent()?.to_path_buf()
    } else {
        start.to_path_buf()
    };
    loop {
        let candidate = dir.join("drkl.toml");
        if candidate.is_file() {
            return Some(candidate);
        }
        if !dir.pop() {
            return None;
        }
    }
}
