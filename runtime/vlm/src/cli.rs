//! `drkl decide SCENE --vlm URL [--backend openai|sglang|replay]`: one decision step for a scene.
//! The `drkl` binary registers [`DecideArgs`], checks them with [`validate`], and calls
//! [`decide`] with the scene and the prompt p_s it built from the scene's risk evidence (or
//! `None`, when `--prompt FILE` supplies it); [`decide`] writes nothing but the `--record`
//! recording, and the binary writes the files of its [`DecideOutput`] as one step.

use crate::backend::openai::OpenAiChat;
use crate::backend::replay::{Recorder, Replay};
use crate::backend::sglang::{ChatTemplate, SglangGenerate};
use crate::backend::{HttpConfig, Vlm, VlmError};
use crate::bev::{self, BevStyle};
use crate::decide::{DecideError, Decided, Decider};
use crate::repr::{
    ReprError, ReprSource, TokenEmbedding, DEFAULT_FALLBACK_WIDTH, MAX_FALLBACK_WIDTH,
};
use crate::request::{camera_offsets, Frame, FrameSlot, Image, VisualInput, VlmRequest};
use crate::{answer, instructions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The most answers one step asks for (`--attempts`).
pub const MAX_ATTEMPTS: u32 = 10;
/// The most extra HTTP attempts (`--retries`).
pub const MAX_RETRIES: u32 = 10;
/// The most tokens one answer may have (`--max-tokens`): far above a four-level answer
/// (hundreds), the context length of today's VLMs.
pub const MAX_TOKENS: u32 = 131_072;
/// The longest limit for one HTTP attempt, seconds (`--timeout-s`): an hour.
pub const MAX_TIMEOUT_S: f64 = 3600.0;

/// Refuses a size or count option above its maximum, naming the flag, the maximum and the
/// fix: `--agents 100000: at most 500 participants per generated scene; give 500 or less
/// (default 30)`. For the options of every `drkl` command (docs/runtime.md, "Limits").
pub fn at_most<T: PartialOrd + std::fmt::Display>(
    flag: &str,
    value: T,
    max: T,
    unit: &str,
    hint: &str,
) -> Result<(), String> {
    if value > max {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        let hint = if hint.is_empty() {
            String::new()
        } else {
            format!(" ({hint})")
        };
        return Err(format!(
            "{flag} {value}: at most {max}{unit}; give {max} or less{hint}"
        ));
    }
    Ok(())
}

/// Refuses a timeout that is not a positive number of seconds up to [`MAX_TIMEOUT_S`].
pub fn check_timeout(flag: &str, seconds: f64) -> Result<(), String> {
    if !(seconds.is_finite() && seconds > 0.0) {
        return Err(format!(
            "{flag} {seconds}: must be a positive number of seconds (default 120)"
        ));
    }
    at_most(flag, seconds, MAX_TIMEOUT_S, "seconds", "default 120")
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    /// OpenAI-compatible chat completions (vLLM, SGLang, llama.cpp server); no hidden states.
    Openai,
    /// SGLang's native /generate with hidden states (server run with --enable-return-hidden-states).
    Sglang,
    /// Recorded responses: --vlm names a JSON Lines recording.
    Replay,
}

/// The visual input's options, shared by `drkl decide` (which sends the frames) and `drkl
/// prompt` (which words the prompt for them): camera images, else rendered bird's-eye views.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct CameraArgs {
    /// Camera images, oldest first, the current frame last (up to five, 2 Hz apart): sent by
    /// `drkl decide`; `drkl prompt` only counts them, to word the prompt for them. Without them
    /// the frames are rendered bird's-eye views of the scene: the current frame and the earlier
    /// frames the scene has at 2 Hz, up to 2 s back.
    #[arg(long = "camera", num_args = 1..=5)]
    pub cameras: Vec<PathBuf>,
    /// Caption name of the camera images.
    #[arg(long, default_value = "front camera")]
    pub camera_view: String,
}

/// Arguments of `drkl decide`.
#[derive(Debug, Clone, clap::Args)]
pub struct DecideArgs {
    /// The scene file (DRKL scene format, JSON).
    pub scene: PathBuf,
    /// Server base URL (e.g. http://127.0.0.1:30000), or the recording file for --backend replay.
    #[arg(long)]
    pub vlm: String,
    /// How to reach the VLM: chat completions, SGLang with hidden states, or a recording.
    #[arg(long, value_enum, default_value = "openai")]
    pub backend: BackendKind,
    /// Model name sent with chat completions.
    #[arg(long, default_value = "default")]
    pub model: String,
    /// Environment variable holding the API key, sent as a bearer token.
    #[arg(long)]
    pub api_key_env: Option<String>,
    /// Limit for one HTTP attempt, seconds (above 0, at most 3600).
    #[arg(long, default_value_t = 120.0)]
    pub timeout_s: f64,
    /// Extra HTTP attempts after timeouts, HTTP 429/5xx or cut-off bodies (at most 10).
    #[arg(long, default_value_t = 2)]
    pub retries: u32,
    /// Answers asked for at most, when answers do not follow the four-level format (1 to 10).
    #[arg(long, default_value_t = 3)]
    pub attempts: u32,
    /// Most tokens the VLM may generate for one answer (1 to 131072).
    #[arg(long, default_value_t = 1024)]
    pub max_tokens: u32,
    /// The prompt p_s as a text file (else the one `drkl` builds from the risk evidence). The
    /// format instructions are appended when it lacks them.
    #[arg(long)]
    pub prompt: Option<PathBuf>,
    #[command(flatten)]
    pub camera: CameraArgs,
    /// Write the frames sent (rendered or given) into this folder (created if missing), as
    /// `<scene id>-<i>.png|jpg`, together with d_s.
    #[arg(long)]
    pub save_frames: Option<PathBuf>,
    /// Where to write d_s (.json or .safetensors); default `<scene id>.ds.json`.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Fallback embedding table (safetensors, tensor `embedding` [35, width]) for backends
    /// without hidden states; default a seeded table.
    #[arg(long)]
    pub embedding: Option<PathBuf>,
    /// Seed of the seeded fallback table (without --embedding); a planner checkpoint must
    /// have been trained on the same.
    #[arg(long, default_value_t = 0)]
    pub embedding_seed: u64,
    /// Width of the seeded fallback table (without --embedding), 1 to 65536.
    #[arg(long, default_value_t = DEFAULT_FALLBACK_WIDTH)]
    pub embedding_width: usize,
    /// Append every response to this recording (replayable with --backend replay; not with
    /// --backend replay itself).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Print the answer and d_s summary as JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, thiserror::Error)]
pub enum DecideCommandError {
    #[error(transparent)]
    Scene(#[from] drkl_scene::SceneError),
    #[error("{0}")]
    Input(String),
    #[error(transparent)]
    Vlm(#[from] VlmError),
    #[error(transparent)]
    Decide(Box<DecideError>),
    #[error(transparent)]
    Repr(#[from] ReprError),
    #[error("writing the output: {0}")]
    Output(#[from] std::io::Error),
}

/// What one decision step produced, not yet written: the caller writes the files as one step
/// and prints the report.
pub struct DecideOutput {
    /// `(path, bytes)`: d_s first, then the frames of `--save-frames`.
    pub files: Vec<(PathBuf, Vec<u8>)>,
    /// The answer and the d_s summary, as `drkl decide` prints them.
    pub report: String,
}

/// Refuses options that cannot work (checked before any request), naming the flag.
pub fn validate(args: &DecideArgs) -> Result<(), DecideCommandError> {
    if args.attempts == 0 {
        return Err(DecideCommandError::Input(
            "--attempts 0: at least one answer must be asked for; give 1 or more (default 3)"
                .to_string(),
        ));
    }
    if args.backend == BackendKind::Replay && args.record.is_some() {
        return Err(DecideCommandError::Input(
            "--record: a replayed recording is not recorded again; drop --record, or record \
             from a live backend (openai or sglang)"
                .to_string(),
        ));
    }
    if args.embedding.is_none() && args.embedding_width == 0 {
        return Err(DecideCommandError::Input(
            "--embedding-width 0: the fallback embedding needs a width above 0; give the width \
             the planner was trained on (default 64)"
                .to_string(),
        ));
    }
    if args.max_tokens == 0 {
        return Err(DecideCommandError::Input(
            "--max-tokens 0: the VLM could not answer; give 1 or more (default 1024)".to_string(),
        ));
    }
    let limits = [
        at_most(
            "--attempts",
            args.attempts,
            MAX_ATTEMPTS,
            "answers",
            "default 3",
        ),
        at_most(
            "--retries",
            args.retries,
            MAX_RETRIES,
            "extra attempts",
            "default 2",
        ),
        at_most(
            "--max-tokens",
            args.max_tokens,
            MAX_TOKENS,
            "tokens",
            "default 1024",
        ),
        at_most(
            "--embedding-width",
            args.embedding_width,
            MAX_FALLBACK_WIDTH,
            "values per vector",
            "give the width the planner was trained on; default 64",
        ),
        check_timeout("--timeout-s", args.timeout_s),
    ];
    limits
        .into_iter()
        .collect::<Result<(), String>>()
        .map_err(DecideCommandError::Input)
}

/// Where d_s goes: `--out`, else `<scene id>.ds.json`.
pub fn ds_path(args: &DecideArgs, scene_id: &str) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{scene_id}.ds.json")))
}

/// One decision step for `scene` (read from `args.scene` by the caller), writing nothing but
/// the `--record` recording: [`frames`], then [`decide_frames`] with a prompt of unknown version.
pub fn decide(
    args: &DecideArgs,
    scene: &drkl_scene::Scene,
    prompt: Option<String>,
) -> Result<DecideOutput, DecideCommandError> {
    validate(args)?;
    let frames = frames(&args.camera, scene)?;
    decide_frames(args, scene, frames, prompt, None)
}

/// One decision step with the frames already made ([`frames`]): the caller words the prompt
/// for exactly these frames (`VisualInput::of(&frames)`), or passes none with `--prompt FILE`
/// (read here), and names the template that made it (`prompt_version`, reported and
/// recorded; `None` when not known).
pub fn decide_frames(
    args: &DecideArgs,
    scene: &drkl_scene::Scene,
    frames: Vec<Frame>,
    prompt: Option<String>,
    prompt_version: Option<String>,
) -> Result<DecideOutput, DecideCommandError> {
    validate(args)?;
    let (prompt, prompt_version) = match (&args.prompt, prompt) {
        (Some(path), _) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                DecideCommandError::Input(format!("--prompt {}: cannot read: {e}", path.display()))
            })?;
            // An empty prompt would send the VLM the answer format alone, no scene.
            if text.trim().is_empty() {
                return Err(DecideCommandError::Input(format!(
                    "--prompt {}: the file is empty; write the prompt with `drkl prompt SCENE -o \
                     FILE`, or leave --prompt out to build it from the scene's risk evidence",
                    path.display()
                )));
            }
            (text, prompt_version)
        }
        (None, Some(p)) => (p, prompt_version),
        (None, None) => {
            return Err(DecideCommandError::Input(
                "no prompt: pass --prompt FILE with the risk-evidence prompt p_s".to_string(),
            ))
        }
    };
    let request = VlmRequest {
        id: scene.id.clone(),
        frames,
        prompt: with_instructions(prompt),
        prompt_version,
    };
    let mut files = Vec::new();
    let table = match &args.embedding {
        Some(path) => TokenEmbedding::load(path)?,
        None => TokenEmbedding::seeded(args.embedding_seed, args.embedding_width)?,
    };
    let vlm = backend(args)?;
    let decided = Decider::new(vlm.as_ref(), &table, args.attempts)
        .decide(&request)
        .map_err(|e| DecideCommandError::Decide(Box::new(e)))?;
    let ds_path = ds_path(args, &scene.id);
    files.push((ds_path.clone(), decided.repr.to_bytes(&ds_path)?));
    if let Some(dir) = &args.save_frames {
        files.extend(frame_files(dir, &scene.id, &request.frames));
    }
    let mut report_bytes = Vec::new();
    report(
        &mut report_bytes,
        args,
        &request,
        &vlm.describe(),
        &decided,
        &ds_path,
    )?;
    Ok(DecideOutput {
        files,
        report: String::from_utf8_lossy(&report_bytes).into_owned(),
    })
}

/// The prompt, with the format instructions appended unless it already carries them.
pub fn with_instructions(prompt: String) -> String {
    if prompt.contains(answer::DECISION_HEADER) && prompt.contains(crate::PLAN_TOKEN) {
        prompt
    } else {
        format!("{}\n\n{}", prompt.trim_end(), instructions())
    }
}

/// Where each frame of the visual input comes from.
enum Source<'a> {
    /// The scene's frame of this id, rendered as a bird's-eye view.
    Render(i64),
    /// A camera image file.
    Camera(&'a Path),
}

/// The one rule for which frames `drkl decide` sends: the camera images, the last the current
/// frame and each earlier one 0.5 s before the next; without them the scene's frames at 2 Hz
/// ([`bev::scene_slots`]), rendered.
fn plan<'a>(
    camera: &'a CameraArgs,
    scene: &drkl_scene::Scene,
) -> Result<Vec<(FrameSlot, Source<'a>)>, DecideCommandError> {
    if camera.cameras.is_empty() {
        let slots = bev::scene_slots(scene).map_err(DecideCommandError::Input)?;
        return Ok(slots
            .into_iter()
            .map(|(offset_s, frame)| {
                let slot = FrameSlot {
                    offset_s,
                    view: bev::BEV_VIEW.to_string(),
                };
                (slot, Source::Render(frame))
            })
            .collect());
    }
    let offsets = camera_offsets(camera.cameras.len()).ok_or_else(|| {
        DecideCommandError::Input(format!(
            "--camera: {} images; at most {} (the current frame and four earlier ones at 2 Hz)",
            camera.cameras.len(),
            crate::request::FRAME_OFFSETS.len()
        ))
    })?;
    Ok(camera
        .cameras
        .iter()
        .zip(offsets)
        .map(|(path, &offset_s)| {
            let slot = FrameSlot {
                offset_s,
                view: camera.camera_view.clone(),
            };
            (slot, Source::Camera(path.as_path()))
        })
        .collect())
}

/// What `drkl decide` would show the VLM for this scene and these options, without reading
/// or rendering an image: `drkl prompt` words the prompt's visual-input sentence from it.
pub fn visual_input(
    camera: &CameraArgs,
    scene: &drkl_scene::Scene,
) -> Result<VisualInput, DecideCommandError> {
    Ok(VisualInput {
        frames: plan(camera, scene)?.into_iter().map(|(s, _)| s).collect(),
    })
}

/// The frames `drkl decide` sends: the camera images read, or the scene's frames rendered
/// (the frames [`visual_input`] describes).
pub fn frames(
    camera: &CameraArgs,
    scene: &drkl_scene::Scene,
) -> Result<Vec<Frame>, DecideCommandError> {
    plan(camera, scene)?
        .into_iter()
        .map(|(slot, source)| {
            let image = match source {
                Source::Render(frame) => {
                    bev::from_scene(scene, frame).and_then(|b| bev::render(&b, BevStyle::default()))
                }
                Source::Camera(path) => Image::read(path),
            }
            .map_err(DecideCommandError::Input)?;
            Ok(Frame {
                offset_s: slot.offset_s,
                view: slot.view,
                image,
            })
        })
        .collect()
}

/// The frames as files `dir/<id>-<i>.<ext>`.
fn frame_files(dir: &Path, id: &str, frames: &[Frame]) -> Vec<(PathBuf, Vec<u8>)> {
    frames
        .iter()
        .enumerate()
        .map(|(i, frame)| {
            let ext = match frame.image.mime {
                crate::request::ImageMime::Png => "png",
                crate::request::ImageMime::Jpeg => "jpg",
            };
            (
                dir.join(format!("{id}-{i}.{ext}")),
                frame.image.bytes.clone(),
            )
        })
        .collect()
}

fn backend(args: &DecideArgs) -> Result<Box<dyn Vlm>, DecideCommandError> {
    let http = || {
        check_timeout("--timeout-s", args.timeout_s).map_err(DecideCommandError::Input)?;
        Ok::<_, DecideCommandError>(HttpConfig {
            model: args.model.clone(),
            api_key_env: args.api_key_env.clone(),
            timeout: Duration::from_secs_f64(args.timeout_s),
            retries: args.retries,
            max_tokens: args.max_tokens,
            ..HttpConfig::new(args.vlm.clone())
        })
    };
    let vlm: Box<dyn Vlm> = match (args.backend, &args.record) {
        (BackendKind::Openai, None) => Box::new(OpenAiChat::new(http()?)?),
        (BackendKind::Openai, Some(r)) => Box::new(Recorder::new(OpenAiChat::new(http()?)?, r)),
        (BackendKind::Sglang, None) => {
            Box::new(SglangGenerate::new(http()?, ChatTemplate::qwen_vl())?)
        }
        (BackendKind::Sglang, Some(r)) => Box::new(Recorder::new(
            SglangGenerate::new(http()?, ChatTemplate::qwen_vl())?,
            r,
        )),
        (BackendKind::Replay, _) => Box::new(Replay::open(Path::new(&args.vlm))?),
    };
    Ok(vlm)
}

fn report(
    out: &mut dyn Write,
    args: &DecideArgs,
    request: &VlmRequest,
    backend: &str,
    decided: &Decided,
    ds_path: &Path,
) -> std::io::Result<()> {
    let source = match &decided.repr.source {
        ReprSource::HiddenStates { .. } => "final-layer hidden states".to_string(),
        ReprSource::TokenEmbedding { table, .. } => format!("fallback embedding ({table})"),
    };
    let id = &request.id;
    if args.json {
        let summary = serde_json::json!({
            "scene": id,
            "backend": backend,
            "frames": request.frames.iter().map(Frame::caption).collect::<Vec<_>>(),
            "prompt_version": request.prompt_version,
            "attempts": decided.attempts,
            "answer": decided.answer,
            "d_s": {
                "path": ds_path.display().to_string(),
                "width": decided.repr.width(),
                "source": decided.repr.source,
            },
        });
        writeln!(
            out,
            "{}",
            serde_json::to_string_pretty(&summary).unwrap_or_default()
        )
    } else {
        write!(out, "{}", decided.answer.to_text())?;
        let prompt = request
            .prompt_version
            .as_deref()
            .map_or_else(String::new, |v| format!(" to {v}"));
        writeln!(
            out,
            "\nscene {id}: {backend}, {} answer(s){prompt}; d_s 3 × {} from {source} written to {}",
            decided.attempts,
            decided.repr.width(),
            ds_path.display()
        )
    }
}
