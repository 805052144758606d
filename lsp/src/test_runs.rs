//! The rule base's `test` blocks, run beside the editor as `drklc test` runs them.
//!
//! A run starts after the project loads, after each save of a rule or ontology file (or a
//! change on disk), and on the `drkl.runTests` command, which the code lens above every test
//! gives. It runs on a thread of its own over a snapshot of the texts (lowering the rules and
//! running the reference interpreter take a while on a large rule base, and typing must not
//! wait), one run at a time: a save during a run asks for one more run after it.
//!
//! A run's results belong to the texts it ran on. Each failure is a diagnostic (source
//! `drklc test`) at its expectation, shown while that file is still at the revision the run
//! read, so a failure is never placed in text that has moved; each test's lens shows its
//! result while no input has changed since the run, and "Run tests" otherwise.

use crate::world::World;
use drkl_ir::testing::{run_tests, Failure, TestReport};
use drkl_ir::{Origin, RuleBase};
use lsp_types as lsp;
use std::collections::BTreeMap;

/// The command that runs every test (the code lenses' command).
pub const RUN_TESTS: &str = "drkl.runTests";

/// The `source` of the diagnostics a test run publishes.
pub const SOURCE: &str = "drklc test";

/// When tests run, from the client's `initializationOptions` (`{"runTests": "onSave"}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    /// At the start, on every save of a project file, on a change on disk and on the command.
    OnSave,
    /// Only on the command.
    OnCommand,
}

impl Policy {
    /// The policy the client asks for; `onSave` when it says nothing. A value that is neither
    /// also gives `onSave`, with a message for the user that says so.
    pub fn from_options(options: Option<&serde_json::Value>) -> (Policy, Option<String>) {
        match options.and_then(|o| o.get("runTests")) {
            None => (Policy::OnSave, None),
            Some(v) if v == "onSave" => (Policy::OnSave, None),
            Some(v) if v == "onCommand" => (Policy::OnCommand, None),
            Some(other) => (
                Policy::OnSave,
                Some(format!(
                    "drkl-lsp: initializationOptions.runTests is {other}, which is neither \
                     \"onSave\" nor \"onCommand\"; the tests run on save (set it to \
                     \"onCommand\" to run them only from a lens)"
                )),
            ),
        }
    }
}

/// A run's result for one test, in the terms of the files it read.
#[derive(Debug, Clone, PartialEq)]
pub struct TestOutcome {
    pub name: String,
    pub file: String,
    /// Where the test block starts.
    pub start: usize,
    pub expectations: usize,
    /// Failed expectations (and facts that do not fit their predicate).
    pub failures: Vec<Placed>,
    /// How many of the failures are invalid facts rather than expectations.
    pub bad_facts: usize,
    /// The test's closure is inconsistent (said as `drklc test` says it; not a failure).
    pub inconsistencies: Vec<String>,
}

impl TestOutcome {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// A message with its place.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    pub file: String,
    pub start: usize,
    pub end: usize,
    pub message: String,
    /// Where each rule that was meant to derive the fact stops matching: the rule's place.
    pub related: Vec<Placed>,
}

/// One finished run.
#[derive(Debug, Clone)]
pub struct TestRun {
    /// The inputs' revision it read ([`World::inputs_revision`]).
    pub inputs_revision: u64,
    /// Each file's revision it read.
    pub revisions: BTreeMap<String, u64>,
    /// The tests' results, or why there are none.
    pub outcome: Result<Vec<TestOutcome>, NotRun>,
    /// The user asked for it (the command), so its end is announced.
    pub announce: bool,
}

impl TestRun {
    /// `N passed, N failed`, as `drklc test` ends.
    pub fn summary(&self) -> String {
        match &self.outcome {
            Ok(tests) => {
                let failed = tests.iter().filter(|t| !t.passed()).count();
                format!(
                    "drklc test: {} passed, {failed} failed",
                    tests.len() - failed
                )
            }
            Err(not_run) => format!("drklc test: the tests did not run: {}", not_run.why),
        }
    }

    pub fn failed(&self) -> bool {
        match &self.outcome {
            Ok(tests) => tests.iter().any(|t| !t.passed()),
            Err(_) => true,
        }
    }
}

/// Why a run has no results.
#[derive(Debug, Clone, PartialEq)]
pub struct NotRun {
    pub why: String,
    /// It panicked: a bug, told to the user whether or not the run was announced.
    pub bug: bool,
}

/// Something to tell the user about a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Notice {
    pub message: String,
    pub typ: lsp::MessageType,
}

/// What a run reads: a copy of the inputs, so the editor goes on while it runs.
struct Snapshot {
    vocabulary: drkl_vocab::Vocabulary,
    /// The analysis' parses: the run parses none of the texts again.
    parses: drklc::ParseCache,
    rules: Vec<(String, String)>,
    inputs_revision: u64,
    revisions: BTreeMap<String, u64>,
    announce: bool,
}

/// Starts runs, one at a time, and keeps the last one's results.
pub struct TestRunner {
    pub policy: Policy,
    /// Runs come back here; the message loop waits on it beside the client's messages.
    finished_tx: crossbeam_channel::Sender<TestRun>,
    finished_rx: crossbeam_channel::Receiver<TestRun>,
    /// A run is under way.
    running: bool,
    /// Another run was asked for during it (and whether that one is announced).
    queued: Option<bool>,
    last: Option<TestRun>,
}

impl TestRunner {
    pub fn new(policy: Policy) -> TestRunner {
        let (finished_tx, finished_rx) = crossbeam_channel::unbounded();
        TestRunner {
            policy,
            finished_tx,
            finished_rx,
            running: false,
            queued: None,
            last: None,
        }
    }

    /// Where finished runs arrive (hand each to [`TestRunner::finished`]).
    pub fn finished_channel(&self) -> crossbeam_channel::Receiver<TestRun> {
        self.finished_rx.clone()
    }

    pub fn is_running(&self) -> bool {
        self.running
    }

    /// Starts a run over the world's current texts, or queues one after the run under way.
    /// `Err` says why it cannot run (the rule base has errors).
    pub fn start(&mut self, world: &World, announce: bool) -> Result<(), String> {
        if self.running {
            self.queued = Some(self.queued.unwrap_or(false) || announce);
            return Ok(());
        }
        if world.has_errors() {
            return Err(
                "the rule base has errors; fix them (see the Problems list) to run its tests"
                    .into(),
            );
        }
        let snapshot = Snapshot {
            vocabulary: world.vocabulary.clone(),
            parses: world.parses(),
            rules: world
                .rules
                .iter()
                .map(|(p, f)| (p.clone(), f.text.clone()))
                .collect(),
            inputs_revision: world.inputs_revision(),
            revisions: world.revisions().clone(),
            announce,
        };
        let tx = self.finished_tx.clone();
        std::thread::Builder::new()
            .name("drkl-lsp tests".into())
            .spawn(move || {
                // The receiver is gone only when the server is: nothing to tell.
                let _ = tx.send(run(snapshot));
            })
            .map_err(|e| format!("could not start a thread for the tests: {e}"))?;
        self.running = true;
        Ok(())
    }

    /// Takes a finished run in; starts the queued one, if any. Returns what to tell the user:
    /// the run's summary when it is announced, and why the queued run could not start when
    /// that one was to be.
    pub fn finished(&mut self, world: &World, run: TestRun) -> Vec<Notice> {
        self.running = false;
        let mut said = Vec::new();
        let bug = matches!(&run.outcome, Err(NotRun { bug: true, .. }));
        if run.announce || bug {
            said.push(Notice {
                message: run.summary(),
                typ: if bug {
                    lsp::MessageType::ERROR
                } else if run.failed() {
                    lsp::MessageType::WARNING
                } else {
                    lsp::MessageType::INFO
                },
            });
        }
        self.last = Some(run);
        if let Some(queued_announce) = self.queued.take() {
            if let Err(why) = self.start(world, queued_announce) {
                if queued_announce {
                    said.push(Notice {
                        message: why,
                        typ: lsp::MessageType::WARNING,
                    });
                }
            }
        }
        said
    }

    /// The last run's messages in the files still at the revision it read, by path.
    pub fn diagnostics(&self, world: &World) -> BTreeMap<String, Vec<lsp::Diagnostic>> {
        let mut by_file: BTreeMap<String, Vec<lsp::Diagnostic>> = BTreeMap::new();
        let Some(run) = &self.last else {
            return by_file;
        };
        let Ok(tests) = &run.outcome else {
            return by_file;
        };
        let current = |file: &str| {
            world.revision(file).is_some()
                && world.revision(file) == run.revisions.get(file).copied()
        };
        for test in tests {
            for f in test.failures.iter().filter(|f| current(&f.file)) {
                let related: Vec<lsp::DiagnosticRelatedInformation> = f
                    .related
                    .iter()
                    .filter(|r| current(&r.file))
                    .filter_map(|r| {
                        Some(lsp::DiagnosticRelatedInformation {
                            location: lsp::Location::new(
                                world.uri(&r.file)?,
                                item_name(world, &r.file, r.start)
                                    .unwrap_or_else(|| first_line(world, &r.file, r.start, r.end)),
                            ),
                            message: r.message.clone(),
                        })
                    })
                    .collect();
                by_file
                    .entry(f.file.clone())
                    .or_default()
                    .push(lsp::Diagnostic {
                        range: first_line(world, &f.file, f.start, f.end),
                        severity: Some(lsp::DiagnosticSeverity::ERROR),
                        source: Some(SOURCE.into()),
                        message: format!("test `{}` failed: {}", test.name, f.message),
                        related_information: (!related.is_empty()).then_some(related),
                        ..Default::default()
                    });
            }
            if current(&test.file) {
                for i in &test.inconsistencies {
                    let verdict = if test.passed() { "passed" } else { "failed" };
                    by_file
                        .entry(test.file.clone())
                        .or_default()
                        .push(lsp::Diagnostic {
                            range: item_name(world, &test.file, test.start).unwrap_or_else(|| {
                                first_line(world, &test.file, test.start, test.start)
                            }),
                            severity: Some(lsp::DiagnosticSeverity::WARNING),
                            source: Some(SOURCE.into()),
                            message: format!(
                                "test `{}` {verdict}, but its closure is inconsistent: {i}",
                                test.name
                            ),
                            ..Default::default()
                        });
                }
            }
        }
        by_file
    }

    /// A lens above each test of `path`'s current text: its last result while no input has
    /// changed since that run, else an offer to run the tests; clicking either runs them.
    pub fn code_lenses(&self, world: &World, path: &str) -> Vec<lsp::CodeLens> {
        let Some(items) = items_of(world, path) else {
            return Vec::new();
        };
        let results: BTreeMap<usize, &TestOutcome> = match &self.last {
            Some(TestRun {
                outcome: Ok(tests),
                inputs_revision,
                ..
            }) if *inputs_revision == world.inputs_revision() => tests
                .iter()
                .filter(|t| t.file == path)
                .map(|t| (t.start, t))
                .collect(),
            _ => BTreeMap::new(),
        };
        items
            .iter()
            .filter_map(|item| match item {
                drklc::syntax::ast::Item::Test(t) => Some(t),
                _ => None,
            })
            .map(|t| {
                let title = match results.get(&t.span.start) {
                    Some(outcome) => outcome_title(outcome),
                    None if self.running => "⟳ running the tests…".to_string(),
                    None => "▶ Run tests".to_string(),
                };
                lsp::CodeLens {
                    range: world.range(path, t.name.span.start, t.name.span.end),
                    command: Some(lsp::Command {
                        title,
                        command: RUN_TESTS.into(),
                        arguments: None,
                    }),
                    data: None,
                }
            })
            .collect()
    }
}

fn outcome_title(t: &TestOutcome) -> String {
    let count = |n: usize, what: &str| {
        if n == 1 {
            format!("1 {what}")
        } else {
            format!("{n} {what}s")
        }
    };
    if t.passed() {
        return format!("✓ passed: {}", count(t.expectations, "expectation"));
    }
    let failed = t.failures.len() - t.bad_facts;
    let mut title = format!(
        "✗ failed: {failed} of {}",
        count(t.expectations, "expectation")
    );
    if t.bad_facts > 0 {
        title.push_str(&format!(", {}", count(t.bad_facts, "invalid fact")));
    }
    title
}

/// The items of `path`'s current text, from the latest analysis.
fn items_of<'w>(world: &'w World, path: &str) -> Option<&'w [drklc::syntax::ast::Item]> {
    let analysis = world.analysis.as_ref()?;
    let file = analysis
        .files
        .iter()
        .find(|f| analysis.sources.get(f.file).path == path)?;
    Some(&file.parsed.ast.items)
}

/// The name of the rule or test whose item starts at `start` in `path`'s current text (an
/// origin's span starts at the item's doc comment).
fn item_name(world: &World, path: &str, start: usize) -> Option<lsp::Range> {
    use drklc::syntax::ast::Item;
    let name = items_of(world, path)?.iter().find_map(|item| match item {
        Item::Rule(r) if r.span.start == start => Some(&r.name),
        Item::Test(t) if t.span.start == start => Some(&t.name),
        _ => None,
    })?;
    Some(world.range(path, name.span.start, name.span.end))
}

/// The range of a span cut to its first line: a test block's origin covers the whole block.
fn first_line(world: &World, path: &str, start: usize, end: usize) -> lsp::Range {
    let text = world.text(path).unwrap_or("");
    let start = start.min(text.len());
    let end = end.clamp(start, text.len());
    let end = text[start..end].find('\n').map_or(end, |i| start + i);
    world.range(path, start, end)
}

/// One run over a snapshot: lower the rules, run the tests, put the results in file terms.
fn run(snapshot: Snapshot) -> TestRun {
    let Snapshot {
        vocabulary,
        mut parses,
        rules,
        inputs_revision,
        revisions,
        announce,
    } = snapshot;
    // The snapshot is the run's own: a panic leaves nothing half-changed that anyone reads.
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let out = drklc::check_with_vocabulary_cached(vocabulary, &rules, &mut parses);
        let not_run = |why: String| NotRun { why, bug: false };
        let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
            return Err(not_run(
                "the rule base has errors; fix them to run its tests".into(),
            ));
        };
        let report = run_tests(rb, None).map_err(|errors| {
            not_run(
                errors
                    .iter()
                    .map(|e| e.to_string())
                    .collect::<Vec<_>>()
                    .join("; "),
            )
        })?;
        Ok(outcomes(rb, &report))
    }))
    .unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Err(NotRun {
            why: format!(
                "running them failed: {what} (a bug: please report it with the rule files)"
            ),
            bug: true,
        })
    });
    TestRun {
        inputs_revision,
        revisions,
        outcome,
        announce,
    }
}

/// The report in file terms (what [`TestRunner`] places once the run is back).
pub fn outcomes(rb: &RuleBase, report: &TestReport) -> Vec<TestOutcome> {
    let place = |origin: &Origin| match origin {
        Origin::Source { file, start, end } => Some((file.clone(), *start, *end)),
        Origin::Ontology { .. } => None,
    };
    report
        .results
        .iter()
        .filter_map(|r| {
            let (file, start, _) = place(&r.origin)?;
            let failures = r
                .failures
                .iter()
                .filter_map(|f| {
                    let (file, start, end) = place(&f.origin)?;
                    let mut message = f.failure.message();
                    for miss in &f.why_not {
                        message.push_str(&format!("\n{}", miss.text()));
                    }
                    let related = f
                        .why_not
                        .iter()
                        .filter_map(|miss| {
                            let rule = rb.rules.iter().find(|r| r.name == miss.rule)?;
                            let (file, start, end) = place(&rule.origin)?;
                            Some(Placed {
                                file,
                                start,
                                end,
                                message: miss.text(),
                                related: Vec::new(),
                            })
                        })
                        .collect();
                    Some(Placed {
                        file,
                        start,
                        end,
                        message,
                        related,
                    })
                })
                .collect();
            Some(TestOutcome {
                name: r.name.clone(),
                file,
                start,
                expectations: r.expectations,
                failures,
                bad_facts: r
                    .failures
                    .iter()
                    .filter(|f| matches!(f.failure, Failure::BadFact { .. }))
                    .count(),
                inconsistencies: r.inconsistencies.clone(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn starter() -> World {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
        let mut world = World::load(&root);
        world.analyse();
        world
    }

    fn wait(runner: &TestRunner) -> TestRun {
        runner
            .finished_channel()
            .recv_timeout(Duration::from_secs(60))
            .expect("a run finishes")
    }

    #[test]
    fn the_policy_comes_from_the_options_and_an_unknown_one_is_said() {
        assert_eq!(Policy::from_options(None), (Policy::OnSave, None));
        let options = |v: serde_json::Value| serde_json::json!({ "runTests": v });
        assert_eq!(
            Policy::from_options(Some(&options("onCommand".into()))),
            (Policy::OnCommand, None)
        );
        assert_eq!(
            Policy::from_options(Some(&options("onSave".into()))),
            (Policy::OnSave, None)
        );
        let (policy, note) = Policy::from_options(Some(&options("never".into())));
        assert_eq!(policy, Policy::OnSave);
        let note = note.expect("said");
        assert!(
            note.contains("runTests is \"never\"") && note.contains("\"onCommand\""),
            "{note}"
        );
    }

    /// A run asked for during another waits for it, and asks only once however many saves
    /// came; its announcement is kept if any of them was the command.
    #[test]
    fn a_run_asked_for_during_a_run_follows_it() {
        let world = starter();
        let mut runner = TestRunner::new(Policy::OnSave);
        runner.start(&world, false).unwrap();
        assert!(runner.is_running());
        runner.start(&world, false).unwrap();
        runner.start(&world, true).unwrap();
        runner.start(&world, false).unwrap();
        let first = wait(&runner);
        assert!(!first.announce);
        assert_eq!(runner.finished(&world, first), Vec::new());
        assert!(runner.is_running(), "the queued run started");
        let second = wait(&runner);
        assert!(second.announce);
        assert_eq!(
            runner.finished(&world, second),
            vec![Notice {
                message: "drklc test: 2 passed, 0 failed".into(),
                typ: lsp::MessageType::INFO
            }]
        );
        assert!(!runner.is_running());
        assert!(runner
            .finished_channel()
            .recv_timeout(Duration::from_millis(200))
            .is_err());
    }

    #[test]
    fn a_lens_title_counts_expectations_and_invalid_facts() {
        let outcome = |failures: usize, bad_facts: usize| TestOutcome {
            name: "t".into(),
            file: "f".into(),
            start: 0,
            expectations: 3,
            failures: (0..failures)
                .map(|_| Placed {
                    file: "f".into(),
                    start: 0,
                    end: 0,
                    message: String::new(),
                    related: Vec::new(),
                })
                .collect(),
            bad_facts,
            inconsistencies: Vec::new(),
        };
        assert_eq!(outcome_title(&outcome(0, 0)), "✓ passed: 3 expectations");
        assert_eq!(
            outcome_title(&outcome(1, 0)),
            "✗ failed: 1 of 3 expectations"
        );
        assert_eq!(
            outcome_title(&outcome(3, 2)),
            "✗ failed: 1 of 3 expectations, 2 invalid facts"
        );
        assert_eq!(
            outcome_title(&outcome(1, 1)),
            "✗ failed: 0 of 3 expectations, 1 invalid fact"
        );
        let mut one = outcome(0, 0);
        one.expectations = 1;
        assert_eq!(outcome_title(&one), "✓ passed: 1 expectation");
    }
}
