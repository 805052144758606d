//! The two per-scene paths agree: `Pipeline::evidence` (adapter g straight into the engine's
//! rows) and `Pipeline::reason` (name-based facts, then IR facts, then the engine) give the
//! same closure, names and evidence on every example scene, for the generated reasoner and
//! for the reference interpreter (`--rules DIR`).

use drkl::Pipeline;
use drkl_evidence::Naming;
use drkl_ir::closure::ProvenanceLevel;
use std::path::Path;

fn examples() -> Vec<(String, drkl_scene::Scene)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenes");
    let mut out = Vec::new();
    for e in std::fs::read_dir(&dir).unwrap() {
        let path = e.unwrap().path();
        if path.extension().is_some_and(|x| x == "json") && !drkl_scene::is_sidecar(&path) {
            let scene = drkl_scene::read_scene(&path).unwrap();
            out.push((path.display().to_string(), scene));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(out.len() > 20, "the example scenes are there");
    out
}

fn same_paths(p: &Pipeline, file: &str, scene: &drkl_scene::Scene) {
    let slow = p.reason(scene, file).unwrap();
    let fast = p.evidence(scene, file).unwrap();
    let rb = p.rule_base();
    assert_eq!(
        fast.closure.fact_texts(rb),
        slow.closure.fact_texts(rb),
        "{file}"
    );
    assert_eq!(fast.evidence, slow.evidence, "{file}");
    assert_eq!(fast.warnings, slow.warnings, "{file}");
    let loaded = p.load(scene, file).unwrap();
    assert_eq!(loaded.naming, Naming::from_facts(&slow.facts), "{file}");
}

#[test]
fn engine_rows_and_named_facts_give_the_same_evidence() {
    let p = Pipeline::generated();
    let scenes = examples();
    let mut risks = 0;
    for (file, scene) in &scenes {
        same_paths(&p, file, scene);
        risks += p.evidence(scene, file).unwrap().evidence.risks.len();
    }
    assert!(risks > 40, "the examples derive risks ({risks})");
    let closed = p.run(
        p.load(&scenes[0].1, &scenes[0].0).unwrap(),
        ProvenanceLevel::Off,
        &scenes[0].0,
    );
    assert!(!closed.closure.is_empty());
}

/// The per-scene path keeps the first derivation of each (fact, rule) pair; every
/// derivation (`Full`) gives the same evidence and the same derivation trees.
#[test]
fn first_derivations_give_the_evidence_and_trees_of_every_derivation() {
    let p = Pipeline::generated();
    let rb = p.rule_base();
    let (mut kept, mut all) = (0, 0);
    for (file, scene) in &examples() {
        let first = p.run(
            p.load(scene, file).unwrap(),
            drkl::EVIDENCE_PROVENANCE,
            file,
        );
        let full = p.run(p.load(scene, file).unwrap(), ProvenanceLevel::Full, file);
        assert_eq!(
            p.extract(&first, &scene.id),
            p.extract(&full, &scene.id),
            "{file}"
        );
        kept += first.closure.derivations().count();
        all += full.closure.derivations().count();
        for f in first.closure.facts() {
            let tree = |c: &drkl_ir::closure::Closure| c.explain(rb, f).map(|t| t.to_string());
            assert_eq!(tree(&first.closure), tree(&full.closure), "{file}");
        }
    }
    assert!(
        kept < all,
        "repeats are left out ({kept} of {all} derivations kept)"
    );
}

#[test]
fn the_interpreter_path_agrees_too() {
    let rules = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../rules-src");
    let p = Pipeline::interpreted(&rules).unwrap();
    for (file, scene) in examples().iter().step_by(7) {
        same_paths(&p, file, scene);
    }
}

/// A rule base that lacks most of the adapter's predicates (the starter): both paths leave
/// the same facts out and name the same predicates, and the engine path names each once.
#[test]
fn predicates_the_rule_base_lacks_are_named_the_same_way_on_both_paths() {
    let starter = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/starter");
    let p = Pipeline::interpreted(&starter).unwrap();
    let (file, scene) = &examples()[0];
    same_paths(&p, file, scene);
    let warnings = p.evidence(scene, file).unwrap().warnings;
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    let (head, list) = w.split_once("asserts: ").expect("the names are listed");
    let names: Vec<&str> = list.split(", ").collect();
    // What the adapter asserted, less what the starter declares: each name once, in order.
    let (facts, _, _) = p.facts(scene, file).unwrap();
    let lacking: std::collections::BTreeSet<&str> = facts
        .facts
        .iter()
        .map(|f| f.pred)
        .filter(|&n| p.rule_base().pred_by_name(n).is_none())
        .collect();
    assert_eq!(names, lacking.into_iter().collect::<Vec<_>>(), "{w}");
    assert!(
        head.contains(&format!("does not declare {} predicate(s)", names.len())),
        "{w}"
    );
    for name in ["ahead_of", "position_x", "VisibleFromEgo"] {
        assert!(names.contains(&name), "{name} in {w}");
    }
}
