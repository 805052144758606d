//! Writes the input of the Pellet conformance harness (tools/conformance/pellet_check.py):
//! the compiled `drkg.owl`/`drkg.nt`, `heads.json`, and one case per scene with its facts as
//! N-Triples and its native closure as JSON lines, closed by drkl-ir's reference interpreter.
//!
//! Scenes: every `test` block of the rule base, plus `--generated N` scenes that merge several
//! test scenes (individuals renamed apart) with their numbers jittered, for larger scenes.
//!
//!     cargo run -p drkl-swrl --example conformance_cases -- [PATH] --out DIR [--generated N] [--seed S]
//!
//! `native_us` in each case.json is the best of five interpreter runs (facts in, closure out;
//! the analysis, done once per rule base, not included). Build with `--release` to measure.

use std::borrow::Cow;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::{Fact, RuleBase, Value};
use drkl_swrl::conformance::{self, write_ontology};
use drkl_vocab::Vocabulary;

struct Args {
    path: PathBuf,
    out: PathBuf,
    generated: usize,
    seed: u64,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        path: PathBuf::from("."),
        out: PathBuf::new(),
        generated: 0,
        seed: 7,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        match a.as_str() {
            "--out" => args.out = PathBuf::from(value("--out")?),
            "--generated" => {
                args.generated = value("--generated")?
                    .parse()
                    .map_err(|e| format!("--generated: {e}"))?
            }
            "--seed" => {
                args.seed = value("--seed")?
                    .parse()
                    .map_err(|e| format!("--seed: {e}"))?
            }
            p if !p.starts_with("--") => args.path = PathBuf::from(p),
            other => return Err(format!("unknown option {other}")),
        }
    }
    if args.out.as_os_str().is_empty() {
        return Err("usage: conformance_cases [PATH] --out DIR [--generated N] [--seed S]".into());
    }
    Ok(args)
}

/// A small deterministic generator (xorshift), so generated scenes are reproducible.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Case {
    name: String,
    source: String,
    facts: Vec<Fact>,
}

/// Every closure fact with the rules deriving it, whether the closure is consistent, and the
/// best timing in µs.
type NativeClosure = (Vec<(Fact, Vec<String>)>, bool, f64);

/// The closure, whether it is consistent, the rules behind each fact, and the best of five
/// timings (µs) of inserting the facts and running the interpreter (the analysis is shared
/// and not timed: it is done once per rule base, as the generated reasoner does at build time).
fn closure_of(
    rb: &RuleBase,
    an: &drkl_ir::analysis::Analysis,
    facts: &[Fact],
) -> Result<NativeClosure, String> {
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t0 = Instant::now();
        let mut it = Interpreter::with_analysis(rb, Cow::Borrowed(an));
        for f in facts {
            it.insert_fact(f).map_err(|e| e.to_string())?;
        }
        let closure = it.run(ProvenanceLevel::Off);
        std::hint::black_box(closure.len());
        best = best.min(t0.elapsed().as_secs_f64() * 1e6);
    }
    let mut it = Interpreter::with_analysis(rb, Cow::Borrowed(an));
    for f in facts {
        it.insert_fact(f).map_err(|e| e.to_string())?;
    }
    let closure = it.run(ProvenanceLevel::RulesPerFact);
    let all = closure
        .facts()
        .map(|f| {
            let rules = closure
                .rules_for(f)
                .into_iter()
                .map(|r| rb.rule(r).name.clone())
                .collect();
            (closure.fact(rb, f), rules)
        })
        .collect();
    Ok((all, closure.is_consistent(), best))
}

/// Several test scenes in one: scene-local names prefixed apart, numbers jittered by up to
/// ±10 % when `jitter`.
fn merged(vocab: &Vocabulary, parts: &[&[Fact]], jitter: bool, rng: &mut Rng) -> Vec<Fact> {
    let mut out = Vec::new();
    for (k, facts) in parts.iter().enumerate() {
        for f in facts.iter() {
            let args = f
                .args
                .iter()
                .map(|a| match a {
                    Value::Ind(n) if !vocab.individuals.contains_key(n) => {
                        Value::Ind(format!("p{k}_{n}"))
                    }
                    Value::Num(x) if jitter && *x != 0.0 => {
                        Value::Num(x * (0.9 + 0.2 * rng.unit()))
                    }
                    other => other.clone(),
                })
                .collect();
            out.push(Fact { pred: f.pred, args });
        }
    }
    out
}

fn run(args: Args) -> Result<(), String> {
    let project = drklc::Project::load(&args.path).map_err(|e| e.message)?;
    let out = drklc::check(&project).map_err(|e| e.message)?;
    let rb = match (&out.rule_base, out.has_errors()) {
        (Some(rb), false) => rb,
        _ => return Err(format!("the rule base has errors:\n{}", out.render_text())),
    };
    let vocab = &out.vocabulary;
    let compiled = drkl_swrl::compile(vocab, rb).map_err(|e| e.to_string())?;
    write_ontology(&args.out, &compiled).map_err(|e| e.to_string())?;

    let mut cases: Vec<Case> = rb
        .tests
        .iter()
        .map(|t| Case {
            name: format!("test-{}", t.name),
            source: format!("test block `{}`", t.name),
            facts: t.facts.clone(),
        })
        .collect();
    let mut rng = Rng(args.seed.max(1));
    for g in 0..args.generated {
        if rb.tests.is_empty() {
            break;
        }
        let k = 2 + rng.below(5);
        let picked: Vec<usize> = (0..k).map(|_| rng.below(rb.tests.len())).collect();
        let parts: Vec<&[Fact]> = picked
            .iter()
            .map(|&i| rb.tests[i].facts.as_slice())
            .collect();
        let jitter = g % 2 == 1;
        let names: Vec<&str> = picked.iter().map(|&i| rb.tests[i].name.as_str()).collect();
        cases.push(Case {
            name: format!("generated-{g:03}"),
            source: format!(
                "{} merged{}: {}",
                k,
                if jitter {
                    ", numbers jittered ±10 %"
                } else {
                    ""
                },
                names.join(", ")
            ),
            facts: merged(vocab, &parts, jitter, &mut rng),
        });
    }

    let an = drkl_ir::analysis::analyse(rb).map_err(|e| format!("analysis: {e:?}"))?;
    let cases_dir = args.out.join("cases");
    let _ = std::fs::remove_dir_all(&cases_dir);
    for case in &cases {
        let (derived, consistent, native_us) = closure_of(rb, &an, &case.facts)?;
        let engine = if cfg!(debug_assertions) {
            "drkl-ir reference interpreter, debug build"
        } else {
            "drkl-ir reference interpreter, release build"
        };
        let case = conformance::Case {
            name: case.name.clone(),
            // A test block's scene is named after its case.
            scene: case.name.clone(),
            source: case.source.clone(),
            facts: &case.facts,
            closure: &derived,
            consistent,
            native_us,
            native_engine: engine.into(),
        };
        conformance::write_case(&cases_dir, vocab, rb, &case).map_err(|e| e.to_string())?;
    }
    eprintln!(
        "wrote {} ({} SWRL rules) and {} cases under {}",
        args.out.display(),
        compiled.rules.len(),
        cases.len(),
        cases_dir.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    match parse_args().and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
