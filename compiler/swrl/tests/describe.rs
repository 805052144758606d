//! The description backend on the small rule base.

mod common;

use drkl_swrl::describe::{
    describe_rules, render_descriptions, stale_descriptions, write_descriptions, Staleness,
};

#[test]
fn risk_rule_reads_in_plain_words() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let d = describe_rules(&vocab, &rb);
    assert_eq!(d.len(), 2, "axiom rules get no description");
    let risk = &d[1];
    assert_eq!(risk.id, "lead_hard_braking");
    assert_eq!(risk.kind, "risk");
    assert_eq!(
        risk.risk_type_label.as_deref(),
        Some("lead vehicle braking")
    );
    assert_eq!(risk.category_label.as_deref(), Some("Vehicle interaction"));
    assert_eq!(
        risk.antecedent,
        "ego is an ego vehicle and lead is a vehicle and lead is ahead in the same lane as ego \
         and lead is braking hard and thw = ego's gap to the lead vehicle / ego's speed \
         and thw is under 2 s and lead and ego are different"
    );
    assert_eq!(risk.conclusion, "lead poses a risk to ego");
    assert_eq!(
        d[0].antecedent,
        "a is a traffic participant and a at f's acceleration is under -4 m/s^2"
    );
}

#[test]
fn snapshots_of_the_description_files() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    for f in render_descriptions(&describe_rules(&vocab, &rb)) {
        insta::assert_snapshot!(f.name, f.text);
    }
}

#[test]
fn stale_check_reports_missing_and_edited_files_and_build_refreshes_them() {
    let vocab = common::vocabulary();
    let rb = common::rule_base(&vocab);
    let files = render_descriptions(&describe_rules(&vocab, &rb));
    let dir = std::env::temp_dir().join(format!("drkl-describe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);

    let stale = stale_descriptions(&dir, &files);
    assert_eq!(stale.len(), 2);
    assert!(stale.iter().all(|s| s.problem == Staleness::Missing));

    write_descriptions(&dir, &files).unwrap();
    assert!(stale_descriptions(&dir, &files).is_empty());

    std::fs::write(dir.join("rules.md"), "edited by hand\n").unwrap();
    let stale = stale_descriptions(&dir, &files);
    assert_eq!(stale.len(), 1);
    assert_eq!(stale[0].problem, Staleness::Differs);
    assert!(stale[0].path.ends_with("rules.md"));
    let _ = std::fs::remove_dir_all(&dir);
}
