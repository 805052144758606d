//! `drkl prompt SCENE --mode M`: the prompt p_s = T(c_s, Z_s) in one evidence mode.

use super::common::{out_path, warn_all, SceneArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use drkl_evidence::prompt::{self, Mode};
use drkl_evidence::Context;
use std::path::PathBuf;

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModeArg {
    None,
    Inferred,
    Descriptions,
    Both,
    Retrieved,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::None => Mode::None,
            ModeArg::Inferred => Mode::Inferred,
            ModeArg::Descriptions => Mode::Descriptions,
            ModeArg::Both => Mode::Both,
            ModeArg::Retrieved => Mode::Retrieved,
        }
    }
}

#[derive(Debug, Clone, clap::Args)]
pub struct PromptArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Evidence mode: none, inferred (events and bound risk relations), descriptions (the
    /// activated rules' descriptions), both, or retrieved (rules given by --retrieved).
    #[arg(long, value_enum, default_value = "both")]
    pub mode: ModeArg,
    /// Rule ids for `--mode retrieved`, comma-separated, or @FILE with one id per line.
    #[arg(long)]
    pub retrieved: Option<String>,
    /// Another template file instead of the built-in prompt-v1.
    #[arg(long)]
    pub template: Option<PathBuf>,
    #[arg(long, short)]
    pub output: Option<PathBuf>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "prompt",
    "The VLM prompt of a scene in an evidence mode",
    PromptArgs,
    run
);

fn retrieved(spec: Option<&str>) -> CliResult<Vec<String>> {
    let Some(spec) = spec else { return Ok(vec![]) };
    let text = match spec.strip_prefix('@') {
        Some(path) => std::fs::read_to_string(path)
            .map_err(|e| CliError::msg(format!("{path}: cannot read: {e}")))?,
        None => spec.replace(',', "\n"),
    };
    Ok(text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .map(str::to_string)
        .collect())
}

pub fn run(a: PromptArgs) -> CliResult {
    let mode = Mode::from(a.mode);
    let ids = retrieved(a.retrieved.as_deref())?;
    if mode == Mode::Retrieved && a.retrieved.is_none() {
        return Err(CliError::msg(
            "--mode retrieved needs --retrieved ID,ID,... or --retrieved @FILE",
        ));
    }
    let template = match &a.template {
        Some(p) => std::fs::read_to_string(p)
            .map_err(|e| CliError::msg(format!("{}: cannot read: {e}", p.display())))?,
        None => prompt::TEMPLATE_V1.to_string(),
    };
    let p = a.scene.pipeline()?;
    let scene = a.scene.read()?;
    let out = p.reason(&scene, &a.scene.file())?;
    warn_all(&out.warnings);
    let ctx = Context::new(&scene, &out.facts);
    let text = prompt::prompt(
        &template,
        mode,
        p.rule_base(),
        &ctx,
        &out.evidence,
        &ids,
        &drkl_vlm::instructions(),
    )
    .map_err(|e| {
        CliError::msg(format!(
            "{}: {e}",
            a.template
                .as_ref()
                .map_or("prompt-v1".into(), |t| t.display().to_string())
        ))
    })?;
    emit(out_path(&a.output), &text)
}
