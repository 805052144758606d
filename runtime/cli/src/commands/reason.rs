//! `drkl reason SCENE`: the risk evidence Z_s of a scene (events and risks), as JSON or text;
//! `--explain` adds the derivation tree of every risk relation.

use super::common::{out_path, warn_all, SceneArgs};
use crate::error::CliResult;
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
    explanations: Vec<Explanation>,
}

#[derive(Serialize)]
struct Explanation {
    fact: String,
    tree: String,
}

pub fn run(a: ReasonArgs) -> CliResult {
    let mut p = a.scene.pipeline()?;
    p.extract.all_frames = a.all_frames;
    let scene = a.scene.read_for(&a.output)?;
    let out = p.evidence(&scene, &a.scene.file())?;
    warn_all(&out.warnings);
    let rb = p.rule_base();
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
            let mut s = if a.explain {
                serde_json::to_string_pretty(&Explained {
                    evidence: &out.evidence,
                    explanations,
                })
            } else {
                serde_json::to_string_pretty(&out.evidence)
            }
            .expect("evidence serializes");
            s.push('\n');
            s
        }
        Format::Text => {
            let mut s = drkl_evidence::to_text(&out.evidence);
            for e in explanations {
                s.push_str(&format!("\nwhy {}:\n{}\n", e.fact, e.tree.trim_end()));
            }
            s
        }
    };
    emit(out_path(&a.output), &text)
}
