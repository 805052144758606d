//! `drkl eval retrieval DIR [--k 5,16] [--format text|json|csv]`: the paper's Table I — rule
//! recall and applicability of the KnowVal- and DriveReg-style baselines against the
//! SWRL-activated reference, for risk rules and for risk chains.
//!
//! Every scene's query, reference and retrievals are written as one JSON line to
//! `--per-scene FILE`, so each figure of the table can be recomputed from it.

use super::common::{at_most, AdapterArgs};
use crate::error::{CliError, CliResult};
use crate::output::{
    check_folder, check_output, emit, refuse_same_outputs, register_input, write_all_atomic,
    Folders,
};
use crate::pipeline::Pipeline;
use drkl_ir::closure::ProvenanceLevel;
use drkl_retrieval::query::vlm_describe_prompt;
use drkl_retrieval::{
    evaluate, Baselines, Pool, Retriever, SceneQuery, SceneReference, SceneRetrieval, TableRow,
};
use drkl_scene::Scene;
use drkl_vlm::backend::openai::OpenAiChat;
use drkl_vlm::backend::HttpConfig;
use drkl_vlm::bev::{scene_frames, BevStyle};
use drkl_vlm::request::VisualInput;
use drkl_vlm::{Vlm, VlmRequest};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Text,
    Json,
    Csv,
}

/// Where the baselines' scene keywords and summaries come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum QuerySourceArg {
    /// The scene's initial facts (categories, relations, current motion states).
    Structured,
    /// A VLM's description of the scene's frames (needs --vlm URL).
    Vlm,
}

#[derive(Debug, Clone, clap::Args)]
pub struct EvalRetrievalArgs {
    /// Scenes: DRKL scene files (*.json) and CommonRoad scenarios (*.xml) under this folder.
    pub dir: Option<PathBuf>,
    /// Retrieval depths (top-k), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "5,16")]
    pub k: Vec<usize>,
    /// Add this many scenes from the bundled seeded scene generator (at most 10000).
    #[arg(long, default_value_t = 0)]
    pub generate: usize,
    /// Seed of the generated scenes.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Output format: the table for people, or its rows as JSON or CSV.
    #[arg(long, value_enum, default_value = "text")]
    pub format: Format,
    /// Write the table here instead of standard output.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Write one JSON line per scene (query, reference, retrievals) here.
    #[arg(long)]
    pub per_scene: Option<PathBuf>,
    /// Write, per scene and method, the retrieved risk-rule ids (one per line) to
    /// `DIR/<scene>.<Method@k>.txt`: the input of `drkl prompt SCENE --mode retrieved --retrieved @FILE`.
    #[arg(long)]
    pub ids_dir: Option<PathBuf>,
    /// Scene keywords and summaries from structured perception (default) or from a VLM.
    #[arg(long, value_enum, default_value = "structured")]
    pub query_source: QuerySourceArg,
    /// OpenAI-compatible VLM server for `--query-source vlm` (e.g. http://127.0.0.1:8000).
    #[arg(long)]
    pub vlm: Option<String>,
    /// Model name sent with chat completions.
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Limit for one VLM request, seconds (above 0, at most 3600).
    #[arg(long, default_value_t = 120.0)]
    pub timeout_s: f64,
    /// Run this rule base through the reference interpreter instead of the generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    /// Exit 0 even when some scenes failed. A scene that cannot be read, that the adapter
    /// rejects, or that the VLM does not describe is reported (stderr, and `skipped` in the
    /// JSON) and left out of the table, and the rest go on; without this flag the command then
    /// exits 1, after writing its outputs (as `drkl batch` does).
    #[arg(long)]
    pub allow_failures: bool,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

/// The most generated scenes (`--generate`).
pub const MAX_GENERATE: usize = 10_000;

/// One scene's line in the per-scene file.
#[derive(Debug, Serialize)]
struct SceneRecord<'a> {
    scene: &'a str,
    query: &'a SceneQuery,
    reference: &'a SceneReference,
    /// `"KnowVal@5"` → what it retrieved.
    retrieved: BTreeMap<String, SceneRetrieval>,
}

/// The table with its context, as `--format json` prints it.
#[derive(Debug, Serialize)]
pub struct Table {
    pub scenes: usize,
    pub scenes_with_risk: usize,
    pub skipped: Vec<String>,
    /// Where scene keywords and summaries came from.
    pub query_source: &'static str,
    pub rows: Vec<TableRow>,
}

/// Named scenes, and the files that could not be read (with why).
type Loaded = (Vec<(String, Scene)>, Vec<String>);

fn load_scenes(a: &EvalRetrievalArgs) -> CliResult<Loaded> {
    let mut scenes = Vec::new();
    let mut skipped = Vec::new();
    if let Some(dir) = &a.dir {
        let mut files = Vec::new();
        for ext in ["json", "xml"] {
            files.extend(
                drkl_planner::data::files_with_extension(dir, ext)
                    .map_err(|e| CliError::msg(format!("{}: {e}", dir.display())))?,
            );
        }
        // Expectation sidecars of the example scenes are not scenes.
        files.retain(|f| !drkl_scene::is_sidecar(f));
        files.sort();
        for f in files {
            let name = f.display().to_string();
            register_input(&f);
            match read_any(&f) {
                Ok(s) => scenes.push((name, s)),
                Err(e) => skipped.push(named(&name, e)),
            }
        }
    }
    if a.generate > 0 {
        let generated = drkl_planner::synth::generate_set(a.seed, a.generate)?;
        for (i, s) in generated.into_iter().enumerate() {
            scenes.push((format!("generated:{}:{i}", a.seed), s));
        }
    }
    Ok((scenes, skipped))
}

fn read_any(path: &Path) -> Result<Scene, String> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
    {
        drkl_planner::data::read_commonroad_file(path).map_err(|e| e.to_string())
    } else {
        drkl_scene::read_scene(path).map_err(|e| e.to_string())
    }
}

/// The VLM that describes scenes for `--query-source vlm`; `None` for structured perception.
fn describer(a: &EvalRetrievalArgs) -> CliResult<Option<OpenAiChat>> {
    match (a.query_source, &a.vlm) {
        (QuerySourceArg::Structured, _) => Ok(None),
        (QuerySourceArg::Vlm, None) => Err(CliError::msg(
            "--query-source vlm needs --vlm URL (an OpenAI-compatible server)",
        )),
        (QuerySourceArg::Vlm, Some(url)) => {
            drkl_vlm::cli::check_timeout("--timeout-s", a.timeout_s).map_err(CliError::Message)?;
            let config = HttpConfig {
                model: a.model.clone(),
                timeout: Duration::from_secs_f64(a.timeout_s),
                ..HttpConfig::new(url.clone())
            };
            OpenAiChat::new(config)
                .map(Some)
                .map_err(|e| CliError::msg(e.to_string()))
        }
    }
}

/// Asks the VLM to describe a scene's frames and reads its keywords and summary.
fn vlm_query(vlm: &OpenAiChat, name: &str, scene: &Scene) -> Result<SceneQuery, String> {
    let frames = scene_frames(scene, BevStyle::default())?;
    let request = VlmRequest {
        id: scene.id.clone(),
        prompt: vlm_describe_prompt(&VisualInput::of(&frames).describe()),
        frames,
        prompt_version: None,
    };
    let reply = vlm
        .generate(&request)
        .map_err(|e| format!("{}: {e}", vlm.describe()))?;
    SceneQuery::from_vlm_answer(&reply.text).map_err(|e| format!("{name}: {e}"))
}

pub fn run(a: EvalRetrievalArgs) -> CliResult {
    if a.k.is_empty() || a.k.contains(&0) {
        return Err(CliError::msg(
            "--k: give one or more depths above 0, e.g. --k 5,16",
        ));
    }
    // A depth given twice would be one table row twice (and, keyed by depth, mixed up).
    if let Some((_, k)) = a.k.iter().enumerate().find(|(i, k)| a.k[..*i].contains(k)) {
        return Err(CliError::msg(format!(
            "--k {}: depth {k} is given twice; give each depth once, e.g. --k 5,16",
            a.k.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(",")
        )));
    }
    at_most(
        "--generate",
        a.generate,
        MAX_GENERATE,
        "scenes",
        "they are all held in memory",
    )?;
    // The output locations are checked before the scenes are read and reasoned over.
    if let Some(dir) = &a.ids_dir {
        check_folder("--ids-dir", dir)?;
    }
    let files: Vec<(&str, &Path)> = [("-o", &a.output), ("--per-scene", &a.per_scene)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    refuse_same_outputs(&files)?;
    let vlm = describer(&a)?;
    let mut pipeline = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut pipeline)?;
    let (scenes, mut skipped) = load_scenes(&a)?;
    // The scene files are inputs now, so an output that is one of them is refused here.
    for (flag, path) in &files {
        check_output(flag, path, Folders::MustExist)?;
    }
    let attempted = scenes.len() + skipped.len();
    if scenes.is_empty() && !skipped.is_empty() {
        return Err(CliError::msg(format!(
            "none of the {} scene file(s) could be read:\n  {}",
            skipped.len(),
            skipped.join("\n").replace('\n', "\n  ")
        )));
    }
    if scenes.is_empty() {
        return Err(CliError::msg(
            "no scenes: give a folder of scenes (*.json, *.xml) and/or --generate N",
        ));
    }
    let rb = pipeline.rule_base();
    let baselines = Baselines::new(rb);
    let methods: [&dyn Retriever; 2] = [&baselines.knowval, &baselines.drivereg];

    let mut references = Vec::new();
    let mut retrievals: BTreeMap<String, Vec<SceneRetrieval>> = BTreeMap::new();
    let mut lines = String::new();
    let mut id_files: Vec<(PathBuf, String)> = Vec::new();
    for (name, scene) in &scenes {
        let facts = match pipeline.facts(scene, name) {
            Ok((_, ir, _)) => ir,
            Err(e) => {
                skipped.push(named(name, e));
                continue;
            }
        };
        // Chains need every derivation, not only the rules per fact.
        let closure = pipeline.closure(&facts, ProvenanceLevel::Full)?;
        let reference = SceneReference::from_closure(rb, &closure);
        let query = match &vlm {
            None => SceneQuery::from_facts(rb, &facts),
            Some(v) => match vlm_query(v, name, scene) {
                Ok(q) => q,
                Err(e) => {
                    skipped.push(named(name, e));
                    continue;
                }
            },
        };
        let mut record = SceneRecord {
            scene: name,
            query: &query,
            reference: &reference,
            retrieved: BTreeMap::new(),
        };
        for &k in &a.k {
            for m in methods {
                let got = SceneRetrieval {
                    risk_rules: m.retrieve(&query, k, Pool::RiskRules),
                    chain_rules: m.retrieve(&query, k, Pool::AllRules),
                };
                let key = format!("{}@{k}", m.name());
                if let Some(dir) = &a.ids_dir {
                    let file = dir.join(format!("{}.{key}.txt", file_stem(name)));
                    id_files.push((
                        file,
                        got.risk_rules.iter().map(|r| format!("{r}\n")).collect(),
                    ));
                }
                record.retrieved.insert(key, got);
            }
        }
        // One retrieval per method and depth for every scene, so that `retrievals[key][i]`
        // stays the scene of `references[i]` (pushing per depth given would misalign a depth
        // given twice).
        for (key, got) in &record.retrieved {
            retrievals.entry(key.clone()).or_default().push(got.clone());
        }
        lines.push_str(&serde_json::to_string(&record).map_err(|e| CliError::msg(e.to_string()))?);
        lines.push('\n');
        references.push(reference);
    }
    let mut rows = Vec::new();
    for &k in &a.k {
        for m in methods {
            let key = format!("{}@{k}", m.name());
            let row = evaluate(
                &format!("{} top-{k}", m.name()),
                &retrievals[&key],
                &references,
            );
            rows.push(row);
        }
    }
    // The SWRL-activated row: the reference retrieved as such (100 % by construction).
    let activated: Vec<SceneRetrieval> = references
        .iter()
        .map(|r| SceneRetrieval {
            risk_rules: r.risk_rules.iter().cloned().collect(),
            chain_rules: r.chain_rules.iter().cloned().collect(),
        })
        .collect();
    rows.push(evaluate("SWRL-activated", &activated, &references));

    let table = Table {
        scenes: references.len(),
        scenes_with_risk: references
            .iter()
            .filter(|r| !r.risk_rules.is_empty())
            .count(),
        skipped,
        query_source: match a.query_source {
            QuerySourceArg::Structured => {
                "structured perception (the scene's initial facts: categories, relations, current motion states)"
            }
            QuerySourceArg::Vlm => "a VLM's description of the scene's frames",
        },
        rows,
    };
    // The table, the per-scene lines and the id files together or not at all (the --ids-dir
    // folder made if missing).
    let text = render(&table, a.format);
    let mut outputs: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    if let Some(path) = &a.output {
        outputs.push((path.clone(), text.clone().into_bytes()));
    }
    if let Some(path) = &a.per_scene {
        outputs.push((path.clone(), lines.into_bytes()));
    }
    outputs.extend(id_files.into_iter().map(|(f, ids)| (f, ids.into_bytes())));
    write_all_atomic(&outputs, Folders::Made)?;
    if a.output.is_none() {
        emit(None, &text)?;
    }
    let what = if a.allow_failures {
        "warning: skipped"
    } else {
        "failed:"
    };
    for s in &table.skipped {
        eprintln!("{what} {}", s.replace('\n', "\n  "));
    }
    if table.skipped.is_empty() || a.allow_failures {
        return Ok(());
    }
    Err(CliError::msg(format!(
        "{} of {attempted} scene(s) failed (listed above) and are left out of the table; fix or \
         remove them, or pass --allow-failures to exit 0 with the rest scored",
        table.skipped.len()
    )))
}

/// A failure of the scene `name`, named once (the scene crate's errors name the file already).
fn named(name: &str, e: impl std::fmt::Display) -> String {
    let e = e.to_string();
    if e.starts_with(name) {
        e
    } else {
        format!("{name}: {e}")
    }
}

/// A scene's name as a file name: the file stem for scene files, `generated-7-3` for generated.
fn file_stem(name: &str) -> String {
    let stem = Path::new(name)
        .file_stem()
        .map_or_else(|| name.to_string(), |s| s.to_string_lossy().into_owned());
    stem.chars()
        .map(|c| {
            if c.is_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "—".to_string(), |v| format!("{:.2}", v * 100.0))
}

pub fn render(t: &Table, format: Format) -> String {
    match format {
        Format::Json => serde_json::to_string_pretty(t).unwrap_or_default() + "\n",
        Format::Csv => {
            let mut s = String::from("method,risk_rule_recall,risk_rule_applicability,chain_recall,chain_applicability\n");
            for r in &t.rows {
                s.push_str(&format!(
                    "{},{},{},{},{}\n",
                    r.method,
                    pct(r.risk_rules.recall),
                    pct(r.risk_rules.applicability),
                    pct(r.risk_chains.recall),
                    pct(r.risk_chains.applicability)
                ));
            }
            s
        }
        Format::Text => {
            let mut s = format!(
                "Rule recall and applicability against SWRL-derived scene references (%)\n\
                 {} scenes, {} with an inferred risk; scene keywords from {}\n\n",
                t.scenes, t.scenes_with_risk, t.query_source
            );
            s.push_str(&format!(
                "{:<18} {:>12} {:>10} {:>12} {:>10}\n",
                "method", "rules recall", "appl.", "chain recall", "appl."
            ));
            for r in &t.rows {
                s.push_str(&format!(
                    "{:<18} {:>12} {:>10} {:>12} {:>10}\n",
                    r.method,
                    pct(r.risk_rules.recall),
                    pct(r.risk_rules.applicability),
                    pct(r.risk_chains.recall),
                    pct(r.risk_chains.applicability)
                ));
            }
            s
        }
    }
}
