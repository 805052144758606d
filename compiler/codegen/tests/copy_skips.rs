//! The two directions of an inverse, and a symmetric rule, in a recursive stratum: each lazy
//! copy passes over the rows that the copy it undoes added in the round before
//! (`drkl_ir::analysis::copies_undone_by`, `rt::scan_around`).

use drkl_codegen::{generate, Options};

/// `behind` has a source besides the copy of `ahead` (`direct`), so the copy back to `ahead`
/// must run; `near` is symmetric and also made by `close`.
const RULES: &str = "\
object ahead behind directly_behind near close
rule fwd: ahead(?x, ?y) => behind(?y, ?x)
rule back: behind(?x, ?y) => ahead(?y, ?x)
rule direct: directly_behind(?x, ?y) => behind(?x, ?y)
rule sym: near(?x, ?y) => near(?y, ?x)
rule close_is_near: close(?x, ?y) => near(?x, ?y)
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
    // Each direction of the inverse skips the other's rows; the symmetric rule skips its own.
    for (rule, undone) in [("fwd", "back"), ("back", "fwd"), ("sym", "sym")] {
        let rb = drkl_ir::text::parse_rule_base(RULES).unwrap();
        let id = |name: &str| rb.rules.iter().position(|r| r.name == name).unwrap();
        let (r, u) = (id(rule), id(undone));
        assert!(
            code.contains(&format!("last_r{u});")) && code.contains(&format!("Rule {r} `{rule}`")),
            "{rule} passes over {undone}'s rows"
        );
    }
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
    assert!(!code.contains("scan_around"), "{code}");
}
