//! `drkl batch DIR --out DIR`: the risk evidence of every scene of a folder, in parallel
//! (rayon) with a progress bar; bad scenes are reported and the rest go on. Ends with a
//! summary table of the risk types found and writes `summary.json` beside the evidence files.
//! `--why-not RULE` adds, per named rule, in how many scenes it fires and where it stops in
//! the others (the first condition no match passes, `drkl_ir::near_miss`), most often first.

use super::common::{at_most, scene_files, AdapterArgs};
use crate::error::{CliError, CliResult};
use crate::output::{create_folder, emit, write_atomic, WRITE_THREADS};
use crate::pipeline::Pipeline;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Debug, Clone, clap::Args)]
pub struct BatchArgs {
    /// Folder of scene files (*.json). Skipped: *.expect.json and *.evidence.json sidecars, and
    /// `summary.json`, the name batch writes its summary under (a scene of that name is
    /// skipped with a warning: rename it to process it).
    pub dir: PathBuf,
    /// Output folder for `<scene>.evidence.json` and `summary.json` (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Run this rule base (a folder of .drkl files or a drkl.toml) through the reference
    /// interpreter instead of the built-in generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    /// Exit 0 even when some scenes failed (they are still listed, in the table and in
    /// `summary.json`); without it batch exits 1 after writing every output.
    #[arg(long)]
    pub allow_failures: bool,
    /// Worker threads, 1 to 1024 (default: all cores); never more than there are scenes.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// For RULE, count the scenes it fires in and, over the others, the condition it stops at
    /// (the first of its conditions, in the order written, that no match passes), most often
    /// first; in the table and in `summary.json` (repeatable).
    #[arg(long = "why-not", value_name = "RULE")]
    pub why_not: Vec<String>,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "batch",
    "Risk evidence of every scene in a folder",
    BatchArgs,
    run
);

#[derive(Debug, Serialize)]
pub struct Summary {
    pub scenes: usize,
    pub ok: usize,
    pub failed: Vec<Failure>,
    pub seconds: f64,
    pub scenes_per_second: f64,
    /// Risk type → (scenes with it, (relation, rule) pairs).
    pub risk_types: BTreeMap<String, TypeCount>,
    /// `--why-not` rule → where it stops over the scenes.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub why_not: BTreeMap<String, RuleOutcomes>,
}

/// Over the scenes reasoned: how often a rule fires, and the conditions it stops at.
#[derive(Debug, Serialize, Default)]
pub struct RuleOutcomes {
    pub fires: usize,
    /// Condition (in the rule's terms) → scenes in which the rule stops there.
    pub stops_at: BTreeMap<String, usize>,
}

/// What one scene gives the summary.
#[derive(Debug, Default)]
struct SceneResult {
    /// The risk type of each (relation, rule) pair.
    risk_types: Vec<String>,
    /// Per `--why-not` rule: the condition it stops at, `None` where it fires.
    why_not: Vec<(String, Option<String>)>,
}

#[derive(Debug, Serialize, Default)]
pub struct TypeCount {
    pub scenes: usize,
    pub pairs: usize,
}

#[derive(Debug, Serialize)]
pub struct Failure {
    pub file: String,
    pub error: String,
}

/// The most worker threads (`--jobs`): each holds a reasoner's buffers and a 64 MiB stack.
pub const MAX_JOBS: usize = 1024;

/// The name of the summary batch writes into the output folder.
pub const SUMMARY: &str = "summary.json";

/// Whether a `summary.json` is one batch wrote (then skipping it needs no warning).
fn is_a_summary(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .is_some_and(|v| v.get("risk_types").is_some() && v.get("scenes_per_second").is_some())
}

/// How many evidence files may wait for a writer: a reasoning worker that is this far ahead
/// of the writers waits, so a slow disk bounds the memory the waiting files take.
const WRITE_QUEUE: usize = 64;

/// One evidence file for a writer: the scene's index, its path and its bytes.
type WriteJob = (usize, PathBuf, String);

/// The threads that write the evidence files (`WRITE_THREADS`), fed through a bounded queue.
/// Done by the reasoning workers, each file's sync bounded `batch` at ~240 scenes/s on one
/// worker; on threads of their own the syncs overlap the reasoning and each other.
struct Writers<'scope> {
    threads: Vec<std::thread::ScopedJoinHandle<'scope, Vec<(usize, CliResult)>>>,
}

impl<'scope> Writers<'scope> {
    /// Starts `n` writers (at least one) in `scope`; the workers send them files through the
    /// returned sender. The writers stop once every clone of it is dropped and the queue is
    /// empty.
    fn start<'env>(
        scope: &'scope std::thread::Scope<'scope, 'env>,
        n: usize,
        progress: &'scope ProgressBar,
    ) -> (Self, std::sync::mpsc::SyncSender<WriteJob>) {
        // The writers check their outputs against this run's inputs, as the workers would.
        let inputs = crate::output::Registry::current();
        let (jobs, queue) = std::sync::mpsc::sync_channel::<WriteJob>(WRITE_QUEUE);
        let queue = std::sync::Arc::new(std::sync::Mutex::new(queue));
        let threads = (0..n.max(1))
            .map(|_| {
                let inputs = inputs.clone();
                let queue = queue.clone();
                scope.spawn(move || {
                    inputs.adopt();
                    let mut done = Vec::new();
                    loop {
                        // The lock is held only while waiting for the next job, not while
                        // writing it.
                        let job = queue.lock().unwrap_or_else(|e| e.into_inner()).recv();
                        let Ok((i, path, json)) = job else { break };
                        done.push((i, write_atomic(&path, json.as_bytes())));
                        progress.inc(1);
                    }
                    done
                })
            })
            .collect();
        (Writers { threads }, jobs)
    }

    /// Waits for the writers (every sender must be dropped first); each of the `n` scenes'
    /// write result, `None` for a scene that sent no file.
    fn finish(self, n: usize) -> Vec<Option<CliResult>> {
        let mut written: Vec<Option<CliResult>> = (0..n).map(|_| None).collect();
        for w in self.threads {
            for (i, r) in w.join().unwrap_or_else(|e| std::panic::resume_unwind(e)) {
                written[i] = Some(r);
            }
        }
        written
    }
}

/// Reasons over scene `f` (the `i`th) and sends its evidence file to the writers; the risk
/// types of its (relation, rule) pairs.
fn reason_one(
    p: &Pipeline,
    why_not: &[drkl_ir::RuleId],
    (i, f): (usize, &PathBuf),
    out: &Path,
    jobs: &std::sync::mpsc::SyncSender<WriteJob>,
    progress: &ProgressBar,
) -> CliResult<SceneResult> {
    let file = f.display().to_string();
    let scene = crate::output::read_scene(f)?;
    let o = p.evidence(&scene, &file)?;
    for w in &o.warnings {
        progress.suspend(|| eprintln!("warning: {w}"));
    }
    let mut json = serde_json::to_string_pretty(&o.evidence).expect("evidence serializes");
    json.push('\n');
    let stem = f
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or(scene.id.clone());
    let path = out.join(format!("{stem}.evidence.json"));
    // Fails only when every writer has stopped, which a panic alone does (and the scope then
    // passes it on).
    jobs.send((i, path, json))
        .map_err(|_| CliError::msg("the evidence writers stopped"))?;
    let rb = p.rule_base();
    Ok(SceneResult {
        risk_types: o
            .evidence
            .risks
            .iter()
            .map(|r| r.risk_type.clone())
            .collect(),
        why_not: why_not
            .iter()
            .map(|&r| {
                // A stop found after cutting the matches is counted apart: it is where the
                // first of them stop, not necessarily all.
                let stop =
                    drkl_ir::near_miss::why_silent(rb, &o.closure, r).map(|m| match m.cut_note() {
                        Some(note) => format!("{} ({note})", m.condition),
                        None => m.condition,
                    });
                (rb.rule(r).name.clone(), stop)
            })
            .collect(),
    })
}

/// Processes every scene; returns the summary (also when some scenes fail).
pub fn batch(
    p: &Pipeline,
    why_not: &[drkl_ir::RuleId],
    files: &[PathBuf],
    out: &Path,
    progress: &ProgressBar,
) -> Summary {
    let start = Instant::now();
    let (reasoned, written) = std::thread::scope(|s| {
        let (writers, jobs) = Writers::start(s, WRITE_THREADS.min(files.len()), progress);
        let reasoned: Vec<CliResult<SceneResult>> = files
            .par_iter()
            .enumerate()
            .map_with(jobs, |jobs, scene| {
                let r = reason_one(p, why_not, scene, out, jobs, progress);
                if r.is_err() {
                    progress.inc(1);
                }
                r
            })
            .collect();
        // Every worker's sender is dropped with the `map_with` states, so the writers see the
        // queue close once it is empty.
        (reasoned, writers.finish(files.len()))
    });
    // A scene is done when its evidence is in place.
    let results = reasoned
        .into_iter()
        .zip(written)
        .zip(files)
        .map(|((r, w), f)| {
            let r = match (r, w) {
                (Ok(_), Some(Err(e))) => Err(e),
                (r, _) => r,
            };
            r.map_err(|e| Failure {
                file: f.display().to_string(),
                error: e.to_string(),
            })
        });
    summarise(results, files.len(), start.elapsed().as_secs_f64())
}

/// The summary of `scenes` scenes' results, processed in `seconds`.
fn summarise(
    results: impl Iterator<Item = Result<SceneResult, Failure>>,
    scenes: usize,
    seconds: f64,
) -> Summary {
    let mut risk_types: BTreeMap<String, TypeCount> = BTreeMap::new();
    let mut why_not: BTreeMap<String, RuleOutcomes> = BTreeMap::new();
    let mut failed = Vec::new();
    let mut ok = 0;
    for r in results {
        match r {
            Ok(scene) => {
                ok += 1;
                for (rule, stop) in scene.why_not {
                    let o = why_not.entry(rule).or_default();
                    match stop {
                        None => o.fires += 1,
                        Some(condition) => *o.stops_at.entry(condition).or_default() += 1,
                    }
                }
                let mut seen = std::collections::BTreeSet::new();
                for t in scene.risk_types {
                    let c = risk_types.entry(t.clone()).or_default();
                    c.pairs += 1;
                    if seen.insert(t) {
                        c.scenes += 1;
                    }
                }
            }
            Err(f) => failed.push(f),
        }
    }
    Summary {
        scenes,
        ok,
        failed,
        seconds,
        scenes_per_second: if seconds > 0.0 {
            ok as f64 / seconds
        } else {
            0.0
        },
        risk_types,
        why_not,
    }
}

/// The summary as a table for people.
pub fn table(s: &Summary) -> String {
    let width = s
        .risk_types
        .keys()
        .map(String::len)
        .max()
        .unwrap_or(9)
        .max(9);
    let mut t = format!("{:<width$}  {:>6}  {:>6}\n", "risk type", "scenes", "pairs");
    for (k, c) in &s.risk_types {
        t.push_str(&format!("{k:<width$}  {:>6}  {:>6}\n", c.scenes, c.pairs));
    }
    if s.risk_types.is_empty() {
        t.push_str("(no risk found)\n");
    }
    t.push_str(&format!(
        "{} scene(s): {} ok, {} failed, {:.2} s ({:.1} scenes/s)\n",
        s.scenes,
        s.ok,
        s.failed.len(),
        s.seconds,
        s.scenes_per_second
    ));
    for (rule, o) in &s.why_not {
        t.push_str(&format!(
            "why not `{rule}`: fires in {} of {} scene(s)",
            o.fires, s.ok
        ));
        if o.stops_at.is_empty() {
            t.push('\n');
            continue;
        }
        t.push_str("; in the others it stops at\n");
        let mut stops: Vec<(&String, &usize)> = o.stops_at.iter().collect();
        stops.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        for (condition, n) in stops {
            t.push_str(&format!("  {n:>6}  {condition}\n"));
        }
    }
    for f in &s.failed {
        t.push_str(&format!("failed: {}\n", f.error.replace('\n', "\n  ")));
    }
    t
}

pub fn run(a: BatchArgs) -> CliResult {
    if a.jobs == Some(0) {
        return Err(CliError::msg(
            "--jobs 0: give at least 1 worker thread, or leave --jobs out to use every core",
        ));
    }
    if let Some(jobs) = a.jobs {
        at_most(
            "--jobs",
            jobs,
            MAX_JOBS,
            "worker threads",
            "leave --jobs out to use every core",
        )?;
    }
    let mut p = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut p)?;
    let why_not = super::reason::why_not_rules(p.rule_base(), &a.why_not)?;
    let files = scene_files(&a.dir)?;
    let skipped = a.dir.join(SUMMARY);
    if skipped.is_file() && !is_a_summary(&skipped) {
        eprintln!(
            "warning: {}: skipped: `{SUMMARY}` is the name batch writes its summary under, so \
             it is not read as a scene; rename the scene to process it",
            skipped.display()
        );
    }
    let summary_path = a.out.join(SUMMARY);
    if summary_path.is_file() && !is_a_summary(&summary_path) {
        return Err(CliError::msg(format!(
            "--out {}: {} is there and is not a batch summary (a scene?); batch would replace it: \
             rename it or choose another --out",
            a.out.display(),
            summary_path.display()
        )));
    }
    create_folder("--out", &a.out)?;
    // Each worker holds a reasoner's buffers: more workers than scenes only cost memory (and
    // thousands of threads take long to start).
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = a.jobs.unwrap_or(cores).min(files.len()).max(1);
    // The workers read scenes and write evidence for this run: its input registry is theirs.
    let inputs = crate::output::Registry::current();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .stack_size(crate::STACK)
        .start_handler(move |_| inputs.adopt())
        .build()
        .map_err(|e| CliError::msg(format!("--jobs {jobs}: cannot start worker threads: {e}")))?;
    let progress = ProgressBar::new(files.len() as u64);
    progress.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} scenes {elapsed}")
            .expect("valid template"),
    );
    let summary = pool.install(|| batch(&p, &why_not, &files, &a.out, &progress));
    progress.finish_and_clear();
    let mut json = serde_json::to_string_pretty(&summary).expect("summary serializes");
    json.push('\n');
    write_atomic(&summary_path, json.as_bytes())?;
    emit(None, &table(&summary))?;
    if summary.failed.is_empty() || a.allow_failures {
        Ok(())
    } else {
        Err(CliError::msg(format!(
            "{} of {} scene(s) failed (listed above); fix or remove them, or pass \
             --allow-failures to exit 0 with the rest processed",
            summary.failed.len(),
            summary.scenes
        )))
    }
}
