//! `min`/`max` in SWRL: the swrlb chain the backend writes, evaluated here step by step in
//! f64 as Pellet does (Java doubles), selects exactly the value `drkl_ir::builtins::min_max`
//! gives the native engines, on edge cases and on seeded random inputs.

mod common;

use std::collections::HashMap;

use drkl_ir::*;
use drkl_owl::doc::{DArg, SwrlAtom};
use drkl_swrl::compile;

/// The common rule base plus `event rule extremes { ... let m = max(v, g), let n = min(g, v),
/// m > n } => HardBraking(a @ f)`.
fn rule_base(vocab: &drkl_vocab::Vocabulary) -> RuleBase {
    let mut rb = common::rule_base(vocab);
    let mut b = common::Builder::new(&rb);
    let a = b.var("a", Sort::Individual, false, None);
    let f = b.var("f", Sort::Individual, false, None);
    b.push("TrafficParticipant", &[a]);
    b.push("Frame", &[f]);
    let s = b.state(a, f);
    let v = b.var("v", Sort::Number, false, Some("m/s"));
    let g = b.var("g", Sort::Number, false, Some("m/s"));
    b.push("speed", &[s, v]);
    b.push("acceleration", &[s, g]);
    let m = b.var("m", Sort::Number, false, Some("m/s"));
    // A name the encoding would pick for one of its own variables: it must be renamed apart.
    let clash = b.var("m_diff", Sort::Number, false, Some("m/s"));
    let n = b.var("n", Sort::Number, false, Some("m/s"));
    for (op, out, args) in [
        (ArithOp::Max, m, [v, g]),
        (ArithOp::Sub, clash, [v, g]),
        (ArithOp::Min, n, [g, v]),
    ] {
        b.body.push(BodyAtom::Builtin(Builtin::Arith {
            op,
            out,
            args: args.iter().map(|x| Term::Var(*x)).collect(),
        }));
    }
    b.body.push(BodyAtom::Builtin(Builtin::Compare {
        op: CmpOp::Gt,
        lhs: Term::Var(m),
        rhs: Term::Var(n),
        division_guard: false,
    }));
    let head = vec![b.atom("HardBraking", &[s])];
    rb.rules.push(Rule {
        name: "extremes".into(),
        kind: RuleKind::Event,
        origin: Origin::Source {
            file: "rules-src/small.drkl".into(),
            start: 300,
            end: 310,
        },
        vars: b.vars,
        body: b.body,
        head,
        meta: RuleMeta::default(),
    });
    rb
}

fn builtins(vocab: &drkl_vocab::Vocabulary) -> Vec<(String, Vec<DArg>)> {
    let rb = rule_base(vocab);
    let compiled = compile(vocab, &rb).unwrap();
    let rule = compiled.rules.iter().find(|r| r.id == "extremes").unwrap();
    rule.body
        .iter()
        .filter_map(|b| match &b.atom {
            SwrlAtom::Builtin(iri, args) => Some((
                iri.trim_start_matches("http://www.w3.org/2003/11/swrlb#")
                    .to_string(),
                args.clone(),
            )),
            _ => None,
        })
        .collect()
}

fn short(a: &DArg) -> String {
    match a {
        DArg::Var(v) => format!("?{}", v.trim_start_matches("urn:swrl:var#")),
        DArg::Double(x) => format!("{x:?}"),
    }
}

/// Runs the chain in order as Pellet would, with `?v` and `?g` bound; `None` when a
/// built-in fails (a comparison is false or a result is not finite: Pellet's Infinity).
fn run(chain: &[(String, Vec<DArg>)], v: f64, g: f64) -> Option<HashMap<String, f64>> {
    let mut env: HashMap<String, f64> = HashMap::new();
    env.insert("?v".into(), v);
    env.insert("?g".into(), g);
    for (name, args) in chain {
        let val = |a: &DArg| match a {
            DArg::Var(_) => env[&short(a)],
            DArg::Double(x) => *x,
        };
        let x = |i: usize| val(&args[i]);
        let r = match name.as_str() {
            "greaterThan" => {
                if x(0) > x(1) {
                    continue;
                }
                return None;
            }
            "subtract" => x(1) - x(2),
            "add" => x(1) + x(2),
            "multiply" => x(1) * x(2),
            "divide" => x(1) / x(2),
            "abs" => x(1).abs(),
            "floor" => x(1).floor(),
            other => panic!("unexpected built-in {other}"),
        };
        if !r.is_finite() {
            return None;
        }
        env.insert(short(&args[0]), r);
    }
    Some(env)
}

#[test]
fn the_encoding_is_the_chain_of_swrlb_arithmetic_in_the_docs() {
    let vocab = common::vocabulary();
    let text: Vec<String> = builtins(&vocab)
        .iter()
        .map(|(n, args)| {
            format!(
                "{n}({})",
                args.iter().map(short).collect::<Vec<_>>().join(", ")
            )
        })
        .collect();
    insta::assert_snapshot!(text.join("\n"));
}

#[test]
fn pellet_arithmetic_selects_exactly_what_the_native_engines_compute() {
    let vocab = common::vocabulary();
    let chain = builtins(&vocab);
    let mut cases: Vec<(f64, f64)> = Vec::new();
    let edges = [
        0.0,
        -0.0,
        0.1,
        0.2,
        0.3,
        -0.1,
        1.0,
        -1.0,
        3.0,
        36.0,
        1e-300,
        -1e-300,
        f64::MIN_POSITIVE,
        5e-324,
        -5e-324,
        1e16,
        -1e16,
        9.007_199_254_740_993e15,
        1e300,
        -1e300,
        drkl_ir::builtins::MIN_MAX_SPAN,
        -drkl_ir::builtins::MIN_MAX_SPAN,
        f64::MAX,
        -f64::MAX,
    ];
    for a in edges {
        for b in edges {
            cases.push((a, b));
            let neighbour = f64::from_bits(a.to_bits() + 1);
            if neighbour.is_finite() {
                cases.push((a, neighbour));
            }
        }
    }
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for _ in 0..200_000 {
        // Decimal values as scenes have them, and raw bit patterns of every magnitude.
        let dec =
            |r: u64| ((r % 2_000_001) as f64 - 1_000_000.0) / 10f64.powi((r >> 40) as i32 % 5);
        let (r1, r2) = (next(), next());
        cases.push((dec(r1), dec(r2)));
        let (b1, b2) = (f64::from_bits(next()), f64::from_bits(next()));
        if b1.is_finite() && b2.is_finite() {
            cases.push((b1, b2));
        }
    }
    let same = |x: f64, y: f64| x == y; // -0.0 and 0.0 are the same value
    for (v, g) in cases {
        let max = drkl_ir::builtins::min_max(true, v, g);
        let min = drkl_ir::builtins::min_max(false, g, v);
        let native = max.zip(min);
        let pellet = run(&chain, v, g);
        match (native, &pellet) {
            (Some((mx, mn)), Some(env)) => {
                assert!(
                    same(env["?m"], mx),
                    "max({v:e}, {g:e}): {} vs {mx}",
                    env["?m"]
                );
                assert!(
                    same(env["?n"], mn),
                    "min({g:e}, {v:e}): {} vs {mn}",
                    env["?n"]
                );
                assert!(
                    same(mx, v.max(g)) && same(mn, v.min(g)),
                    "exact at {v:e}, {g:e}"
                );
            }
            // The comparison m > n fails on equal inputs, in both.
            (Some((mx, mn)), None) => assert!(mx <= mn, "Pellet fails at {v:e}, {g:e}"),
            (None, None) => {}
            (None, Some(_)) => panic!("native fails, Pellet holds at {v:e}, {g:e}"),
        }
    }
}
