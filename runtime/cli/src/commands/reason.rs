//! `drkl reason SCENE`: the risk evidence Z_s of a scene (events and risks), as JSON or text;
//! `--explain` adds the derivation tree of every risk relation, `--why-not RULE` where a rule
//! that concludes nothing in the scene stops matching it.

use super::common::{out_path, warn_all, SceneArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use drkl_evidence::Evidence;
use serde::Serialize;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    Json,
    Text,
}

#[derive(Debug, Clone, clap::Args)]
pub struct ReasonArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Output format: the evidence as JSON, or as text for people.
    #[arg(long, value_enum, default_value = "json")]
    pub format: Format,
    /// Write here instead of stdout (atomically).
    #[arg(long, short)]
    pub output: Option<PathBuf>,
    /// Add the derivation tree of every risk relation.
    #[arg(long)]
    pub explain: bool,
    /// Report events of the history frames too.
    #[arg(long)]
    pub all_frames: bool,
    /// Say where RULE stops matching the scene when it concludes nothing: the first of its
    /// conditions, in the order written, that no match of the scene's facts passes, with the
    /// values the matches had there (repeatable).
    #[arg(long = "why-not", value_name = "RULE")]
    pub why_not: Vec<String>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "reason",
    "Risk evidence of a scene: events and risks",
    ReasonArgs,
    run
);

#[derive(Serialize)]
struct Explained<'a> {
    #[serde(flatten)]
    evidence: &'a Evidence,
    #[serde(skip_serializing_if = "Option::is_none")]
    explanations: Option<Vec<Explanation>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    why_not: Option<Vec<WhyNot>>,
}

/// `--why-not RULE`: whether the rule fires in the scene, and if not, where it stops.
#[derive(Serialize)]
struct WhyNot {
    rule: String,
    fires: bool,
    /// How many of its conditions held before the one that failed.
    #[serde(skip_serializing_if = "Option::is_none")]
    held: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    fails_at: Option<String>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    found: Vec<String>,
    /// Whether only the first matches were followed to the failing condition.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    partial: bool,
}

/// The rules `--why-not` names, each looked up (an unknown name is an error that suggests the
/// nearest rule name), before the scene is read.
pub(crate) fn why_not_rules(
    rb: &drkl_ir::RuleBase,
    names: &[String],
) -> CliResult<Vec<drkl_ir::RuleId>> {
    names
        .iter()
        .map(|name| {
            rb.rule_by_name(name).ok_or_else(|| {
                let rules = rb.rules.iter().map(|r| r.name.as_str());
                let hint = drklc::diagnostics::did_you_mean(name, rules)
                    .map(|n| format!(": did you mean `{n}`?"))
                    .unwrap_or_default();
                CliError::msg(format!(
                    "--why-not {name}: the rule base has no rule `{name}`{hint}"
                ))
            })
        })
        .collect()
}

#[derive(Serialize)]
struct Explanation {
    fact: String,
    tree: String,
}

pub fn run(a: ReasonArgs) -> CliResult {
    let mut p = a.scene.pipeline()?;
    p.extract.all_frames = a.all_frames;
    let why_not_rules = why_not_rules(p.rule_base(), &a.why_not)?;
    let scene = a.scene.read_for(&a.output)?;
    let out = p.evidence(&scene, &a.scene.file())?;
    warn_all(&out.warnings);
    let rb = p.rule_base();
    // Each as JSON, and as a line for the text format.
    let (why_not, why_not_lines): (Vec<WhyNot>, Vec<String>) = why_not_rules
        .iter()
        .map(
            |&r| match drkl_ir::near_miss::why_silent(rb, &out.closure, r) {
                None => {
                    let rule = rb.rule(r).name.clone();
                    let line = format!("`{rule}` fires in this scene");
                    let w = WhyNot {
                        rule,
                        fires: true,
                        held: None,
                        fails_at: None,
                        found: Vec::new(),
                        partial: false,
                    };
                    (w, line)
                }
                Some(m) => {
                    let line = m.text();
                    let w = WhyNot {
                        rule: m.rule,
                        fires: false,
                        held: Some(m.held),
                        fails_at: Some(m.condition),
                        found: m.found,
                        partial: m.partial,
                    };
                    (w, line)
                }
            },
        )
        .unzip();
    let explanations: Vec<Explanation> = if a.explain {
        let mut seen = std::collections::BTreeSet::new();
        out.evidence
            .risks
            .iter()
            .filter(|r| seen.insert((r.source.clone(), r.target.clone())))
            .filter_map(|r| drkl_evidence::evidence::risk_fact(rb, &out.closure, r))
            .filter_map(|f| {
                let tree = out.closure.explain(rb, f)?;
                Some(Explanation {
                    fact: out.closure.fact_text(rb, f),
                    tree: tree.to_string(),
                })
            })
            .collect()
    } else {
        vec![]
    };
    let text = match a.format {
        Format::Json => {
            let mut s = serde_json::to_string_pretty(&Explained {
                evidence: &out.evidence,
                explanations: a.explain.then_some(explanations),
                why_not: (!a.why_not.is_empty()).then_some(why_not),
            })
            .expect("evidence serializes");
            s.push('\n');
            s
        }
        Format::Text => {
            let mut s = drkl_evidence::to_text(&out.evidence);
            for e in explanations {
                s.push_str(&format!("\nwhy {}:\n{}\n", e.fact, e.tree.trim_end()));
            }
            for line in &why_not_lines {
                s.push_str(&format!("\nwhy not: {line}\n"));
            }
            s
        }
    };
    emit(out_path(&a.output), &text)
}
