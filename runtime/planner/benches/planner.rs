//! Planner benchmarks (a bench binary printing figures): inference per scene (median over scenes,
//! one scene per call, 5 DDIM steps) and training throughput (samples/s over both stages).
//! `cargo bench -p drkl-planner --bench planner [-- CHECKPOINT]`

use std::time::Instant;

use drkl_planner::{features, synth, train, Planner, Sample, TrainConfig};
use drkl_vlm::TokenEmbedding;

fn main() {
    let table = TokenEmbedding::seeded(0, drkl_vlm::repr::DEFAULT_FALLBACK_WIDTH).expect("table");
    let samples: Vec<Sample> = synth::generate_set(99, 200)
        .expect("synthetic scenes")
        .iter()
        .filter_map(|s| Sample::from_logged(features::extract(s).expect("features"), &table))
        .collect();

    let t0 = Instant::now();
    let fe: Vec<_> = synth::generate_set(98, 50)
        .expect("scenes")
        .iter()
        .map(|s| features::extract(s).expect("f"))
        .collect();
    let feature_ms = t0.elapsed().as_secs_f64() * 1e3 / fe.len() as f64;

    let cfg = TrainConfig {
        stage1_steps: 20,
        stage2_steps: 40,
        show_progress: false,
        ..TrainConfig::default()
    };
    let (trained, log) = train(&samples, &cfg, None).expect("training");
    let planner = match std::env::args().nth(1).filter(|a| !a.starts_with('-')) {
        Some(path) => Planner::load(std::path::Path::new(&path)).expect("checkpoint"),
        None => trained,
    };
    let mut times: Vec<f64> = samples
        .iter()
        .take(100)
        .map(|s| {
            let t = Instant::now();
            planner.plan(&[s]).expect("plan");
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let batch: Vec<&Sample> = samples.iter().take(64).collect();
    let t = Instant::now();
    planner.plan(&batch).expect("plan");
    let batched_ms = t.elapsed().as_secs_f64() * 1e3 / batch.len() as f64;
    println!(
        "planner inference per scene (1 scene/call, 5 DDIM steps): median {:.2} ms, p90 {:.2} ms",
        times[times.len() / 2],
        times[times.len() * 9 / 10]
    );
    println!("planner inference per scene (batch of 64): {batched_ms:.2} ms");
    println!("feature extraction (BEV raster + agents) per scene: {feature_ms:.2} ms");
    println!(
        "training throughput: {:.0} samples/s (batch {}, {} steps over both stages, {} parameters)",
        log.samples_per_s,
        cfg.batch_size,
        cfg.stage1_steps + cfg.stage2_steps,
        log.parameters
    );
}
