//! `cargo bench -p drklc --bench check`: time of `drklc check` (read files, load the ontology,
//! parse, resolve, type-check, lower, add the ontology's rules) on the starter rule base, and
//! on the full DRKG rule base when the repository has one. Prints min / median / mean.

use std::path::Path;
use std::time::{Duration, Instant};

fn measure(label: &str, runs: usize, mut f: impl FnMut()) {
    f(); // warm-up
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed()
        })
        .collect();
    times.sort();
    let mean = times.iter().sum::<Duration>() / runs as u32;
    println!(
        "{label:<44} min {:>8.2} ms   median {:>8.2} ms   mean {:>8.2} ms   ({runs} runs)",
        times[0].as_secs_f64() * 1e3,
        times[runs / 2].as_secs_f64() * 1e3,
        mean.as_secs_f64() * 1e3
    );
}

fn bench_project(name: &str, dir: &Path, runs: usize) {
    let project = match drklc::Project::load(dir) {
        Ok(p) => p,
        Err(e) => {
            println!("{name}: skipped ({e})");
            return;
        }
    };
    let inputs = project.read().expect("readable project");
    let out = drklc::check_inputs(&inputs);
    let rules = out.rule_base.as_ref().map(|rb| rb.rules.len()).unwrap_or(0);
    println!(
        "{name}: {} rule files, {} ontology files, {} IR rules, {} diagnostics",
        inputs.rules.len(),
        inputs.ontology.len(),
        rules,
        out.diagnostics.len()
    );
    measure(
        &format!("{name}: check (files read, end to end)"),
        runs,
        || {
            let out = drklc::check(&project).expect("readable");
            std::hint::black_box(out);
        },
    );
    measure(&format!("{name}: check_inputs (in memory)"), runs, || {
        std::hint::black_box(drklc::check_inputs(&inputs));
    });
    // Where the time goes: the ontology (horned-owl) and the rules on their own.
    measure(&format!("{name}:   ontology load only"), runs, || {
        std::hint::black_box(drkl_owl::load_ontology_files(&inputs.ontology));
    });
    let vocab = drkl_owl::load_ontology_files(&inputs.ontology).0;
    measure(
        &format!("{name}:   rules only (parse..lower, axioms)"),
        runs,
        || {
            std::hint::black_box(drklc::check_with_vocabulary(vocab.clone(), &inputs.rules));
        },
    );
    measure(&format!("{name}:   parse only"), runs, || {
        for (i, (_, text)) in inputs.rules.iter().enumerate() {
            std::hint::black_box(drklc::syntax::parse(drklc::FileId(i as u32), text));
        }
    });
}

fn main() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    bench_project("starter", &repo.join("examples/starter"), 200);
    if repo.join("rules-src").is_dir() {
        bench_project("drkg", &repo, 30);
    }
}
