//! Generates the reasoner at build time.
//!
//! 1. `reasoner.rs`: the rule base of the repository — `rules-src/**/*.drkl` over
//!    `ontology/*.ofn` — compiled with the drklc library and drkl-codegen. A rule base with
//!    errors fails the build, printing the compiler's own rendered diagnostics.
//!    `DRKL_RULES=<project folder or drkl.toml>` builds another project instead (e.g.
//!    `examples/starter`): the fallback while the real rule base does not check clean.
//! 2. `fixture.rs`: the differential-test rule set `fixtures/differential.ir` (IR text form),
//!    so codegen is tested independently of the real rule base; and `fixture_costed.rs`, the
//!    same rules with row estimates, so that their join orders are chosen by cost.
//!
//! `rerun-if-changed` names every source file and the folders holding them (new files).

use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("../..");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    println!("cargo:rerun-if-env-changed=DRKL_RULES");
    println!("cargo:rerun-if-changed=build.rs");

    let project_path = match std::env::var("DRKL_RULES") {
        Ok(p) if !p.is_empty() => {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                root.join(p)
            }
        }
        _ => root.clone(),
    };
    let rb = compile_project(&project_path);
    let code = drkl_codegen::generate(&rb, &drkl_codegen::Options::default())
        .unwrap_or_else(|errs| fail("the rule base", &errs));
    write_if_changed(&out.join("reasoner.rs"), &code);

    let fixture_path = manifest.join("fixtures/differential.ir");
    println!("cargo:rerun-if-changed={}", fixture_path.display());
    let text = std::fs::read_to_string(&fixture_path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", fixture_path.display()));
    let fixture = drkl_ir::text::parse_rule_base(&text)
        .unwrap_or_else(|e| panic!("{}: {e}", fixture_path.display()));
    let options = drkl_codegen::Options {
        title: "The differential-test reasoner".into(),
        // Every join that can read a pair index does, so the tests meet them all.
        pair_walks: drkl_codegen::PairWalks::Everywhere,
        ..Default::default()
    };
    let code = drkl_codegen::generate(&fixture, &options)
        .unwrap_or_else(|errs| fail("the fixture", &errs));
    write_if_changed(&out.join("fixture.rs"), &code);

    // 3. `fixture_costed.rs`: the fixture planned by cost, from made-up but fixed estimates
    //    that vary by predicate, so that the cost-based join orders meet the same tests.
    let mut costed = fixture;
    costed.row_estimates = (0..costed.predicates.len())
        .map(|i| {
            let rows = 1.0 + ((i * 7919) % 53) as f64;
            let d0 = (rows / (1 + i % 3) as f64).max(1.0);
            let d1 = (rows / (1 + (i / 3) % 4) as f64).max(1.0);
            let class = costed.predicates[i].kind == drkl_ir::PredKind::Class;
            Some(drkl_ir::RowEstimate {
                rows,
                distinct: [d0, if class { 0.0 } else { d1 }],
            })
        })
        .collect();
    let options = drkl_codegen::Options {
        title: "The differential-test reasoner, planned by cost".into(),
        pair_walks: drkl_codegen::PairWalks::Everywhere,
        ..Default::default()
    };
    let code = drkl_codegen::generate(&costed, &options)
        .unwrap_or_else(|errs| fail("the cost-planned fixture", &errs));
    write_if_changed(&out.join("fixture_costed.rs"), &code);
}

fn compile_project(path: &Path) -> drkl_ir::RuleBase {
    let project = drklc::Project::load(path)
        .unwrap_or_else(|e| panic!("cannot open the DRKL project at {}: {e}", path.display()));
    for file in project
        .ontology_files()
        .into_iter()
        .flatten()
        .chain(project.rule_files().into_iter().flatten())
    {
        println!("cargo:rerun-if-changed={}", file.display());
    }
    if let Some(o) = &project.ontology {
        println!("cargo:rerun-if-changed={}", o.display());
    }
    for r in &project.rules {
        rerun_dirs(r);
    }
    if let Some(c) = &project.config {
        println!("cargo:rerun-if-changed={}", c.display());
    }
    if let Some(s) = &project.statistics {
        println!("cargo:rerun-if-changed={}", s.display());
    }
    let output = drklc::check(&project).unwrap_or_else(|e| panic!("{e}"));
    // Stale or missing descriptions (E0903) are for `drklc build` to fix; they do not change
    // the closure, so they do not stop the reasoner from building.
    let blocking = output
        .diagnostics
        .iter()
        .filter(|d| d.severity == drklc::Severity::Error && d.code != drklc::Code::E0903)
        .count();
    if blocking > 0 || output.rule_base.is_none() {
        eprintln!("{}", output.render_text());
        panic!(
            "the DRKL rule base at {} has {} error(s) (shown above); fix them, or set \
             DRKL_RULES=examples/starter to build the reasoner from the starter rules",
            path.display(),
            blocking
        );
    }
    if output.warning_count() > 0 {
        for line in output.render_text().lines() {
            println!("cargo:warning={line}");
        }
    }
    let mut rb = output.rule_base.expect("checked above");
    relative_origins(&mut rb, &project.root);
    rb
}

/// Rules' source paths relative to the project's folder (`rules-src/causes.drkl`), so that the
/// generated code does not depend on where the checkout lies (it stays byte-stable, and the
/// binary does not carry the builder's paths).
fn relative_origins(rb: &mut drkl_ir::RuleBase, root: &Path) {
    let relative = |origin: &mut drkl_ir::Origin| {
        let (drkl_ir::Origin::Source { file, .. } | drkl_ir::Origin::Ontology { file, .. }) =
            origin;
        if let Ok(rel) = Path::new(file.as_str()).strip_prefix(root) {
            *file = rel.to_string_lossy().into_owned();
        }
    };
    for rule in &mut rb.rules {
        relative(&mut rule.origin);
    }
    for test in &mut rb.tests {
        relative(&mut test.origin);
        for expect in &mut test.expects {
            relative(&mut expect.origin);
        }
    }
}

/// Folders too, so that adding a rule file reruns the build.
fn rerun_dirs(dir: &Path) {
    if dir.is_dir() {
        println!("cargo:rerun-if-changed={}", dir.display());
        if let Ok(entries) = std::fs::read_dir(dir) {
            let mut subdirs: Vec<PathBuf> = entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_dir())
                .collect();
            subdirs.sort();
            for d in subdirs {
                rerun_dirs(&d);
            }
        }
    }
}

fn fail(what: &str, errs: &[drkl_ir::analysis::AnalysisError]) -> ! {
    for e in errs {
        eprintln!("error: {e}");
    }
    panic!(
        "{what} cannot be compiled to Rust: {} rule(s) cannot be evaluated (shown above)",
        errs.len()
    );
}

/// Leaves the file (and its mtime) alone when the code is unchanged, so an unrelated edit
/// does not recompile the generated crate.
fn write_if_changed(path: &Path, code: &str) {
    if std::fs::read_to_string(path).ok().as_deref() != Some(code) {
        std::fs::write(path, code)
            .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    }
}
