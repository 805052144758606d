//! Rename (with prepareRename), document highlights, workspace symbols, quick fixes and
//! hover in ontology files, over the protocol against the starter rule base.

mod support;

use lsp_types as lsp;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use support::*;

fn starter(rel: &str) -> (PathBuf, String) {
    let path = starter_root().join(rel);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// A fresh copy of the starter project in a temporary folder, with `edit` applied to the
/// text of the file at `edited` (relative to the root).
fn starter_copy(tag: &str, edited: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drkl-lsp-refactor-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for rel in [
        "drkl.toml",
        "ontology/starter.ofn",
        "rules/events.drkl",
        "rules/relations.drkl",
        "rules/risks.drkl",
        "descriptions/rules.json",
        "descriptions/rules.md",
    ] {
        let (_, mut text) = starter(rel);
        if rel == edited {
            text = edit(&text);
        }
        let to = dir.join(rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::write(&to, text).unwrap();
    }
    dir
}

fn rename(
    c: &mut Client,
    at: lsp::TextDocumentPositionParams,
    new_name: &str,
) -> Result<lsp::WorkspaceEdit, (i32, String)> {
    let resp = c.request::<lsp::request::Rename>(lsp::RenameParams {
        text_document_position: at,
        new_name: new_name.into(),
        work_done_progress_params: Default::default(),
    });
    match resp.error {
        Some(e) => Err((e.code, e.message)),
        None => Ok(
            serde_json::from_value::<Option<lsp::WorkspaceEdit>>(resp.result.unwrap())
                .unwrap()
                .expect("an edit"),
        ),
    }
}

fn prepare(
    c: &mut Client,
    at: lsp::TextDocumentPositionParams,
) -> Result<lsp::PrepareRenameResponse, (i32, String)> {
    let resp = c.request::<lsp::request::PrepareRenameRequest>(at);
    match resp.error {
        Some(e) => Err((e.code, e.message)),
        None => Ok(
            serde_json::from_value::<Option<lsp::PrepareRenameResponse>>(resp.result.unwrap())
                .unwrap()
                .expect("a range"),
        ),
    }
}

/// Where [`with_statistics`] puts the join planner's statistics in a starter copy.
const STATISTICS: &str = "rules/join-statistics.json";

/// `RequestFailed`: what a refused rename answers.
const REFUSED: i32 = -32803;

fn refused(r: Result<lsp::WorkspaceEdit, (i32, String)>, says: &str) {
    match r {
        Err((code, message)) => {
            assert_eq!(code, REFUSED, "{message}");
            assert!(message.contains(says), "{says:?} in {message:?}");
        }
        Ok(edit) => panic!("refused ({says}), but got {edit:#?}"),
    }
}

/// Byte offset of a position (its column in UTF-16 units, as the protocol counts).
fn offset(text: &str, p: lsp::Position) -> usize {
    let start: usize = text
        .split_inclusive('\n')
        .take(p.line as usize)
        .map(str::len)
        .sum();
    let mut units = 0;
    for (i, c) in text[start..].char_indices() {
        if units >= p.character as usize {
            return start + i;
        }
        units += c.len_utf16();
    }
    text.len()
}

/// `text` with `edits` applied.
fn apply(text: &str, edits: &[lsp::TextEdit]) -> String {
    let mut edits: Vec<_> = edits.to_vec();
    edits.sort_by_key(|e| std::cmp::Reverse((e.range.start.line, e.range.start.character)));
    let mut out = text.to_string();
    for e in edits {
        let (s, t) = (offset(&out, e.range.start), offset(&out, e.range.end));
        out.replace_range(s..t, &e.new_text);
    }
    out
}

/// The project under `root` with the edit applied (files by path relative to the root), and
/// the words each edit replaced.
fn applied(
    root: &Path,
    edit: &lsp::WorkspaceEdit,
) -> (BTreeMap<String, String>, BTreeMap<String, Vec<String>>) {
    let changes = edit.changes.clone().unwrap_or_default();
    let mut files = BTreeMap::new();
    let mut replaced = BTreeMap::new();
    for rel in [
        "ontology/starter.ofn",
        "rules/events.drkl",
        "rules/relations.drkl",
        "rules/risks.drkl",
        // Generated files, where the project has them.
        "descriptions/rules.json",
        "descriptions/rules.md",
        STATISTICS,
    ] {
        let path = root.join(rel);
        let Ok(text) = std::fs::read_to_string(&path) else {
            assert!(!rel.ends_with(".drkl") && !rel.ends_with(".ofn"), "{rel}");
            continue;
        };
        let edits = changes.get(&uri(&path)).cloned().unwrap_or_default();
        let words: Vec<String> = edits
            .iter()
            .map(|e| text[offset(&text, e.range.start)..offset(&text, e.range.end)].to_string())
            .collect();
        if !words.is_empty() {
            replaced.insert(rel.to_string(), words);
        }
        files.insert(rel.to_string(), apply(&text, &edits));
    }
    for u in changes.keys() {
        let known = files.keys().any(|rel| uri(&root.join(rel)) == *u);
        assert!(known, "an edit of a file outside the project: {u}");
    }
    (files, replaced)
}

/// Errors of `drklc check` on the files.
fn errors(files: &BTreeMap<String, String>) -> Vec<String> {
    let ontology: Vec<(String, String)> = files
        .iter()
        .filter(|(p, _)| p.ends_with(".ofn"))
        .map(|(p, t)| (p.clone(), t.clone()))
        .collect();
    let rules: Vec<(String, String)> = files
        .iter()
        .filter(|(p, _)| p.ends_with(".drkl"))
        .map(|(p, t)| (p.clone(), t.clone()))
        .collect();
    drklc::check_sources(&ontology, &rules)
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| format!("{} {}", d.code.as_str(), d.message))
        .collect()
}

#[test]
fn the_server_advertises_the_new_capabilities() {
    let caps = drkl_lsp::server_capabilities();
    assert_eq!(
        caps.rename_provider,
        Some(lsp::OneOf::Right(lsp::RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        }))
    );
    assert_eq!(
        caps.document_highlight_provider,
        Some(lsp::OneOf::Left(true))
    );
    assert_eq!(caps.workspace_symbol_provider, Some(lsp::OneOf::Left(true)));
    let Some(lsp::CodeActionProviderCapability::Options(actions)) = caps.code_action_provider
    else {
        panic!("{:?}", caps.code_action_provider)
    };
    assert_eq!(
        actions.code_action_kinds,
        Some(vec![lsp::CodeActionKind::QUICKFIX])
    );
}

/// A rule variable: its declaration, its uses and its `{x}` placeholder, in that rule only;
/// a `let`; a test individual in one test, not the other test's of the same name.
#[test]
fn rename_a_variable_a_let_and_a_test_individual() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let mut c = Client::start(&root);
    c.open(&path, &text);

    let at = nth_pos(&path, &text, "lead: Vehicle", 0, 0);
    let prepared = prepare(&mut c, at.clone()).unwrap();
    let lsp::PrepareRenameResponse::RangeWithPlaceholder { range, placeholder } = prepared else {
        panic!("{prepared:?}")
    };
    assert_eq!(placeholder, "lead");
    assert_eq!(range.end.character - range.start.character, 4);

    let edit = rename(&mut c, at, "leader").unwrap();
    let (files, replaced) = applied(&root, &edit);
    // The descriptions name the variable too ("lead ahead of ego ...").
    assert_eq!(
        replaced.keys().collect::<Vec<_>>(),
        [
            "descriptions/rules.json",
            "descriptions/rules.md",
            "rules/risks.drkl"
        ]
    );
    assert_eq!(replaced["rules/risks.drkl"].len(), 6, "{replaced:?}");
    assert!(replaced["rules/risks.drkl"].iter().all(|w| w == "lead"));
    let risks = &files["rules/risks.drkl"];
    assert!(
        risks.contains("describe \"{leader} ahead of {ego}"),
        "{risks}"
    );
    assert!(risks.contains("} => poses_risk_to(leader, ego)"), "{risks}");
    assert!(risks.contains("HardBraking(leader @ now)"), "{risks}");
    // `lead_hard_braking`, `lead_braking_thw` and the type `lead_vehicle_braking_risk` stay.
    assert!(risks.contains("risk rule lead_hard_braking") && risks.contains("< lead_braking_thw"));
    assert!(risks.contains("type lead_vehicle_braking_risk"));
    assert_eq!(errors(&files), Vec::<String>::new());

    // From the placeholder: the same edit.
    let from_placeholder = rename(&mut c, nth_pos(&path, &text, "{lead}", 0, 1), "leader").unwrap();
    assert_eq!(from_placeholder, edit);

    // A `let`: its binding, its comparison and its placeholder.
    let edit = rename(&mut c, nth_pos(&path, &text, "{thw}", 0, 1), "headway").unwrap();
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(replaced["rules/risks.drkl"], ["thw", "thw", "thw"]);
    assert!(files["rules/risks.drkl"].contains("let headway = gap_to_lead"));
    assert_eq!(errors(&files), Vec::<String>::new());

    // `car1` of the first test: not the second test's `car1`.
    let first = text.find("test lead_hard_braking_fires").unwrap();
    let n = text[..first].matches("car1: Car").count();
    let edit = rename(&mut c, nth_pos(&path, &text, "car1: Car", n, 0), "lead_car").unwrap();
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(replaced["rules/risks.drkl"].len(), 6, "{replaced:?}");
    let risks = &files["rules/risks.drkl"];
    let second = risks.find("test lead_hard_braking_long_headway").unwrap();
    assert!(risks[..second].contains("expect poses_risk_to(lead_car, ego) by lead_hard_braking"));
    assert!(!risks[..second].contains("car1"), "{risks}");
    assert_eq!(risks[second..].matches("car1").count(), 5, "{risks}");
    assert_eq!(errors(&files), Vec::<String>::new());
    c.shutdown();
}

/// A rule's name is rewritten in its definition and in `by` clauses of other (unopened)
/// files; a constant in its definition and uses.
#[test]
fn rename_a_rule_and_a_constant_across_files() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let events = root.join("rules/events.drkl");
    let mut c = Client::start(&root);
    c.open(&path, &text);
    // From `by hard_braking` in risks.drkl: the definition is in events.drkl, not open.
    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "by hard_braking", 0, 3),
        "harsh_braking",
    )
    .unwrap();
    let changes = edit.changes.as_ref().unwrap();
    assert!(changes.contains_key(&uri(&events)), "{edit:#?}");
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(replaced["rules/events.drkl"], ["hard_braking"]);
    assert_eq!(replaced["rules/risks.drkl"], ["hard_braking"]);
    assert!(files["rules/events.drkl"].contains("event rule harsh_braking {"));
    // The constant `hard_braking_accel` and the class `HardBraking` are other names.
    assert!(files["rules/events.drkl"].contains("< hard_braking_accel"));
    assert_eq!(errors(&files), Vec::<String>::new());

    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "lead_braking_thw", 1, 2),
        "min_headway",
    )
    .unwrap();
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(
        replaced["rules/risks.drkl"],
        ["lead_braking_thw", "lead_braking_thw"]
    );
    assert!(files["rules/risks.drkl"].contains("const min_headway = 2.0 s"));
    assert_eq!(errors(&files), Vec::<String>::new());
    c.shutdown();
}

/// A class: its uses in every rule file (open or not) and every token of the ontology that
/// spells its IRI, prefixed or full, but not its label or a comment. The same edit from the
/// ontology file. An individual written as a term of an atom (`red`).
#[test]
fn rename_a_term_rewrites_the_rules_and_the_ontology() {
    let root = starter_copy("term", "ontology/starter.ofn", |t: &str| {
        t.replacen(
            "SubClassOf(drkg:Turning drkg:Event)",
            "SubClassOf(<https://w3id.org/drkl/drkg#Turning> drkg:Event)\n\
                 # Turning is also what the comment says\n\
                 AnnotationAssertion(rdfs:comment drkg:Turning \"Turning: drkg:Turning\"@en)",
            1,
        )
    });
    let path = root.join("rules/risks.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let ofn_path = root.join("ontology/starter.ofn");
    let ofn = std::fs::read_to_string(&ofn_path).unwrap();
    let mut c = Client::start(&root);
    c.open(&path, &text);

    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "HardBraking(lead", 0, 3),
        "SevereBraking",
    )
    .unwrap();
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(
        replaced["rules/events.drkl"],
        ["HardBraking"],
        "unopened rule file"
    );
    assert_eq!(
        replaced["rules/risks.drkl"].len(),
        3,
        "the rule and two expects: {replaced:?}"
    );
    assert_eq!(replaced["ontology/starter.ofn"].len(), 3, "{replaced:?}");
    let new_ofn = &files["ontology/starter.ofn"];
    assert!(new_ofn.contains("Declaration(Class(drkg:SevereBraking))"));
    assert!(new_ofn.contains("SubClassOf(drkg:SevereBraking drkg:Braking)"));
    assert!(
        new_ofn.contains("AnnotationAssertion(rdfs:label drkg:SevereBraking \"hard braking\"@en)")
    );
    assert!(!new_ofn.contains("drkg:HardBraking"));
    assert_eq!(errors(&files), Vec::<String>::new());

    // From the ontology file, on a use in an axiom (not the declaration): the same edit.
    c.open(&ofn_path, &ofn);
    let from_ofn = rename(
        &mut c,
        nth_pos(
            &ofn_path,
            &ofn,
            "SubClassOf(drkg:HardBraking",
            0,
            "SubClassOf(drkg:".len() + 1,
        ),
        "SevereBraking",
    )
    .unwrap();
    let key = |e: &lsp::WorkspaceEdit| {
        let mut v: Vec<_> = e
            .changes
            .clone()
            .unwrap()
            .into_iter()
            .flat_map(|(u, es)| {
                es.into_iter()
                    .map(move |x| (u.to_string(), x.range.start, x.range.end))
            })
            .collect();
        v.sort_by_key(|(u, s, e)| (u.clone(), s.line, s.character, e.line, e.character));
        v
    };
    assert_eq!(key(&from_ofn), key(&edit));

    // A full IRI is rewritten in its local name; the comment and the string are not.
    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "HardBraking(lead", 0, 0),
        "SevereBraking",
    );
    assert!(edit.is_ok());
    let turning = root.join("rules/events.drkl");
    let events = std::fs::read_to_string(&turning).unwrap();
    let edit = rename(
        &mut c,
        nth_pos(&turning, &events, "Turning(a @ f)", 0, 0),
        "Swerving",
    )
    .unwrap();
    let (files, _) = applied(&root, &edit);
    let new_ofn = &files["ontology/starter.ofn"];
    assert!(new_ofn.contains("SubClassOf(<https://w3id.org/drkl/drkg#Swerving> drkg:Event)"));
    assert!(new_ofn.contains("# Turning is also what the comment says"));
    assert!(new_ofn
        .contains("AnnotationAssertion(rdfs:comment drkg:Swerving \"Turning: drkg:Turning\"@en)"));
    assert!(new_ofn.contains("Declaration(Class(drkg:Swerving))"));
    assert!(files["rules/events.drkl"].contains("=> Swerving(a @ f)"));
    assert_eq!(errors(&files), Vec::<String>::new());

    // `red` in `light_state(light @ now, red)` is the individual, not a variable.
    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "now, red)", 0, 5),
        "red_signal",
    )
    .unwrap();
    let (files, replaced) = applied(&root, &edit);
    assert_eq!(replaced["rules/risks.drkl"], ["red"]);
    assert_eq!(
        replaced["ontology/starter.ofn"],
        ["red", "red"],
        "declaration and assertion"
    );
    assert!(
        files["ontology/starter.ofn"].contains("ClassAssertion(drkg:LightColour drkg:red_signal)")
    );
    assert_eq!(errors(&files), Vec::<String>::new());
    c.shutdown();
    let _ = std::fs::remove_dir_all(&root);
}

/// Names that are not identifiers, keywords, built-ins, the wrong case for the kind, and
/// names taken in the same scope are refused with a message; so are keywords and built-ins
/// themselves, and global renames while a rule file does not parse.
#[test]
fn renames_that_would_break_the_rule_base_are_refused() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let mut c = Client::start(&root);
    c.open(&path, &text);
    let lead = nth_pos(&path, &text, "lead: Vehicle", 0, 0);
    refused(
        rename(&mut c, lead.clone(), "1lead"),
        "is not a DRKL identifier",
    );
    refused(
        rename(&mut c, lead.clone(), "lead car"),
        "is not a DRKL identifier",
    );
    refused(rename(&mut c, lead.clone(), "rule"), "is a keyword");
    refused(
        rename(&mut c, lead.clone(), "abs"),
        "is a built-in function",
    );
    refused(rename(&mut c, lead.clone(), "Lead"), "snake_case");
    refused(
        rename(&mut c, lead.clone(), "ego"),
        "already declared in this item",
    );
    refused(
        rename(&mut c, lead.clone(), "lead_braking_thw"),
        "a constant `lead_braking_thw` exists",
    );
    refused(
        rename(&mut c, lead.clone(), "red"),
        "individual of the ontology",
    );
    // Another rule's variable of that name is no collision.
    assert!(rename(&mut c, lead, "light").is_ok());

    let class = nth_pos(&path, &text, "HardBraking(lead", 0, 0);
    refused(
        rename(&mut c, class.clone(), "severe_braking"),
        "UpperCamelCase",
    );
    refused(
        rename(&mut c, class.clone(), "Braking"),
        "already a class of the ontology",
    );
    let prop = nth_pos(&path, &text, "gap_to_lead(ego", 0, 0);
    refused(rename(&mut c, prop.clone(), "GapToLead"), "snake_case");
    refused(
        rename(&mut c, prop.clone(), "speed"),
        "already a data property",
    );
    // `drkg:unit` is the ontology's annotation property.
    refused(
        rename(&mut c, prop, "unit"),
        "`drkg:unit` is already used in the ontology",
    );
    // The individual `red` where a rule that uses it has a variable `light`.
    refused(
        rename(&mut c, nth_pos(&path, &text, "now, red)", 0, 5), "light"),
        "would be taken for the variable",
    );
    refused(
        rename(
            &mut c,
            nth_pos(&path, &text, "lead_braking_thw", 1, 0),
            "red_light_decel",
        ),
        "a constant `red_light_decel` exists already",
    );
    // A constant renamed to a variable of a rule that uses it would be hidden.
    refused(
        rename(
            &mut c,
            nth_pos(&path, &text, "lead_braking_thw", 1, 0),
            "thw",
        ),
        "would be hidden",
    );
    refused(
        rename(
            &mut c,
            nth_pos(&path, &text, "risk rule lead_hard_braking", 0, 10),
            "red_light_late_braking",
        ),
        "a rule `red_light_late_braking` exists already",
    );

    // Nothing to rename: a keyword, a built-in, a module, blank space.
    for (needle, delta, says) in [
        ("risk rule lead_hard_braking", 1, "`risk` is a keyword"),
        ("pow(speed", 1, "`pow` is a built-in function"),
        ("module vehicle_interaction", 8, "is a module name"),
        ("    ego: EgoVehicle", 1, "nothing here can be renamed"),
    ] {
        match prepare(&mut c, nth_pos(&path, &text, needle, 0, delta)) {
            Err((code, message)) => {
                assert_eq!(code, REFUSED);
                assert!(message.contains(says), "{says:?} in {message:?}");
            }
            Ok(r) => panic!("{needle}: {r:?}"),
        }
    }

    // A syntax error in another file: its uses could not be found.
    let events = root.join("rules/events.drkl");
    let broken = std::fs::read_to_string(&events).unwrap().replacen(
        "} => HardBraking(a @ f)",
        "} => HardBraking(a @ f",
        1,
    );
    c.open(&events, &broken);
    let why = prepare(&mut c, nth_pos(&path, &text, "HardBraking(lead", 0, 0)).unwrap_err();
    assert_eq!(why.0, REFUSED);
    assert!(
        why.1.contains("events.drkl:") && why.1.contains("syntax error"),
        "{}",
        why.1
    );
    // A variable of a rule that parses can still be renamed.
    assert!(rename(
        &mut c,
        nth_pos(&path, &text, "lead: Vehicle", 0, 0),
        "leader"
    )
    .is_ok());
    c.shutdown();
}

fn highlights(c: &mut Client, at: lsp::TextDocumentPositionParams) -> Vec<lsp::DocumentHighlight> {
    let h: Option<Vec<lsp::DocumentHighlight>> = c
        .result::<lsp::request::DocumentHighlightRequest>(lsp::DocumentHighlightParams {
            text_document_position_params: at,
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    h.unwrap_or_default()
}

/// Highlights stay in the document; declarations, definitions and rule-head conclusions
/// are writes, other uses reads.
#[test]
fn document_highlights_tell_writes_from_reads() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let (events, events_text) = starter("rules/events.drkl");
    let (ofn_path, ofn) = starter("ontology/starter.ofn");
    let mut c = Client::start(&root);
    c.open(&path, &text);
    c.open(&events, &events_text);
    c.open(&ofn_path, &ofn);
    use lsp::DocumentHighlightKind as K;
    let kinds =
        |h: &[lsp::DocumentHighlight]| -> Vec<K> { h.iter().map(|h| h.kind.unwrap()).collect() };

    let lead = highlights(&mut c, nth_pos(&path, &text, "{lead}", 0, 2));
    assert_eq!(lead.len(), 6, "{lead:#?}");
    let write: Vec<_> = lead.iter().filter(|h| h.kind == Some(K::WRITE)).collect();
    assert_eq!(write.len(), 1);
    let decl_line = text[..text.find("lead: Vehicle").unwrap()]
        .matches('\n')
        .count() as u32;
    assert_eq!(write[0].range.start.line, decl_line);

    // In events.drkl the rule concludes HardBraking; in risks.drkl it only reads it.
    assert_eq!(
        kinds(&highlights(
            &mut c,
            nth_pos(&events, &events_text, "HardBraking", 0, 0)
        )),
        [K::WRITE]
    );
    let in_risks = highlights(&mut c, nth_pos(&path, &text, "HardBraking(lead", 0, 0));
    assert_eq!(kinds(&in_risks), [K::READ, K::READ, K::READ]);
    // A constant: its definition and its uses.
    let thw = highlights(&mut c, nth_pos(&path, &text, "lead_braking_thw", 1, 0));
    assert_eq!(kinds(&thw), [K::WRITE, K::READ]);
    // The ontology file: the declaration writes, the other axioms read.
    let in_ofn = highlights(
        &mut c,
        nth_pos(&ofn_path, &ofn, "SubClassOf(drkg:HardBraking", 0, 17),
    );
    assert_eq!(kinds(&in_ofn), [K::WRITE, K::READ, K::READ]);
    assert!(in_ofn
        .iter()
        .all(|h| h.range.end.character - h.range.start.character == 11));
    // Nothing: a keyword.
    assert!(highlights(&mut c, nth_pos(&path, &text, "risk rule", 0, 1)).is_empty());
    c.shutdown();
}

fn symbols(c: &mut Client, query: &str) -> Vec<lsp::SymbolInformation> {
    let r: Option<lsp::WorkspaceSymbolResponse> =
        c.result::<lsp::request::WorkspaceSymbolRequest>(lsp::WorkspaceSymbolParams {
            query: query.into(),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    match r.unwrap() {
        lsp::WorkspaceSymbolResponse::Flat(s) => s,
        other => panic!("{other:?}"),
    }
}

/// Rules, constants and terms of the whole project, by a case-insensitive substring or
/// subsequence of their names, best matches first.
#[test]
fn workspace_symbols_find_rules_constants_and_terms() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let mut c = Client::start(&root);
    c.open(&path, &text);
    let found = symbols(&mut c, "HARD_braking");
    let names: Vec<&str> = found.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names[0], "hard_braking", "the exact match first: {names:?}");
    assert_eq!(names[1], "hard_braking_accel", "then a prefix: {names:?}");
    assert!(
        names.contains(&"lead_hard_braking"),
        "a substring: {names:?}"
    );
    assert!(!names.contains(&"HardBraking"), "no `_` in it: {names:?}");
    let first = names.len();
    let found = [found.clone(), symbols(&mut c, "HRDBRK")].concat();
    let subsequence: Vec<&str> = found[first..].iter().map(|s| s.name.as_str()).collect();
    assert!(
        subsequence.contains(&"HardBraking") && subsequence.contains(&"hard_braking"),
        "a subsequence, case ignored: {subsequence:?}"
    );
    let kind = |n: &str| found.iter().find(|s| s.name == n).unwrap().kind;
    assert_eq!(kind("hard_braking"), lsp::SymbolKind::FUNCTION);
    assert_eq!(kind("hard_braking_accel"), lsp::SymbolKind::CONSTANT);
    assert_eq!(kind("HardBraking"), lsp::SymbolKind::CLASS);
    // Unopened files and the ontology, with their containers.
    let rule = found.iter().find(|s| s.name == "hard_braking").unwrap();
    assert_eq!(rule.location.uri, uri(&root.join("rules/events.drkl")));
    assert_eq!(rule.container_name.as_deref(), Some("motion_events"));
    let class = found.iter().find(|s| s.name == "HardBraking").unwrap();
    assert_eq!(class.location.uri, uri(&root.join("ontology/starter.ofn")));

    let names = |q: &str, c: &mut Client| -> Vec<String> {
        symbols(c, q).into_iter().map(|s| s.name).collect()
    };
    let lhb = names("lhb", &mut c);
    assert!(lhb.contains(&"lead_hard_braking".to_string()), "{lhb:?}");
    let props = names("poses", &mut c);
    assert_eq!(props, ["poses_risk_to"]);
    assert!(names("zzzq", &mut c).is_empty());
    // Everything for an empty query: the three rule files' rules and constants, the terms.
    let all = symbols(&mut c, "");
    for want in [
        "same_lane_lead",
        "red_light_decel",
        "poses_risk_to",
        "red",
        "Vehicle",
    ] {
        assert!(all.iter().any(|s| s.name == want), "{want}");
    }
    assert!(
        all.iter().all(|s| s.kind != lsp::SymbolKind::METHOD),
        "no tests"
    );
    c.shutdown();
}

fn actions(
    c: &mut Client,
    path: &Path,
    range: lsp::Range,
    only: Option<Vec<lsp::CodeActionKind>>,
) -> Vec<lsp::CodeAction> {
    let r: Option<lsp::CodeActionResponse> =
        c.result::<lsp::request::CodeActionRequest>(lsp::CodeActionParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(path)),
            range,
            context: lsp::CodeActionContext {
                diagnostics: Vec::new(),
                only,
                trigger_kind: None,
            },
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    r.unwrap_or_default()
        .into_iter()
        .map(|a| match a {
            lsp::CodeActionOrCommand::CodeAction(a) => a,
            other => panic!("{other:?}"),
        })
        .collect()
}

fn whole(text: &str) -> lsp::Range {
    lsp::Range::new(
        lsp::Position::new(0, 0),
        lsp::Position::new(text.lines().count() as u32 + 1, 0),
    )
}

/// The one quick fix of a document with one mistake: its title, and the text it makes.
fn one_fix(c: &mut Client, path: &Path, text: &str, version: i32) -> (String, String) {
    c.change(path, version, text);
    let diags = c.diagnostics_for(path);
    assert!(!diags.is_empty(), "a diagnostic for {text}");
    let found = actions(c, path, whole(text), None);
    let [action] = &found[..] else {
        panic!("one action: {found:#?} for {diags:#?}")
    };
    assert_eq!(action.kind, Some(lsp::CodeActionKind::QUICKFIX));
    assert_eq!(action.is_preferred, Some(true));
    let attached = action.diagnostics.as_ref().unwrap();
    assert_eq!(attached.len(), 1);
    assert!(
        diags.contains(&attached[0]),
        "the published diagnostic: {attached:?}"
    );
    let changes = action.edit.as_ref().unwrap().changes.as_ref().unwrap();
    assert_eq!(changes.len(), 1);
    (action.title.clone(), apply(text, &changes[&uri(path)]))
}

/// Each quick fix turns the broken text back into the starter's (or, for W0103, adds the
/// doc line); diagnostics without a mechanical fix get none.
#[test]
fn quick_fixes_apply_the_compilers_suggestions() {
    let root = starter_root();
    let (events, clean) = starter("rules/events.drkl");
    let (risks, risks_clean) = starter("rules/risks.drkl");
    let mut c = Client::start(&root);
    c.open(&events, &clean);
    assert!(c.diagnostics_for(&events).is_empty());
    let mut version = 1;
    let mut check =
        |c: &mut Client, path: &Path, clean: &str, from: &str, to: &str, title: &str| {
            version += 1;
            let broken = clean.replacen(from, to, 1);
            assert_ne!(broken, clean);
            let (got_title, fixed) = one_fix(c, path, &broken, version);
            assert_eq!(got_title, title);
            assert_eq!(fixed, clean, "fixing {to:?}");
        };
    // A misspelt class, property, constant, unit; a name spaced from its `(`.
    check(
        &mut c,
        &events,
        &clean,
        "a: TrafficParticipant",
        "a: TraficParticipant",
        "Change `TraficParticipant` to `TrafficParticipant`",
    );
    check(
        &mut c,
        &events,
        &clean,
        "acceleration(a @ f)",
        "acceleraton(a @ f)",
        "Change `acceleraton` to `acceleration`",
    );
    check(
        &mut c,
        &events,
        &clean,
        "< hard_braking_accel",
        "< hard_braking_acel",
        "Change `hard_braking_acel` to `hard_braking_accel`",
    );
    check(
        &mut c,
        &events,
        &clean,
        "-4 m/s^2",
        "-4 m/sx^2",
        "Change `sx` to `s`",
    );
    check(
        &mut c,
        &events,
        &clean,
        "abs(yaw_rate(a @ f))",
        "abs(yaw_rate (a @ f))",
        "Remove the space between `yaw_rate` and `(`",
    );
    // A bare number where the comparison needs a unit: the unit that fits.
    let bare = clean.replacen("speed(a @ f1) < stopped_speed", "speed(a @ f1) < 0.3", 1);
    let (title, fixed) = one_fix(&mut c, &events, &bare, 21);
    assert_eq!(title, "Write `0.3 m/s`");
    assert!(fixed.contains("speed(a @ f1) < 0.3 m/s"), "{fixed}");
    c.change(&events, 22, &clean);
    assert!(c.diagnostics_for(&events).is_empty());

    c.open(&risks, &risks_clean);
    let _ = c.diagnostics_for(&risks);
    version = 30;
    let mut check = |c: &mut Client, from: &str, to: &str, title: &str| {
        version += 1;
        let broken = risks_clean.replacen(from, to, 1);
        let (got_title, fixed) = one_fix(c, &risks, &broken, version);
        assert_eq!(got_title, title);
        assert_eq!(fixed, risks_clean, "fixing {to:?}");
    };
    check(
        &mut c,
        "{lead} ahead",
        "{leed} ahead",
        "Change `{leed}` to `{lead}`",
    );
    check(
        &mut c,
        "light_state(light @ now, red)",
        "light_state(light @ now, rde)",
        "Change `rde` to `red`",
    );
    check(
        &mut c,
        "by lead_hard_braking\n    expect HardBraking",
        "by lead_hard_brakng\n    expect HardBraking",
        "Change `lead_hard_brakng` to `lead_hard_braking`",
    );

    // W0103: a `///` line above the rule, at its indentation; the warning then asks for text.
    let doc = "/// The vehicle ahead in the ego lane brakes hard while the ego follows at a short headway.\n";
    let undocumented = risks_clean.replacen(doc, "", 1);
    let (title, fixed) = one_fix(&mut c, &risks, &undocumented, 50);
    assert_eq!(
        title,
        "Add a `///` doc comment above risk rule `lead_hard_braking`"
    );
    assert_eq!(fixed, risks_clean.replacen(doc, "/// \n", 1));
    c.change(&risks, 51, &fixed);
    let diags = c.diagnostics_for(&risks);
    assert!(
        diags
            .iter()
            .all(|d| d.message.contains("an empty doc comment")),
        "{diags:#?}"
    );
    assert!(
        actions(&mut c, &risks, whole(&fixed), None).is_empty(),
        "no second doc line"
    );

    // Only the diagnostics in the range; only when quick fixes are wanted.
    let broken = risks_clean.replacen("{lead} ahead", "{leed} ahead", 1);
    c.change(&risks, 52, &broken);
    let _ = c.diagnostics_for(&risks);
    let line = broken[..broken.find("{leed}").unwrap()]
        .matches('\n')
        .count() as u32;
    let on = |l: u32| lsp::Range::new(lsp::Position::new(l, 0), lsp::Position::new(l, 200));
    assert_eq!(actions(&mut c, &risks, on(line), None).len(), 1);
    assert!(actions(&mut c, &risks, on(line + 3), None).is_empty());
    assert!(actions(
        &mut c,
        &risks,
        on(line),
        Some(vec![lsp::CodeActionKind::REFACTOR])
    )
    .is_empty());
    assert_eq!(
        actions(
            &mut c,
            &risks,
            on(line),
            Some(vec![lsp::CodeActionKind::QUICKFIX])
        )
        .len(),
        1
    );

    // No mechanical fix: a domain violation (which variable was meant?), an unknown name with
    // no near match.
    for (from, to) in [
        (
            "ahead_in_lane(lead @ now, ego @ now)",
            "ahead_in_lane(lead @ now, now)",
        ),
        ("HardBraking(lead @ now)", "Zzyzx(lead @ now)"),
    ] {
        let broken = risks_clean.replacen(from, to, 1);
        version += 1;
        c.change(&risks, version + 100, &broken);
        let diags = c.diagnostics_for(&risks);
        assert!(!diags.is_empty(), "{to}");
        assert!(
            actions(&mut c, &risks, whole(&broken), None).is_empty(),
            "{to}: {diags:#?}"
        );
    }
    c.shutdown();
}

fn hover_md(c: &mut Client, at: lsp::TextDocumentPositionParams) -> Option<String> {
    let h: Option<lsp::Hover> = c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
        text_document_position_params: at,
        work_done_progress_params: Default::default(),
    });
    h.map(|h| match h.contents {
        lsp::HoverContents::Markup(m) => m.value,
        other => panic!("{other:?}"),
    })
}

/// A name in an ontology file hovers as the term does in a rule file; other IRIs, comments
/// and strings do not.
#[test]
fn hover_in_an_ontology_file_shows_the_term() {
    let root = starter_root();
    let (path, text) = starter("rules/risks.drkl");
    let (ofn_path, ofn) = starter("ontology/starter.ofn");
    let mut c = Client::start(&root);
    c.open(&path, &text);
    c.open(&ofn_path, &ofn);
    let in_rules = hover_md(&mut c, nth_pos(&path, &text, "HardBraking(lead", 0, 2)).unwrap();
    for (needle, delta) in [
        ("Declaration(Class(drkg:HardBraking", 25),
        ("SubClassOf(drkg:HardBraking", 18),
        ("SubClassOf(drkg:HardBraking", 11),
    ] {
        let md = hover_md(&mut c, nth_pos(&ofn_path, &ofn, needle, 0, delta));
        assert_eq!(md.as_deref(), Some(in_rules.as_str()), "{needle}+{delta}");
    }
    let prop = hover_md(
        &mut c,
        nth_pos(
            &ofn_path,
            &ofn,
            "AnnotationAssertion(drkg:unit drkg:speed",
            0,
            36,
        ),
    )
    .unwrap();
    assert!(prop.starts_with("**speed** — data property"), "{prop}");
    assert!(prop.contains("unit: m/s"), "{prop}");
    // The hover's range is the local name.
    let h: Option<lsp::Hover> = c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
        text_document_position_params: nth_pos(
            &ofn_path,
            &ofn,
            "SubClassOf(drkg:HardBraking",
            0,
            20,
        ),
        work_done_progress_params: Default::default(),
    });
    let r = h.unwrap().range.unwrap();
    assert_eq!(
        r.end.character - r.start.character,
        "HardBraking".len() as u32
    );
    for (needle, delta) in [
        ("rdfs:label drkg:EgoVehicle", 2),   // not a term of the vocabulary
        ("# Events (classes of states)", 3), // a comment
        ("\"hard braking\"@en", 3),          // a string
        ("AnnotationAssertion(drkg:unit", 22), // an annotation property
    ] {
        assert_eq!(
            hover_md(&mut c, nth_pos(&ofn_path, &ofn, needle, 0, delta)),
            None,
            "{needle}"
        );
    }
    c.shutdown();
}

/// Gives a starter copy a statistics file that fits its rule base (every predicate measured,
/// one column for a class, two for a property), named by its drkl.toml.
fn with_statistics(root: &Path) {
    let project = drklc::Project::load(root).unwrap();
    let out = drklc::check(&project).unwrap();
    let rb = out.rule_base.as_ref().expect("the starter is clean");
    let mut predicates = serde_json::Map::new();
    for p in &rb.predicates {
        let columns = match out.vocabulary.kind_of(&p.name) {
            Some(drkl_vocab::TermKind::Class) => 1,
            _ => 2,
        };
        predicates.insert(
            p.name.clone(),
            serde_json::json!({"rows": 3.0, "distinct": vec![2.0; columns]}),
        );
    }
    let stats = serde_json::json!({
        "format": 1,
        "about": "made up for a test of rename",
        "scenes": 1,
        "predicates": predicates,
    });
    std::fs::write(
        root.join(STATISTICS),
        serde_json::to_string_pretty(&stats).unwrap() + "\n",
    )
    .unwrap();
    let config = root.join("drkl.toml");
    let toml = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &config,
        toml.replace(
            "descriptions = \"descriptions\"",
            &format!("descriptions = \"descriptions\"\nstatistics = \"{STATISTICS}\""),
        ),
    )
    .unwrap();
}

/// What `drklc check` reports about the project on disk: errors, W0901 (statistics) and
/// E0903 (descriptions).
fn check_on_disk(root: &Path) -> Vec<String> {
    let project = drklc::Project::load(root).unwrap();
    let out = drklc::check(&project).unwrap();
    let stale = drklc::check_descriptions(&project, &out);
    out.diagnostics
        .iter()
        .chain(&stale)
        .filter(|d| d.is_error() || d.code == drklc::Code::W0901)
        .map(|d| format!("{} {}", d.code.as_str(), d.message))
        .collect()
}

/// A rename keeps the checked-in descriptions and the statistics in step: `drklc check` of
/// the renamed project reports neither E0903 nor W0901, without `drklc build` or
/// `drkl statistics`.
#[test]
fn a_rename_keeps_the_generated_files_in_step() {
    // (tag, file, needle, delta, new name, whether the statistics change)
    let cases = [
        // A rule: its id in both description files.
        (
            "rule",
            "rules/risks.drkl",
            "by hard_braking",
            3,
            "harsh_braking",
            false,
        ),
        // A class without a label: "is turning" becomes "is swerving"; its key.
        (
            "class",
            "rules/events.drkl",
            "Turning(a @ f)",
            0,
            "Swerving",
            true,
        ),
        // A data property without a label: "a at f's acceleration"; its key.
        (
            "property",
            "rules/events.drkl",
            "acceleration(a @ f)",
            0,
            "accel",
            true,
        ),
        // A variable: the sentences that name it.
        (
            "variable",
            "rules/events.drkl",
            "a: TrafficParticipant",
            0,
            "agent",
            false,
        ),
    ];
    for (tag, file, needle, delta, new_name, statistics) in cases {
        let root = starter_copy(&format!("generated-{tag}"), "", |t: &str| t.to_string());
        with_statistics(&root);
        assert_eq!(check_on_disk(&root), Vec::<String>::new(), "{tag}: before");
        let path = root.join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut c = Client::start(&root);
        let edit = rename(&mut c, nth_pos(&path, &text, needle, 0, delta), new_name).unwrap();
        c.shutdown();
        let (files, replaced) = applied(&root, &edit);
        assert!(
            replaced.contains_key("descriptions/rules.json")
                && replaced.contains_key("descriptions/rules.md"),
            "{tag}: {replaced:?}"
        );
        assert_eq!(replaced.contains_key(STATISTICS), statistics, "{tag}");
        if statistics {
            assert_eq!(replaced[STATISTICS].len(), 1, "{tag}: the one key");
            assert!(
                files[STATISTICS].contains(&format!("\"{new_name}\": {{")),
                "{tag}"
            );
        }
        for (rel, text) in &files {
            std::fs::write(root.join(rel), text).unwrap();
        }
        assert_eq!(check_on_disk(&root), Vec::<String>::new(), "{tag}: after");
        let _ = std::fs::remove_dir_all(&root);
    }
}

/// Descriptions that were stale before the rename are left as they are: rewriting them would
/// slip unrelated changes into the rename.
#[test]
fn stale_descriptions_are_not_rewritten_by_a_rename() {
    let root = starter_copy("stale-descriptions", "descriptions/rules.md", |t: &str| {
        t.replacen("brakes hard", "brakes very hard", 1)
    });
    let path = root.join("rules/events.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut c = Client::start(&root);
    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "event rule turning", 0, 11),
        "yawing",
    )
    .unwrap();
    c.shutdown();
    let (files, replaced) = applied(&root, &edit);
    assert!(
        !replaced.contains_key("descriptions/rules.md"),
        "{replaced:?}"
    );
    // rules.json was in step: it follows the rename, in the changed letters only.
    assert_eq!(replaced["descriptions/rules.json"], ["turn"]);
    assert!(files["descriptions/rules.json"].contains("\"id\": \"yawing\""));
    let _ = std::fs::remove_dir_all(&root);
}

/// Descriptions checked out with CRLF line endings (git's `autocrlf` on Windows) are in step
/// with the rules, so a rename edits them too, against their own lines, and they keep CRLF
/// throughout: `drklc check` is clean before and after.
#[test]
fn a_rename_keeps_crlf_descriptions_in_step() {
    let crlf = |t: &str| t.replace('\n', "\r\n");
    let root = starter_copy("crlf-descriptions", "descriptions/rules.md", crlf);
    let json = root.join("descriptions/rules.json");
    std::fs::write(&json, crlf(&std::fs::read_to_string(&json).unwrap())).unwrap();
    assert_eq!(check_on_disk(&root), Vec::<String>::new(), "before");
    let path = root.join("rules/risks.drkl");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut c = Client::start(&root);
    let edit = rename(
        &mut c,
        nth_pos(&path, &text, "by hard_braking", 0, 3),
        "harsh_braking",
    )
    .unwrap();
    c.shutdown();
    let (files, replaced) = applied(&root, &edit);
    assert!(
        replaced.contains_key("descriptions/rules.json")
            && replaced.contains_key("descriptions/rules.md"),
        "{replaced:?}"
    );
    for (rel, text) in &files {
        std::fs::write(root.join(rel), text).unwrap();
    }
    assert_eq!(check_on_disk(&root), Vec::<String>::new(), "after");
    for rel in ["descriptions/rules.md", "descriptions/rules.json"] {
        let text = &files[rel];
        assert!(text.contains("harsh_braking"), "{rel}");
        assert!(
            !text.replace("\r\n", "").contains('\n'),
            "{rel} keeps CRLF throughout"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// A malformed ontology buffer (an IRI without its `>`, stray bytes, an unterminated string)
/// never brings the server down: every request at every kind of place answers, and once the
/// text is fixed its names work again.
#[test]
fn a_malformed_ontology_buffer_is_served() {
    let root = starter_copy("malformed-ofn", "", |t: &str| t.to_string());
    let ofn_path = root.join("ontology/starter.ofn");
    let ofn = std::fs::read_to_string(&ofn_path).unwrap();
    let broken = ofn.replacen(
        "SubClassOf(drkg:Car drkg:Vehicle)",
        "SubClassOf(<https://w3id.org/drkl/drkg#Car drkg:Vehicle)\n\u{1}>)) é ^^ @ :=",
        1,
    ) + "AnnotationAssertion(rdfs:comment drkg:Car \"never closed\n";
    let mut c = Client::start(&root);
    c.open(&ofn_path, &broken);
    let _ = c.diagnostics_for(&ofn_path);
    let mut places = vec![
        nth_pos(&ofn_path, &broken, "<https://w3id.org/drkl/drkg#Car", 0, 3),
        nth_pos(&ofn_path, &broken, "\u{1}>", 0, 1),
        nth_pos(&ofn_path, &broken, "é ^^", 0, 2),
        nth_pos(&ofn_path, &broken, "\"never closed", 0, 4),
    ];
    let end = broken.lines().count() as u32;
    places.push(lsp::TextDocumentPositionParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(&ofn_path)),
        position: lsp::Position::new(end + 3, 0),
    });
    for at in places {
        // A panic would answer InternalError: only answers and refusals pass.
        let _ = hover_md(&mut c, at.clone());
        if let Err((code, message)) = prepare(&mut c, at.clone()) {
            assert_eq!(code, REFUSED, "{message}");
        }
        if let Err((code, message)) = rename(&mut c, at.clone(), "Automobile") {
            assert_eq!(code, REFUSED, "{message}");
        }
        let _ = highlights(&mut c, at.clone());
        let refs = c.request::<lsp::request::References>(lsp::ReferenceParams {
            text_document_position: at,
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
            context: lsp::ReferenceContext {
                include_declaration: true,
            },
        });
        assert!(refs.error.is_none(), "{refs:?}");
    }
    // The file does not load while it is broken, so its names are not terms; fixed, they are.
    c.change(&ofn_path, 2, &ofn);
    let _ = c.diagnostics_for(&ofn_path);
    let at = nth_pos(&ofn_path, &ofn, "SubClassOf(drkg:Truck", 0, 17);
    let md = hover_md(&mut c, at.clone()).expect("a hover on drkg:Truck");
    assert!(md.contains("Truck"), "{md}");
    assert!(!highlights(&mut c, at).is_empty());
    c.shutdown();
    let _ = std::fs::remove_dir_all(&root);
}
