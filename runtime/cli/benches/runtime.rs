//! The per-scene runtime path and batch throughput, printed as figures for BENCHMARKS.md:
//! adapter g (scene → IR facts), generated reasoner (closure with full provenance), evidence
//! extraction, on synthetic scenes of 30 agents × 5 frames; then `drkl batch` over 200 scene
//! files. Run: `cargo bench -p drkl --bench runtime` (the `drkl` binary's allocator, mimalloc;
//! `--no-default-features` for the system allocator).

#[cfg(feature = "mimalloc")]
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use drkl::commands::batch::batch;
use drkl::Pipeline;
use drkl_evidence::{extract, ExtractOptions, Naming};
use drkl_ir::closure::ProvenanceLevel;
use drkl_scene::synthetic::busy_road;
use drkl_scene::*;
use std::time::Instant;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let p = Pipeline::generated();
    let rb = p.rule_base();
    let scenes: Vec<Scene> = (0..50)
        .map(|s| check(busy_road(s, 30), "bench").expect("valid bench scene"))
        .collect();
    let (mut ta, mut tr, mut te, mut tt) = (vec![], vec![], vec![], vec![]);
    // The same path with each closure's buffers freed (`Closure::into_storage`) instead of
    // recycled into the next scene's reasoner when it is dropped, so that every scene
    // allocates them afresh: the odd rounds, alternating with the main path's even ones
    // (round 0 is a warm-up).
    let mut fresh_total = vec![];
    let (mut facts_n, mut closure_n, mut risks_n) = (0usize, 0usize, 0usize);
    let rounds = 8;
    for round in 0..rounds {
        let recycle = round % 2 == 0;
        for s in &scenes {
            let t0 = Instant::now();
            let loaded = p.load(s, "bench").unwrap();
            let t1 = Instant::now();
            let closed = p.run(loaded, drkl::EVIDENCE_PROVENANCE, "bench");
            let t2 = Instant::now();
            let z = p.extract(&closed, &s.id);
            let t3 = Instant::now();
            if round > 0 && recycle {
                ta.push((t1 - t0).as_secs_f64() * 1e3);
                tr.push((t2 - t1).as_secs_f64() * 1e3);
                te.push((t3 - t2).as_secs_f64() * 1e3);
                tt.push((t3 - t0).as_secs_f64() * 1e3);
            } else if round > 0 {
                fresh_total.push((t3 - t0).as_secs_f64() * 1e3);
            }
            closure_n += closed.closure.len();
            risks_n += z.risks.len();
            if !recycle {
                drop(closed.closure.into_storage());
            }
        }
    }
    let n = (scenes.len() * rounds) as f64;
    for s in &scenes {
        facts_n += p.facts(s, "bench").unwrap().1.len();
    }
    println!(
        "per scene (30 agents x 5 frames, {} scenes x 3 timed rounds, buffers recycled, {} allocator, median ms):",
        scenes.len(),
        if cfg!(feature = "mimalloc") { "mimalloc" } else { "system" }
    );
    println!(
        "  adapter g        {:8.3} ms   ({:.0} initial facts, straight into the engine)",
        median(ta),
        facts_n as f64 / scenes.len() as f64
    );
    println!(
        "  reasoner (FirstPerRule) {:8.3} ms   ({:.0} closure facts)",
        median(tr),
        closure_n as f64 / n
    );
    println!(
        "  evidence         {:8.3} ms   ({:.1} risk pairs)",
        median(te),
        risks_n as f64 / n
    );
    println!("  total            {:8.3} ms", median(tt));
    println!(
        "  total, buffers allocated per scene (4 rounds between) {:8.3} ms",
        median(fresh_total)
    );
    // The name-based path `Pipeline::reason` keeps for the prompt context: adapter g into
    // SceneFacts, then IR facts, then the engine.
    let mut t = vec![];
    for s in &scenes {
        let t0 = Instant::now();
        let (facts, ir, _) = p.facts(s, "bench").unwrap();
        let mut r = drkl_reasoner::Reasoner::new();
        for f in &ir {
            drkl_ir::closure::Engine::insert_fact(&mut r, f).unwrap();
        }
        t.push(t0.elapsed().as_secs_f64() * 1e3);
        let c = drkl_ir::closure::Engine::run(r, drkl::EVIDENCE_PROVENANCE);
        let z = extract(
            rb,
            &c,
            &Naming::from_facts(&facts),
            &s.id,
            &ExtractOptions::default(),
        );
        assert!(!z.events.is_empty());
    }
    println!(
        "  adapter g via SceneFacts + IR facts (Pipeline::reason) {:8.3} ms",
        median(t)
    );
    // The reasoner alone at each provenance level, interleaved in rotating order so that a
    // slow phase of a shared machine does not fall on one level.
    let levels = ProvenanceLevel::ALL;
    let mut t = vec![Vec::new(); levels.len()];
    for round in 0..3 {
        for (i, s) in scenes.iter().enumerate() {
            for k in 0..levels.len() {
                let l = (i + round + k) % levels.len();
                let loaded = p.load(s, "bench").unwrap();
                let t0 = Instant::now();
                let c = p.run(loaded, levels[l], "bench");
                t[l].push(t0.elapsed().as_secs_f64() * 1e3);
                assert!(!c.closure.is_empty());
            }
        }
    }
    for (level, t) in levels.iter().zip(t) {
        println!("  reasoner alone ({level:?}) {:8.3} ms", median(t));
    }

    let dir = std::env::temp_dir().join(format!("drkl-bench-{}", std::process::id()));
    let input = dir.join("in");
    std::fs::create_dir_all(&input).unwrap();
    let files: Vec<_> = (0..200)
        .map(|i| {
            let f = input.join(format!("s{i:03}.json"));
            std::fs::write(&f, to_json(&busy_road(1000 + i, 30))).unwrap();
            f
        })
        .collect();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = dir.join(format!("out{threads}"));
        std::fs::create_dir_all(&out).unwrap();
        let bar = indicatif::ProgressBar::hidden();
        let summary = pool.install(|| batch(&p, &[], &files, &out, &bar));
        assert_eq!(summary.ok, files.len());
        println!(
            "batch: {} scene files (read + validate + reason + write), {threads} thread(s): {:.2} s, {:.0} scenes/s",
            files.len(),
            summary.seconds,
            summary.scenes_per_second
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
