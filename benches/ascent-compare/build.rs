//! With the `ascent` feature: compiles one rule base and emits it twice — as an Ascent program
//! and as a DRKL reasoner (drkl-codegen, support code from `drkl_reasoner::rt`) — so the
//! benchmark compares the two engines on exactly the same rules.
//!
//! The rule base is `examples/starter` unless `DRKL_ASCENT_RULES` names another project
//! (a folder or drkl.toml, relative to the repository root). Ascent's macro is slow on large
//! rule bases (the issue measured ~84 s in release for 120 rules; the full DRKG lowers to
//! 500+ rules with its axioms), so the full rule base is opt-in.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    #[cfg(feature = "ascent")]
    generate();
}

#[cfg(feature = "ascent")]
fn generate() {
    use std::path::PathBuf;
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = manifest.join("../..");
    println!("cargo:rerun-if-env-changed=DRKL_ASCENT_RULES");
    let path = match std::env::var("DRKL_ASCENT_RULES") {
        Ok(p) if !p.is_empty() => {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                root.join(p)
            }
        }
        _ => root.join("examples/starter"),
    };
    let project = drklc::Project::load(&path).unwrap_or_else(|e| panic!("{e}"));
    for f in project
        .ontology_files()
        .into_iter()
        .flatten()
        .chain(project.rule_files().into_iter().flatten())
    {
        println!("cargo:rerun-if-changed={}", f.display());
    }
    let out = drklc::check(&project).unwrap_or_else(|e| panic!("{e}"));
    // Stale descriptions (E0903) do not change the closure.
    let blocking = out
        .diagnostics
        .iter()
        .filter(|d| d.severity == drklc::Severity::Error && d.code != drklc::Code::E0903)
        .count();
    if blocking > 0 || out.rule_base.is_none() {
        eprintln!("{}", out.render_text());
        panic!(
            "the rule base at {} has errors (shown above)",
            path.display()
        );
    }
    let rb = out.rule_base.expect("checked above");
    let dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it"));
    let ascent = drkl_codegen::generate_ascent(&rb).unwrap_or_else(|e| panic!("{e:?}"));
    std::fs::write(dir.join("ascent_program.rs"), ascent).expect("OUT_DIR is writable");
    let options = drkl_codegen::Options {
        support: "drkl_reasoner::rt".into(),
        title: format!("The DRKL reasoner for {}", path.display()),
        ..Default::default()
    };
    let native = drkl_codegen::generate(&rb, &options).unwrap_or_else(|e| panic!("{e:?}"));
    std::fs::write(dir.join("native.rs"), native).expect("OUT_DIR is writable");
}
