//! `drkl import commonroad|highway-env|nureasoning IN -o OUT`: other formats → scene JSON.
//! OUT is a file when one scene results, a folder (created) when several do.

use crate::error::{CliError, CliResult};
use crate::output::{write_all_atomic, write_atomic, Folders};
use drkl_scene::import;
use drkl_scene::Scene;
use std::collections::HashMap;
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
    /// The input's format.
    #[arg(value_enum)]
    pub format: Source,
    /// The input file.
    pub input: PathBuf,
    /// Output scene file, or folder when the input yields several scenes (one
    /// `<scene id>.json` each, the id made a safe file name: `/` and the like become `_`).
    /// A failed import leaves OUT as it was: older scenes of the same names are replaced only
    /// when every scene has been written.
    #[arg(long, short)]
    pub output: PathBuf,
    /// The current frame: a CommonRoad time step, a highway-env step or a nuReasoning frame
    /// index (default: 2 s into the track, so that four history frames exist).
    #[arg(long)]
    pub at: Option<i64>,
    /// CommonRoad only: the obstacle to use as the ego (default: the planning problem's vehicle).
    #[arg(long)]
    pub ego: Option<u64>,
    /// highway-env / nuReasoning only: one scene every N steps (N ≥ 1) instead of a single one.
    #[arg(long)]
    pub every: Option<usize>,
    /// The side of the road traffic keeps to, `right` or `left`, stated on every imported scene
    /// in place of what the importer reads (CommonRoad: the benchmark id's country code;
    /// nuReasoning: the clip location; highway-env: right). The rules' kerb side follows it.
    #[arg(long, value_name = "SIDE")]
    pub driving_side: Option<drkl_scene::DrivingSide>,
}

pub const SUBCOMMAND: super::Subcommand = crate::subcommand!(
    "import",
    "Convert CommonRoad, highway-env or nuReasoning data to scenes",
    ImportArgs,
    run
);

/// Refuses options that the format does not read (they would be ignored without a word).
fn check_options(a: &ImportArgs) -> CliResult {
    let format = match a.format {
        Source::Commonroad => "commonroad",
        Source::HighwayEnv => "highway-env",
        Source::Nureasoning => "nureasoning",
    };
    if a.ego.is_some() && a.format != Source::Commonroad {
        return Err(CliError::msg(format!(
            "--ego applies to commonroad only (the ego of a {format} log is its own vehicle); \
             leave it out"
        )));
    }
    if a.every.is_some() && a.format == Source::Commonroad {
        return Err(CliError::msg(
            "--every applies to highway-env and nureasoning only (a CommonRoad scenario gives \
             one scene, chosen with --at); leave it out",
        ));
    }
    if a.every == Some(0) {
        return Err(CliError::msg(
            "--every 0: give a step of 1 or more (one scene every N steps)",
        ));
    }
    Ok(())
}

pub fn run(a: ImportArgs) -> CliResult {
    check_options(&a)?;
    let file = a.input.display().to_string();
    crate::output::register_input(&a.input);
    crate::output::refuse_an_input_as("-o", &a.output)?;
    let text = std::fs::read_to_string(&a.input)
        .map_err(|e| CliError::msg(format!("{file}: cannot read: {e}")))?;
    let mut scenes: Vec<Scene> = match a.format {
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
    if let Some(side) = a.driving_side {
        import::override_driving_side(&mut scenes, side);
    }
    write_scenes(&scenes, &a.output)?;
    eprintln!("imported {} scene(s) from {file}", scenes.len());
    Ok(())
}

/// Writes one scene to `out`, or several into the folder `out`, one `<id>.json` each. A failed
/// run changes nothing: a folder this call created is removed, and in a folder that was already
/// there every file is as it was (an older scene of the same name included).
fn write_scenes(scenes: &[Scene], out: &Path) -> CliResult {
    if scenes.len() == 1 && !out.is_dir() {
        return write_atomic(out, drkl_scene::to_json(&scenes[0]).as_bytes());
    }
    // Decide every file name before writing any, so that a clash writes nothing.
    let names: Vec<String> = scenes.iter().map(|s| scene_file_name(&s.id)).collect();
    let mut taken: HashMap<&str, &str> = HashMap::new();
    for (s, name) in scenes.iter().zip(&names) {
        if let Some(first) = taken.insert(name, &s.id) {
            return Err(CliError::msg(format!(
                "{}: scenes `{first}` and `{}` would both be written to {name}; \
                 the input gives two scenes the same id (or ids that differ only in characters \
                 a file name cannot hold): import them one at a time with --at",
                out.display(),
                s.id
            )));
        }
    }
    if out.exists() && !out.is_dir() {
        return Err(CliError::msg(format!(
            "-o {}: the input gives {} scenes, which go into a folder, but a file of that name \
             is in the way; give a folder path (created if missing), or import one scene with --at",
            out.display(),
            scenes.len()
        )));
    }
    let files: Vec<(PathBuf, Vec<u8>)> = scenes
        .iter()
        .zip(&names)
        .map(|(s, name)| (out.join(name), drkl_scene::to_json(s).into_bytes()))
        .collect();
    // The folder (made if missing, removed again if the write fails) and every scene in it,
    // together or not at all.
    write_all_atomic(&files, Folders::Made)
}

/// The file name for a scene: its id with every character but letters, digits, `-`, `_` and
/// `.` made `_` (so no path separator or control character is left), `scene` before a
/// leading dot (so the name is neither `..` nor hidden), and `.json` added. Ids come from the
/// input (a nuReasoning clip token, a log's file name), so they are not trusted to stay
/// inside the output folder.
fn scene_file_name(id: &str) -> String {
    let mut name: String = id
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    // A leading dot would hide the file, and `..` would name the parent.
    if name.is_empty() || name.starts_with('.') {
        name.insert_str(0, "scene");
    }
    name.push_str(".json");
    name
}

#[cfg(test)]
mod tests {
    use super::{scene_file_name, write_scenes};

    /// Two ids that make one file name: an error naming both, and nothing written.
    #[test]
    fn a_file_name_clash_writes_nothing() {
        let minimal = include_str!("../../../scene/tests/fixtures/minimal.json");
        let mut a = drkl_scene::parse_scene(minimal, "minimal.json").unwrap();
        let mut b = a.clone();
        a.id = "clip/7".into();
        b.id = "clip_7".into();
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("scenes");
        let err = write_scenes(&[a, b], &out).unwrap_err().to_string();
        assert!(
            err.contains("`clip/7` and `clip_7` would both be written to clip_7.json"),
            "{err}"
        );
        assert!(!out.exists());
        insta::assert_snapshot!(err.replace(out.to_str().unwrap(), "OUT"));
    }

    #[test]
    fn ids_become_file_names_inside_the_folder() {
        assert_eq!(scene_file_name("clip-007"), "clip-007.json");
        assert_eq!(scene_file_name("a/b-000"), "a_b-000.json");
        assert_eq!(scene_file_name("../x"), "scene.._x.json");
        assert_eq!(scene_file_name(".."), "scene...json");
        assert_eq!(scene_file_name(""), "scene.json");
        assert_eq!(scene_file_name("a\\b:c\n"), "a_b_c_.json");
        assert_eq!(scene_file_name("séquence"), "séquence.json");
    }
}
