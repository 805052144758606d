//! The driver: runs every stage over a project's files and collects all diagnostics.
//!
//! Every file is parsed, every parsed item resolved and checked, whatever failed elsewhere;
//! only the IR needs a clean rule base.

use super::{Inputs, Project, ProjectError};
use crate::diagnostics::{self, Code, Diagnostic};
use crate::hir::{self, Hir};
use crate::lower;
use crate::source::{FileId, FileKind, SourceMap};
use crate::syntax::{self, Parsed};
use drkl_ir::RuleBase;
use drkl_vocab::Vocabulary;
use std::sync::Arc;

/// One rule file after parsing.
#[derive(Debug, Clone)]
pub struct ParsedFile {
    pub file: FileId,
    /// Shared with the [`ParseCache`], so a re-check of unchanged files copies no syntax tree.
    /// Its diagnostics are also in [`CheckOutput::diagnostics`].
    pub parsed: Arc<Parsed>,
}

/// Everything `check` found out.
#[derive(Debug, Clone)]
pub struct CheckOutput {
    pub vocabulary: Vocabulary,
    /// The lowered rule base (DSL rules, then the ontology's rules), when there are no errors.
    pub rule_base: Option<RuleBase>,
    /// Sorted by file and position.
    pub diagnostics: Vec<Diagnostic>,
    /// Ontology files first, then rule files.
    pub sources: SourceMap,
    /// The ASTs of the rule files (for the formatter and the language server).
    pub files: Vec<ParsedFile>,
    /// The checked items (only those without errors).
    pub hir: Hir,
}

impl CheckOutput {
    pub fn error_count(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.is_error()).count()
    }

    pub fn warning_count(&self) -> usize {
        self.diagnostics.len() - self.error_count()
    }

    pub fn has_errors(&self) -> bool {
        self.error_count() > 0
    }

    /// The diagnostics rendered for people (no colour).
    pub fn render_text(&self) -> String {
        diagnostics::render::to_text(&self.sources, &self.diagnostics)
    }

    /// The diagnostics as JSON lines.
    pub fn render_json(&self) -> String {
        diagnostics::render::to_json_lines(&self.sources, &self.diagnostics)
    }
}

/// Reads and checks a project. `Err` only for I/O and project-file problems.
pub fn check(project: &Project) -> Result<CheckOutput, ProjectError> {
    let inputs = project.read()?;
    Ok(check_inputs(&inputs))
}

/// The checked-in descriptions must match the rules, as `cargo fmt --check` holds formatting:
/// one E0903 per missing or differing file. Only `drklc check` asks (building, testing and the
/// reasoner's build script must not fail on it), and only for a clean rule base, whose
/// descriptions are defined.
pub fn check_descriptions(project: &Project, out: &CheckOutput) -> Vec<Diagnostic> {
    let (Some(dir), Some(descriptions)) = (&project.descriptions, out.descriptions()) else {
        return Vec::new();
    };
    drkl_swrl::describe::stale_descriptions(dir, &descriptions.files)
        .into_iter()
        .map(|stale| {
            let what = match stale.problem {
                drkl_swrl::describe::Staleness::Missing => "is missing",
                drkl_swrl::describe::Staleness::Differs => "does not match the rules",
            };
            Diagnostic::new(
                Code::E0903,
                format!(
                    "the rule description file `{}` {what}",
                    stale.path.display()
                ),
            )
            .with_help("run `drklc build` to regenerate the descriptions, then commit them")
        })
        .collect()
}

pub fn check_inputs(inputs: &Inputs) -> CheckOutput {
    let mut out = check_sources(&inputs.ontology, &inputs.rules);
    if let Some((path, text)) = &inputs.statistics {
        super::statistics::apply(&mut out, path, text);
    }
    out
}

/// Checks in-memory texts: `(path, text)` pairs of ontology files and rule files.
pub fn check_sources(ontology: &[(String, String)], rules: &[(String, String)]) -> CheckOutput {
    let mut sources = SourceMap::new();
    let mut diags = Vec::new();
    for (path, text) in ontology {
        sources.add(path.clone(), text.clone(), FileKind::Ontology);
    }
    let (vocabulary, errors) = drkl_owl::load_ontology_files(ontology);
    for e in errors {
        let d = Diagnostic::new(Code::E0902, e.message.clone()).with_note(
            "names this file would declare are not reported as unknown in the rules until it loads",
        );
        diags.push(match sources.by_path(&e.file) {
            Some(f) => {
                let len = sources.get(f).text.len();
                let span =
                    syntax::ast::Span::new(e.start.min(len), e.end.min(len).max(e.start.min(len)));
                d.at(f, span, "here")
            }
            None => d.with_note(format!("in `{}`", e.file)),
        });
    }
    check_against(vocabulary, sources, diags, rules, None, Depth::Lower)
}

/// Checks rule texts against an already loaded vocabulary (the language server caches it).
pub fn check_with_vocabulary(vocabulary: Vocabulary, rules: &[(String, String)]) -> CheckOutput {
    against_vocabulary(vocabulary, rules, None, Depth::Lower)
}

/// Parses kept between checks, so that a check after an edit re-parses only the edited file
/// (parsing is most of a check's time). An entry is reused only when the file's path, its
/// place in the list (its `FileId`, which its spans carry) and its text are all unchanged.
/// A clone shares the syntax trees (the language server's test runs check from one).
///
/// It also keeps the checked items of every file that checked without a diagnostic, and
/// reuses them while the file's parse is the same one, the vocabulary equal and every answer
/// the file's check had from the others ([`hir::typeck::GlobalRead`]) the same: after an edit
/// of one file, only that file and those reading what the edit changed are type-checked again
/// (type checking every file was most of an editor's check once parsing was cached).
#[derive(Debug, Default, Clone)]
pub struct ParseCache {
    entries: std::collections::HashMap<String, (FileId, String, Arc<Parsed>)>,
    checked: CheckedFiles,
}

/// Checked items of files that checked clean, with what they were checked against.
#[derive(Debug, Default, Clone)]
struct CheckedFiles {
    /// What the kept files were checked against: the vocabulary, and whether an ontology file
    /// failed to load (E0902).
    vocabulary: Option<(Vocabulary, bool)>,
    /// By path: the file's place, its parse (the same `Arc` means the same text) and items.
    files: std::collections::HashMap<String, (FileId, Arc<Parsed>, hir::typeck::FileItems)>,
    /// How many files the last check took as they were.
    last_reused: usize,
}

impl ParseCache {
    /// How many files the last check with this cache did not type-check again.
    pub fn reused_files(&self) -> usize {
        self.checked.last_reused
    }
}

/// [`check_with_vocabulary`] with a [`ParseCache`]: the same output, faster on repeated checks.
pub fn check_with_vocabulary_cached(
    vocabulary: Vocabulary,
    rules: &[(String, String)],
    cache: &mut ParseCache,
) -> CheckOutput {
    against_vocabulary(vocabulary, rules, Some(cache), Depth::Lower)
}

/// What an editor shows for rule texts: [`check_with_vocabulary_cached`] without lowering
/// to IR, so `rule_base` is `None`. The diagnostics placed in the rule files are the same;
/// the ontology's own (an axiom outside OWL 2 RL) are not repeated here without a place:
/// checking the ontology files ([`check_sources`]) reports them in those files. The
/// language server runs this on every change; lowering was a third of its time.
pub fn check_rules_cached(
    vocabulary: Vocabulary,
    rules: &[(String, String)],
    cache: &mut ParseCache,
) -> CheckOutput {
    against_vocabulary(vocabulary, rules, Some(cache), Depth::TypeCheck)
}

/// Rule texts alone against a loaded vocabulary (no ontology sources to place diagnostics in).
fn against_vocabulary(
    vocabulary: Vocabulary,
    rules: &[(String, String)],
    cache: Option<&mut ParseCache>,
    depth: Depth,
) -> CheckOutput {
    check_against(
        vocabulary,
        SourceMap::new(),
        Vec::new(),
        rules,
        cache,
        depth,
    )
}

/// How far a check goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Depth {
    /// Through type checking: every diagnostic of the rule files.
    TypeCheck,
    /// Also lower the rules and the ontology's axioms to the rule IR.
    Lower,
}

fn check_against(
    vocabulary: Vocabulary,
    mut sources: SourceMap,
    mut diags: Vec<Diagnostic>,
    rules: &[(String, String)],
    mut cache: Option<&mut ParseCache>,
    depth: Depth,
) -> CheckOutput {
    let mut files = Vec::new();
    for (path, text) in rules {
        let file = sources.add(path.clone(), text.clone(), FileKind::Rules);
        let cached = cache.as_deref().and_then(|c| c.entries.get(path)).and_then(
            |(id, cached_text, parsed)| {
                (*id == file && cached_text == text).then(|| Arc::clone(parsed))
            },
        );
        let parsed = match cached {
            Some(parsed) => parsed,
            None => {
                let parsed = Arc::new(syntax::parse(file, text));
                if let Some(c) = cache.as_deref_mut() {
                    c.entries
                        .insert(path.clone(), (file, text.clone(), Arc::clone(&parsed)));
                }
                parsed
            }
        };
        diags.extend(parsed.diagnostics.iter().cloned());
        files.push(ParsedFile { file, parsed });
    }
    let refs: Vec<(FileId, &Parsed)> = files.iter().map(|f| (f.file, &*f.parsed)).collect();
    let globals = hir::resolve::collect(&refs, &mut diags);
    let (hir, kept) = match cache.as_deref_mut() {
        Some(cache) => {
            let checked = &mut cache.checked;
            let ontology_broken = diags.iter().any(|d| d.code == Code::E0902);
            let same = checked
                .vocabulary
                .as_ref()
                .is_some_and(|(v, broken)| *broken == ontology_broken && *v == vocabulary);
            if !same {
                checked.files.clear();
                checked.vocabulary = Some((vocabulary.clone(), ontology_broken));
            }
            let reuse: Vec<Option<&hir::typeck::FileItems>> = rules
                .iter()
                .zip(&files)
                .map(|((path, _), f)| {
                    let (id, parsed, items) = checked.files.get(path)?;
                    (*id == f.file
                        && Arc::ptr_eq(parsed, &f.parsed)
                        && items.reads.iter().all(|r| r.holds(&globals)))
                    .then_some(items)
                })
                .collect();
            checked.last_reused = reuse.iter().flatten().count();
            let reused: Vec<bool> = reuse.iter().map(Option::is_some).collect();
            let (hir, ranges) =
                hir::typeck::check_reusing(&vocabulary, &globals, &refs, &reuse, &mut diags);
            (hir, Some((ranges, reused)))
        }
        None => (
            hir::typeck::check(&vocabulary, &globals, &refs, &mut diags),
            None,
        ),
    };
    hir::contradictions::check(&vocabulary, &hir, &mut diags);
    if let (Some(cache), Some((ranges, reused))) = (cache, kept) {
        // A file any diagnostic names (a syntax error, a warning, the other place of a
        // duplicate) is checked again next time; a clean one is kept.
        let named: std::collections::HashSet<FileId> = diags
            .iter()
            .flat_map(|d| d.primary.iter().chain(&d.secondary))
            .map(|l| l.file)
            .collect();
        for ((((path, _), f), range), reused) in rules.iter().zip(&files).zip(&ranges).zip(reused) {
            if named.contains(&f.file) {
                cache.checked.files.remove(path);
            } else if !reused {
                // A file taken as it was keeps its entry; one checked this time gets a new one.
                cache.checked.files.insert(
                    path.clone(),
                    (f.file, Arc::clone(&f.parsed), range.items(&hir)),
                );
            }
        }
    }
    let rb = (depth == Depth::Lower).then(|| lower_to_ir(&hir, &vocabulary, &sources, &mut diags));
    diagnostics::sort(&mut diags);
    let has_errors = diags.iter().any(Diagnostic::is_error);
    CheckOutput {
        vocabulary,
        rule_base: rb.filter(|_| !has_errors),
        diagnostics: diags,
        sources,
        files,
        hir,
    }
}

/// The rule IR of checked rules: the DSL rules, then the ontology's axiom rules; an axiom
/// outside the supported fragment is a diagnostic (placed in its file when `sources` has it).
fn lower_to_ir(
    hir: &Hir,
    vocabulary: &Vocabulary,
    sources: &SourceMap,
    diags: &mut Vec<Diagnostic>,
) -> RuleBase {
    let mut rb = lower::lower(hir, vocabulary, sources);
    let messages = drkl_ir::ontology::lower_axioms(vocabulary, &mut rb);
    for u in &vocabulary.unsupported {
        let mut d = Diagnostic::new(Code::E0901, format!("axiom outside the supported OWL 2 RL fragment: {}", u.text))
            .with_help("rewrite the axiom within OWL 2 RL (subclass, equivalence of named classes, property axioms), or drop it");
        if let Some(f) = sources.by_path(&u.loc.file) {
            let len = sources.get(f).text.len();
            d = d.at(
                f,
                syntax::ast::Span::new(
                    u.loc.start.min(len),
                    u.loc.end.min(len).max(u.loc.start.min(len)),
                ),
                "this axiom",
            );
        }
        diags.push(d);
    }
    for m in messages {
        // Unsupported axioms were reported above, with their location.
        if vocabulary.unsupported.iter().any(|u| m.ends_with(&u.text)) {
            continue;
        }
        diags.push(Diagnostic::new(Code::E0901, m));
    }
    rb
}
