//! `drkl decide SCENE --vlm URL [--backend openai|sglang|replay]`: reason over the scene, build
//! the prompt p_s in an evidence mode, ask the VLM, print the four-level answer and write d_s.
//! The VLM half (frames, backends, parsing, d_s) is `drkl_vlm::cli`; this module adds the
//! risk-evidence prompt.

use super::common::{
    read_template, warn_all, AdapterArgs, ChosenTemplate, ModeArg, PromptVersionArg,
};
use crate::error::{CliError, CliResult};
use crate::output::{
    check_folder, check_output, emit, read_scene, refuse_same_outputs, register_input,
    write_all_atomic, Folders,
};
use crate::pipeline::Pipeline;
use drkl_evidence::prompt::{self, Mode, PromptVersion};
use drkl_evidence::Context;
use drkl_vlm::cli::BackendKind;
use drkl_vlm::request::VisualInput;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, clap::Args)]
pub struct DecideCommandArgs {
    #[command(flatten)]
    pub vlm: drkl_vlm::cli::DecideArgs,
    /// Evidence mode of the prompt: none, inferred, descriptions or both (for retrieved rules,
    /// write the prompt with `drkl prompt --mode retrieved` and pass it with --prompt).
    #[arg(long, value_enum, default_value = "both")]
    pub mode: ModeArg,
    /// The built-in template (default v2): v2 (prompt-v2) says what images are sent with the
    /// prompt (the frames this request attaches: how many, how far apart, camera images or
    /// rendered bird's-eye views); v1 (prompt-v1, the paper's text) always says "the current
    /// front-camera frame and four earlier frames sampled at 2 Hz". With --prompt FILE it
    /// builds nothing: it states the template that made FILE (`drkl prompt --prompt-version
    /// V -o FILE`), for the report and the --record recording; without it such a prompt's
    /// version is recorded as `unknown`.
    #[arg(long, value_enum)]
    pub prompt_version: Option<PromptVersionArg>,
    /// The prompt template (as `drkl prompt --template`; checked the same way, its
    /// {{visual_input}} filled from the frames sent) instead of a built-in one; not with
    /// --prompt, which gives the whole prompt.
    #[arg(long, conflicts_with_all = ["prompt", "prompt_version"])]
    pub template: Option<PathBuf>,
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
    let v = &a.vlm;
    drkl_vlm::cli::validate(v).map_err(|e| CliError::msg(e.to_string()))?;
    // Every file read is an input no output may replace (`--vlm rec.jsonl -o rec.jsonl`).
    let scene = read_scene(&v.scene)?;
    for p in v.prompt.iter().chain(&v.camera.cameras).chain(&v.embedding) {
        register_input(p);
    }
    if v.backend == BackendKind::Replay {
        register_input(Path::new(&v.vlm));
    }
    let built_in = a.prompt_version.unwrap_or(PromptVersionArg::V2);
    let template = read_template(a.template.as_deref(), built_in.into())?;
    // The outputs are checked before the VLM is asked.
    let ds = drkl_vlm::cli::ds_path(v, &scene.id);
    check_output("-o", &ds, Folders::MustExist)?;
    if let Some(record) = &v.record {
        refuse_same_outputs(&[("-o", &ds), ("--record", record)])?;
        // The recording is appended to as answers come, so it is checked here.
        check_output("--record", record, Folders::MustExist)?;
    }
    if let Some(dir) = &v.save_frames {
        check_folder("--save-frames", dir)?;
    }
    let vlm_error = |e: drkl_vlm::cli::DecideCommandError| CliError::msg(e.to_string());
    // The frames first: the prompt says what they are.
    let frames = drkl_vlm::cli::frames(&v.camera, &scene).map_err(vlm_error)?;
    // `decide_frames` reads a `--prompt FILE` itself; its version is the one stated, or
    // `unknown`.
    let (prompt, version) = match &v.prompt {
        Some(_) => {
            let stated = a.prompt_version.map(|s| PromptVersion::from(s).as_str());
            (None, stated.unwrap_or(UNKNOWN_PROMPT_VERSION))
        }
        None => {
            let visual = VisualInput::of(&frames).describe();
            (
                Some(evidence_prompt(&a, &scene, &template, &visual)?),
                template.version.as_str(),
            )
        }
    };
    let done = drkl_vlm::cli::decide_frames(v, &scene, frames, prompt, Some(version.to_string()))
        .map_err(vlm_error)?;
    // d_s and the frames together or not at all (the frames' folder made if missing).
    write_all_atomic(&done.files, Folders::Made)?;
    emit(None, &done.report)
}

/// What the report and the recording name as the version of a `--prompt FILE` prompt given
/// without `--prompt-version`: said outright, where a missing field would read like a
/// recording made before versions were recorded.
pub const UNKNOWN_PROMPT_VERSION: &str = "unknown";

/// p_s = T(c_s, Z_s) with the template (built-in or `--template`), as `drkl prompt` writes it,
/// its visual-input sentence `visual` worded for the frames sent.
fn evidence_prompt(
    a: &DecideCommandArgs,
    scene: &drkl_scene::Scene,
    template: &ChosenTemplate,
    visual: &str,
) -> CliResult<String> {
    let mode = Mode::from(a.mode);
    if mode == Mode::Retrieved {
        return Err(CliError::msg(
            "--mode retrieved needs the retrieved rule ids: write the prompt with `drkl prompt --mode retrieved --retrieved …` and pass it with --prompt FILE",
        ));
    }
    let mut p = Pipeline::from_option(a.rules.as_deref())?;
    a.adapter.apply(&mut p)?;
    let file = a.vlm.scene.display().to_string();
    let out = p.reason(scene, &file)?;
    warn_all(&out.warnings);
    let ctx = Context::new(scene, &out.facts);
    prompt::prompt(
        &template.text,
        mode,
        p.rule_base(),
        &ctx,
        &out.evidence,
        &[],
        &drkl_vlm::instructions(),
        visual,
    )
    .map_err(|e| {
        CliError::msg(format!(
            "{}: {e}",
            a.template
                .as_ref()
                .map_or(template.version.clone(), |t| t.display().to_string())
        ))
    })
}
