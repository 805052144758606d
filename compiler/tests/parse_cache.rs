//! A check that reuses cached parses gives exactly the output of a fresh check, before and after
//! an edit (the language server relies on it).

use drklc::{check_with_vocabulary, check_with_vocabulary_cached, ParseCache, Project};

#[test]
fn cached_checks_equal_fresh_checks() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
    let inputs = Project::load(&root).unwrap().read().unwrap();
    let vocab = drklc::check_inputs(&inputs).vocabulary;
    let mut cache = ParseCache::default();

    let render = |out: &drklc::CheckOutput| (out.render_json(), format!("{:?}", out.rule_base));
    let fresh = check_with_vocabulary(vocab.clone(), &inputs.rules);
    let first = check_with_vocabulary_cached(vocab.clone(), &inputs.rules, &mut cache);
    let second = check_with_vocabulary_cached(vocab.clone(), &inputs.rules, &mut cache);
    assert_eq!(render(&fresh), render(&first));
    assert_eq!(render(&fresh), render(&second));

    // Break one file: the cached check reports exactly what a fresh one does.
    let mut edited = inputs.rules.clone();
    edited[0].1 = edited[0].1.replacen("Frame", "Frme", 1);
    let fresh = check_with_vocabulary(vocab.clone(), &edited);
    let cached = check_with_vocabulary_cached(vocab.clone(), &edited, &mut cache);
    assert!(fresh.has_errors());
    assert_eq!(render(&fresh), render(&cached));

    // And back.
    let back = check_with_vocabulary_cached(vocab, &inputs.rules, &mut cache);
    assert_eq!(
        render(&back).0,
        render(&check_with_vocabulary(
            back.vocabulary.clone(),
            &inputs.rules
        ))
        .0
    );
    assert!(!back.has_errors());
}

/// The language server's check skips lowering; the diagnostics it places in the rule files
/// must be exactly a full check's, on the real rule base and the starter, clean and broken
/// (a parse error, an unknown name), and it must not reuse a parse across a vocabulary change.
#[test]
fn the_editor_check_places_the_same_diagnostics_as_a_full_check() {
    use drklc::check_rules_cached;
    let manifest = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for root in [manifest.join(".."), manifest.join("../examples/starter")] {
        let inputs = Project::load(&root).unwrap().read().unwrap();
        let vocab = drklc::check_inputs(&inputs).vocabulary;
        let placed = |out: &drklc::CheckOutput| {
            out.diagnostics
                .iter()
                .filter(|d| d.primary.is_some())
                .cloned()
                .collect::<Vec<_>>()
        };
        let mut broken_parse = inputs.rules.clone();
        broken_parse[0].1 = broken_parse[0].1.replacen('}', "", 1);
        let mut broken_name = inputs.rules.clone();
        let last = broken_name.len() - 1;
        broken_name[last].1 = broken_name[last].1.replacen("Frame", "Frme", 1);
        let mut cache = ParseCache::default();
        for rules in [&inputs.rules, &broken_parse, &broken_name, &inputs.rules] {
            let full = check_with_vocabulary(vocab.clone(), rules);
            let editor = check_rules_cached(vocab.clone(), rules, &mut cache);
            assert_eq!(placed(&editor), placed(&full), "{}", root.display());
            assert_eq!(editor.diagnostics.len(), placed(&editor).len());
            assert!(editor.rule_base.is_none());
            assert_eq!(format!("{:?}", editor.hir), format!("{:?}", full.hir));
        }
        let clean = check_rules_cached(vocab.clone(), &inputs.rules, &mut cache);
        let broken = check_rules_cached(vocab.clone(), &broken_name, &mut cache);
        assert!(
            !clean.has_errors() && broken.has_errors(),
            "{}",
            root.display()
        );
    }
}
