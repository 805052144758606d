//! Arguments and steps shared by the scene commands.

use crate::error::{CliError, CliResult};
use crate::pipeline::Pipeline;
use drkl_scene::Scene;
use std::path::{Path, PathBuf};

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

#[derive(Debug, Clone, clap::Args)]
pub struct AdapterArgs {
    /// History frames before the current one.
    #[arg(long, default_value_t = 4)]
    pub history: usize,
    /// Sampling rate of the frames, Hz.
    #[arg(long, default_value_t = 2.0)]
    pub rate: f64,
}

impl AdapterArgs {
    pub fn apply(&self, p: &mut Pipeline) -> CliResult {
        if !(self.rate.is_finite() && self.rate > 0.0) {
            return Err(CliError::msg(format!(
                "--rate {}: the rate must be a positive number of Hz",
                self.rate
            )));
        }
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
            crate::output::check_output("-o", o)?;
        }
        Ok(scene)
    }

    pub fn file(&self) -> String {
        self.scene.display().to_string()
    }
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
