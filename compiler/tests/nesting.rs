//! Deeply nested expressions: past `MAX_NESTING` levels they are an E0002 error; at the limit
//! every stage (parser, type checker, lowering, formatter, interpreter, SWRL and description
//! backends) works, and so does a chain of thousands of `let`s in any order, a rule of as many
//! atoms. Every check runs on a 1 MiB thread, half a test thread's default stack, in the debug
//! build: before the limit, 500 pairs of parentheses overflowed the stack and aborted.

use drklc::syntax::parser::MAX_NESTING;
use std::path::Path;

const STACK: usize = 1 << 20;

fn starter_ontology() -> Vec<(String, String)> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter/ontology/starter.ofn");
    let text = std::fs::read_to_string(path).expect("starter ontology");
    vec![("starter.ofn".into(), text)]
}

/// A risk rule whose body ends with `lines`, and a test in which it fires.
fn rule_file(lines: &str) -> String {
    format!(
        "module deep

const slow = 2 m/s source \"test\"

/// Fires for a slow vehicle, however its speed is computed.
risk rule deep_rule
    type lead_vehicle_braking_risk
    category vehicle_interaction
    describe \"{{p}} is slow\"
{{
    p: Vehicle
    ego: EgoVehicle
    f: CurrentFrame
{lines}
}} => poses_risk_to(p, ego)

test fires {{
    facts {{
        car: Car
        me: EgoVehicle
        f0: CurrentFrame
        car @ f0 {{ speed = 1 m/s }}
    }}
    expect poses_risk_to(car, me) by deep_rule
}}
"
    )
}

/// Runs `f` on a thread with a [`STACK`]-byte stack (an overflow aborts the test binary).
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(STACK)
        .spawn(f)
        .expect("spawn")
        .join()
        .expect("no panic")
}

/// Every stage over the file; the codes of its diagnostics, and the rendered text.
fn every_stage(text: String) -> (Vec<String>, String) {
    on_small_stack(move || {
        let rules = vec![("deep.drkl".to_string(), text.clone())];
        let out = drklc::check_sources(&starter_ontology(), &rules);
        let codes: Vec<String> = out.diagnostics.iter().map(|d| d.code.to_string()).collect();
        match drklc::fmt::format_source(&text) {
            Ok(formatted) => {
                // The formatter's output parses back to the same canonical text.
                assert_eq!(drklc::fmt::format_source(&formatted).ok(), Some(formatted));
            }
            Err(diags) => assert!(codes.contains(&diags[0].code.to_string())),
        }
        if let Some(rb) = &out.rule_base {
            let report = drkl_ir::testing::run_tests(rb, None).expect("tests run");
            assert_eq!((report.passed(), report.failed()), (1, 0), "the rule fires");
            let compiled = drkl_swrl::compile(&out.vocabulary, rb).expect("SWRL");
            drkl_swrl::render_all(&compiled).expect("rendered");
            let d = drkl_swrl::describe::describe_rules(&out.vocabulary, rb);
            drkl_swrl::describe::render_descriptions(&d);
        }
        (codes, out.render_text())
    })
}

/// `open` and `close` wrapped `n` times around `inner`, ten levels to a line.
fn wrapped(n: usize, open: &str, inner: &str, close: &str) -> String {
    let lines = |piece: &str| {
        (0..n)
            .collect::<Vec<_>>()
            .chunks(10)
            .map(|c| piece.repeat(c.len()))
            .collect::<Vec<_>>()
            .join("\n        ")
    };
    format!("{}{inner}{}", lines(open), lines(close))
}

/// `speed(p @ f)` with `n` operators: `s - s + s - ...`, whose value is the speed.
fn chain(n: usize) -> String {
    let mut s = "speed(p @ f)".to_string();
    for i in 0..n {
        let op = if i % 2 == 0 { "-" } else { "+" };
        s.push_str(if i % 10 == 9 { "\n        " } else { " " });
        s.push_str(&format!("{op} speed(p @ f)"));
    }
    // An odd number of operators leaves `s - s`: add it back.
    if n % 2 == 1 {
        s.push_str(" + speed(p @ f)");
    }
    s
}

/// `n + 1` lets, each defined by the next (checking `a0` once checked all of them inside it).
fn lets_in_reverse(n: usize) -> String {
    let mut s = String::new();
    for i in 0..n {
        s.push_str(&format!("    let a{i} = a{} * 1\n", i + 1));
    }
    s.push_str(&format!("    let a{n} = speed(p @ f)\n    a0 <= slow"));
    s
}

fn codes_of(lines: &str) -> Vec<String> {
    every_stage(rule_file(lines)).0
}

#[test]
fn every_stage_works_at_the_limit() {
    let n = MAX_NESTING;
    // Parentheses: `(((slow)))`, `n` pairs.
    let parens = format!("    speed(p @ f) <= {}", wrapped(n, "(", "slow", ")"));
    assert_eq!(codes_of(&parens), Vec::<String>::new());
    // Calls: `abs(abs(...speed(p @ f)...))`, the data property the innermost level.
    let calls = format!(
        "    {} <= slow",
        wrapped(n - 1, "abs(", "speed(p @ f)", ")")
    );
    assert_eq!(codes_of(&calls), Vec::<String>::new());
    // Two-argument calls: `max(max(...speed(p @ f)..., 0), 0)`.
    let max_calls = format!(
        "    {} <= slow",
        wrapped(n - 1, "max(", "speed(p @ f)", ", 0)")
    );
    assert_eq!(codes_of(&max_calls), Vec::<String>::new());
    // An operator chain (left-nested: one level per operator) ending in a call.
    let ops = format!("    {} <= slow", chain(n - 2));
    assert_eq!(codes_of(&ops), Vec::<String>::new());
    // An even run of `-` in front of a call.
    let negs = format!("    {}speed(p @ f) <= slow", "- ".repeat(n - 2));
    assert_eq!(codes_of(&negs), Vec::<String>::new());
    // Lets checked inside lets: each is two levels (`*` and the name).
    assert_eq!(codes_of(&lets_in_reverse(60)), Vec::<String>::new());
}

#[test]
fn nesting_past_the_limit_is_e0002_not_a_crash() {
    let e0002 = vec!["E0002".to_string()];
    let n = MAX_NESTING + 1;
    let parens = |n| format!("    speed(p @ f) <= {}", wrapped(n, "(", "slow", ")"));
    assert_eq!(codes_of(&parens(n)), e0002);
    assert_eq!(codes_of(&parens(5000)), e0002);
    let calls = |n| format!("    {} <= slow", wrapped(n, "abs(", "speed(p @ f)", ")"));
    assert_eq!(codes_of(&calls(n)), e0002);
    assert_eq!(codes_of(&calls(5000)), e0002);
    let min_calls = |n| {
        format!(
            "    {} <= slow",
            wrapped(n, "min(", "speed(p @ f)", ", slow)")
        )
    };
    assert_eq!(codes_of(&min_calls(n)), e0002);
    assert_eq!(codes_of(&min_calls(5000)), e0002);
    let ops = |n| format!("    {} <= slow", chain(n));
    assert_eq!(codes_of(&ops(n)), e0002);
    assert_eq!(codes_of(&ops(20_000)), e0002);
    let negs = |n: usize| format!("    {}speed(p @ f) <= slow", "- ".repeat(n));
    assert_eq!(codes_of(&negs(n)), e0002);
    assert_eq!(codes_of(&negs(20_000)), e0002);
}

/// `let`s are checked in the order of their uses, not inside one another, and lowered and
/// joined without recursion: a chain of 5000 in either order is a rule of 5000 atoms, and
/// every stage runs it on the small stack (once the check stopped at 128 lets with E0002, and
/// the interpreter recursed once per atom).
#[test]
fn let_chains_of_any_length_and_order_check_and_run() {
    assert_eq!(codes_of(&lets_in_reverse(5000)), Vec::<String>::new());
    let mut lines = "    let a5000 = speed(p @ f)\n".to_string();
    for i in (0..5000).rev() {
        lines.push_str(&format!("    let a{i} = a{} * 1\n", i + 1));
    }
    lines.push_str("    a0 <= slow");
    assert_eq!(codes_of(&lines), Vec::<String>::new());
}

/// A cycle through `let`s is E0402 at the `let` it comes back to, and no check loops.
#[test]
fn a_let_cycle_is_e0402() {
    let mut lines = String::new();
    for i in 0..1000 {
        lines.push_str(&format!("    let a{i} = a{} * 1\n", (i + 1) % 1000));
    }
    lines.push_str("    speed(p @ f) <= slow\n    a0 <= slow");
    let (codes, text) = every_stage(rule_file(&lines));
    assert_eq!(codes, ["E0402"]);
    assert!(
        text.contains("`a0` is defined in terms of itself"),
        "{text}"
    );
}

#[test]
fn e0002_messages() {
    let parens = format!(
        "    speed(p @ f) <= {}",
        wrapped(MAX_NESTING + 6, "(", "slow", ")")
    );
    let ops = format!("    {} <= slow", chain(MAX_NESTING + 6));
    let negs = format!("    {}speed(p @ f) <= slow", "- ".repeat(MAX_NESTING + 6));
    let text = [parens, ops, negs]
        .map(|lines| every_stage(rule_file(&lines)).1)
        .join("\n");
    insta::assert_snapshot!(text);
}
