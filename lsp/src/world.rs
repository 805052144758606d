//! The server's state: the project's files (open documents override the disk), the cached
//! vocabulary, and the latest analysis.
//!
//! A change to a rule file re-checks the rule texts against the cached vocabulary — no file is
//! re-read and the ontology is not re-parsed. A change to an ontology file reloads the
//! vocabulary from the in-memory ontology texts.

use crate::index::{self, Occurrence};
use crate::line_index::LineIndex;
use drkl_vocab::Vocabulary;
use drklc::CheckOutput;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub struct World {
    /// Ontology files by path.
    pub ontology: BTreeMap<String, String>,
    /// Rule files by path.
    pub rules: BTreeMap<String, String>,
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
    /// The line index of every text above, rebuilt when the text changes.
    line_indexes: BTreeMap<String, LineIndex>,
    /// The project, its folders made canonical, when a drkl.toml was found: only its files
    /// join the analysis ([`drklc::Project::includes`]).
    project: Option<drklc::Project>,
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
            line_indexes: BTreeMap::new(),
            project: None,
        }
    }

    /// Loads the project whose drkl.toml is at or above `root`.
    pub fn load(root: &Path) -> Self {
        let mut world = World::empty();
        match find_project(root).map(|p| drklc::Project::load(&p)) {
            Some(Ok(project)) => {
                let canonical = |p: &PathBuf| std::fs::canonicalize(p).unwrap_or(p.clone());
                world.project = Some(drklc::Project {
                    rules: project.rules.iter().map(canonical).collect(),
                    ontology: project.ontology.as_ref().map(canonical),
                    ..project.clone()
                });
                match project.read() {
                    Ok(inputs) => {
                        world.ontology =
                            inputs.ontology.into_iter().map(|(p, t)| (abs(&p), t)).collect();
                        world.rules = inputs.rules.into_iter().map(|(p, t)| (abs(&p), t)).collect();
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
        world.line_indexes = world
            .rules
            .iter()
            .chain(world.ontology.iter())
            .map(|(p, t)| (p.clone(), LineIndex::new(t)))
            .collect();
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

    /// Takes a file out of the analysis (a closed document that is not on disk).
    pub fn remove(&mut self, path: &str) {
        self.line_indexes.remove(path);
        if self.ontology.remove(path).is_some() {
            self.reload_vocabulary();
        }
        self.rules.remove(path);
    }

    /// The line index of a file's current text.
    pub fn line_index(&self, path: &str) -> Option<&LineIndex> {
        self.line_indexes.get(path)
    }

    /// The range of a byte span in a file's current text, or `Range::default()` for a file
    /// that is not there.
    pub fn range(&self, path: &str, start: usize, end: usize) -> lsp_types::Range {
        match (self.text(path), self.line_index(path)) {
            (Some(text), Some(index)) => index.range(text, start, end),
            _ => lsp_types::Range::default(),
        }
    }

    pub fn is_ontology(path: &str) -> bool {
        path.ends_with(".ofn")
    }

    /// Sets a file's text (open or changed document).
    pub fn set_text(&mut self, path: &str, text: String) {
        self.line_indexes
            .insert(path.to_string(), LineIndex::new(&text));
        if Self::is_ontology(path) {
            self.ontology.insert(path.to_string(), text);
            self.reload_vocabulary();
        } else {
            self.rules.insert(path.to_string(), text);
        }
    }

    pub fn text(&self, path: &str) -> Option<&str> {
        self.rules
            .get(path)
            .or_else(|| self.ontology.get(path))
            .map(String::as_str)
    }

    fn reload_vocabulary(&mut self) {
        let ontology: Vec<(String, String)> = self
            .ontology
            .iter()
            .map(|(p, t)| (p.clone(), t.clone()))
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
            .map(|(p, t)| (p.clone(), t.clone()))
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
