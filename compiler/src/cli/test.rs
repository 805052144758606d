//! `drklc test [PATH] [--coverage] [--filter NAME]`: runs the rule base's `test` blocks through
//! the reference interpreter; prints each failure with its place, then `N passed, N failed`.

use super::common::{print_diagnostics, write_stdout, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use crate::CheckOutput;
use drkl_ir::testing::{run_tests, TestReport};
use drkl_ir::{BodyAtom, Origin, RuleBase, RuleKind};
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub project: ProjectArgs,
    /// Report which rules and body atoms the tests exercise.
    #[arg(long)]
    pub coverage: bool,
    /// Run only the tests whose name contains this (none matching is a usage error).
    #[arg(long)]
    pub filter: Option<String>,
}

pub fn run(args: Args) -> ExitCode {
    let out = match args.project.check() {
        Ok(o) => o,
        Err(code) => return code,
    };
    if let Err(code) = print_diagnostics(&out, args.project.message_format) {
        return code;
    }
    let Some(rb) = out.rule_base.as_ref().filter(|_| !out.has_errors()) else {
        say!("error: the rule base has errors; fix them to run its tests");
        return ExitCode::from(EXIT_ERRORS);
    };
    let report = match run_tests(rb, args.filter.as_deref()) {
        Ok(r) => r,
        Err(errs) => {
            for e in errs {
                say!("error: {e}");
            }
            return ExitCode::from(EXIT_ERRORS);
        }
    };
    // A filter that matches nothing is most likely a typo: "0 passed" would read as success.
    if let (Some(f), true) = (&args.filter, report.results.is_empty()) {
        say!("error: --filter {f}: no test's name contains it; run `drklc test` without --filter to see every test");
        return ExitCode::from(EXIT_USAGE);
    }
    if let Err(code) = write_stdout(&render_report(&out, rb, &report, args.coverage)) {
        return code;
    }
    ExitCode::from(if report.failed() == 0 {
        EXIT_OK
    } else {
        EXIT_ERRORS
    })
}

/// `file:line:col` of an origin.
fn place(out: &CheckOutput, origin: &Origin) -> String {
    match origin {
        Origin::Source { file, start, .. } => match out.sources.by_path(file) {
            Some(id) => {
                let (line, col) = out.sources.get(id).line_col(*start);
                format!("{file}:{line}:{col}")
            }
            None => file.clone(),
        },
        Origin::Ontology { axiom, file } => format!("{file}: {axiom}"),
    }
}

/// The whole report as text; the last line is `N passed, N failed`.
pub fn render_report(
    out: &CheckOutput,
    rb: &RuleBase,
    report: &TestReport,
    coverage: bool,
) -> String {
    let mut s = String::new();
    for r in report.results.iter().filter(|r| !r.passed()) {
        s.push_str(&format!("FAILED {} ({})\n", r.name, place(out, &r.origin)));
        for f in &r.failures {
            s.push_str(&format!(
                "  {}: {}\n",
                place(out, &f.origin),
                f.failure.message()
            ));
            for miss in &f.why_not {
                s.push_str(&format!("    {}\n", miss.text()));
            }
        }
        for i in &r.inconsistencies {
            s.push_str(&format!(
                "  note: the test's closure is inconsistent: {i}\n"
            ));
        }
    }
    // A test that passes on an inconsistent closure proves less than it seems (any fact of a
    // clashing subject may be an accident of the clash): say so, as for a failed one.
    for r in report
        .results
        .iter()
        .filter(|r| r.passed() && !r.inconsistencies.is_empty())
    {
        for i in &r.inconsistencies {
            s.push_str(&format!(
                "note: {} ({}) passed, but its closure is inconsistent: {i}\n",
                r.name,
                place(out, &r.origin)
            ));
        }
    }
    if coverage {
        s.push_str(&coverage_text(out, rb, report));
    }
    s.push_str(&format!(
        "{} passed, {} failed\n",
        report.passed(),
        report.failed()
    ));
    s
}

fn coverage_text(out: &CheckOutput, rb: &RuleBase, report: &TestReport) -> String {
    let cov = &report.coverage;
    let dsl: Vec<usize> = (0..rb.rules.len())
        .filter(|&i| rb.rules[i].kind != RuleKind::Axiom)
        .collect();
    let fired = dsl.iter().filter(|&&i| cov.rule_derivations[i] > 0).count();
    let (mut atoms, mut matched) = (0, 0);
    for &i in &dsl {
        for (k, b) in rb.rules[i].body.iter().enumerate() {
            if matches!(b, BodyAtom::Atom(_)) {
                atoms += 1;
                matched += cov.atoms_matched[i][k] as usize;
            }
        }
    }
    let axioms: Vec<usize> = (0..rb.rules.len())
        .filter(|&i| rb.rules[i].kind == RuleKind::Axiom)
        .collect();
    let axioms_fired = axioms
        .iter()
        .filter(|&&i| cov.rule_derivations[i] > 0)
        .count();
    let pct = |a: usize, b: usize| {
        if b == 0 {
            100.0
        } else {
            100.0 * a as f64 / b as f64
        }
    };
    let mut s = format!(
        "coverage: {fired} of {} rules fired ({:.0}%), {matched} of {atoms} body atoms matched ({:.0}%), {axioms_fired} of {} axiom rules fired\n",
        dsl.len(),
        pct(fired, dsl.len()),
        pct(matched, atoms),
        axioms.len()
    );
    for &i in dsl.iter().filter(|&&i| cov.rule_derivations[i] == 0) {
        let rule = &rb.rules[i];
        let missing: Vec<String> = rule
            .body
            .iter()
            .enumerate()
            .filter(|(k, b)| matches!(b, BodyAtom::Atom(_)) && !cov.atoms_matched[i][*k])
            .map(|(_, b)| drkl_ir::pretty::body_atom(rb, rule, b))
            .collect();
        let why = if missing.is_empty() {
            "every atom has facts in some test, but never together".to_string()
        } else {
            format!("no test has facts for {}", missing.join(", "))
        };
        s.push_str(&format!(
            "  never fired: {} ({}): {why}\n",
            rule.name,
            place(out, &rule.origin)
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULES: &str = r#"module motion_events

const hard_braking_accel = -4 m/s^2 source "test"

/// Hard braking.
event rule hard_braking {
    a: TrafficParticipant
    f: Frame
    acceleration(a @ f) < hard_braking_accel
} => HardBraking(a @ f)

test brakes {
    facts {
        car1: Car
        f0: CurrentFrame
        car1 @ f0 { acceleration = -5 m/s^2 }
    }
    expect HardBraking(car1 @ f0) by hard_braking
}

test fails_every_way {
    facts {
        car1: Car
        car2: Car
        f0: CurrentFrame
        car1 @ f0 { acceleration = -5 m/s^2 }
        car2 @ f0 { acceleration = -1 m/s^2 }
    }
    expect HardBraking(car2 @ f0)
    expect not HardBraking(car1 @ f0)
    expect not HardBraking(car1 @ f0) by hard_braking
    expect not Vehicle(car1)
}

/// Two vehicles in one lane.
relation rule lead_in_lane {
    a: Vehicle
    b: Vehicle
    f: Frame
    l: Lane
    in_lane(a @ f, l)
    in_lane(b @ f, l)
    a != b
    gap_to_lead(b @ f) > 0 m
} => ahead_in_lane(a @ f, b @ f)

test in_other_lanes {
    facts {
        car1: Car
        car2: Car
        lane1: Lane
        lane2: Lane
        f0: CurrentFrame
        car2 @ f0 { gap_to_lead = 12 m }
        in_lane(car1 @ f0, lane1)
        in_lane(car2 @ f0, lane2)
    }
    expect ahead_in_lane(car1 @ f0, car2 @ f0) by lead_in_lane
}

test passes_on_a_clash {
    facts {
        car3: Car
        f0: CurrentFrame
        Frame(car3)
        car3 @ f0 { acceleration = -5 m/s^2 }
    }
    expect HardBraking(car3 @ f0)
}
"#;

    fn output() -> CheckOutput {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../examples/starter/ontology/starter.ofn");
        let ontology = std::fs::read_to_string(&root).expect("starter ontology");
        crate::check_sources(
            &[("starter.ofn".into(), ontology)],
            &[("brakes.drkl".into(), RULES.into())],
        )
    }

    #[test]
    fn reports_each_failure_with_its_place_and_the_closing_line() {
        let out = output();
        assert!(!out.has_errors(), "{}", out.render_text());
        let rb = out.rule_base.as_ref().unwrap();
        let report = run_tests(rb, None).unwrap();
        assert_eq!((report.passed(), report.failed()), (2, 2));
        let text = render_report(&out, rb, &report, true);
        assert!(text.ends_with("2 passed, 2 failed\n"));
        assert!(
            text.contains("note: passes_on_a_clash (brakes.drkl:61:1) passed, but its closure is inconsistent"),
            "{text}"
        );
        // Where each rule meant to derive a missing fact stops, with the values there.
        assert!(
            text.contains(
                "`hard_braking` fails at `acceleration(a @ f) < -4 m/s^2` \
                 (acceleration(car2 @ f0) is -1 m/s^2)"
            ),
            "{text}"
        );
        assert!(
            text.contains(
                "`lead_in_lane` fails at `in_lane(b @ f, l)` (no in_lane(car2 @ f0, lane1))"
            ),
            "{text}"
        );
        insta::assert_snapshot!(text);
    }

    #[test]
    fn filter_selects_tests_by_name() {
        let out = output();
        let rb = out.rule_base.as_ref().unwrap();
        let report = run_tests(rb, Some("brakes")).unwrap();
        assert_eq!(report.results.len(), 1);
        assert_eq!(
            render_report(&out, rb, &report, false),
            "1 passed, 0 failed\n"
        );
    }
}
