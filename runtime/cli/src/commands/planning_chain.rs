//! The decision chain behind `drkl plan` and `drkl eval planning`: adapter → reasoner →
//! evidence → prompt → VLM (with `--vlm URL`) or the planner's stand-in policy → d_s. Each scene
//! is reasoned over once and reused for every evidence condition.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;
use std::time::Duration;

use drkl_evidence::prompt::{self, Mode, PromptVersion};
use drkl_evidence::{Context, Evidence};
use drkl_planner::command::source::{
    Comparison, Condition, DecisionSource, Origin, SourcedDecision,
};
use drkl_planner::features::SceneFeatures;
use drkl_planner::policy::{self, RiskCue};
use drkl_planner::Command;
use drkl_retrieval::{DriveRegIndex, KnowValIndex, Pool, Retriever, RuleCorpus, SceneQuery};
use drkl_scene::Scene;
use drkl_vlm::backend::openai::OpenAiChat;
use drkl_vlm::backend::HttpConfig;
use drkl_vlm::bev::{scene_frames, BevStyle};
use drkl_vlm::request::VisualInput;
use drkl_vlm::{Decider, Decision, TokenEmbedding, Vlm, VlmRequest};

use crate::error::{CliError, CliResult};
use crate::pipeline::{Outcome, Pipeline};

/// The VLM options shared by `plan` and `eval planning`.
#[derive(Debug, Clone, clap::Args)]
pub struct ChainArgs {
    /// OpenAI-compatible VLM server (e.g. http://127.0.0.1:8000). Without it, d_s comes from the
    /// fallback: the stand-in decision policy and the seeded embedding table.
    #[arg(long)]
    pub vlm: Option<String>,
    /// Model name sent with chat completions.
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Limit for one VLM request, seconds (with --vlm; above 0, at most 3600).
    #[arg(long, default_value_t = 120.0)]
    pub timeout_s: f64,
    /// Seed of the fallback embedding table (as `drkl decide`); the checkpoint must have been
    /// trained on the same (its metadata names it; another is refused).
    #[arg(long, default_value_t = 0)]
    pub embedding_seed: u64,
    /// Width of the fallback embedding table (1 to 65536); the checkpoint must have been
    /// trained on the same.
    #[arg(long, default_value_t = drkl_vlm::repr::DEFAULT_FALLBACK_WIDTH)]
    pub embedding_width: usize,
    /// The built-in prompt template of the VLM's prompts (with --vlm): v2 says what images are
    /// sent (the scene's rendered bird's-eye views), v1 (the paper's text) "the current
    /// front-camera frame and four earlier frames sampled at 2 Hz".
    #[arg(long, value_enum, default_value = "v2")]
    pub prompt_version: super::common::PromptVersionArg,
}

/// The retrieval baselines of Table II and their depths.
const RETRIEVAL_DEPTHS: [usize; 2] = [5, 16];

/// Every planning condition: no evidence, the three representations of the scene-grounded
/// evidence, and the retrieval baselines at top-5 and top-16.
pub fn all_conditions() -> Vec<Condition> {
    let mut c = Condition::standard();
    for k in RETRIEVAL_DEPTHS {
        for m in ["knowval", "drivereg"] {
            c.push(Condition::new(&format!("{m}_top{k}"), Comparison::Source));
        }
    }
    c
}

pub struct ChainSource {
    pipeline: Pipeline,
    knowval: KnowValIndex,
    drivereg: DriveRegIndex,
    table: TokenEmbedding,
    vlm: Option<Box<dyn Vlm>>,
    prompt_version: PromptVersion,
    conditions: Vec<Condition>,
    cache: RefCell<HashMap<String, Rc<Outcome>>>,
}

impl ChainSource {
    pub fn new(
        pipeline: Pipeline,
        args: &ChainArgs,
        conditions: Vec<Condition>,
    ) -> CliResult<Self> {
        super::common::at_most(
            "--embedding-width",
            args.embedding_width,
            drkl_vlm::repr::MAX_FALLBACK_WIDTH,
            "values per vector",
            "give the width the checkpoint was trained on; default 64",
        )?;
        let table =
            TokenEmbedding::seeded(args.embedding_seed, args.embedding_width).map_err(|e| {
                CliError::msg(format!(
                    "--embedding-width {}: {e}; give the width the checkpoint was trained on \
                     (default 64)",
                    args.embedding_width
                ))
            })?;
        let vlm: Option<Box<dyn Vlm>> = match &args.vlm {
            None => None,
            Some(url) => {
                drkl_vlm::cli::check_timeout("--timeout-s", args.timeout_s)
                    .map_err(CliError::Message)?;
                let config = HttpConfig {
                    model: args.model.clone(),
                    timeout: Duration::from_secs_f64(args.timeout_s),
                    ..HttpConfig::new(url.clone())
                };
                Some(Box::new(
                    OpenAiChat::new(config).map_err(|e| CliError::msg(e.to_string()))?,
                ))
            }
        };
        let corpus = RuleCorpus::from_rule_base(pipeline.rule_base());
        Ok(ChainSource {
            knowval: KnowValIndex::new(corpus.clone(), Default::default()),
            drivereg: DriveRegIndex::new(corpus, Default::default()),
            pipeline,
            table,
            vlm,
            prompt_version: args.prompt_version.into(),
            conditions,
            cache: RefCell::new(HashMap::new()),
        })
    }

    fn outcome(&self, scene: &Scene) -> Result<Rc<Outcome>, String> {
        if let Some(o) = self.cache.borrow().get(&scene.id) {
            return Ok(o.clone());
        }
        let out = Rc::new(
            self.pipeline
                .reason(scene, &scene.id)
                .map_err(|e| e.to_string())?,
        );
        self.cache
            .borrow_mut()
            .insert(scene.id.clone(), out.clone());
        Ok(out)
    }
}

/// A retrieval baseline: its method name and depth.
type RetrievalSpec<'a> = Option<(&'a str, usize)>;

/// A condition's prompt mode, and for a retrieval baseline its method and depth.
fn mode_of(condition: &Condition) -> Result<(Mode, RetrievalSpec<'_>), String> {
    if let Some((method, k)) = condition.name.split_once("_top") {
        let k: usize = k
            .parse()
            .map_err(|_| format!("condition `{}`: bad depth", condition.name))?;
        return Ok((Mode::Retrieved, Some((method, k))));
    }
    Mode::parse(&condition.name)
        .filter(|m| *m != Mode::Retrieved)
        .map(|m| (m, None))
        .ok_or_else(|| {
            format!(
                "condition `{}` is not an evidence mode (none, inferred, descriptions, both) or a retrieval baseline",
                condition.name
            )
        })
}

/// The risks aimed at the ego, as the policy sees them in a mode: bound to their source agent
/// (inferred, both), or only the activated rule (descriptions), or nothing (none).
pub fn risk_cues(
    mode: Mode,
    evidence: &Evidence,
    scene: &Scene,
    f: &SceneFeatures,
) -> Vec<RiskCue> {
    let names = drkl_scene::adapter::entity_names(scene);
    let to_ego = evidence
        .risks
        .iter()
        .filter(|r| r.target.starts_with("ego"));
    match mode {
        Mode::None | Mode::Retrieved => Vec::new(),
        Mode::Descriptions => {
            let mut rules: Vec<&str> = to_ego.map(|r| r.rule.as_str()).collect();
            rules.sort_unstable();
            rules.dedup();
            rules
                .into_iter()
                .map(|r| RiskCue {
                    risk_type: r.to_string(),
                    source_slot: None,
                })
                .collect()
        }
        Mode::Inferred | Mode::Both => to_ego
            .map(|r| {
                let id = names
                    .iter()
                    .find(|(_, n)| **n == r.source)
                    .map(|(id, _)| *id);
                RiskCue {
                    risk_type: r.risk_type.clone(),
                    source_slot: id.and_then(|id| f.agent_ids.iter().position(|a| *a == id)),
                }
            })
            .collect(),
    }
}

impl DecisionSource for ChainSource {
    fn conditions(&self) -> Vec<Condition> {
        self.conditions.clone()
    }

    fn decide(
        &self,
        scene: &Scene,
        f: &SceneFeatures,
        condition: &Condition,
    ) -> Result<SourcedDecision, String> {
        let (mode, retrieval) = mode_of(condition)?;
        let out = self.outcome(scene)?;
        let retrieved: Vec<String> = match retrieval {
            None => Vec::new(),
            Some((method, k)) => {
                let query = SceneQuery::from_facts(self.pipeline.rule_base(), &out.ir_facts);
                let r: &dyn Retriever = match method {
                    "knowval" => &self.knowval,
                    "drivereg" => &self.drivereg,
                    other => return Err(format!("unknown retrieval method `{other}`")),
                };
                r.retrieve(&query, k, Pool::RiskRules)
            }
        };
        match &self.vlm {
            Some(vlm) => {
                let ctx = Context::new(scene, &out.facts);
                let frames = scene_frames(scene, BevStyle::default())?;
                let p = prompt::prompt(
                    self.prompt_version.text(),
                    mode,
                    self.pipeline.rule_base(),
                    &ctx,
                    &out.evidence,
                    &retrieved,
                    &drkl_vlm::instructions(),
                    &VisualInput::of(&frames).describe(),
                )?;
                let request = VlmRequest {
                    id: scene.id.clone(),
                    frames,
                    prompt: drkl_vlm::cli::with_instructions(p),
                    prompt_version: Some(self.prompt_version.as_str().to_string()),
                };
                let decided = Decider::new(vlm.as_ref(), &self.table, 3)
                    .decide(&request)
                    .map_err(|e| e.to_string())?;
                let Decision { lon, lat, .. } = decided.answer.decision;
                Ok(SourcedDecision {
                    repr: decided.repr,
                    command: Command { lon, lat },
                    origin: Origin::Vlm,
                })
            }
            None => {
                // Retrieved rules reach the policy unbound, as they reach a VLM's prompt.
                let cues = match retrieval {
                    Some(_) => retrieved
                        .iter()
                        .map(|r| RiskCue {
                            risk_type: r.clone(),
                            source_slot: None,
                        })
                        .collect(),
                    None => risk_cues(mode, &out.evidence, scene, f),
                };
                let command = policy::decide(f, scene.route.as_ref().map(|r| r.command), &cues);
                let repr = self.table.embed(&Decision {
                    rationale: String::new(),
                    lon: command.lon,
                    lat: command.lat,
                });
                Ok(SourcedDecision {
                    repr,
                    command,
                    origin: Origin::FallbackPolicy,
                })
            }
        }
    }
}

/// The checkpoint to use: the one given, else `models/planner.safetensors` here, else the one
/// committed in the repository this binary was built from.
pub fn checkpoint_path(given: Option<&std::path::Path>) -> std::path::PathBuf {
    if let Some(p) = given {
        return p.to_path_buf();
    }
    let local = std::path::PathBuf::from(drkl_planner::command::train::DEFAULT_CHECKPOINT);
    if local.exists() {
        return local;
    }
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../"))
        .join(drkl_planner::command::train::DEFAULT_CHECKPOINT)
}

pub fn load_planner(given: Option<&std::path::Path>) -> CliResult<drkl_planner::Planner> {
    let path = checkpoint_path(given);
    crate::output::register_input(&path);
    drkl_planner::Planner::load(&path).map_err(|e| {
        CliError::msg(format!(
            "{e}\n  help: train one with `drkl train-planner -o {}` or pass --checkpoint FILE",
            path.display()
        ))
    })
}
