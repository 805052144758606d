//! Arguments and steps shared by the scene commands.

use crate::error::{CliError, CliResult};
use crate::pipeline::Pipeline;
use drkl_evidence::prompt::{Mode, PromptVersion};
use drkl_scene::Scene;
use std::path::{Path, PathBuf};

/// `--mode`: the evidence mode of a prompt ([`Mode`]).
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

impl ModeArg {
    /// A `--mode` parser for the commands that have no retrieved rules to list (`plan`):
    /// every mode but `retrieved`, which is then left out of `--help` too.
    pub fn evidence_modes() -> impl clap::builder::TypedValueParser<Value = ModeArg> {
        use clap::builder::{PossibleValuesParser, TypedValueParser};
        use clap::ValueEnum;
        let modes = ModeArg::value_variants()
            .iter()
            .filter(|m| **m != ModeArg::Retrieved)
            .filter_map(ModeArg::to_possible_value);
        // The parser admits only those names, so each maps back to its mode.
        PossibleValuesParser::new(modes)
            .map(|name| ModeArg::from_str(&name, false).unwrap_or(ModeArg::Both))
    }
}

/// `--prompt-version`: which built-in template ([`PromptVersion`]) makes the prompt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PromptVersionArg {
    /// prompt-v1, the paper's text: "the current front-camera frame and four earlier frames
    /// sampled at 2 Hz", whatever is sent.
    V1,
    /// prompt-v2: the visual-input sentence says what is sent.
    V2,
}

impl From<PromptVersionArg> for PromptVersion {
    fn from(v: PromptVersionArg) -> PromptVersion {
        match v {
            PromptVersionArg::V1 => PromptVersion::V1,
            PromptVersionArg::V2 => PromptVersion::V2,
        }
    }
}

/// How to read a scene and which rule base to run.
#[derive(Debug, Clone, clap::Args)]
pub struct SceneArgs {
    /// The scene file (DRKL scene format, JSON; see docs/scene-format.md).
    pub scene: PathBuf,
    /// Run this rule base (a folder of .drkl files or a drkl.toml) through the reference
    /// interpreter instead of the built-in generated reasoner.
    #[arg(long)]
    pub rules: Option<PathBuf>,
    #[command(flatten)]
    pub adapter: AdapterArgs,
}

/// The most history frames (`--history`): 50 s of history at the default 2 Hz.
pub const MAX_HISTORY: usize = 100;
/// The highest sampling rate (`--rate`), Hz: ten times a 10-Hz recording's.
pub const MAX_RATE_HZ: f64 = 100.0;

#[derive(Debug, Clone, clap::Args)]
pub struct AdapterArgs {
    /// History frames before the current one that the scene adapter asserts facts about (at
    /// most 100); not the frames a VLM is sent (`drkl decide` sends the scene's frames at 2 Hz,
    /// up to 2 s back).
    #[arg(long, default_value_t = 4)]
    pub history: usize,
    /// Sampling rate of the adapter's frames, Hz (above 0, at most 100).
    #[arg(long, default_value_t = 2.0)]
    pub rate: f64,
}

/// [`drkl_vlm::cli::at_most`] as a command error.
pub fn at_most<T: PartialOrd + std::fmt::Display>(
    flag: &str,
    value: T,
    max: T,
    unit: &str,
    hint: &str,
) -> CliResult {
    drkl_vlm::cli::at_most(flag, value, max, unit, hint).map_err(CliError::Message)
}

impl AdapterArgs {
    pub fn apply(&self, p: &mut Pipeline) -> CliResult {
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(CliError::msg(format!(
                "--rate {}: the rate must be a positive number of Hz",
                self.rate
            )));
        }
        at_most("--rate", self.rate, MAX_RATE_HZ, "Hz", "default 2")?;
        at_most(
            "--history",
            self.history,
            MAX_HISTORY,
            "frames",
            "default 4",
        )?;
        p.adapter.history = self.history;
        p.adapter.rate_hz = self.rate;
        Ok(())
    }
}

impl SceneArgs {
    pub fn pipeline(&self) -> CliResult<Pipeline> {
        let mut p = Pipeline::from_option(self.rules.as_deref())?;
        self.adapter.apply(&mut p)?;
        Ok(p)
    }

    /// Reads the scene (noting it as an input), then checks `-o` before the scene is reasoned
    /// over, as `plan` and `decide` do: not an input, not a folder, in a folder that exists.
    pub fn read_for(&self, output: &Option<PathBuf>) -> CliResult<Scene> {
        let scene = crate::output::read_scene(&self.scene)?;
        if let Some(o) = output {
            crate::output::check_output("-o", o, crate::output::Folders::MustExist)?;
        }
        Ok(scene)
    }

    pub fn file(&self) -> String {
        self.scene.display().to_string()
    }
}

/// A prompt template chosen by `--prompt-version` or `--template`, checked.
#[derive(Debug, Clone)]
pub struct ChosenTemplate {
    pub text: String,
    /// What made the prompt, as outputs and recordings name it: `prompt-v2`, `prompt-v1`, or
    /// `template FILE`.
    pub version: String,
}

/// The prompt template of `--template FILE` (noted as an input), checked before any scene is
/// read: an empty file, an unknown `{{placeholder}}` or a missing required one
/// (`drkl_evidence::prompt::REQUIRED_PLACEHOLDERS`) is an error naming the file, the place and
/// the fix. Without a file, the built-in template of `version` (`--prompt-version`, default
/// prompt-v2).
pub fn read_template(path: Option<&Path>, version: PromptVersion) -> CliResult<ChosenTemplate> {
    let Some(p) = path else {
        return Ok(ChosenTemplate {
            text: version.text().to_string(),
            version: version.as_str().to_string(),
        });
    };
    crate::output::register_input(p);
    let text = std::fs::read_to_string(p)
        .map_err(|e| CliError::msg(format!("--template {}: cannot read: {e}", p.display())))?;
    drkl_evidence::prompt::Template::parse(&text)
        .map_err(|e| CliError::msg(format!("--template {}: {e}", p.display())))?;
    Ok(ChosenTemplate {
        text,
        version: format!("template {}", p.display()),
    })
}

/// The scene files (`*.json`) of a folder, sorted, not recursively; sidecars of scenes
/// (`*.expect.json`, `*.evidence.json`, a batch's `summary.json`) are not scenes.
pub fn scene_files(dir: &Path) -> CliResult<Vec<PathBuf>> {
    let rd = std::fs::read_dir(dir)
        .map_err(|e| CliError::msg(format!("{}: cannot read the folder: {e}", dir.display())))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files.retain(|p| !drkl_scene::is_sidecar(p));
    Ok(files)
}

/// The scene files that arguments naming files or folders stand for: files as given, each
/// folder's [`scene_files`]. A folder without a scene is an error (it would add nothing
/// without a word).
pub fn scene_args_files(args: &[PathBuf]) -> CliResult<Vec<PathBuf>> {
    let mut files = Vec::new();
    for a in args {
        if a.is_dir() {
            let found = scene_files(a)?;
            if found.is_empty() {
                return Err(CliError::msg(format!(
                    "{}: the folder holds no scene (*.json) files; give a folder of scenes or \
                     scene files",
                    a.display()
                )));
            }
            files.extend(found);
        } else {
            files.push(a.clone());
        }
    }
    Ok(files)
}

/// Prints warnings (never silently drops them).
pub fn warn_all(warnings: &[String]) {
    for w in warnings {
        eprintln!("warning: {w}");
    }
}

pub fn out_path(o: &Option<PathBuf>) -> Option<&Path> {
    o.as_deref()
}
