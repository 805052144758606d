//! `drklc graph [PATH] [-o FILE]`: the rule dependency graph with its strata, as DOT
//! (stdout, or FILE plus an SVG beside it when Graphviz's `dot` is installed).

use super::common::{print_diagnostics, usage_error, write_stdout, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use crate::project::Project;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
    /// Write the DOT to FILE instead of stdout, and an SVG beside it (FILE with the extension
    /// .svg) when Graphviz's `dot` is installed. `-o NAME.svg` writes NAME.dot and NAME.svg.
    /// When `dot` fails, the DOT is kept and no SVG is left (status 2). With --strata, the text
    /// goes to FILE and no SVG is drawn. The project's own files (its rules, ontology,
    /// drkl.toml and statistics) are never overwritten.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Print the strata and join plans as text instead of DOT.
    #[arg(long)]
    pub strata: bool,
}

pub fn run(args: Args) -> ExitCode {
    let project = match args.project.open() {
        Ok(p) => p,
        Err(code) => return code,
    };
    // Where the output goes, decided before any work, so that a refused path costs nothing.
    let targets = match &args.output {
        Some(output) => match Targets::new(output, args.strata, &project) {
            Ok(t) => Some(t),
            Err(message) => return usage_error(&message),
        },
        None => None,
    };
    let out = match crate::check(&project) {
        Ok(o) => o,
        Err(e) => return usage_error(&e.message),
    };
    if let Err(code) = print_diagnostics(&out, args.project.message_format) {
        return code;
    }
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        say!("error: the rule base has errors; fix them to draw its graph");
        return ExitCode::from(EXIT_ERRORS);
    };
    let an = match drkl_ir::analysis::analyse(rb) {
        Ok(an) => an,
        Err(errs) => {
            for e in errs {
                say!("error: {e}");
            }
            return ExitCode::from(EXIT_ERRORS);
        }
    };
    let text = if args.strata {
        drkl_ir::analysis::strata_text(rb, &an)
    } else {
        drkl_ir::dot::dependency_dot(rb, &an)
    };
    let Some(targets) = targets else {
        return match write_stdout(&text) {
            Ok(()) => ExitCode::from(EXIT_OK),
            Err(code) => code,
        };
    };
    let path = &targets.text;
    if let Err(e) = write_via_temp(path, |tmp| std::fs::write(tmp, &text)) {
        return usage_error(&format!("cannot write {}: {e}", path.display()));
    }
    say!("wrote {} ({} strata)", path.display(), an.strata.len());
    let Some(svg) = &targets.svg else {
        return ExitCode::from(EXIT_OK);
    };
    match render_svg(path, svg) {
        Ok(()) => {
            say!("wrote {}", svg.display());
            ExitCode::from(EXIT_OK)
        }
        Err(Render::NoGraphviz) => {
            say!("note: Graphviz `dot` is not installed; no SVG written");
            ExitCode::from(EXIT_OK)
        }
        Err(Render::Failed(why)) => {
            let (dot, svg) = (path.display(), svg.display());
            say!(
                "error: Graphviz could not draw the graph: {why}\n  \
                 = note: {dot} was written and is complete; no SVG was left behind\n  \
                 = help: draw it with another layout engine, e.g. `sfdp -Tsvg {dot} -o {svg}`, \
                 or read the strata as text with `drklc graph --strata`"
            );
            ExitCode::from(EXIT_USAGE)
        }
    }
}

/// The files `-o` writes.
#[derive(Debug, PartialEq)]
struct Targets {
    /// The DOT (or with --strata, the text).
    text: PathBuf,
    svg: Option<PathBuf>,
}

impl Targets {
    /// `-o FILE` as files to write; `Err` when one would overwrite an input of the project.
    fn new(output: &Path, strata: bool, project: &Project) -> Result<Targets, String> {
        let is_svg = output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
        let targets = if strata {
            Targets {
                text: output.to_path_buf(),
                svg: None,
            }
        } else if is_svg {
            // The SVG is what was asked for; the DOT it is drawn from goes beside it.
            Targets {
                text: output.with_extension("dot"),
                svg: Some(output.to_path_buf()),
            }
        } else {
            Targets {
                text: output.to_path_buf(),
                svg: Some(output.with_extension("svg")),
            }
        };
        let inputs = project_inputs(project)?;
        for target in std::iter::once(&targets.text).chain(&targets.svg) {
            let at = resolved(target);
            if inputs.iter().any(|i| resolved(i) == at) {
                let what = if target == output {
                    format!("`{}` is", target.display())
                } else {
                    format!("it would write `{}`,", target.display())
                };
                return Err(format!(
                    "`-o {}`: {what} a file of the project (its rules, ontology, drkl.toml or \
                     statistics); write the graph somewhere else, e.g. `-o graph.dot`",
                    output.display(),
                ));
            }
            // A new `.drkl` or `.ofn` file would be read as rules or ontology next time.
            if target
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("drkl") || e.eq_ignore_ascii_case("ofn"))
            {
                return Err(format!(
                    "`-o {}`: `{}` would be read as a rule or ontology file; name the graph \
                     `.dot` or `.svg`, e.g. `-o graph.dot`",
                    output.display(),
                    target.display()
                ));
            }
        }
        Ok(targets)
    }
}

/// Every file the project reads: rules, ontology, drkl.toml, statistics.
fn project_inputs(project: &Project) -> Result<Vec<PathBuf>, String> {
    let mut files = project.rule_files().map_err(|e| e.message)?;
    files.extend(project.ontology_files().map_err(|e| e.message)?);
    files.extend(project.config.iter().cloned());
    files.extend(project.statistics.iter().cloned());
    Ok(files)
}

/// A path made absolute and free of `..` and links, so that two spellings of one file compare
/// equal; a file that does not exist yet is resolved through its folder.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(folder), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// A temporary name beside `path`, for writing it whole before it takes `path`'s place.
fn temp_beside(path: &Path) -> PathBuf {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Writes `path` through a temporary file beside it, renamed into place only when `write`
/// succeeds: a failure leaves no partial file (and an older `path` as it was).
fn write_via_temp(
    path: &Path,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> std::io::Result<()> {
    let tmp = temp_beside(path);
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

enum Render {
    NoGraphviz,
    /// What went wrong, in a line or a few.
    Failed(String),
}

/// `dot -Tsvg DOT -o SVG`, via a temporary file: Graphviz writes a partial SVG when layout fails.
fn render_svg(dot: &Path, svg: &Path) -> Result<(), Render> {
    let tmp = temp_beside(svg);
    let output = Command::new("dot")
        .arg("-Tsvg")
        .arg(dot)
        .arg("-o")
        .arg(&tmp)
        .output();
    let outcome = match output {
        Ok(o) if o.status.success() => std::fs::rename(&tmp, svg)
            .map_err(|e| Render::Failed(format!("cannot write {}: {e}", svg.display()))),
        Ok(o) => Err(Render::Failed(dot_failure(&o))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Err(Render::NoGraphviz),
        Err(e) => Err(Render::Failed(format!("cannot run `dot`: {e}"))),
    };
    if outcome.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    outcome
}

/// `dot`'s status and its first error lines (it can print thousands).
fn dot_failure(o: &std::process::Output) -> String {
    const SHOWN: usize = 3;
    let stderr = String::from_utf8_lossy(&o.stderr);
    let errors: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("Error") || l.contains("error"))
        .collect();
    let mut why = format!("`dot -Tsvg` failed ({})", o.status);
    if !errors.is_empty() {
        why.push_str(": ");
        why.push_str(&errors[..errors.len().min(SHOWN)].join("; "));
        if errors.len() > SHOWN {
            why.push_str(&format!("; and {} more", errors.len() - SHOWN));
        }
    }
    why
}

#[cfg(test)]
mod tests {
    use super::*;

    fn starter() -> Project {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
        Project::load(root).expect("starter opens")
    }

    #[test]
    fn starter_dependency_graph_as_dot() {
        let project = starter();
        let out = crate::check(&project).expect("starter reads");
        let rb = out.rule_base.as_ref().expect("starter is clean");
        let an = drkl_ir::analysis::analyse(rb).expect("starter analyses");
        let dot = drkl_ir::dot::dependency_dot(rb, &an);
        assert!(dot.starts_with("digraph drkl_rules {\n  newrank=true;\n"));
        insta::assert_snapshot!(dot);
    }

    #[test]
    fn an_svg_output_gets_a_dot_beside_it() {
        let p = starter();
        let t = |o: &str, strata| Targets::new(Path::new(o), strata, &p);
        let both = |dot: &str, svg: &str| Targets {
            text: dot.into(),
            svg: Some(svg.into()),
        };
        assert_eq!(t("/tmp/g.dot", false), Ok(both("/tmp/g.dot", "/tmp/g.svg")));
        assert_eq!(t("/tmp/g.svg", false), Ok(both("/tmp/g.dot", "/tmp/g.svg")));
        assert_eq!(t("/tmp/g", false), Ok(both("/tmp/g", "/tmp/g.svg")));
        let text = Targets {
            text: "/tmp/g.svg".into(),
            svg: None,
        };
        assert_eq!(t("/tmp/g.svg", true), Ok(text));
    }
}
