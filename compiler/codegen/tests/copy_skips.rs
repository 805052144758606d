//! Lazy copies of recursive strata that pass over rows whose images are there already
//! (`drkl_ir::analysis::skippable_sources`, `rt::scan_gaps`): the two directions of an
//! inverse skip each other's rows of the round before; a symmetric rule skips its own, those
//! of a rule whose body is symmetric in the head's variables, and those of the plain copies of
//! two mutually inverse properties.

use drkl_codegen::{generate, Options};

/// `behind` has a source besides the copy of `ahead` (`direct`), so the copy back to `ahead`
/// must run. `near` is symmetric and also made by `close` (no mirror: read), `mates` (a body
/// symmetric in `?s` and `?t`: skipped) and the plain copies of `left` and `right`, which
/// are each other's inverse (skipped).
const RULES: &str = "\
object ahead behind directly_behind near close in_lane left right
rule fwd: ahead(?x, ?y) => behind(?y, ?x)
rule back: behind(?x, ?y) => ahead(?y, ?x)
rule direct: directly_behind(?x, ?y) => behind(?x, ?y)
rule sym: near(?x, ?y) => near(?y, ?x)
rule close_is_near: close(?x, ?y) => near(?x, ?y)
rule mates: in_lane(?s, ?l), in_lane(?t, ?l), different(?s, ?t) => near(?s, ?t)
rule left_right: left(?x, ?y) => right(?y, ?x)
rule right_left: right(?x, ?y) => left(?y, ?x)
rule left_near: left(?x, ?y) => near(?x, ?y)
rule right_near: right(?x, ?y) => near(?x, ?y)
";

/// The recursive strata's functions and the plans of their copies.
fn copies(rules: &str) -> String {
    let rb = drkl_ir::text::parse_rule_base(rules).expect("fixture parses");
    let code = generate(&rb, &Options::default()).expect("the rules generate");
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    let mut start = None;
    for (i, l) in lines.iter().enumerate() {
        if l.starts_with("    /// Stratum ") || l.starts_with("    /// Rule ") {
            start = Some(i);
        }
        if let (Some(s), "    }") = (start, *l) {
            let text = lines[s..=i].join("\n");
            if text.contains("recursive, semi-naive") || text.contains("skip: (u32, u32)") {
                out.push(text);
            }
            start = None;
        }
    }
    out.join("\n\n")
}

#[test]
fn copies_pass_over_the_rows_of_the_copies_they_undo() {
    let code = copies(RULES);
    let rb = drkl_ir::text::parse_rule_base(RULES).unwrap();
    let id = |name: &str| rb.rules.iter().position(|r| r.name == name).unwrap();
    // What each copy is called with: the rows of the round before that it passes over, in
    // the order of the calls that added them.
    let skips = |rule: &str| {
        let line = code
            .lines()
            .find(|l| l.contains(&format!("_r{}_0(prov, &b, &[", id(rule))))
            .unwrap_or_else(|| panic!("{rule} is called with rows to skip"));
        let list = line.split("&[").nth(1).unwrap().split(']').next().unwrap();
        list.to_string()
    };
    let last = |names: &[&str]| {
        names
            .iter()
            .map(|n| format!("last_r{}", id(n)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    assert_eq!(skips("fwd"), last(&["back"]));
    assert_eq!(skips("back"), last(&["fwd"]));
    assert_eq!(
        skips("sym"),
        last(&["mates", "left_near", "right_near", "sym"])
    );
    insta::assert_snapshot!(code);
}

#[test]
fn a_copy_that_nothing_undoes_scans_its_whole_delta() {
    // `fwd` alone: nothing copies `behind` back, so nothing is passed over.
    let code = copies(
        "\
object ahead behind other
rule fwd: ahead(?x, ?y) => behind(?y, ?x)
rule grow: behind(?x, ?y), other(?y, ?z) => ahead(?x, ?z)
",
    );
    assert!(!code.is_empty(), "the stratum is recursive");
    assert!(!code.contains("scan_gaps"), "{code}");
}
