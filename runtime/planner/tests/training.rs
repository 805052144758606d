//! Training smoke tests: seconds, not minutes. They check that the two stages run, that the loss
//! falls, that training and sampling are deterministic, and that checkpoints round-trip.

use drkl_planner::{features, synth, train, Planner, Sample, TrainConfig};
use drkl_vlm::TokenEmbedding;

fn samples(count: usize) -> Vec<Sample> {
    let table = TokenEmbedding::seeded(0, 16).unwrap();
    synth::generate_set(21, count)
        .unwrap()
        .iter()
        .map(|s| Sample::from_logged(features::extract(s).unwrap(), &table).unwrap())
        .collect()
}

fn tiny() -> TrainConfig {
    TrainConfig {
        batch_size: 8,
        stage1_steps: 15,
        stage2_steps: 15,
        show_progress: false,
        ..TrainConfig::default()
    }
}

#[test]
fn both_stages_train_and_the_loss_falls() {
    let data = samples(24);
    let (planner, log) = train(&data, &tiny(), Some("seed:0".into())).unwrap();
    assert_eq!(log.records.len(), 30);
    let first: f32 = log.records[..5].iter().map(|r| r.total).sum::<f32>() / 5.0;
    let last: f32 = log.records[25..].iter().map(|r| r.total).sum::<f32>() / 5.0;
    assert!(last < first, "loss did not fall: {first} → {last}");
    assert!(log.samples_per_s > 0.0);
    assert_eq!(planner.meta.stage, drkl_planner::model::Stage::Full);
    let refs: Vec<&Sample> = data.iter().take(3).collect();
    let plans = planner.plan(&refs).unwrap();
    assert_eq!(plans.len(), 3);
    assert_eq!(plans[0].waypoints.len(), 10);
    assert_eq!(plans[0].grid().len(), 51);
    assert_eq!(plans[0].grid()[0], drkl_metrics::Pose::new(0.0, 0.0, 0.0));
}

#[test]
fn training_and_sampling_are_deterministic_and_checkpoints_round_trip() {
    let data = samples(12);
    let cfg = TrainConfig {
        stage1_steps: 3,
        stage2_steps: 3,
        ..tiny()
    };
    let (a, log_a) = train(&data, &cfg, None).unwrap();
    let (_, log_b) = train(&data, &cfg, None).unwrap();
    let totals = |l: &drkl_planner::TrainLog| l.records.iter().map(|r| r.total).collect::<Vec<_>>();
    assert_eq!(totals(&log_a), totals(&log_b));

    let refs: Vec<&Sample> = data.iter().take(2).collect();
    let plans = a.plan(&refs).unwrap();
    let dir = std::env::temp_dir().join(format!("drkl-planner-ckpt-{}", std::process::id()));
    let path = dir.join("planner.safetensors");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&path, a.to_bytes().unwrap()).unwrap();
    let b = Planner::load(&path).unwrap();
    assert_eq!(b.meta, a.meta);
    assert_eq!(b.plan(&refs).unwrap(), plans);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_wrong_decision_width_is_refused_with_the_fix() {
    let data = samples(2);
    let planner = Planner::new(drkl_planner::model::ModelConfig::small(8), 1).unwrap();
    let err = planner.plan(&[&data[0]]).unwrap_err().to_string();
    assert!(
        err.contains("width 16") && err.contains("train-planner"),
        "{err}"
    );
}

/// Same width, other fallback table: refused like a wrong width, naming the seed to pass.
#[test]
fn d_s_from_another_fallback_table_is_refused() {
    let mut planner = Planner::new(drkl_planner::model::ModelConfig::small(16), 1).unwrap();
    planner.meta.decision_table = Some("seed:0".into());
    let decision = drkl_vlm::Decision {
        rationale: String::new(),
        lon: drkl_vlm::vocab::LonAction::ALL[0],
        lat: drkl_vlm::vocab::LatAction::ALL[0],
    };
    let same = drkl_vlm::TokenEmbedding::seeded(0, 16)
        .unwrap()
        .embed(&decision);
    planner.check_decision("s", &same).unwrap();
    let other = drkl_vlm::TokenEmbedding::seeded(5, 16)
        .unwrap()
        .embed(&decision);
    let err = planner.check_decision("s", &other).unwrap_err().to_string();
    assert!(
        err.contains("seed:5") && err.contains("seed:0") && err.contains("--embedding-seed 0"),
        "{err}"
    );
    let narrow = drkl_vlm::TokenEmbedding::seeded(0, 8)
        .unwrap()
        .embed(&decision);
    let err = planner
        .check_decision("s", &narrow)
        .unwrap_err()
        .to_string();
    assert!(err.contains("width 8"), "{err}");
}

#[test]
fn a_file_that_is_not_a_checkpoint_is_named() {
    let dir = std::env::temp_dir().join(format!("drkl-planner-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.safetensors");
    std::fs::write(&path, b"not a checkpoint").unwrap();
    let err = Planner::load(&path).err().unwrap().to_string();
    assert!(
        err.contains("bad.safetensors") && err.contains("not a safetensors file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
