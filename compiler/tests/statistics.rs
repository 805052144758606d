//! The join planner's statistics (`statistics = "…"` in drkl.toml): read into the rule base's
//! row estimates, reported when they cannot be read (E0904) or do not fit the rule base
//! (W0901), and used to order each rule's atoms by cost.

use drkl_ir::statistics::{PredicateSize, Statistics, STATISTICS_FORMAT};
use drklc::{Code, Inputs, Project};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// The starter project's texts, with these statistics.
fn starter_with(statistics: Option<String>) -> Inputs {
    let mut inputs = Project::load(root().join("examples/starter"))
        .expect("starter project")
        .read()
        .expect("readable");
    inputs.statistics = statistics.map(|t| ("stats.json".to_string(), t));
    inputs
}

/// Every starter predicate at `rows` rows with `distinct` values per column, except `special`.
fn uniform(rows: f64, distinct: f64, special: &[(&str, f64)]) -> Statistics {
    let rb = drklc::check_inputs(&starter_with(None))
        .rule_base
        .expect("starter checks");
    let predicates = rb
        .predicates
        .iter()
        .map(|p| {
            let n = special
                .iter()
                .find(|(name, _)| *name == p.name)
                .map_or(rows, |s| s.1);
            let columns = if p.kind == drkl_ir::PredKind::Class {
                1
            } else {
                2
            };
            (
                p.name.clone(),
                PredicateSize {
                    rows: n,
                    distinct: vec![distinct.min(n); columns],
                },
            )
        })
        .collect();
    Statistics {
        format: STATISTICS_FORMAT,
        about: "test".into(),
        scenes: 1,
        predicates,
    }
}

fn plan_of(inputs: &Inputs, rule: &str) -> String {
    let out = drklc::check_inputs(inputs);
    let rb = out.rule_base.expect("checks clean");
    let an = drkl_ir::analysis::analyse(&rb).expect("analyses");
    let text = drkl_ir::analysis::strata_text(&rb, &an);
    let mut lines = text.lines();
    lines
        .find(|l| l.trim() == format!("rule {rule}"))
        .and_then(|_| lines.next())
        .unwrap_or_else(|| panic!("no plan for {rule}"))
        .trim()
        .to_string()
}

#[test]
fn statistics_order_the_atoms_by_cost() {
    // Statically the rule starts from the vehicles; when yaw rates are measured as rare, it
    // starts from them instead, and its indexes follow.
    let rule = "turning";
    let static_plan = plan_of(&starter_with(None), rule);
    assert!(
        static_plan.starts_with("plan: Vehicle(?a) [scan]"),
        "{static_plan}"
    );
    let rare_yaw = uniform(100.0, 50.0, &[("yaw_rate", 2.0)]);
    let costed = plan_of(&starter_with(Some(rare_yaw.to_json())), rule);
    assert!(costed.starts_with("plan: yaw_rate("), "{costed}");
    // The file is data only: the same rules, the same closure contract, other plans.
    let out = drklc::check_inputs(&starter_with(Some(rare_yaw.to_json())));
    assert!(out.diagnostics.is_empty(), "{}", out.render_text());
    let rb = out.rule_base.expect("checks clean");
    let yaw = rb.pred_by_name("yaw_rate").expect("declared");
    assert_eq!(
        rb.row_estimates[yaw.0 as usize],
        Some(drkl_ir::RowEstimate {
            rows: 2.0,
            distinct: [2.0, 2.0]
        })
    );
    assert!(rb.row_estimates.iter().all(Option::is_some));
}

#[test]
fn a_statistics_file_that_is_not_json_is_an_error_at_its_place() {
    let text = "{\n  \"format\": 1,\n  \"about\": \"x\",\n  \"scenes\": 1,\n  \"predicates\": {\n    \"Car\": {\"rows\": 1.0, \"distinct\": [1.0]},\n  }\n}\n";
    let out = drklc::check_inputs(&starter_with(Some(text.into())));
    let codes: Vec<Code> = out.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, vec![Code::E0904]);
    assert!(
        out.rule_base.is_none(),
        "a broken file must not plan silently"
    );
    insta::assert_snapshot!(out.render_text());
}

#[test]
fn a_statistics_file_of_another_format_is_an_error() {
    let mut stats = uniform(10.0, 5.0, &[]);
    stats.format = STATISTICS_FORMAT + 1;
    let out = drklc::check_inputs(&starter_with(Some(stats.to_json())));
    let codes: Vec<Code> = out.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, vec![Code::E0904]);
    assert!(out.render_text().contains("this compiler reads format 1"));
}

#[test]
fn statistics_measured_for_another_rule_base_warn_and_still_plan() {
    let mut stats = uniform(10.0, 5.0, &[]);
    stats.predicates.remove("speed");
    stats.predicates.insert(
        "NoSuchClass".into(),
        PredicateSize {
            rows: 3.0,
            distinct: vec![3.0],
        },
    );
    stats
        .predicates
        .get_mut("Car")
        .expect("starter class")
        .distinct = vec![1.0, 1.0];
    let out = drklc::check_inputs(&starter_with(Some(stats.to_json())));
    let codes: Vec<Code> = out.diagnostics.iter().map(|d| d.code).collect();
    assert_eq!(codes, vec![Code::W0901]);
    let rb = out.rule_base.as_ref().expect("a warning does not block");
    let at = |name: &str| rb.row_estimates[rb.pred_by_name(name).expect("declared").0 as usize];
    assert_eq!(at("speed"), None);
    assert_eq!(at("Car"), None);
    assert!(at("Vehicle").is_some());
    insta::assert_snapshot!(out.render_text());
}

#[test]
fn the_rule_base_statistics_fit_the_rule_base() {
    let project = Project::load(root()).expect("the repository's project");
    assert!(
        project.statistics.is_some(),
        "drkl.toml names the statistics file"
    );
    let out = drklc::check(&project).expect("readable");
    let stale: Vec<String> = out
        .diagnostics
        .iter()
        .filter(|d| matches!(d.code, Code::W0901 | Code::E0904))
        .map(|d| d.message.clone())
        .collect();
    assert!(
        stale.is_empty(),
        "{stale:?}: regenerate with `drkl statistics --synthetic 40 -o rules-src/join-statistics.json`"
    );
    let rb = out.rule_base.expect("the rule base checks");
    assert!(rb.row_estimates.iter().all(Option::is_some));
}
