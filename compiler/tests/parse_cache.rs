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
