//! The input of the Pellet conformance harness (`tools/conformance/pellet_check.py`): the
//! emitted ontology with `heads.json` (which rules conclude each class or property), and one
//! folder per case with the case's initial facts (`facts.nt`), its native closure
//! (`closure.jsonl`), the rules behind each closure assertion (`derivations.json`) and what
//! the case is (`case.json`). Both writers of cases use it: `drkl conformance` (scenes through
//! the runtime's adapter and engine) and the `conformance_cases` example (the rule base's test
//! blocks through the reference interpreter).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use drkl_ir::{Fact, RuleBase, Value};
use drkl_owl::doc::SwrlAtom;
use drkl_vocab::Vocabulary;

use crate::emit::{files, render_all, BackendError, Compiled};
use crate::facts::{closure_to_jsonl, facts_to_ntriples, FactError, SceneIris};
use crate::names::scene_namespace;

/// Why a case or the ontology could not be written.
#[derive(Debug)]
pub enum CaseError {
    Backend(BackendError),
    Fact(FactError),
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
}

impl std::fmt::Display for CaseError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CaseError::Backend(e) => write!(f, "{e}"),
            CaseError::Fact(e) => write!(f, "{e}"),
            CaseError::Io { path, error } => write!(f, "cannot write {}: {error}", path.display()),
        }
    }
}

impl std::error::Error for CaseError {}

impl From<BackendError> for CaseError {
    fn from(e: BackendError) -> Self {
        CaseError::Backend(e)
    }
}

impl From<FactError> for CaseError {
    fn from(e: FactError) -> Self {
        CaseError::Fact(e)
    }
}

/// One case: a scene's initial facts and its native closure, each closure fact with the
/// names of the rules that derive it (an asserted fact has none).
pub struct Case<'a> {
    /// The case's folder name under `cases/`.
    pub name: String,
    /// The scene id, which names the scene's IRIs ([`scene_namespace`]).
    pub scene: String,
    /// Where the case came from, for people.
    pub source: String,
    pub facts: &'a [Fact],
    pub closure: &'a [(Fact, Vec<String>)],
    pub consistent: bool,
    /// The native closure's time, µs.
    pub native_us: f64,
    /// What computed the closure.
    pub native_engine: String,
}

/// A file of the harness's input: its path relative to the folder it goes in, and its text.
pub type HarnessFile = (PathBuf, String);

fn write_files(dir: &Path, files: &[HarnessFile]) -> Result<(), CaseError> {
    for (rel, text) in files {
        let path = dir.join(rel);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|error| CaseError::Io {
                path: parent.to_path_buf(),
                error,
            })?;
        }
        std::fs::write(&path, text).map_err(|error| CaseError::Io { path, error })?;
    }
    Ok(())
}

/// `drkg.ofn`, `drkg.owl`, `drkg.nt` and `heads.json`, rendered: the files
/// [`write_ontology`] writes, for a caller that writes them its own way (`drkl conformance`
/// writes them with its cases as one atomic group).
pub fn ontology_files(compiled: &Compiled) -> Result<Vec<HarnessFile>, CaseError> {
    let emitted = render_all(compiled).map_err(BackendError::from)?;
    let mut out: Vec<HarnessFile> = files(&emitted)
        .into_iter()
        .map(|(name, text)| (PathBuf::from(name), text.to_string()))
        .collect();
    out.push((
        PathBuf::from("heads.json"),
        serde_json::to_string_pretty(&rule_heads(compiled)).expect("plain data"),
    ));
    Ok(out)
}

/// Writes `drkg.ofn`, `drkg.owl`, `drkg.nt` and `heads.json` into `out`.
pub fn write_ontology(out: &Path, compiled: &Compiled) -> Result<(), CaseError> {
    write_files(out, &ontology_files(compiled)?)
}

/// For each class or property IRI, the ids of the rules whose head concludes it: the harness
/// names them when Pellet entails an assertion the native closure lacks.
fn rule_heads(compiled: &Compiled) -> BTreeMap<String, Vec<String>> {
    let mut heads: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for r in &compiled.rules {
        for h in &r.head {
            let key = match h {
                SwrlAtom::Class(c, _) => c.clone(),
                SwrlAtom::Object(p, ..) | SwrlAtom::Data(p, ..) => p.clone(),
                _ => continue,
            };
            let ids = heads.entry(key).or_default();
            if !ids.contains(&r.id) {
                ids.push(r.id.clone());
            }
        }
    }
    heads
}

/// Writes `case` into `cases_dir/<name>/` (created; files there are replaced).
pub fn write_case(
    cases_dir: &Path,
    vocab: &Vocabulary,
    rb: &RuleBase,
    case: &Case,
) -> Result<(), CaseError> {
    write_files(cases_dir, &case_files(vocab, rb, case)?)
}

/// The files of `case`, rendered, under `<name>/`: the files [`write_case`] writes.
pub fn case_files(
    vocab: &Vocabulary,
    rb: &RuleBase,
    case: &Case,
) -> Result<Vec<HarnessFile>, CaseError> {
    let dir = PathBuf::from(&case.name);
    let closure: Vec<Fact> = case.closure.iter().map(|(f, _)| f.clone()).collect();
    let facts = facts_to_ntriples(vocab, rb, &case.scene, case.facts)?;
    let closure = closure_to_jsonl(vocab, rb, &case.scene, &closure)?;
    // Which rules derive each assertion, for the harness's mismatch reports; the ontology's
    // axioms are one entry, since a mismatch is never explained by which axiom it was.
    let iris = SceneIris::new(vocab, rb, &case.scene);
    let mut derivations: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (f, rules) in case.closure {
        let key = serde_json::to_string(&iris.assertion(f)?).expect("plain data");
        let entry = derivations.entry(key).or_default();
        for r in rules {
            let short = if r.starts_with("axiom:") {
                "(ontology axiom)".to_string()
            } else {
                r.clone()
            };
            if !entry.contains(&short) {
                entry.push(short);
            }
        }
    }
    let meta = serde_json::json!({
        "scene": case.scene,
        "namespace": scene_namespace(&case.scene),
        "source": case.source,
        "facts": case.facts.len(),
        "individuals": individuals(case.facts).len(),
        "closure_facts": case.closure.len(),
        "consistent": case.consistent,
        "native_us": case.native_us,
        "native_engine": case.native_engine,
    });
    Ok(vec![
        (dir.join("facts.nt"), facts),
        (dir.join("closure.jsonl"), closure),
        (
            dir.join("derivations.json"),
            serde_json::to_string(&derivations).expect("plain data"),
        ),
        (
            dir.join("case.json"),
            serde_json::to_string_pretty(&meta).expect("plain data"),
        ),
    ])
}

/// The individuals the facts name.
fn individuals(facts: &[Fact]) -> BTreeSet<&str> {
    facts
        .iter()
        .flat_map(|f| &f.args)
        .filter_map(|a| match a {
            Value::Ind(n) => Some(n.as_str()),
            Value::Num(_) => None,
        })
        .collect()
}
