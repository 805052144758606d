//! Closure of one rule base (examples/starter unless DRKL_ASCENT_RULES says otherwise) on synthetic scenes (10, 30, 100 agents × 5 frames): the generated
//! DRKL reasoner (provenance off and rules-per-fact) against the same rules as an Ascent
//! program, interleaved in one process so the ratio holds on a noisy machine. Prints figures;
//! asserts only that both engines compute the same closure.
//!
//!     cargo bench -p drkl-ascent-compare --features ascent

use drkl_ascent_compare::native::{rule_base, Reasoner};
use drkl_ascent_compare::program::{push_row, rows, AscentProgram};
use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_reasoner::synthetic;
use std::collections::BTreeSet;
use std::time::{Duration, Instant};

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn us(d: Duration) -> String {
    format!("{:.1}", d.as_secs_f64() * 1e6)
}

fn main() {
    let rb = rule_base();
    println!(
        "rule base: {} rules ({} from axioms), {} predicates",
        rb.rules.len(),
        rb.rules
            .iter()
            .filter(|r| r.kind == drkl_ir::RuleKind::Axiom)
            .count(),
        rb.predicates.len()
    );
    println!("| agents × frames | facts in | closure | DRKL off (µs) | DRKL rules-per-fact (µs) | Ascent (µs) | Ascent / DRKL rpf |");
    println!("|---|---|---|---|---|---|---|");
    for (agents, iters) in [(10, 400), (30, 200), (100, 30)] {
        let scene = synthetic::scene(rb, agents, 5, 7);
        if !scene.skipped.is_empty() {
            eprintln!(
                "note: predicates missing from the rule base, facts skipped: {:?}",
                scene.skipped
            );
        }
        let mut symbols = Reasoner::symbols_template();
        let input = scene.encode(rb, &mut symbols);
        // Frozen, so each iteration's copy of the prepared table is a reference count.
        let symbols = symbols.freeze();

        // Same closure in both engines.
        let mut r = Reasoner::with_symbols(symbols.clone()).expect("template");
        for &(p, row) in &input {
            r.insert_row(p, row);
        }
        let native = r.run(ProvenanceLevel::Off);
        let mut prog = AscentProgram::default();
        for &(p, row) in &input {
            push_row(&mut prog, p.0, row);
        }
        prog.run();
        for p in 0..rb.predicates.len() as u32 {
            let a: BTreeSet<[u64; 2]> = rows(&prog, p).into_iter().collect();
            let n: BTreeSet<[u64; 2]> = native
                .relation(drkl_ir::PredId(p))
                .rows
                .iter()
                .copied()
                .collect();
            assert_eq!(
                a, n,
                "Ascent and DRKL differ on {}",
                rb.predicates[p as usize].name
            );
        }

        let (mut off, mut rpf, mut asc) = (Vec::new(), Vec::new(), Vec::new());
        let drkl = |level: ProvenanceLevel| {
            let syms = symbols.clone();
            let t = Instant::now();
            let mut r = Reasoner::with_symbols(syms).expect("template");
            for &(p, row) in &input {
                r.insert_row(p, row);
            }
            let c = r.run(level);
            let d = t.elapsed();
            std::hint::black_box(&c);
            d
        };
        let ascent = || {
            let t = Instant::now();
            let mut prog = AscentProgram::default();
            for &(p, row) in &input {
                push_row(&mut prog, p.0, row);
            }
            prog.run();
            let d = t.elapsed();
            std::hint::black_box(&prog);
            d
        };
        for i in 0..iters {
            // The order rotates, so no engine always runs right after another's cache use.
            for k in 0..3 {
                match (i + k) % 3 {
                    0 => off.push(drkl(ProvenanceLevel::Off)),
                    1 => rpf.push(drkl(ProvenanceLevel::RulesPerFact)),
                    _ => asc.push(ascent()),
                }
            }
        }
        let (off, rpf, asc) = (median(off), median(rpf), median(asc));
        println!(
            "| {agents} × 5 | {} | {} | {} | {} | {} | {:.2}× |",
            input.len(),
            native.len(),
            us(off),
            us(rpf),
            us(asc),
            asc.as_secs_f64() / rpf.as_secs_f64()
        );
    }
}
