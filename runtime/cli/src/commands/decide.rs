//! `drkl decide SCENE --vlm URL [--backend openai|sglang|replay]`: reason over the scene, build
//! the prompt p_s in an evidence mode, ask the VLM, print the four-level answer and write d_s.
//! The VLM half (frames, backends, parsing, d_s) is `drkl_vlm::cli`; this module adds the
//! risk-evidence prompt.

use super::common::{warn_all, AdapterArgs};
use super::prompt::ModeArg;
use crate::error::{CliError, CliResult};
use crate::pipeline::Pipeline;
use drkl_evidence::prompt::{self, Mode};
use drkl_evidence::Context;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Args)]
pub struct DecideCommandArgs {
    #[command(flatten)]
    pub vlm: drkl_vlm::cli::DecideArgs,
    /// Evidence mode of the prompt: none, inferred, descriptions or both (for retrieved rules,
    /// write the prompt with `drkl prompt --mode retrieved` and pass it with --prompt).
    #[arg(long, value_enum, default_value = "both")]
    pub mode: ModeArg,
    /// Run this rule base through the reference interpreter instead of the generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "decide",
    "Ask the VLM for the four-level answer of a scene and write its decision representation d_s",
    DecideCommandArgs,
    run
);

pub fn run(a: DecideCommandArgs) -> CliResult {
    let prompt = match a.vlm.prompt {
        Some(_) => None,
        None => Some(evidence_prompt(&a)?),
    };
    let stdout = std::io::stdout();
    drkl_vlm::cli::run(&a.vlm, prompt, &mut stdout.lock()).map_err(|e| CliError::msg(e.to_string()))
}

/// p_s = T(c_s, Z_s) with the built-in template, as `drkl prompt` writes it.
fn evidence_prompt(a: &DecideCommandArgs) -> CliResult<String> {
    let mode = Mode::from(a.mode);
    if mode == Mode::Retrieved {
        return Err(CliError::msg(
            "--mode retrieved needs the retrieved rule ids: write the prompt with `drkl prompt --mode retrieved --retrieved …` and pass it with --prompt FILE",
        ));
    }
    let mut p = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut p)?;
    let file = a.vlm.scene.display().to_string();
    let scene = drkl_scene::read_scene(&a.vlm.scene)?;
    let out = p.reason(&scene, &file)?;
    warn_all(&out.warnings);
    let ctx = Context::new(&scene, &out.facts);
    prompt::prompt(
        prompt::TEMPLATE_V1,
        mode,
        p.rule_base(),
        &ctx,
        &out.evidence,
        &[],
        &drkl_vlm::instructions(),
    )
    .map_err(|e| CliError::msg(format!("prompt-v1: {e}")))
}
