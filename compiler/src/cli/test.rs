//! `drklc test [PATH] [--coverage] [--filter NAME] [--format text|json|junit]`: runs the rule
//! base's `test` blocks through the reference interpreter; prints each failure with its place,
//! then `N passed, N failed` (or the same report as one JSON document, or as JUnit XML for CI).

use super::common::{print_diagnostics, write_stdout, MessageFormat, ProjectArgs};
use super::{EXIT_ERRORS, EXIT_OK, EXIT_USAGE};
use crate::CheckOutput;
use drkl_ir::near_miss::NearMiss;
use drkl_ir::testing::{run_tests, Failure, TestReport, TestResult};
use drkl_ir::{BodyAtom, Origin, RuleBase, RuleKind};
use std::process::ExitCode;

/// How `drklc test` prints its report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum ReportFormat {
    /// Each failure with its place, then `N passed, N failed`.
    #[default]
    Text,
    /// One JSON document: every test with its result, failures with their places and where
    /// the rule stops matching; coverage with --coverage.
    Json,
    /// JUnit XML, as CI systems read it: a test suite per rule file, a test case per test.
    Junit,
}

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
    /// How to print the report. With json or junit, stdout holds the report alone and the
    /// diagnostics go to stderr (as JSON lines with --message-format json).
    #[arg(long, value_enum, default_value_t)]
    pub format: ReportFormat,
}

pub fn run(args: Args) -> ExitCode {
    if args.coverage && args.format == ReportFormat::Junit {
        say!("error: --coverage has no place in JUnit XML; use --format json or text for it");
        return ExitCode::from(EXIT_USAGE);
    }
    let out = match args.project.check() {
        Ok(o) => o,
        Err(code) => return code,
    };
    if args.format == ReportFormat::Text {
        if let Err(code) = print_diagnostics(&out, args.project.message_format) {
            return code;
        }
    } else if args.project.message_format == MessageFormat::Json {
        // stdout is the report's.
        eprint!("{}", out.render_json());
    } else if let Err(code) = print_diagnostics(&out, MessageFormat::Human) {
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
    let text = match args.format {
        ReportFormat::Text => render_report(&out, rb, &report, args.coverage),
        ReportFormat::Json => render_json(&out, rb, &report, args.coverage),
        ReportFormat::Junit => render_junit(&out, &report),
    };
    if let Err(code) = write_stdout(&text) {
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
    match (origin, location(out, origin)) {
        (Origin::Ontology { axiom, file }, _) => format!("{file}: {axiom}"),
        (_, (file, Some((line, col)))) => format!("{file}:{line}:{col}"),
        (_, (file, None)) => file,
    }
}

/// The file of an origin, and its 1-based line and column for a place in a rule file.
fn location(out: &CheckOutput, origin: &Origin) -> (String, Option<(usize, usize)>) {
    match origin {
        Origin::Source { file, start, .. } => {
            let at = out
                .sources
                .by_path(file)
                .map(|id| out.sources.get(id).line_col(*start));
            (file.clone(), at)
        }
        Origin::Ontology { file, .. } => (file.clone(), None),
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

/// What the tests exercised, as the text and JSON reports give it.
struct CoverageSummary {
    rules: usize,
    rules_fired: usize,
    body_atoms: usize,
    body_atoms_matched: usize,
    axiom_rules: usize,
    axiom_rules_fired: usize,
    /// The DSL rules no test fired, each with why (the body atoms no test has facts for).
    never_fired: Vec<(usize, String)>,
}

fn coverage_summary(rb: &RuleBase, report: &TestReport) -> CoverageSummary {
    let cov = &report.coverage;
    let dsl: Vec<usize> = (0..rb.rules.len())
        .filter(|&i| rb.rules[i].kind != RuleKind::Axiom)
        .collect();
    let (mut body_atoms, mut body_atoms_matched) = (0, 0);
    for &i in &dsl {
        for (k, b) in rb.rules[i].body.iter().enumerate() {
            if matches!(b, BodyAtom::Atom(_)) {
                body_atoms += 1;
                body_atoms_matched += cov.atoms_matched[i][k] as usize;
            }
        }
    }
    let axioms: Vec<usize> = (0..rb.rules.len())
        .filter(|&i| rb.rules[i].kind == RuleKind::Axiom)
        .collect();
    let never_fired = cov
        .never_fired(rb)
        .into_iter()
        .map(|n| (n.rule, n.why))
        .collect();
    CoverageSummary {
        rules: dsl.len(),
        rules_fired: dsl.iter().filter(|&&i| cov.rule_derivations[i] > 0).count(),
        body_atoms,
        body_atoms_matched,
        axiom_rules: axioms.len(),
        axiom_rules_fired: axioms
            .iter()
            .filter(|&&i| cov.rule_derivations[i] > 0)
            .count(),
        never_fired,
    }
}

fn coverage_text(out: &CheckOutput, rb: &RuleBase, report: &TestReport) -> String {
    let c = coverage_summary(rb, report);
    let pct = |a: usize, b: usize| {
        if b == 0 {
            100.0
        } else {
            100.0 * a as f64 / b as f64
        }
    };
    let mut s = format!(
        "coverage: {} of {} rules fired ({:.0}%), {} of {} body atoms matched ({:.0}%), {} of {} axiom rules fired\n",
        c.rules_fired,
        c.rules,
        pct(c.rules_fired, c.rules),
        c.body_atoms_matched,
        c.body_atoms,
        pct(c.body_atoms_matched, c.body_atoms),
        c.axiom_rules_fired,
        c.axiom_rules
    );
    for (i, why) in &c.never_fired {
        let rule = &rb.rules[*i];
        s.push_str(&format!(
            "  never fired: {} ({}): {why}\n",
            rule.name,
            place(out, &rule.origin)
        ));
    }
    s
}

/// A place as JSON fields: `file`, and `line` and `column` (1-based) in a rule file.
fn json_place(out: &CheckOutput, origin: &Origin) -> serde_json::Map<String, serde_json::Value> {
    let (file, at) = location(out, origin);
    let mut m = serde_json::Map::new();
    m.insert("file".into(), file.into());
    if let Some((line, column)) = at {
        m.insert("line".into(), line.into());
        m.insert("column".into(), column.into());
    }
    m
}

/// The kind of a failure, as the JSON report names it.
fn failure_kind(f: &Failure) -> &'static str {
    match f {
        Failure::Missing { .. } => "missing",
        Failure::WrongRule { .. } => "wrong_rule",
        Failure::Present { .. } => "present",
        Failure::DerivedBy { .. } => "derived_by",
        Failure::BadFact { .. } => "bad_fact",
    }
}

fn near_miss_json(miss: &NearMiss) -> serde_json::Value {
    serde_json::json!({
        "rule": miss.rule,
        "held": miss.held,
        "fails_at": miss.condition,
        "found": miss.found,
        "partial": miss.partial,
        "text": miss.text(),
    })
}

/// The report as one JSON document (`--format json`).
pub fn render_json(
    out: &CheckOutput,
    rb: &RuleBase,
    report: &TestReport,
    coverage: bool,
) -> String {
    let tests: Vec<serde_json::Value> = report
        .results
        .iter()
        .map(|r| {
            let failures: Vec<serde_json::Value> = r
                .failures
                .iter()
                .map(|f| {
                    let mut m = json_place(out, &f.origin);
                    m.insert("kind".into(), failure_kind(&f.failure).into());
                    m.insert("message".into(), f.failure.message().into());
                    m.insert(
                        "why_not".into(),
                        f.why_not.iter().map(near_miss_json).collect(),
                    );
                    m.into()
                })
                .collect();
            let mut m = serde_json::Map::new();
            m.insert("name".into(), r.name.clone().into());
            m.extend(json_place(out, &r.origin));
            m.insert("passed".into(), r.passed().into());
            m.insert("expectations".into(), r.expectations.into());
            m.insert("failures".into(), failures.into());
            m.insert("inconsistencies".into(), r.inconsistencies.clone().into());
            m.into()
        })
        .collect();
    let mut doc = serde_json::json!({
        "passed": report.passed(),
        "failed": report.failed(),
        "tests": tests,
    });
    if coverage {
        let c = coverage_summary(rb, report);
        let never_fired: Vec<serde_json::Value> = c
            .never_fired
            .iter()
            .map(|(i, why)| {
                let rule = &rb.rules[*i];
                let mut m = serde_json::Map::new();
                m.insert("rule".into(), rule.name.clone().into());
                m.extend(json_place(out, &rule.origin));
                m.insert("why".into(), why.clone().into());
                m.into()
            })
            .collect();
        doc["coverage"] = serde_json::json!({
            "rules": c.rules,
            "rules_fired": c.rules_fired,
            "body_atoms": c.body_atoms,
            "body_atoms_matched": c.body_atoms_matched,
            "axiom_rules": c.axiom_rules,
            "axiom_rules_fired": c.axiom_rules_fired,
            "never_fired": never_fired,
        });
    }
    let mut text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    text.push('\n');
    text
}

/// XML's five escapes, for attribute values and text alike; other control characters
/// (which XML 1.0 does not allow) become spaces.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\t' => out.push(ch),
            c if (c as u32) < 0x20 => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The report as JUnit XML (`--format junit`): a `testsuite` per rule file, in the order the
/// files come, a `testcase` per test with a `failure` holding its failures as the text report
/// gives them; an inconsistent closure is the test case's `system-out`.
pub fn render_junit(out: &CheckOutput, report: &TestReport) -> String {
    let mut files: Vec<(String, Vec<&TestResult>)> = Vec::new();
    for r in &report.results {
        let (file, _) = location(out, &r.origin);
        match files.iter_mut().find(|(f, _)| *f == file) {
            Some((_, tests)) => tests.push(r),
            None => files.push((file, vec![r])),
        }
    }
    let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    s.push_str(&format!(
        "<testsuites name=\"drklc test\" tests=\"{}\" failures=\"{}\" errors=\"0\">\n",
        report.results.len(),
        report.failed()
    ));
    for (file, tests) in &files {
        let failed = tests.iter().filter(|r| !r.passed()).count();
        s.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failed}\" errors=\"0\">\n",
            xml_escape(file),
            tests.len()
        ));
        for r in tests {
            let line = location(out, &r.origin).1.map_or(0, |(l, _)| l);
            let head = format!(
                "    <testcase name=\"{}\" classname=\"{}\" file=\"{}\" line=\"{line}\"",
                xml_escape(&r.name),
                xml_escape(file),
                xml_escape(file)
            );
            if r.passed() && r.inconsistencies.is_empty() {
                s.push_str(&head);
                s.push_str("/>\n");
                continue;
            }
            s.push_str(&head);
            s.push_str(">\n");
            if let Some(first) = r.failures.first() {
                let mut body = String::new();
                for f in &r.failures {
                    body.push_str(&format!(
                        "{}: {}\n",
                        place(out, &f.origin),
                        f.failure.message()
                    ));
                    for miss in &f.why_not {
                        body.push_str(&format!("  {}\n", miss.text()));
                    }
                }
                s.push_str(&format!(
                    "      <failure message=\"{}\" type=\"{}\">{}</failure>\n",
                    xml_escape(&first.failure.message()),
                    failure_kind(&first.failure),
                    xml_escape(&body)
                ));
            }
            if !r.inconsistencies.is_empty() {
                let notes: Vec<String> = r
                    .inconsistencies
                    .iter()
                    .map(|i| format!("note: the test's closure is inconsistent: {i}"))
                    .collect();
                s.push_str(&format!(
                    "      <system-out>{}</system-out>\n",
                    xml_escape(&notes.join("\n"))
                ));
            }
            s.push_str("    </testcase>\n");
        }
        s.push_str("  </testsuite>\n");
    }
    s.push_str("</testsuites>\n");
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
    fn the_json_report_gives_every_test_with_its_failures_and_coverage() {
        let out = output();
        let rb = out.rule_base.as_ref().unwrap();
        let report = run_tests(rb, None).unwrap();
        let text = render_json(&out, rb, &report, true);
        let doc: serde_json::Value = serde_json::from_str(&text).expect("one JSON document");
        assert_eq!(
            (doc["passed"].as_u64(), doc["failed"].as_u64()),
            (Some(2), Some(2))
        );
        let tests = doc["tests"].as_array().unwrap();
        assert_eq!(tests.len(), 4);
        let failing = tests
            .iter()
            .find(|t| t["name"] == "fails_every_way")
            .unwrap();
        assert_eq!(failing["passed"], false);
        assert_eq!(failing["expectations"], 4);
        let kinds: Vec<&str> = failing["failures"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["kind"].as_str().unwrap())
            .collect();
        assert_eq!(kinds, ["missing", "present", "derived_by", "present"]);
        let missing = &failing["failures"][0];
        assert_eq!(
            (missing["file"].as_str(), missing["line"].as_u64()),
            (Some("brakes.drkl"), Some(29))
        );
        assert_eq!(missing["why_not"][0]["rule"], "hard_braking");
        assert_eq!(
            missing["why_not"][0]["fails_at"],
            "acceleration(a @ f) < -4 m/s^2"
        );
        assert_eq!(doc["coverage"]["rules"], 2);
        insta::assert_snapshot!(text);
    }

    #[test]
    fn the_junit_report_has_a_suite_per_file_and_a_case_per_test() {
        let out = output();
        let rb = out.rule_base.as_ref().unwrap();
        let report = run_tests(rb, None).unwrap();
        let xml = render_junit(&out, &report);
        assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"drklc test\" tests=\"4\" failures=\"2\""), "{xml}");
        assert_eq!(xml.matches("<testcase ").count(), 4);
        assert_eq!(xml.matches("<failure ").count(), 2);
        // Messages are escaped: `<` of a comparison, the quotes of a text.
        assert!(xml.contains("&lt; -4 m/s^2"), "{xml}");
        assert!(!xml.contains("< -4"), "{xml}");
        insta::assert_snapshot!(xml);
    }

    /// The JUnit report reads back as XML with the same counts, names and messages.
    #[test]
    fn the_junit_report_is_well_formed_xml() {
        let out = output();
        let rb = out.rule_base.as_ref().unwrap();
        let report = run_tests(rb, None).unwrap();
        let xml = render_junit(&out, &report);
        let doc = roxmltree::Document::parse(&xml).expect("well-formed XML");
        let root = doc.root_element();
        assert_eq!(root.tag_name().name(), "testsuites");
        assert_eq!(root.attribute("tests"), Some("4"));
        let cases: Vec<_> = root
            .descendants()
            .filter(|n| n.has_tag_name("testcase"))
            .collect();
        let names: Vec<&str> = cases.iter().filter_map(|c| c.attribute("name")).collect();
        assert_eq!(
            names,
            [
                "brakes",
                "fails_every_way",
                "in_other_lanes",
                "passes_on_a_clash"
            ]
        );
        let failure = cases[1]
            .children()
            .find(|n| n.has_tag_name("failure"))
            .expect("a failure");
        assert!(failure
            .text()
            .unwrap_or("")
            .contains("`hard_braking` fails at `acceleration(a @ f) < -4 m/s^2`"));
    }

    proptest::proptest! {
        /// Any text, escaped, reads back from an attribute and from an element as itself
        /// (with the control characters XML cannot hold as spaces).
        #[test]
        fn escaped_text_reads_back(text in "\\PC*|[<>&\"'\u{0}-\u{1f}a ]*") {
            let escaped = xml_escape(&text);
            let xml = format!("<a b=\"{escaped}\">{escaped}</a>");
            let doc = roxmltree::Document::parse(&xml).expect("well-formed");
            let want: String = text
                .chars()
                .map(|c| if (c as u32) < 0x20 && c != '\n' && c != '\t' { ' ' } else { c })
                .collect();
            proptest::prop_assert_eq!(doc.root_element().text().unwrap_or(""), want.as_str());
            // An attribute's value has its whitespace normalised by XML: compare without it.
            let attribute: String = doc.root_element().attribute("b").unwrap_or("").split_whitespace().collect();
            let plain: String = want.split_whitespace().collect();
            proptest::prop_assert_eq!(attribute, plain);
        }
    }

    #[test]
    fn xml_escapes_markup_and_control_characters() {
        assert_eq!(
            xml_escape("a < b & \"c\" > 'd'\u{1}\n"),
            "a &lt; b &amp; &quot;c&quot; &gt; &apos;d&apos; \n"
        );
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
