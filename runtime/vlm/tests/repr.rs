//! d_s: the fallback embedding, validation, and JSON / safetensors files.

use drkl_vlm::repr::{ReprError, EMBEDDING_ROWS};
use drkl_vlm::{Decision, DecisionRepr, LatAction, LonAction, ReprSource, TokenEmbedding};
use std::path::PathBuf;

fn decision(lon: LonAction, lat: LatAction) -> Decision {
    Decision {
        rationale: "r".to_string(),
        lon,
        lat,
    }
}

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-vlm-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_seeded_table_is_deterministic_and_unit_length() {
    let a = TokenEmbedding::seeded(42, 64).unwrap();
    let b = TokenEmbedding::seeded(42, 64).unwrap();
    let c = TokenEmbedding::seeded(43, 64).unwrap();
    let d = decision(LonAction::Keep, LatAction::ChangeLeft);
    assert_eq!(a.embed(&d), b.embed(&d));
    assert_ne!(a.embed(&d).lon, c.embed(&d).lon);
    let repr = a.embed(&d);
    assert_eq!(repr.width(), 64);
    for v in [&repr.lon, &repr.lat, &repr.plan] {
        let norm: f32 = v.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-5, "norm {norm}");
    }
    // Pinned values: the table must not change between machines or releases.
    let first: Vec<String> = repr.lon[..3].iter().map(|x| format!("{x:.6}")).collect();
    insta::assert_snapshot!(first.join(" "), @"-0.072911 0.051302 0.202739");
}

#[test]
fn every_token_and_pair_has_its_own_row() {
    let table = TokenEmbedding::seeded(1, 32).unwrap();
    let mut lons = Vec::new();
    let mut plans = Vec::new();
    for lon in LonAction::ALL {
        lons.push(table.embed(&decision(lon, LatAction::KeepLane)).lon);
        for lat in LatAction::ALL {
            let r = table.embed(&decision(lon, lat));
            assert_eq!(r.lon, table.embed(&decision(lon, LatAction::NudgeLeft)).lon);
            plans.push(r.plan);
        }
    }
    lons.dedup();
    assert_eq!(lons.len(), 5);
    plans.sort_by(|a, b| a.partial_cmp(b).unwrap());
    plans.dedup();
    assert_eq!(
        plans.len(),
        25,
        "the plan row depends on the (lon, lat) pair"
    );
}

#[test]
fn d_s_round_trips_through_json_and_safetensors() {
    let dir = scratch("roundtrip");
    let table = TokenEmbedding::seeded(5, 16).unwrap();
    let repr = table.embed(&decision(
        LonAction::DecelerateStrongly,
        LatAction::NudgeLeft,
    ));
    for name in ["d_s.json", "d_s.safetensors"] {
        let path = dir.join(name);
        repr.save(&path).unwrap();
        assert_eq!(DecisionRepr::load(&path).unwrap(), repr, "{name}");
    }
    let json = std::fs::read_to_string(dir.join("d_s.json")).unwrap();
    assert!(json.contains("\"kind\": \"token_embedding\""));
    let hidden = DecisionRepr {
        lon: vec![1.0, 2.0],
        lat: vec![3.0, 4.0],
        plan: vec![5.0, 6.0],
        source: ReprSource::HiddenStates {
            backend: "sglang http://h/generate".to_string(),
            tokens: [
                "<lon:keep>".into(),
                "<lat:keep_lane>".into(),
                "<plan>".into(),
            ],
        },
    };
    let path = dir.join("hidden.safetensors");
    hidden.save(&path).unwrap();
    assert_eq!(DecisionRepr::load(&path).unwrap(), hidden);
}

#[test]
fn a_learned_table_loads_from_safetensors() {
    let dir = scratch("table");
    let table = TokenEmbedding::seeded(9, 24).unwrap();
    let path = dir.join("embedding.safetensors");
    table.save(&path).unwrap();
    let loaded = TokenEmbedding::load(&path).unwrap();
    assert_eq!(loaded.width(), 24);
    let d = decision(LonAction::Accelerate, LatAction::ChangeRight);
    assert_eq!(loaded.embed(&d).concat(), table.embed(&d).concat());
    assert_eq!(EMBEDDING_ROWS, 35);
}

#[test]
fn bad_d_s_files_are_rejected_with_the_file_named() {
    let dir = scratch("bad");
    let ragged = DecisionRepr {
        lon: vec![1.0, 2.0],
        lat: vec![3.0],
        plan: vec![5.0, 6.0],
        source: ReprSource::TokenEmbedding {
            table: "seed:1".to_string(),
            tokens: [
                "<lon:keep>".into(),
                "<lat:keep_lane>".into(),
                "<plan>".into(),
            ],
        },
    };
    let err = ragged.validate().unwrap_err();
    insta::assert_snapshot!(err.to_string(), @"invalid decision representation: widths 2, 1, 2 (lon, lat, plan) must be equal and non-zero");
    let path = dir.join("nan.json");
    let nan = DecisionRepr {
        lat: vec![f32::NAN, 1.0],
        ..ragged.clone()
    };
    std::fs::write(
        &path,
        serde_json::to_string(&nan)
            .unwrap()
            .replace("null", "1e999"),
    )
    .unwrap();
    let err = DecisionRepr::load(&path).unwrap_err();
    assert!(matches!(err, ReprError::File { .. }));
    let path = dir.join("garbage.safetensors");
    std::fs::write(&path, b"not a tensor file").unwrap();
    let err = DecisionRepr::load(&path).unwrap_err();
    assert!(
        err.to_string().starts_with(&path.display().to_string()),
        "{err}"
    );
    assert!(TokenEmbedding::seeded(1, 0).is_err());
}

/// Saving is atomic: a save that cannot take the target's place (a folder is in the way) fails
/// naming the file and leaves nothing beside it, and a save over an older file replaces it whole.
#[test]
fn a_failed_save_leaves_no_file_behind() {
    let dir = scratch("atomic");
    let names = || {
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let table = TokenEmbedding::seeded(3, 8).unwrap();
    let repr = table.embed(&decision(LonAction::Keep, LatAction::KeepLane));
    for name in ["d_s.json", "d_s.safetensors", "embedding.safetensors"] {
        std::fs::create_dir(dir.join(name)).unwrap();
    }
    for name in ["d_s.json", "d_s.safetensors"] {
        let path = dir.join(name);
        let err = repr.save(&path).unwrap_err();
        assert!(
            matches!(&err, ReprError::File { path: p, .. } if *p == path.display().to_string()),
            "{err}"
        );
    }
    let path = dir.join("embedding.safetensors");
    let err = table.save(&path).unwrap_err();
    assert!(
        err.to_string().starts_with(&path.display().to_string()),
        "{err}"
    );
    assert_eq!(
        names(),
        ["d_s.json", "d_s.safetensors", "embedding.safetensors"],
        "no temporary file is left"
    );

    // Over an older file: the new content, whole, and still no temporary file.
    let path = dir.join("older.json");
    std::fs::write(&path, "older content").unwrap();
    repr.save(&path).unwrap();
    assert_eq!(DecisionRepr::load(&path).unwrap(), repr);
    assert_eq!(names().len(), 4);
}
