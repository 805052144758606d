//! Closure of the rule base on synthetic scenes (docs/scene-facts.md) of 10, 30 and 100 agents
//! × 5 frames at each provenance level; prints medians (no timed asserts).
//!
//!     cargo bench -p drkl-reasoner --bench closure
//!
//! "insert + run" starts from a prepared symbol table (the scene's names interned once) and
//! the encoded rows, as an adapter that keeps its names would; "run" is the closure alone;
//! "recycled" is "insert + run" on the buffers of the closure before it, which a dropped
//! closure hands to the thread's next reasoner (`Reasoner::recycle`), in the same iterations;
//! the other columns free each closure's buffers (`Closure::into_storage`) instead.

use drkl_ir::closure::{Engine, FactRef, ProvenanceLevel};
use drkl_ir::ir::{Origin, RuleBase};
use drkl_reasoner::{rule_base, synthetic, Reasoner};
use std::collections::{BTreeMap, HashSet};
use std::time::{Duration, Instant};

fn median(mut v: Vec<Duration>) -> f64 {
    v.sort();
    v[v.len() / 2].as_secs_f64() * 1e6
}

fn main() {
    let rb = rule_base();
    println!(
        "rule base: {} rules, {} predicates",
        rb.rules.len(),
        rb.predicates.len()
    );
    println!(
        "| agents × frames | facts in | closure | level | insert + run (µs) | run only (µs) | recycled (µs) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (agents, iters) in [(10, 400), (30, 200), (100, 40)] {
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
        let levels = ProvenanceLevel::ALL;
        // The levels are interleaved (in rotating order), so a slow phase of a shared machine
        // does not fall on one of them.
        let mut total = vec![Vec::new(); levels.len()];
        let mut run = vec![Vec::new(); levels.len()];
        let mut recycled = vec![Vec::new(); levels.len()];
        let mut closure_len = 0;
        for i in 0..iters {
            for k in 0..levels.len() {
                let l = (i + k) % levels.len();
                let syms = symbols.clone();
                let t0 = Instant::now();
                let mut r = Reasoner::with_symbols(syms).expect("template");
                for &(p, row) in &input {
                    r.insert_row(p, row);
                }
                let t1 = Instant::now();
                let c = r.run(levels[l]);
                let t2 = Instant::now();
                total[l].push(t2 - t0);
                run[l].push(t2 - t1);
                closure_len = c.len();
                std::hint::black_box(&c);
                // The same on this closure's buffers (dropped, it recycles them); the second
                // closure's are freed, so the next iteration's first reasoner is a fresh one.
                drop(c);
                let syms = symbols.clone();
                let t0 = Instant::now();
                let mut r = Reasoner::with_symbols(syms).expect("template");
                for &(p, row) in &input {
                    r.insert_row(p, row);
                }
                let c = r.run(levels[l]);
                recycled[l].push(t0.elapsed());
                assert_eq!(c.len(), closure_len);
                std::hint::black_box(&c);
                drop(c.into_storage());
            }
        }
        for (l, level) in levels.iter().enumerate() {
            println!(
                "| {agents} × 5 | {} | {closure_len} | {level:?} | {:.1} | {:.1} | {:.1} |",
                input.len(),
                median(std::mem::take(&mut total[l])),
                median(std::mem::take(&mut run[l])),
                median(std::mem::take(&mut recycled[l]))
            );
        }
    }
    composition(rb, 30);
}

/// Where the closure's facts come from at `agents` × 5, at `Full` provenance: each derived
/// fact counted once, under the source of its first derivation (a DSL rule, or the kind of
/// ontology axiom). It says what the closure's size is made of, which bounds what faster
/// per-fact code can win.
fn composition(rb: &RuleBase, agents: usize) {
    let scene = synthetic::scene(rb, agents, 5, 7);
    let mut symbols = Reasoner::symbols_template();
    let input = scene.encode(rb, &mut symbols);
    let mut r = Reasoner::with_symbols(symbols.freeze()).expect("template");
    for &(p, row) in &input {
        r.insert_row(p, row);
    }
    let c = r.run(ProvenanceLevel::Full);
    let mut seen: HashSet<FactRef> = HashSet::new();
    let mut by_source: BTreeMap<String, usize> = BTreeMap::new();
    let mut derivations = 0;
    for d in c.derivations() {
        derivations += 1;
        if !seen.insert(d.head) || c.is_asserted(d.head) {
            continue;
        }
        let source = match &rb.rules[d.rule.0 as usize].origin {
            Origin::Source { .. } => "DSL rules".to_string(),
            Origin::Ontology { axiom, .. } => {
                axiom.split('(').next().unwrap_or(axiom).to_string() + " axioms"
            }
        };
        *by_source.entry(source).or_default() += 1;
    }
    let asserted = c.facts().filter(|&f| c.is_asserted(f)).count();
    println!();
    println!(
        "closure composition at {agents} × 5: {} facts, {asserted} asserted, {} derived ({derivations} derivations)",
        c.len(),
        c.len() - asserted
    );
    println!("| derived by (first derivation) | facts | share of closure |");
    println!("|---|---|---|");
    let mut rows: Vec<_> = by_source.into_iter().collect();
    rows.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    for (source, n) in rows {
        println!(
            "| {source} | {n} | {:.1} % |",
            100.0 * n as f64 / c.len() as f64
        );
    }
}
