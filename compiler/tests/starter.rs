//! The starter rule base checks clean and lowers to the expected IR.

use drkl_ir::{pretty, RuleKind};
use std::path::Path;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("repo root")
}

#[test]
fn starter_checks_clean_and_lowers() {
    let project = drklc::Project::load(repo().join("examples/starter")).expect("project");
    let out = drklc::check(&project).expect("readable");
    assert!(out.diagnostics.is_empty(), "{}", out.render_text());
    let rb = out.rule_base.as_ref().expect("rule base");
    let mut text = String::new();
    for r in rb.rules.iter().filter(|r| r.kind != RuleKind::Axiom) {
        text.push_str(&pretty::rule(rb, r));
        text.push('\n');
        text.push_str(&format!(
            "  describe: {:?}\n  vars: {:?}\n",
            r.meta.describe,
            r.vars
                .iter()
                .map(|v| (&v.name, v.synthetic, &v.unit))
                .collect::<Vec<_>>()
        ));
    }
    for t in &rb.tests {
        text.push_str(&format!("test {}\n", t.name));
        for f in &t.facts {
            text.push_str(&format!("  fact {}\n", pretty::fact(rb, f)));
        }
        for e in &t.expects {
            text.push_str(&format!(
                "  expect {} (by {:?})\n",
                e.text,
                e.by.map(|r| rb.rule(r).name.clone())
            ));
        }
    }
    insta::assert_snapshot!(text);
}

#[test]
fn repository_rule_base_checks_clean() {
    let rules = repo().join("rules-src");
    let has_rules = std::fs::read_dir(&rules)
        .map(|mut d| {
            d.any(|e| {
                e.is_ok_and(|e| {
                    e.path().extension().is_some_and(|x| x == "drkl") || e.path().is_dir()
                })
            })
        })
        .unwrap_or(false);
    if !has_rules {
        eprintln!("skipped: rules-src/ holds no rule files yet");
        return;
    }
    let project = drklc::Project::load(repo()).expect("drkl.toml at the repository root");
    let out = drklc::check(&project).expect("readable");
    assert!(!out.has_errors(), "{}", out.render_text());
    let rb = out.rule_base.as_ref().expect("rule base");
    assert!(
        rb.rules.iter().any(|r| r.kind == RuleKind::Risk),
        "the DRKG has risk rules"
    );
}
