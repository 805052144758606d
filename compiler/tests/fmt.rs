//! The formatter: canonical output for a messy file (snapshot), and over the whole corpus
//! (starter, rules-src, the diagnostic cases that parse): idempotent, every comment kept in
//! order, and the same AST up to spans.

use drklc::fmt::format_source;
use drklc::syntax::{lexical, parse};
use drklc::FileId;
use std::path::{Path, PathBuf};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn drkl_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for p in paths {
        if p.is_dir() {
            drkl_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "drkl") {
            out.push(p);
        }
    }
}

fn corpus() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in [
        "examples/starter/rules",
        "rules-src",
        "compiler/tests/cases",
    ] {
        drkl_files(&repo().join(dir), &mut files);
    }
    files
}

/// The AST's debug form without byte offsets.
fn shape(text: &str) -> String {
    let ast = parse(FileId(0), text).ast;
    let dbg = format!("{ast:?}");
    let mut out = String::with_capacity(dbg.len());
    let mut rest = dbg.as_str();
    while let Some(i) = rest.find("Span { start: ") {
        out.push_str(&rest[..i]);
        let after = &rest[i..];
        let end = after.find('}').map(|e| e + 1).unwrap_or(after.len());
        out.push_str("Span");
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

fn comment_texts(text: &str) -> Vec<String> {
    lexical::scan(text)
        .comments
        .iter()
        .map(|c| text[c.span.start..c.span.end].trim_end().to_string())
        .collect()
}

#[test]
fn corpus_is_stable_under_formatting() {
    let files = corpus();
    assert!(
        files.len() >= 3,
        "the corpus should hold at least the starter rules"
    );
    let mut formatted_files = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).expect("readable");
        let Ok(once) = format_source(&text) else {
            continue;
        };
        formatted_files += 1;
        let twice = format_source(&once)
            .unwrap_or_else(|d| panic!("{}: formatted output does not parse: {d:?}", f.display()));
        assert_eq!(once, twice, "{}: formatting is not idempotent", f.display());
        assert_eq!(
            comment_texts(&text),
            comment_texts(&once),
            "{}: comments changed",
            f.display()
        );
        assert_eq!(
            shape(&text),
            shape(&once),
            "{}: formatting changed the AST",
            f.display()
        );
    }
    assert!(formatted_files >= 3);
}

#[test]
fn starter_and_rule_base_are_formatted() {
    let mut files = Vec::new();
    drkl_files(&repo().join("examples/starter/rules"), &mut files);
    for f in files {
        let text = std::fs::read_to_string(&f).expect("readable");
        assert_eq!(
            format_source(&text).ok().as_deref(),
            Some(text.as_str()),
            "{} is not formatted",
            f.display()
        );
    }
}

/// A checkout with CRLF line endings (git's `autocrlf` on Windows) is formatted as it stands:
/// every formatted file of the corpus, its `\n`s turned into `\r\n`, formats to itself,
/// comments included, and a messy CRLF file formats to the LF result in CRLF. A file whose
/// first line ends in `\n` is written with `\n` throughout, whatever its other lines say.
#[test]
fn line_endings_follow_the_first_line() {
    let mut files = 0;
    for f in corpus() {
        let text = std::fs::read_to_string(&f).expect("readable");
        if format_source(&text).as_ref() != Ok(&text) {
            continue;
        }
        files += 1;
        let crlf = text.replace('\n', "\r\n");
        assert_eq!(
            format_source(&crlf).as_ref(),
            Ok(&crlf),
            "{} with CRLF line endings",
            f.display()
        );
    }
    assert!(files >= 3, "{files} formatted files in the corpus");

    let messy = "module  a\r\n// why\r\nconst k=1.0 s source \"x\"   \r\n";
    let lf = format_source(&messy.replace("\r\n", "\n")).expect("formats");
    assert_eq!(format_source(messy), Ok(lf.replace('\n', "\r\n")));
    let mixed = "module a\n// why\r\nconst k = 1.0 s source \"x\"\r\n";
    assert_eq!(format_source(mixed), Ok(lf));
}

#[test]
fn messy_file_formats_canonically() {
    let messy = r#"// header comment
module   messy   // trailing on module
const a=1.0 s source "x"
const b = -3   m/s^2
/// doc of r
///
/// second paragraph
risk rule r type lead_vehicle_braking_risk   category vehicle_interaction
  describe "{x} brakes"   // why
{ x: Vehicle, f: Frame
  // own-line comment


  speed(x@f)>a*(2+b) // trailing
  let t = gap_to_lead(x @ f)/speed(x @ f)
      // before the brace
}=>poses_risk_to(x,x)
test t { facts { x: Car f: Frame x @ f {speed = 1 m/s,acceleration=0} } expect not HardBraking(x @ f) by r }
// end of file
"#;
    let once = format_source(messy).expect("parses");
    assert_eq!(format_source(&once).expect("parses"), once);
    assert_eq!(comment_texts(messy), comment_texts(&once));
    insta::assert_snapshot!(once);
}

#[test]
fn syntax_errors_are_not_formatted() {
    let err = format_source("module m\nevent rule r {\n").unwrap_err();
    assert_eq!(err[0].code, drklc::Code::E0001);
}

/// A bare number before `source` is a number and its source (`source` is a keyword, never a
/// unit), and the formatter writes it back on one line, as it does a quantity.
#[test]
fn a_unitless_constant_takes_its_source_on_the_same_line() {
    let text = "module m\n\nconst k = 2.0 source \"a choice\"\nconst g = 9.81 m/s^2 source \"g\"\n";
    let parsed = parse(FileId(0), text);
    assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
    let consts: Vec<_> = parsed
        .ast
        .items
        .iter()
        .filter_map(|i| match i {
            drklc::syntax::ast::Item::Const(c) => Some(c),
            _ => None,
        })
        .collect();
    assert_eq!(consts.len(), 2);
    assert!(consts[0].value.unit.is_none(), "{:?}", consts[0]);
    assert!(consts[0].source.is_some(), "{:?}", consts[0]);
    assert_eq!(format_source(text).as_deref(), Ok(text));
    let two_lines = "module m\n\nconst k = 2.0\n    source \"a choice\"\n";
    let formatted = format_source(two_lines).unwrap();
    assert_eq!(format_source(&formatted).as_deref(), Ok(formatted.as_str()));
    assert!(
        parse(FileId(0), &formatted).diagnostics.is_empty(),
        "{formatted}"
    );
}

/// A body line may start with `(`: the line above ends at its last name (calls take their `(`
/// with no space), and the formatter keeps the lines apart and every `name(` together.
#[test]
fn a_body_line_may_start_with_a_parenthesis() {
    let text =
        "module m\n\nevent rule r {\n    a: Vehicle\n    f: Frame\n    let v = speed(a @ f)\n    \
                (v + 1 m/s) * 2 > abs(v)\n} => Stopped(a @ f)\n";
    let parsed = parse(FileId(0), text);
    assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
    let Some(drklc::syntax::ast::Item::Rule(r)) = parsed.ast.items.get(1) else {
        panic!("a rule: {:?}", parsed.ast.items);
    };
    assert_eq!(r.body.len(), 4, "{:?}", r.body);
    assert_eq!(format_source(text).as_deref(), Ok(text));
}

/// The text of an expression: names, calls (`min`/`max` with two arguments), numbers with
/// units, `(...)`, `-` and operators, nested a few levels.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("v".to_string()),
        Just("speed(a @ f)".to_string()),
        Just("2 m/s".to_string()),
        Just("3".to_string()),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            inner.clone().prop_map(|e| format!("({e})")),
            inner.clone().prop_map(|e| format!("abs({e})")),
            (inner.clone(), inner.clone()).prop_map(|(l, r)| format!("max({l}, {r})")),
            (inner.clone(), inner.clone()).prop_map(|(l, r)| format!("min({l},{r})")),
            inner.clone().prop_map(|e| format!("-{e}")),
            (inner.clone(), inner.clone()).prop_map(|(l, r)| format!("{l} + {r}")),
            (inner.clone(), inner).prop_map(|(l, r)| format!("{l} * {r}")),
        ]
    })
}

use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    /// Whatever expression ends a `let` line, a next line that starts with `(` is an item of its
    /// own; formatting keeps the AST, is idempotent, and never spaces a name from its `(`.
    #[test]
    fn lines_starting_with_parentheses_round_trip(
        value in expression(), lhs in expression(), rhs in expression(),
    ) {
        let text = format!(
            "module m\n\nevent rule r {{\n    a: Vehicle\n    f: Frame\n    let v = {value}\n    \
             ({lhs}) < {rhs}\n}} => Stopped(a @ f)\n"
        );
        let parsed = parse(FileId(0), &text);
        prop_assert!(parsed.diagnostics.is_empty(), "{text}\n{:?}", parsed.diagnostics);
        let Some(drklc::syntax::ast::Item::Rule(r)) = parsed.ast.items.get(1) else {
            panic!("a rule: {text}");
        };
        prop_assert_eq!(r.body.len(), 4, "{}", text);
        let once = format_source(&text).expect("parses");
        let twice = format_source(&once);
        prop_assert_eq!(twice.as_ref(), Ok(&once));
        prop_assert_eq!(shape(&text), shape(&once));
        let spaced = once.as_bytes().windows(3).any(|w| {
            (w[0].is_ascii_alphanumeric() || w[0] == b'_') && w[1] == b' ' && w[2] == b'('
        });
        prop_assert!(!spaced, "a name spaced from its `(`: {}", once);
    }
}

/// `min` and `max` are calls like `abs`: their two arguments are separated by `, `.
#[test]
fn min_and_max_calls_are_formatted_like_other_calls() {
    let text = "module m\n\nevent rule r {\n    a: Vehicle\n    f: Frame\n    \
                let v = max( speed(a @ f),2 m/s )\n    min(v,max(v , 1 m/s))>1 m/s\n} => Stopped(a @ f)\n";
    let want = "module m\n\nevent rule r {\n    a: Vehicle\n    f: Frame\n    \
                let v = max(speed(a @ f), 2 m/s)\n    min(v, max(v, 1 m/s)) > 1 m/s\n} => Stopped(a @ f)\n";
    assert_eq!(format_source(text).as_deref(), Ok(want));
}
