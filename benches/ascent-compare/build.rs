//! With the `ascent` feature: compiles the same project as drkl-reasoner's build.rs
//! (`rules-src/` + `ontology/`, or `DRKL_RULES`) and emits it as an Ascent program.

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
    println!("cargo:rerun-if-env-changed=DRKL_RULES");
    let path = match std::env::var("DRKL_RULES") {
        Ok(p) if !p.is_empty() => {
            let p = PathBuf::from(p);
            if p.is_absolute() {
                p
            } else {
                root.join(p)
            }
        }
        _ => root,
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
    if out.has_errors() || out.rule_base.is_none() {
        eprintln!("{}", out.render_text());
        panic!("the rule base has errors (shown above)");
    }
    let rb = out.rule_base.expect("checked above");
    let code = drkl_codegen::generate_ascent(&rb).unwrap_or_else(|e| panic!("{e:?}"));
    let dest =
        PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets it")).join("ascent_program.rs");
    std::fs::write(&dest, code).unwrap_or_else(|e| panic!("cannot write {}: {e}", dest.display()));
}
