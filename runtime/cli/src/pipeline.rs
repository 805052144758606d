//! The per-scene path of the runtime: scene → adapter g → initial facts → closure (generated
//! reasoner, or the reference interpreter for `--rules DIR`) → evidence Z_s.

use crate::error::{CliError, CliResult};
use drkl_evidence::{extract_with, EventVocabulary, Evidence, ExtractOptions, Naming};
use drkl_ir::analysis::Analysis;
use drkl_ir::closure::{Closure, Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::{Fact, RuleBase};
use drkl_scene::adapter::facts::{EngineFacts, SceneFacts, UnknownPredicates};
use drkl_scene::adapter::{scene_facts, scene_facts_into, AdapterConfig};
use drkl_scene::Scene;
use drkl_vocab::Vocabulary;
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Which engine computes the closure.
enum Rules {
    /// The reasoner generated at build time from this repository's rule base.
    Generated,
    /// Another rule base, checked by the front end and run by the reference interpreter.
    Interpreted {
        rb: Box<RuleBase>,
        analysis: Box<Analysis>,
        vocab: Box<Vocabulary>,
    },
}

pub struct Pipeline {
    rules: Rules,
    pub adapter: AdapterConfig,
    pub extract: ExtractOptions,
    vocab: OnceLock<Result<Vocabulary, String>>,
    /// What every scene's events name, made on first use.
    events: OnceLock<EventVocabulary>,
}

/// Everything one scene produced.
pub struct Outcome {
    pub facts: SceneFacts,
    pub ir_facts: Vec<Fact>,
    pub closure: Closure,
    pub evidence: Evidence,
    /// Predicates the adapter asserts that the rule base lacks (a contract mismatch).
    pub warnings: Vec<String>,
}

/// The provenance the per-scene paths keep: evidence needs, per (fact, rule), the first
/// derivation (descriptions, chains, `--explain`), not every repeat of it.
pub const EVIDENCE_PROVENANCE: ProvenanceLevel = ProvenanceLevel::FirstPerRule;

/// The per-scene path's result without the name-based facts ([`Pipeline::evidence`]).
pub struct Reasoned {
    pub closure: Closure,
    pub evidence: Evidence,
    pub warnings: Vec<String>,
}

/// A scene's initial facts loaded into the engine, ready to run ([`Pipeline::load`]).
pub struct Loaded<'p> {
    engine: LoadedEngine<'p>,
    pub naming: Naming,
    pub warnings: Vec<String>,
}

enum LoadedEngine<'p> {
    Generated(Box<drkl_reasoner::Reasoner>),
    Interpreted(Box<Interpreter<'p>>),
}

/// A closure and the names evidence needs ([`Pipeline::run`]).
pub struct Closed {
    pub closure: Closure,
    pub naming: Naming,
    pub warnings: Vec<String>,
}

/// A fact the engine refuses; `file` is the scene it came from, where known.
fn refused(file: Option<&str>, e: drkl_ir::closure::FactError) -> CliError {
    let at = file.map(|f| format!("{f}: ")).unwrap_or_default();
    CliError::msg(format!(
        "{at}the adapter produced a fact the reasoner refuses: {e}"
    ))
}

/// The warning for facts left out because the rule base lacks their predicates (both paths).
fn missing_warnings(file: &str, missing: Option<UnknownPredicates>) -> Vec<String> {
    missing
        .map(|m| format!("{file}: {m}"))
        .into_iter()
        .collect()
}

/// The repository this binary was built from (its generated reasoner's rule base).
pub(crate) fn build_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

impl Pipeline {
    /// The generated reasoner.
    pub fn generated() -> Self {
        Pipeline {
            rules: Rules::Generated,
            adapter: AdapterConfig::default(),
            extract: ExtractOptions::default(),
            vocab: OnceLock::new(),
            events: OnceLock::new(),
        }
    }

    /// A rule base from a folder (or project file), through the reference interpreter.
    pub fn interpreted(path: &Path) -> CliResult<Self> {
        let project = drklc::Project::load(path)
            .map_err(|e| CliError::msg(format!("{}: {e}", path.display())))?;
        // A rule base without rules would run, find nothing and look like a scene without risk.
        let rule_files = project.rule_files_checked(path).map_err(|e| {
            CliError::msg(format!(
                "--rules {}: {e}; pass a folder of .drkl files, a .drkl file or a drkl.toml \
                 (e.g. the drkl.toml at the root of this repository)",
                path.display()
            ))
        })?;
        // Every file the rule base is made of is an input no output may replace.
        for f in rule_files
            .iter()
            .chain(project.config.iter())
            .chain(project.statistics.iter())
        {
            crate::output::register_input(f);
        }
        for f in project.ontology_files().unwrap_or_default() {
            crate::output::register_input(&f);
        }
        let out = drklc::check(&project)
            .map_err(|e| CliError::msg(format!("{}: {e}", path.display())))?;
        let Some(rb) = out.rule_base.clone().filter(|_| !out.has_errors()) else {
            return Err(CliError::msg(format!(
                "the rule base in {} has {} error(s):\n{}",
                path.display(),
                out.error_count(),
                out.render_text()
            )));
        };
        let analysis = drkl_ir::analysis::analyse(&rb).map_err(|errs| {
            let lines: Vec<String> = errs.iter().map(|e| format!("  {e}")).collect();
            CliError::msg(format!(
                "the rule base in {} cannot be evaluated:\n{}",
                path.display(),
                lines.join("\n")
            ))
        })?;
        Ok(Pipeline {
            rules: Rules::Interpreted {
                rb: Box::new(rb),
                analysis: Box::new(analysis),
                vocab: Box::new(out.vocabulary),
            },
            adapter: AdapterConfig::default(),
            extract: ExtractOptions::default(),
            vocab: OnceLock::new(),
            events: OnceLock::new(),
        })
    }

    /// `--rules DIR` if given, else the generated reasoner.
    pub fn from_option(rules: Option<&Path>) -> CliResult<Self> {
        match rules {
            Some(p) => Self::interpreted(p),
            None => Ok(Self::generated()),
        }
    }

    pub fn rule_base(&self) -> &RuleBase {
        match &self.rules {
            Rules::Generated => drkl_reasoner::rule_base(),
            Rules::Interpreted { rb, .. } => rb,
        }
    }

    /// The ontology's vocabulary (for IRIs): the interpreted project's, or this repository's
    /// ontology read on first use.
    pub fn vocabulary(&self) -> CliResult<&Vocabulary> {
        if let Rules::Interpreted { vocab, .. } = &self.rules {
            return Ok(vocab);
        }
        let loaded = self.vocab.get_or_init(|| {
            let project = drklc::Project::load(build_root()).map_err(|e| e.to_string())?;
            let inputs = project.read().map_err(|e| e.to_string())?;
            let (vocab, errors) = drkl_owl::load_ontology_files(&inputs.ontology);
            if let Some(e) = errors.first() {
                return Err(format!(
                    "{}: the ontology does not load: {}",
                    e.file, e.message
                ));
            }
            Ok(vocab)
        });
        loaded.as_ref().map_err(|e| CliError::msg(e.clone()))
    }

    /// The closure of a set of initial facts.
    pub fn closure(&self, facts: &[Fact], level: ProvenanceLevel) -> CliResult<Closure> {
        match &self.rules {
            Rules::Generated => {
                let mut r = drkl_reasoner::Reasoner::new();
                for f in facts {
                    r.insert_fact(f).map_err(|e| refused(None, e))?;
                }
                Ok(r.run(level))
            }
            Rules::Interpreted { rb, analysis, .. } => {
                let mut it = Interpreter::with_analysis(rb, Cow::Borrowed(analysis));
                for f in facts {
                    it.insert_fact(f).map_err(|e| refused(None, e))?;
                }
                Ok(it.run(level))
            }
        }
    }

    /// The initial facts of a scene, as IR facts of this rule base.
    pub fn facts(
        &self,
        scene: &Scene,
        file: &str,
    ) -> CliResult<(SceneFacts, Vec<Fact>, Vec<String>)> {
        let facts = scene_facts(scene, &self.adapter, file)?;
        let (ir, missing) = facts.to_ir(self.rule_base());
        Ok((facts, ir, missing_warnings(file, missing)))
    }

    /// Adapter g straight into the engine: each fact is encoded into a row as the adapter
    /// measures it, with no name-based fact in between.
    pub fn load(&self, scene: &Scene, file: &str) -> CliResult<Loaded<'_>> {
        fn adapt<E: Engine>(
            p: &Pipeline,
            scene: &Scene,
            file: &str,
            engine: &mut E,
        ) -> CliResult<(Naming, Vec<String>)> {
            let sink = scene_facts_into(scene, &p.adapter, file, EngineFacts::new(engine))?;
            let (names, missing) = sink.finish().map_err(|e| refused(Some(file), e))?;
            Ok((Naming::from_names(names), missing_warnings(file, missing)))
        }
        let (engine, (naming, warnings)) = match &self.rules {
            Rules::Generated => {
                let mut r = drkl_reasoner::Reasoner::boxed();
                let names = adapt(self, scene, file, &mut *r)?;
                (LoadedEngine::Generated(r), names)
            }
            Rules::Interpreted { rb, analysis, .. } => {
                let mut it = Box::new(Interpreter::with_analysis(rb, Cow::Borrowed(analysis)));
                let names = adapt(self, scene, file, &mut *it)?;
                (LoadedEngine::Interpreted(it), names)
            }
        };
        Ok(Loaded {
            engine,
            naming,
            warnings,
        })
    }

    /// The closure of a loaded scene; an inconsistent closure adds a warning.
    pub fn run(&self, loaded: Loaded<'_>, level: ProvenanceLevel, file: &str) -> Closed {
        let closure = match loaded.engine {
            LoadedEngine::Generated(r) => r.run_boxed(level),
            LoadedEngine::Interpreted(it) => it.run(level),
        };
        let mut warnings = loaded.warnings;
        self.inconsistency_warnings(&closure, file, &mut warnings);
        Closed {
            closure,
            naming: loaded.naming,
            warnings,
        }
    }

    /// Evidence Z_s of a closed scene.
    pub fn extract(&self, closed: &Closed, scene_id: &str) -> Evidence {
        extract_with(
            self.event_vocabulary(),
            self.rule_base(),
            &closed.closure,
            &closed.naming,
            scene_id,
            &self.extract,
        )
    }

    /// The event classes and rule names of the rule base, for evidence.
    fn event_vocabulary(&self) -> &EventVocabulary {
        self.events
            .get_or_init(|| EventVocabulary::new(self.rule_base()))
    }

    /// The per-scene path (adapter g into the engine, closure with the first derivation of
    /// each (fact, rule) pair — all that evidence and derivation trees read —, evidence), for
    /// callers that need no name-based facts.
    pub fn evidence(&self, scene: &Scene, file: &str) -> CliResult<Reasoned> {
        let loaded = self.load(scene, file)?;
        let closed = self.run(loaded, EVIDENCE_PROVENANCE, file);
        let evidence = self.extract(&closed, &scene.id);
        Ok(Reasoned {
            closure: closed.closure,
            evidence,
            warnings: closed.warnings,
        })
    }

    fn inconsistency_warnings(&self, closure: &Closure, file: &str, out: &mut Vec<String>) {
        for i in closure.inconsistencies() {
            out.push(format!(
                "{file}: inconsistent closure: {}",
                closure.inconsistency_text(self.rule_base(), i)
            ));
        }
    }

    /// The whole per-scene path, keeping the adapter's name-based facts and their IR form
    /// (for the prompt context and retrieval); [`Pipeline::evidence`] is the faster path.
    pub fn reason(&self, scene: &Scene, file: &str) -> CliResult<Outcome> {
        let (facts, ir_facts, mut warnings) = self.facts(scene, file)?;
        let closure = self.closure(&ir_facts, EVIDENCE_PROVENANCE)?;
        self.inconsistency_warnings(&closure, file, &mut warnings);
        let evidence = extract_with(
            self.event_vocabulary(),
            self.rule_base(),
            &closure,
            &Naming::from_facts(&facts),
            &scene.id,
            &self.extract,
        );
        Ok(Outcome {
            facts,
            ir_facts,
            closure,
            evidence,
            warnings,
        })
    }
}
