//! Property test: a rule base that still checks clean after rule-level edits (a threshold set
//! to an extreme, a comparison turned round, a condition deleted or repeated; see
//! `drkl_test_support::rule_edits`) goes through every backend, as `drklc check` promises:
//!
//! - the OWL/SWRL backend compiles it, and each of the three renderings (functional syntax,
//!   RDF/XML, N-Triples) reads back with horned-owl to the components it was made from;
//! - its rule descriptions render;
//! - the Rust backend generates a reasoner for it, byte for byte the same each time, and the
//!   code parses as a Rust file (what the reasoner crate's build would compile).
//!
//! `drkl`'s `fuzz_rules` runs the same edits through the interpreter and the `--rules`
//! commands. CI runs a short pass. A longer run:
//! `DRKL_FUZZ_CASES=300 cargo test -p drkl-tests --release --test fuzz_backends`.

use drkl_ir::ir::Origin;
use drkl_owl::{read_components, render, Format};
use drkl_test_support::rule_edits::{apply_all, numbers, rule_edit, RuleEdit};
use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The repository's project (ontology, rules, join statistics), read once.
fn inputs() -> &'static drklc::Inputs {
    static I: OnceLock<drklc::Inputs> = OnceLock::new();
    I.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        drklc::Project::load(&root)
            .and_then(|p| p.read())
            .expect("the repository's project reads")
    })
}

fn cases(default: u32) -> u32 {
    std::env::var("DRKL_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Every backend on the checked rule base of `inputs`; `Err` says which one failed and how.
/// `Ok(false)` when the edit made the rule base fail its check (nothing to build).
fn build_everything(inputs: &drklc::Inputs) -> Result<bool, String> {
    let out = drklc::check_inputs(inputs);
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        // The checker refused the edit: its diagnostics are the product, and render.
        let _ = out.render_text();
        return Ok(false);
    };
    let compiled = drkl_swrl::compile(&out.vocabulary, rb)
        .map_err(|e| format!("a clean rule base the SWRL backend cannot express: {e}"))?;
    let expected = drkl_owl::write::doc_components(&compiled.doc);
    for format in [Format::Functional, Format::RdfXml, Format::NTriples] {
        let text = render(&compiled.doc, format).map_err(|e| format!("{format:?}: {e}"))?;
        let read = read_components(&text, format)
            .map_err(|e| format!("{format:?} does not read back: {e}"))?;
        if read != expected {
            let lost: Vec<_> = expected
                .iter()
                .filter(|c| !read.contains(c))
                .take(3)
                .collect();
            let added: Vec<_> = read
                .iter()
                .filter(|c| !expected.contains(c))
                .take(3)
                .collect();
            return Err(format!(
                "{format:?} reads back to other components: lost {lost:?}, gained {added:?}"
            ));
        }
    }
    let descriptions = out
        .descriptions()
        .ok_or("a clean rule base without descriptions")?;
    let dsl_rules = rb
        .rules
        .iter()
        .filter(|r| matches!(r.origin, Origin::Source { .. }))
        .count();
    if descriptions.rules != dsl_rules {
        return Err(format!(
            "{} descriptions for the rule base's DSL rules",
            descriptions.rules
        ));
    }
    let code = drkl_codegen::generate(rb, &drkl_codegen::Options::default())
        .map_err(|e| format!("a clean rule base the Rust backend refuses: {e:?}"))?;
    let again = drkl_codegen::generate(rb, &drkl_codegen::Options::default()).ok();
    if again.as_ref() != Some(&code) {
        return Err("the generated reasoner differs between two runs (not byte-stable)".into());
    }
    syn::parse_file(&code).map_err(|e| format!("the generated reasoner is not Rust: {e}"))?;
    Ok(true)
}

/// The rule base as it stands goes through every backend: the property's starting point, and
/// what makes a failure below the edit's doing.
#[test]
fn the_rule_base_goes_through_every_backend() {
    assert_eq!(build_everything(inputs()), Ok(true));
}

/// Edits that keep the rule base clean do reach the backends (the property below is not
/// vacuous): three of a file's `const` thresholds set to 10^300 in turn (numbers in comments
/// are edits too, but change nothing the backends see).
#[test]
fn extreme_thresholds_check_clean_and_go_through_every_backend() {
    let base = inputs();
    let at = base
        .rules
        .iter()
        .position(|(path, _)| path.ends_with("lanes.drkl"))
        .expect("rules-src/lanes.drkl");
    let text = &base.rules[at].1;
    // The first number of a `const` line: the constant's value.
    let thresholds: Vec<usize> = numbers(text)
        .iter()
        .enumerate()
        .filter(|(_, &(start, _))| {
            let line = &text[text[..start].rfind('\n').map_or(0, |i| i + 1)..start];
            line.starts_with("const ") && !line.contains(|c: char| c.is_ascii_digit())
        })
        .map(|(k, _)| k)
        .take(3)
        .collect();
    assert_eq!(
        thresholds.len(),
        3,
        "lanes.drkl has at least three `const` thresholds"
    );
    for k in thresholds {
        let edit = RuleEdit::Number { at: k, value: 3 };
        let mut inputs = base.clone();
        inputs.rules[at].1 = apply_all(text, std::slice::from_ref(&edit));
        assert!(inputs.rules[at].1.contains("= 1e300 "), "{edit:?}");
        assert_eq!(build_everything(&inputs), Ok(true), "{edit:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(6), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn edited_rule_bases_that_check_clean_go_through_every_backend(
        which in any::<usize>(),
        edits in prop::collection::vec(rule_edit(), 1..4),
    ) {
        let mut inputs = inputs().clone();
        let n = inputs.rules.len();
        let (_, text) = &mut inputs.rules[which % n];
        *text = apply_all(text, &edits);
        if let Err(e) = build_everything(&inputs) {
            prop_assert!(false, "{}: {e}", inputs.rules[which % n].0);
        }
    }
}
