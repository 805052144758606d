//! `drkl conformance SCENES… -o DIR`: checks the native closure of scenes against Pellet.
//!
//! Each scene goes through the runtime's own path (adapter g, then the generated reasoner or
//! `--rules`' interpreter) and is written as a case of the Pellet harness
//! (`drkl_swrl::conformance`): its initial facts as N-Triples and its closure as JSON lines,
//! beside the emitted `drkg.owl`. Then `tools/conformance/pellet_check.py` loads each case
//! into Pellet (through owlready2) and compares. Pellet is Java reached through Python, so
//! the harness is run as a program; `--cases-only` writes the cases without it (the repository's
//! `tools/conformance/run.sh` adds them to the rule base's own test cases that way).

use super::common::{scene_args_files, warn_all, AdapterArgs};
use crate::error::{CliError, CliResult};
use crate::output::{check_folder, check_output, write_all_atomic, Folders};
use crate::pipeline::{build_root, Pipeline};
use drkl_ir::closure::ProvenanceLevel;
use drkl_ir::Fact;
use drkl_swrl::conformance::{case_files, ontology_files, Case};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[derive(Debug, Clone, clap::Args)]
pub struct ConformanceArgs {
    /// Scene files, or folders of them (every `*.json` scene in the folder).
    #[arg(required = true)]
    pub scenes: Vec<PathBuf>,
    /// The harness's folder (made if missing): `drkg.owl`, `drkg.nt`, `heads.json`, and
    /// `cases/scene-<file name>/` per scene, written together or not at all (a failed write
    /// leaves the folder as it was). Without --cases-only the other cases in its `cases/` are
    /// then removed, so that the check covers exactly these scenes.
    #[arg(long, short)]
    pub output: PathBuf,
    /// Run this rule base (a folder of .drkl files or a drkl.toml) through the reference
    /// interpreter instead of the built-in generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub adapter: AdapterArgs,
    /// At most this many scenes, spread evenly over the sorted list (0: every scene).
    #[arg(long, default_value_t = 0)]
    pub max: usize,
    /// Write the ontology and the cases, and leave out the Pellet check (cases already in
    /// the folder stay; those of these scenes are replaced).
    #[arg(long)]
    pub cases_only: bool,
    /// The Python that runs the harness; it needs owlready2 0.49 and Java
    /// (tools/conformance/setup.sh makes such a .venv). Default: the repository's
    /// `.venv/bin/python` when there is one, else `python3`.
    #[arg(long)]
    pub python: Option<PathBuf>,
    /// The harness script (default: the repository's tools/conformance/pellet_check.py).
    #[arg(long)]
    pub harness: Option<PathBuf>,
    /// Pellet checks this many cases, spread evenly (0: every case). Pellet takes seconds for
    /// a scene of hundreds of facts, minutes for one of thousands.
    #[arg(long, default_value_t = 0)]
    pub sample: usize,
}

/// One scene read and closed, before its case is written.
struct Closed {
    source: String,
    scene: String,
    facts: Vec<Fact>,
    derived: Vec<(Fact, Vec<String>)>,
    consistent: bool,
    native_us: f64,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "conformance",
    "Check the native closure of scenes against Pellet (OWL 2 + SWRL), case by case",
    ConformanceArgs,
    run
);

pub fn run(a: ConformanceArgs) -> CliResult {
    let out = &a.output;
    // The folder is checked before any scene is closed, as every output is.
    check_folder("-o", out)?;
    check_output("-o", &out.join("drkg.owl"), Folders::Made)?;
    let files = pick(&scene_args_files(&a.scenes)?, a.max);
    let names = case_names(&files)?;
    let mut p = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut p)?;
    if a.rules.is_none() {
        same_rules_as_built()?;
    }
    let vocab = p.vocabulary()?;
    let rb = p.rule_base();
    let engine = engine_name(a.rules.as_deref());
    // Every scene is read and closed before anything is written, so a bad scene leaves the
    // folder as it was.
    let closed = close_scenes(&p, &files)?;

    let compiled = drkl_swrl::compile(vocab, rb)
        .map_err(|e| CliError::msg(format!("the rule base cannot be written as SWRL: {e}")))?;
    let cases: Vec<Case> = names
        .iter()
        .zip(&closed)
        .map(|(name, c)| Case {
            name: name.clone(),
            scene: c.scene.clone(),
            source: c.source.clone(),
            facts: &c.facts,
            closure: &c.derived,
            consistent: c.consistent,
            native_us: c.native_us,
            native_engine: engine.clone(),
        })
        .collect();
    let harness = render_harness(out, &compiled, &cases, vocab, rb)?;
    // The ontology and every case together or not at all.
    write_all_atomic(&harness, Folders::Made)?;
    let cases_dir = out.join("cases");
    if !a.cases_only {
        remove_other_cases(&cases_dir, &names)?;
    }
    eprintln!(
        "conformance: {} ({} SWRL rules) and {} scene case(s) under {}",
        out.display(),
        compiled.rules.len(),
        files.len(),
        cases_dir.display()
    );
    if a.cases_only {
        return Ok(());
    }
    check_with_pellet(&a)
}

/// The harness's files for `out`: the ontology with `heads.json`, and each case's folder under
/// `cases/`, as `(path under out, bytes)` for [`write_all_atomic`], so that they go through the
/// invocation's output checks and the atomic group write like every other output of drkl (a
/// bad path is refused by name, and a failure leaves no half-written case).
fn render_harness(
    out: &Path,
    compiled: &drkl_swrl::Compiled,
    cases: &[Case],
    vocab: &drkl_vocab::Vocabulary,
    rb: &drkl_ir::RuleBase,
) -> CliResult<Vec<(PathBuf, Vec<u8>)>> {
    let failed =
        |e: drkl_swrl::conformance::CaseError| CliError::msg(format!("{}: {e}", out.display()));
    let mut files = ontology_files(compiled).map_err(failed)?;
    for case in cases {
        let rendered = case_files(vocab, rb, case).map_err(failed)?;
        files.extend(
            rendered
                .into_iter()
                .map(|(rel, text)| (Path::new("cases").join(rel), text)),
        );
    }
    files.sort();
    Ok(files
        .into_iter()
        .map(|(rel, text)| (out.join(rel), text.into_bytes()))
        .collect())
}

/// Removes what `cases_dir` holds besides the cases of `names`, so that the check covers
/// exactly these scenes. Done after the new cases are in place: a failed write keeps the
/// older ones.
fn remove_other_cases(cases_dir: &Path, names: &[String]) -> CliResult {
    let Ok(entries) = std::fs::read_dir(cases_dir) else {
        return Ok(());
    };
    for entry in entries.flatten() {
        if names.iter().any(|n| entry.file_name() == n.as_str()) {
            continue;
        }
        let path = entry.path();
        let removed = if path.is_dir() {
            std::fs::remove_dir_all(&path)
        } else {
            std::fs::remove_file(&path)
        };
        removed.map_err(|source| CliError::Write {
            path: path.display().to_string(),
            source,
        })?;
    }
    Ok(())
}

/// What computes the closures, for `case.json`.
fn engine_name(rules: Option<&Path>) -> String {
    let build = if cfg!(debug_assertions) {
        "debug"
    } else {
        "release"
    };
    match rules {
        Some(r) => format!(
            "drkl-ir reference interpreter over {}, {build} build",
            r.display()
        ),
        None => format!("the generated reasoner (drkl-reasoner), {build} build"),
    }
}

/// Reads each scene and closes it, keeping the rules behind each closure fact.
fn close_scenes(p: &Pipeline, files: &[PathBuf]) -> CliResult<Vec<Closed>> {
    let rb = p.rule_base();
    let mut closed = Vec::with_capacity(files.len());
    for file in files {
        let shown = file.display().to_string();
        let scene = crate::output::read_scene(file)?;
        let (_, facts, warnings) = p.facts(&scene, &shown)?;
        warn_all(&warnings);
        let start = Instant::now();
        let closure = p.closure(&facts, ProvenanceLevel::RulesPerFact)?;
        let native_us = start.elapsed().as_secs_f64() * 1e6;
        let derived: Vec<(Fact, Vec<String>)> = closure
            .facts()
            .map(|f| {
                let rules = closure.rules_for(f).into_iter();
                let rules = rules.map(|r| rb.rule(r).name.clone()).collect();
                (closure.fact(rb, f), rules)
            })
            .collect();
        closed.push(Closed {
            source: format!("scene file {shown}"),
            scene: scene.id,
            facts,
            derived,
            consistent: closure.is_consistent(),
            native_us,
        });
    }
    Ok(closed)
}

/// At most `max` of `files` (0: all), spread evenly.
fn pick(files: &[PathBuf], max: usize) -> Vec<PathBuf> {
    if max == 0 || files.len() <= max {
        return files.to_vec();
    }
    let step = files.len() as f64 / max as f64;
    (0..max)
        .map(|i| files[(i as f64 * step) as usize].clone())
        .collect()
}

/// Each scene's case folder, `scene-<file stem>`; two scenes with one stem are an error
/// before anything is written (their cases would overwrite each other).
fn case_names(files: &[PathBuf]) -> CliResult<Vec<String>> {
    let mut seen: BTreeMap<String, &Path> = BTreeMap::new();
    let mut names = Vec::with_capacity(files.len());
    for f in files {
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let name = format!("scene-{stem}");
        if let Some(first) = seen.insert(name.clone(), f) {
            return Err(CliError::msg(format!(
                "{} and {} would both be the case {name}; give scenes with different file names",
                first.display(),
                f.display()
            )));
        }
        names.push(name);
    }
    Ok(names)
}

/// The built-in reasoner was generated from the repository's rule base when `drkl` was built;
/// the ontology written for Pellet is compiled from that repository now. A rule base changed
/// since would make Pellet check other rules than the reasoner runs, so it is refused.
fn same_rules_as_built() -> CliResult {
    let root = build_root();
    let stale = |why: String| {
        CliError::msg(format!(
            "{}: {why}; rebuild drkl (cargo build -p drkl), or pass --rules {} to check the \
             rule base there through the reference interpreter",
            root.display(),
            root.display()
        ))
    };
    let project = drklc::Project::load(&root).map_err(|e| stale(format!("cannot open: {e}")))?;
    let checked = drklc::check(&project).map_err(|e| stale(format!("cannot check: {e}")))?;
    let Some(now) = checked.rule_base else {
        return Err(stale("the rule base there has errors".into()));
    };
    if without_paths(now) != without_paths(drkl_reasoner::rule_base().clone()) {
        return Err(stale(
            "the rule base there has changed since this drkl was built".into(),
        ));
    }
    Ok(())
}

/// The rule base without its tests and with its rules' file paths blank: the paths name the
/// folder the rules were read from, which differs between the build and now (and the
/// embedded rule base has no tests).
fn without_paths(mut rb: drkl_ir::RuleBase) -> drkl_ir::RuleBase {
    rb.tests.clear();
    for r in &mut rb.rules {
        match &mut r.origin {
            drkl_ir::Origin::Source { file, .. } | drkl_ir::Origin::Ontology { file, .. } => {
                file.clear()
            }
        }
    }
    rb
}

/// Runs the Pellet harness over the folder; its report goes to `report.json` there.
fn check_with_pellet(a: &ConformanceArgs) -> CliResult {
    let root = build_root();
    let harness = a
        .harness
        .clone()
        .unwrap_or_else(|| root.join("tools/conformance/pellet_check.py"));
    if !harness.is_file() {
        return Err(CliError::msg(format!(
            "{}: the Pellet harness is not there; pass --harness PATH (tools/conformance/\
             pellet_check.py in the DRKL repository), or --cases-only to write the cases alone",
            harness.display()
        )));
    }
    let python = a.python.clone().unwrap_or_else(|| {
        let venv = root.join(".venv/bin/python");
        if venv.is_file() {
            venv
        } else {
            PathBuf::from("python3")
        }
    });
    let report = a.output.join("report.json");
    let status = Command::new(&python)
        .arg(&harness)
        .arg(&a.output)
        .arg("--sample")
        .arg(a.sample.to_string())
        .arg("--report")
        .arg(&report)
        .status()
        .map_err(|e| {
            CliError::msg(format!(
                "{}: cannot run the Pellet harness: {e}; pass --python PATH (a Python with \
                 owlready2 0.49: tools/conformance/setup.sh makes one)",
                python.display()
            ))
        })?;
    match status.code() {
        Some(0) => Ok(()),
        code => Err(CliError::msg(format!(
            "conformance: the Pellet check failed ({}); its output is above, and the report \
             (when it got that far) is {}",
            code.map_or("killed by a signal".into(), |c| format!("exit status {c}")),
            report.display()
        ))),
    }
}
