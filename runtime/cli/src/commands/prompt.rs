//! `drkl prompt SCENE --mode M`: the prompt p_s = T(c_s, Z_s) in one evidence mode.

use super::common::{out_path, read_template, warn_all, ModeArg, PromptVersionArg, SceneArgs};
use crate::error::{CliError, CliResult};
use crate::output::emit;
use drkl_evidence::prompt::{self, Mode};
use drkl_evidence::Context;
use std::path::PathBuf;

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
    /// The built-in template: v2 (prompt-v2) says what images `drkl decide` sends with the
    /// prompt for this scene and --camera images (how many, how far apart, camera images or
    /// rendered bird's-eye views); v1 (prompt-v1, the paper's text) always says "the current
    /// front-camera frame and four earlier frames sampled at 2 Hz".
    #[arg(long, value_enum, default_value = "v2")]
    pub prompt_version: PromptVersionArg,
    /// Another template file instead of a built-in one: text with the placeholders
    /// {{context}}, {{evidence}} and {{instructions}} (each required), {{evidence_title}},
    /// {{visual_input}} (the sentence saying what images are sent), an optional
    /// {{#evidence}}…{{/evidence}} block (dropped in mode none) and {{! comments }}; any
    /// other {{tag}} is an error.
    #[arg(long, conflicts_with = "prompt_version")]
    pub template: Option<PathBuf>,
    // The images the prompt will go with (`drkl decide --prompt FILE --camera IMG...`): the
    // visual-input sentence is worded for them as `drkl decide` sends them; the images are not
    // read. Without them, for the rendered bird's-eye views `drkl decide` sends.
    #[command(flatten)]
    pub camera: drkl_vlm::cli::CameraArgs,
    /// Write the prompt here instead of stdout (atomically).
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
        Some(path) => {
            crate::output::register_input(std::path::Path::new(path));
            std::fs::read_to_string(path)
                .map_err(|e| CliError::msg(format!("--retrieved @{path}: cannot read: {e}")))?
        }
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
    // Only the retrieved mode lists retrieved rules: elsewhere they would be silently unused.
    if mode != Mode::Retrieved && a.retrieved.is_some() {
        return Err(CliError::msg(
            "--retrieved is used only with --mode retrieved; drop it or pass --mode retrieved",
        ));
    }
    let template = read_template(a.template.as_deref(), a.prompt_version.into())?;
    for c in &a.camera.cameras {
        crate::output::register_input(c);
    }
    let p = a.scene.pipeline()?;
    // An unknown id is the --retrieved list's fault, not the template's: say so before the
    // prompt is built.
    if mode == Mode::Retrieved {
        let rb = p.rule_base();
        let unknown: Vec<&str> = ids
            .iter()
            .filter(|id| rb.rule_by_name(id).is_none())
            .map(String::as_str)
            .collect();
        if !unknown.is_empty() {
            let names: Vec<String> = unknown.iter().map(|u| format!("`{u}`")).collect();
            let what = if names.len() == 1 {
                "is not a rule"
            } else {
                "are not rules"
            };
            return Err(CliError::msg(format!(
                "--retrieved: {} {what} of the rule base ({}); give rule names as the rule base \
                 spells them (e.g. the ids `drkl eval retrieval --ids-dir DIR` writes)",
                names.join(", "),
                a.scene.rules.as_ref().map_or_else(
                    || "the built-in one".to_string(),
                    |r| r.display().to_string()
                )
            )));
        }
    }
    let scene = a.scene.read_for(&a.output)?;
    let out = p.reason(&scene, &a.scene.file())?;
    warn_all(&out.warnings);
    let ctx = Context::new(&scene, &out.facts);
    // Worded by the rule `drkl decide` sends its frames by.
    let visual = drkl_vlm::cli::visual_input(&a.camera, &scene)
        .map_err(|e| CliError::msg(format!("{}: {e}", a.scene.file())))?;
    let text = prompt::prompt(
        &template.text,
        mode,
        p.rule_base(),
        &ctx,
        &out.evidence,
        &ids,
        &drkl_vlm::instructions(),
        &visual.describe(),
    )
    .map_err(|e| {
        CliError::msg(format!(
            "{}: {e}",
            a.template
                .as_ref()
                .map_or(template.version.clone(), |t| t.display().to_string())
        ))
    })?;
    emit(out_path(&a.output), &text)
}
