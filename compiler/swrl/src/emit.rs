//! The OWL/SWRL backend's entry points: compile a rule base into an [`OwlDoc`] and render
//! it as `drkg.ofn` (the readable golden form), `drkg.owl` (RDF/XML, for Pellet through
//! owlready2 and Protégé) and `drkg.nt` (N-Triples).

use std::path::Path;

use drkl_ir::RuleBase;
use drkl_owl::doc::OwlDoc;
use drkl_owl::{render, Format, WriteError};
use drkl_vocab::{Vocabulary, DRKG_NS};

use crate::lower::{lower_rules, ontology_items, rule_item, LowerError, SwrlRule};
use crate::names;

/// The rule base compiled for OWL: the document and the SWRL rules it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Compiled {
    pub doc: OwlDoc,
    pub rules: Vec<SwrlRule>,
}

/// The three renderings of one compiled rule base.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Emitted {
    pub ofn: String,
    pub owl: String,
    pub nt: String,
}

/// Why the backend could not produce its files.
#[derive(Debug)]
pub enum BackendError {
    Lower(LowerError),
    Write(WriteError),
    Io { path: String, error: std::io::Error },
}

impl std::fmt::Display for BackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BackendError::Lower(e) => write!(f, "cannot express {e} in SWRL"),
            BackendError::Write(e) => write!(f, "{e}"),
            BackendError::Io { path, error } => write!(f, "cannot write {path}: {error}"),
        }
    }
}

impl std::error::Error for BackendError {}

impl From<LowerError> for BackendError {
    fn from(e: LowerError) -> Self {
        BackendError::Lower(e)
    }
}

impl From<WriteError> for BackendError {
    fn from(e: WriteError) -> Self {
        BackendError::Write(e)
    }
}

/// Named prefixes only: horned-owl's RDF/XML writer emits invalid XML for an empty `:`.
fn prefixes(vocab: &Vocabulary) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = [
        ("drkg", DRKG_NS),
        ("owl", names::OWL),
        ("rdf", names::RDF),
        ("rdfs", names::RDFS),
        ("xsd", names::XSD),
        ("swrlb", names::SWRLB),
        ("var", names::VAR_NS),
    ]
    .into_iter()
    .map(|(a, b)| (a.to_string(), b.to_string()))
    .collect();
    for (name, ns) in &vocab.prefixes {
        if !name.is_empty() && !out.iter().any(|(n, i)| n == name || i == ns) {
            out.push((name.clone(), ns.clone()));
        }
    }
    out
}

/// Compile the ontology plus one SWRL rule per DSL rule.
pub fn compile(vocab: &Vocabulary, rb: &RuleBase) -> Result<Compiled, LowerError> {
    let rules = lower_rules(vocab, rb)?;
    let mut items = ontology_items(vocab, rb);
    items.extend(rules.iter().map(|r| rule_item(vocab, r)));
    let doc = OwlDoc {
        ontology_iri: names::ONTOLOGY_IRI.into(),
        prefixes: prefixes(vocab),
        items,
    };
    Ok(Compiled { doc, rules })
}

/// Render a compiled rule base in the three formats.
pub fn render_all(compiled: &Compiled) -> Result<Emitted, WriteError> {
    Ok(Emitted {
        ofn: render(&compiled.doc, Format::Functional)?,
        owl: render(&compiled.doc, Format::RdfXml)?,
        nt: render(&compiled.doc, Format::NTriples)?,
    })
}

/// Compile and render.
pub fn emit(vocab: &Vocabulary, rb: &RuleBase) -> Result<Emitted, BackendError> {
    Ok(render_all(&compile(vocab, rb)?)?)
}

/// The file names the backend writes, with their contents.
pub fn files(e: &Emitted) -> [(&'static str, &str); 3] {
    [
        ("drkg.ofn", e.ofn.as_str()),
        ("drkg.owl", e.owl.as_str()),
        ("drkg.nt", e.nt.as_str()),
    ]
}

/// Write `drkg.ofn`, `drkg.owl` and `drkg.nt` into `dir` (created if missing).
pub fn write_dir(dir: &Path, e: &Emitted) -> Result<(), BackendError> {
    std::fs::create_dir_all(dir).map_err(|error| BackendError::Io {
        path: dir.display().to_string(),
        error,
    })?;
    for (name, text) in files(e) {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|error| BackendError::Io {
            path: path.display().to_string(),
            error,
        })?;
    }
    Ok(())
}
