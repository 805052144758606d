//! Snapshots of the IR, the strata with their join plans, the generated Rust and the Ascent
//! program for the starter rule base (examples/starter), plus byte-stability of the output.

use drkl_ir::analysis::{analyse, strata_text};
use std::path::Path;

fn starter() -> drkl_ir::RuleBase {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/starter");
    let project = drklc::Project::load(&root).expect("starter project opens");
    let out = drklc::check(&project).expect("starter files read");
    // Missing descriptions (E0903) are the descriptions backend's business, not the closure's.
    let blocking = out
        .diagnostics
        .iter()
        .filter(|d| d.severity == drklc::Severity::Error && d.code != drklc::Code::E0903)
        .count();
    assert_eq!(blocking, 0, "{}", out.render_text());
    out.rule_base.expect("clean check yields a rule base")
}

#[test]
fn starter_ir() {
    insta::assert_snapshot!(drkl_ir::pretty::rule_base(&starter()));
}

#[test]
fn starter_strata_and_plans() {
    let rb = starter();
    let an = analyse(&rb).expect("starter analyses");
    insta::assert_snapshot!(strata_text(&rb, &an));
}

#[test]
fn starter_generated_rust() {
    let rb = starter();
    let code = drkl_codegen::generate(&rb, &drkl_codegen::Options::default()).unwrap();
    // The embedded JSON is one long line; snapshot the code around it.
    let code: String = code
        .lines()
        .map(|l| {
            if l.starts_with("pub const RULE_BASE_JSON") {
                "pub const RULE_BASE_JSON: &str = \"…\";"
            } else if l.starts_with("pub const RULE_TESTS_JSON") {
                "pub const RULE_TESTS_JSON: &str = \"…\";"
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    insta::assert_snapshot!(code);
}

#[test]
fn starter_ascent_program() {
    insta::assert_snapshot!(drkl_codegen::generate_ascent(&starter()).unwrap());
}

#[test]
fn output_is_byte_stable() {
    let (a, b) = (starter(), starter());
    let o = drkl_codegen::Options::default();
    assert_eq!(
        drkl_codegen::generate(&a, &o).unwrap(),
        drkl_codegen::generate(&b, &o).unwrap()
    );
}

#[test]
fn unsafe_rules_are_reported_not_generated() {
    let rb = drkl_ir::text::parse_rule_base("class A B\nrule bad: A(?x) => B(?y)").unwrap();
    let errs = drkl_codegen::generate(&rb, &drkl_codegen::Options::default()).unwrap_err();
    assert_eq!(
        errs[0].to_string(),
        "rule `bad`: head variable `y` is bound by no atom of the body (DL-safety)"
    );
}

#[test]
fn method_names_avoid_keywords_and_engine_methods() {
    assert_eq!(drkl_codegen::method_name("speed"), "speed");
    assert_eq!(drkl_codegen::method_name("HardBraking"), "HardBraking");
    assert_eq!(drkl_codegen::method_name("type"), "pred_type");
    assert_eq!(drkl_codegen::method_name("run"), "pred_run");
    assert_eq!(drkl_codegen::method_name("default"), "pred_default");
    assert_eq!(drkl_codegen::method_name("template"), "pred_template");
    assert_eq!(
        drkl_codegen::method_name("pred_by_name"),
        "pred_pred_by_name"
    );
    assert_eq!(drkl_codegen::method_name("stratum_3"), "pred_stratum_3");
    assert_eq!(drkl_codegen::method_name("s2_r14_0"), "pred_s2_r14_0");
    assert_eq!(drkl_codegen::method_name("stratum_x"), "stratum_x");
    assert_eq!(drkl_codegen::method_name("s2_road"), "s2_road");
    assert_eq!(drkl_codegen::method_name("odd-name"), "pred_odd_name");
}
