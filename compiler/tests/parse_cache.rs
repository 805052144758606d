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

/// The items of files that checked clean are reused while the others' names are as they were;
/// every edit that changes what a file's check reads must check it again. Edits of the real
/// rule base, each compared with a fresh check (diagnostics, HIR): spans moved in one file, a
/// constant's value changed (its uses are elsewhere too), a rule name defined again earlier
/// (which makes the first definition another file's), a constant removed, and back.
#[test]
fn reused_checked_files_give_what_a_fresh_check_gives() {
    use drklc::check_rules_cached;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let inputs = Project::load(&root).unwrap().read().unwrap();
    let vocab = drklc::check_inputs(&inputs).vocabulary;
    let file = |name: &str| {
        inputs
            .rules
            .iter()
            .position(|(p, _)| p.ends_with(name))
            .unwrap_or_else(|| panic!("{name}"))
    };
    let (causes, lanes) = (file("causes.drkl"), file("lanes.drkl"));
    let edit = |rules: &[(String, String)], i: usize, from: &str, to: &str| {
        let mut rules = rules.to_vec();
        assert!(rules[i].1.contains(from), "{from}");
        rules[i].1 = rules[i].1.replacen(from, to, 1);
        rules
    };
    let moved = edit(&inputs.rules, lanes, "module", "// moved\nmodule");
    let constant = edit(
        &inputs.rules,
        causes,
        "const visible_cause_time = 1.0 s",
        "const visible_cause_time = 1.5 s",
    );
    // A rule of lanes.drkl (which comes later) defined again at the end of an earlier file.
    let lanes_text = &inputs.rules[lanes].1;
    let start = lanes_text
        .find("relation rule ")
        .expect("a relation rule in lanes.drkl");
    let end = start + lanes_text[start..].find("\n}").expect("its end") + 2;
    let end = end + lanes_text[end..].find('\n').unwrap_or(0);
    let mut duplicated = inputs.rules.clone();
    let earlier = if causes < lanes { causes } else { 0 };
    duplicated[earlier].1 = format!("{}\n{}\n", duplicated[earlier].1, &lanes_text[start..end]);
    // A constant of ego_scene.drkl that risks/road_geometry.drkl uses too.
    let ego_scene = file("ego_scene.drkl");
    let line = inputs.rules[ego_scene]
        .1
        .lines()
        .find(|l| l.starts_with("const curve_lookahead = "))
        .expect("the constant")
        .to_string();
    let value: String = line["const curve_lookahead = ".len()..]
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.')
        .collect();
    let shared = edit(
        &inputs.rules,
        ego_scene,
        &format!("const curve_lookahead = {value}"),
        &format!("const curve_lookahead = {value}1"),
    );
    let removed = edit(
        &inputs.rules,
        causes,
        "const visible_cause_time = 1.0 s",
        "const visible_cause_tim = 1.0 s",
    );
    let n = inputs.rules.len();
    let mut cache = ParseCache::default();
    // What each check takes as it was: every file once all are clean and unchanged; all but
    // the edited one when the edit changes nothing another file reads; none otherwise.
    for (what, rules, reused) in [
        ("clean", &inputs.rules, 0),
        ("clean again", &inputs.rules, n),
        ("spans moved", &moved, n - 1),
        ("clean", &inputs.rules, n - 1),
        // Only causes.drkl uses this one.
        ("a constant's value", &constant, n - 1),
        ("clean", &inputs.rules, n - 1),
        ("a shared constant's value", &shared, n - 2),
        ("clean", &inputs.rules, n - 2),
        // The first definition moves to causes.drkl, and lanes.drkl's becomes the duplicate.
        ("a rule defined again earlier", &duplicated, n - 2),
        ("clean", &inputs.rules, n - 2),
        ("a constant removed", &removed, n - 1),
        ("clean", &inputs.rules, n - 1),
        ("clean again", &inputs.rules, n),
    ] {
        let fresh = check_rules_cached(vocab.clone(), rules, &mut ParseCache::default());
        let editor = check_rules_cached(vocab.clone(), rules, &mut cache);
        assert_eq!(editor.render_json(), fresh.render_json(), "{what}");
        assert_eq!(
            format!("{:?}", editor.hir),
            format!("{:?}", fresh.hir),
            "{what}"
        );
        assert_eq!(cache.reused_files(), reused, "{what}");
    }
    // The value edit reaches rules outside causes.drkl only if they use the constant; the
    // removal does: its uses are errors.
    let removal = check_with_vocabulary(vocab.clone(), &removed);
    assert!(removal.has_errors());
    let duplicate = check_with_vocabulary(vocab, &duplicated);
    assert!(duplicate
        .diagnostics
        .iter()
        .any(|d| d.code == drklc::Code::E0701));
}

/// Random edits of the starter's files, each check with the cache compared with a fresh one:
/// the reuse is never seen in the output.
#[test]
fn random_edits_with_reuse_give_what_fresh_checks_give() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/starter");
    let inputs = Project::load(&root).unwrap().read().unwrap();
    let vocab = drklc::check_inputs(&inputs).vocabulary;
    const SNIPPETS: &[&str] = &[
        "",
        "x",
        "}",
        "\n",
        "// c\n",
        "const lead_braking_thw = 3.0 s\n",
        "const stopped_speed = 2 km/h\n",
        "Frme",
        "event rule hard_braking { a: Car f: Frame speed(a @ f) < 1 m/s } => HardBraking(a @ f)\n",
        "lead_braking_thw",
        "stopped_speed",
    ];
    let mut rng = 0x2545_F491_4F6C_DD1D_u64;
    let mut next = |n: usize| {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng % n as u64) as usize
    };
    let mut rules = inputs.rules.clone();
    let mut cache = ParseCache::default();
    let mut reused = 0;
    for step in 0..120 {
        if step % 15 == 14 {
            rules = inputs.rules.clone();
        } else {
            let i = next(rules.len());
            let text = &mut rules[i].1;
            let mut at = next(text.len() + 1);
            while !text.is_char_boundary(at) {
                at -= 1;
            }
            let mut end = (at + next(12)).min(text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            text.replace_range(at..end, SNIPPETS[next(SNIPPETS.len())]);
        }
        let fresh = drklc::check_rules_cached(vocab.clone(), &rules, &mut ParseCache::default());
        let editor = drklc::check_rules_cached(vocab.clone(), &rules, &mut cache);
        reused += cache.reused_files();
        assert_eq!(editor.render_json(), fresh.render_json(), "step {step}");
        assert_eq!(
            format!("{:?}", editor.hir),
            format!("{:?}", fresh.hir),
            "step {step}"
        );
    }
    assert!(reused > 0, "some checks reused files");
}
