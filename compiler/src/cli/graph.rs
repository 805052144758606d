//! `drklc graph [PATH] [-o FILE.dot]`: the rule dependency graph with its strata, as DOT
//! (stdout, or FILE.dot plus FILE.svg when Graphviz's `dot` is installed).

use super::common::{print_diagnostics, usage_error, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use std::path::PathBuf;
use std::process::{Command, ExitCode};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
    /// Write the DOT here (and an SVG beside it when `dot` is installed) instead of stdout.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print the strata and join plans as text instead of DOT.
    #[arg(long)]
    pub strata: bool,
}

pub fn run(args: Args) -> ExitCode {
    let out = match args.project.check() {
        Ok(o) => o,
        Err(code) => return code,
    };
    print_diagnostics(&out, args.project.message_format);
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        eprintln!("error: the rule base has errors; fix them to draw its graph");
        return ExitCode::from(EXIT_ERRORS);
    };
    let an = match drkl_ir::analysis::analyse(rb) {
        Ok(an) => an,
        Err(errs) => {
            for e in errs {
                eprintln!("error: {e}");
            }
            return ExitCode::from(EXIT_ERRORS);
        }
    };
    let text = if args.strata {
        drkl_ir::analysis::strata_text(rb, &an)
    } else {
        drkl_ir::dot::dependency_dot(rb, &an)
    };
    let Some(path) = args.output else {
        print!("{text}");
        return ExitCode::from(EXIT_OK);
    };
    if let Err(e) = std::fs::write(&path, &text) {
        return usage_error(&format!("cannot write {}: {e}", path.display()));
    }
    eprintln!("wrote {} ({} strata)", path.display(), an.strata.len());
    if args.strata {
        return ExitCode::from(EXIT_OK);
    }
    let svg = path.with_extension("svg");
    match Command::new("dot")
        .arg("-Tsvg")
        .arg(&path)
        .arg("-o")
        .arg(&svg)
        .status()
    {
        Ok(s) if s.success() => eprintln!("wrote {}", svg.display()),
        Ok(s) => {
            eprintln!("error: `dot -Tsvg` failed ({s}); the DOT file is fine");
            return ExitCode::from(EXIT_USAGE);
        }
        Err(_) => eprintln!("note: Graphviz `dot` is not installed; no SVG written"),
    }
    ExitCode::from(EXIT_OK)
}

#[cfg(test)]
mod tests {
    #[test]
    fn starter_dependency_graph_as_dot() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
        let project = crate::Project::load(&root).expect("starter opens");
        let out = crate::check(&project).expect("starter reads");
        let rb = out.rule_base.as_ref().expect("starter is clean");
        let an = drkl_ir::analysis::analyse(rb).expect("starter analyses");
        let dot = drkl_ir::dot::dependency_dot(rb, &an);
        assert!(dot.starts_with("digraph drkl_rules {"));
        insta::assert_snapshot!(dot);
    }
}
