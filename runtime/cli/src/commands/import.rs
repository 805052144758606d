//! `drkl import commonroad|highway-env|nureasoning IN -o OUT`: other formats → scene JSON.
//! OUT is a file when one scene results, a folder (created) when several do.

use crate::error::{CliError, CliResult};
use crate::output::write_atomic;
use drkl_scene::import;
use drkl_scene::Scene;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Source {
    /// CommonRoad XML scenario (2018b or 2020a).
    Commonroad,
    /// The JSON-lines log of tools/highway_env/export.py.
    HighwayEnv,
    /// A nuReasoning clip exported to JSON (tools/nureasoning/export.py).
    Nureasoning,
}

#[derive(Debug, Clone, clap::Args)]
pub struct ImportArgs {
    #[arg(value_enum)]
    pub format: Source,
    /// The input file.
    pub input: PathBuf,
    /// Output scene file, or folder when the input yields several scenes.
    #[arg(long, short)]
    pub output: PathBuf,
    /// The current frame: a CommonRoad time step, a highway-env step or a nuReasoning frame
    /// index (default: 2 s into the track, so that four history frames exist).
    #[arg(long)]
    pub at: Option<i64>,
    /// CommonRoad: the obstacle to use as the ego (default: the planning problem's vehicle).
    #[arg(long)]
    pub ego: Option<u64>,
    /// highway-env / nuReasoning: one scene every N steps instead of a single one.
    #[arg(long)]
    pub every: Option<usize>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "import",
    "Convert CommonRoad, highway-env or nuReasoning data to scenes",
    ImportArgs,
    run
);

pub fn run(a: ImportArgs) -> CliResult {
    let file = a.input.display().to_string();
    let text = std::fs::read_to_string(&a.input)
        .map_err(|e| CliError::msg(format!("{file}: cannot read: {e}")))?;
    let scenes: Vec<Scene> = match a.format {
        Source::Commonroad => {
            let opts = import::CommonRoadOptions {
                current_step: a.at,
                ego_id: a.ego,
            };
            vec![import::import_commonroad(&text, &file, &opts)?]
        }
        Source::HighwayEnv => {
            let opts = import::StepOptions {
                at: a.at,
                every: a.every,
            };
            import::import_highway_env(&text, &file, &opts)?
        }
        Source::Nureasoning => {
            let opts = import::StepOptions {
                at: a.at,
                every: a.every,
            };
            import::import_nureasoning(&text, &file, &opts)?
        }
    };
    write_scenes(&scenes, &a.output)?;
    eprintln!("imported {} scene(s) from {file}", scenes.len());
    Ok(())
}

fn write_scenes(scenes: &[Scene], out: &Path) -> CliResult {
    if scenes.len() == 1 && !out.is_dir() {
        return write_atomic(out, drkl_scene::to_json(&scenes[0]).as_bytes());
    }
    std::fs::create_dir_all(out).map_err(|source| CliError::Write {
        path: out.display().to_string(),
        source,
    })?;
    for s in scenes {
        write_atomic(
            &out.join(format!("{}.json", s.id)),
            drkl_scene::to_json(s).as_bytes(),
        )?;
    }
    Ok(())
}
