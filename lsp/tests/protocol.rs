//! In-memory protocol tests, one per feature, against the starter rule base.

mod support;

use lsp_server::{Message, Notification, Request, RequestId};
use lsp_types as lsp;
use lsp_types::notification::Notification as _;
use lsp_types::request::Request as _;
use support::*;

fn file(name: &str) -> (std::path::PathBuf, String) {
    let path = starter_root().join("rules").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

#[test]
fn diagnostics_appear_on_a_bad_edit_and_clear_on_the_fix() {
    let (path, text) = file("events.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    assert!(
        c.diagnostics_for(&path).is_empty(),
        "the starter rules are clean"
    );

    let broken = text.replacen("a: TrafficParticipant", "a: TraficParticipant", 1);
    c.change(&path, 2, &broken);
    let diags = c.diagnostics_for(&path);
    assert_eq!(diags.len(), 1, "{diags:#?}");
    let d = &diags[0];
    assert_eq!(d.code, Some(lsp::NumberOrString::String("E0101".into())));
    assert!(d.message.contains("TraficParticipant"), "{}", d.message);
    assert!(
        d.message.contains("TrafficParticipant"),
        "did-you-mean: {}",
        d.message
    );
    let line = broken[..broken.find("TraficParticipant").unwrap()]
        .matches('\n')
        .count() as u32;
    assert_eq!(d.range.start.line, line);

    c.change(&path, 3, &text);
    assert!(c.diagnostics_for(&path).is_empty(), "fixed file is cleared");
    c.shutdown();
}

#[test]
fn hover_shows_terms_constants_and_let_units() {
    let (path, text) = file("risks.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let hover = |c: &mut Client, needle: &str, delta: usize| -> String {
        let h: Option<lsp::Hover> = c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
            text_document_position_params: pos_params(&path, &text, needle, delta),
            work_done_progress_params: Default::default(),
        });
        match h.expect("a hover").contents {
            lsp::HoverContents::Markup(m) => m.value,
            other => panic!("{other:?}"),
        }
    };
    let class = hover(&mut c, "HardBraking(lead", 2);
    assert!(class.starts_with("**HardBraking** — class"), "{class}");
    let prop = hover(&mut c, "gap_to_lead(ego", 1);
    assert!(
        prop.contains("data property") && prop.contains("unit: m"),
        "{prop}"
    );
    let thw = hover(&mut c, "thw < lead_braking_thw", 0);
    assert!(thw.contains("let thw") && thw.contains("`s`"), "{thw}");
    let constant = hover(&mut c, "lead_braking_thw\n", 0);
    assert!(
        constant.contains("const lead_braking_thw") && constant.contains("RISK_CATALOGUE"),
        "{constant}"
    );
    c.shutdown();
}

#[test]
fn definition_jumps_into_the_ontology_and_to_locals() {
    let (path, text) = file("risks.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let def: Option<lsp::GotoDefinitionResponse> =
        c.result::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
            text_document_position_params: pos_params(&path, &text, "HardBraking(lead", 1),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let lsp::GotoDefinitionResponse::Scalar(loc) = def.expect("a definition") else {
        panic!()
    };
    assert!(
        loc.uri.path().ends_with("ontology/starter.ofn"),
        "{}",
        loc.uri
    );
    let ofn = std::fs::read_to_string(starter_root().join("ontology/starter.ofn")).unwrap();
    let line = ofn.lines().nth(loc.range.start.line as usize).unwrap();
    assert!(line.contains("HardBraking"), "{line}");

    let def: Option<lsp::GotoDefinitionResponse> =
        c.result::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
            text_document_position_params: pos_params(&path, &text, "thw < lead", 0),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let lsp::GotoDefinitionResponse::Scalar(loc) = def.expect("a definition") else {
        panic!()
    };
    let decl_line = text[..text.find("let thw").unwrap()].matches('\n').count() as u32;
    assert_eq!(loc.range.start.line, decl_line);
    c.shutdown();
}

#[test]
fn references_of_a_constant_across_the_file() {
    let (path, text) = file("events.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let refs: Option<Vec<lsp::Location>> =
        c.result::<lsp::request::References>(lsp::ReferenceParams {
            text_document_position: pos_params(&path, &text, "stopped_speed", 0),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
            context: lsp::ReferenceContext {
                include_declaration: true,
            },
        });
    let refs = refs.unwrap();
    assert_eq!(
        refs.len(),
        text.matches("stopped_speed").count(),
        "{refs:#?}"
    );
    c.shutdown();
}

#[test]
fn completion_follows_the_context() {
    let (path, text) = file("events.drkl");
    let mut c = Client::start(&starter_root());
    let edited = text.replacen("    f: Frame\n", "    f: Frame\n    x: \n    y: →Ve\n", 1);
    c.open(&path, &edited);
    let labels = |c: &mut Client,
                  needle: &str,
                  delta: usize|
     -> Vec<(String, Option<lsp::CompletionItemKind>)> {
        let r: Option<lsp::CompletionResponse> =
            c.result::<lsp::request::Completion>(lsp::CompletionParams {
                text_document_position: pos_params(&path, &edited, needle, delta),
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
                context: None,
            });
        match r.unwrap() {
            lsp::CompletionResponse::Array(items) => {
                items.into_iter().map(|i| (i.label, i.kind)).collect()
            }
            lsp::CompletionResponse::List(l) => {
                l.items.into_iter().map(|i| (i.label, i.kind)).collect()
            }
        }
    };
    let after_colon = labels(&mut c, "x: \n", 3);
    assert!(after_colon.iter().any(|(l, _)| l == "Vehicle"));
    assert!(
        after_colon
            .iter()
            .all(|(_, k)| *k == Some(lsp::CompletionItemKind::CLASS)),
        "{after_colon:?}"
    );

    // After a multi-byte character (`→`, one UTF-16 unit, three bytes): the word typed after
    // it is completed; the server once sliced the line inside the `→` and crashed.
    let line = edited[..edited.find("    y: →Ve").unwrap()]
        .matches('\n')
        .count() as u32;
    let after_arrow: Option<lsp::CompletionResponse> =
        c.result::<lsp::request::Completion>(lsp::CompletionParams {
            text_document_position: lsp::TextDocumentPositionParams {
                text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
                position: lsp::Position::new(line, "    y: →Ve".encode_utf16().count() as u32),
            },
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
            context: None,
        });
    let lsp::CompletionResponse::Array(items) = after_arrow.unwrap() else {
        panic!("a completion list")
    };
    assert!(items.iter().any(|i| i.label == "Vehicle"), "{items:?}");

    // Inside `acceleration(`: variables whose class fits the property's domain.
    let args = labels(&mut c, "acceleration(a @ f)", "acceleration(".len());
    assert!(args.iter().any(|(l, _)| l == "a"), "{args:?}");
    assert!(
        !args.iter().any(|(l, _)| l == "f"),
        "a frame is not a participant: {args:?}"
    );
    c.shutdown();
}

#[test]
fn document_symbols_and_semantic_tokens() {
    let (path, text) = file("events.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let syms: Option<lsp::DocumentSymbolResponse> = c
        .result::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let lsp::DocumentSymbolResponse::Nested(syms) = syms.unwrap() else {
        panic!()
    };
    let names: Vec<&str> = syms.iter().map(|s| s.name.as_str()).collect();
    assert!(
        names.contains(&"motion_events") && names.contains(&"hard_braking"),
        "{names:?}"
    );
    assert!(syms.iter().any(|s| s.kind == lsp::SymbolKind::CONSTANT));

    let toks: Option<lsp::SemanticTokensResult> = c
        .result::<lsp::request::SemanticTokensFullRequest>(lsp::SemanticTokensParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let lsp::SemanticTokensResult::Tokens(toks) = toks.unwrap() else {
        panic!()
    };
    // The file starts with `module motion_events`: a keyword, then a namespace.
    assert_eq!(
        (
            toks.data[0].delta_line,
            toks.data[0].delta_start,
            toks.data[0].length
        ),
        (0, 0, 6)
    );
    assert_eq!(toks.data[0].token_type, 0);
    assert_eq!(toks.data[1].token_type, 9);
    // `HardBraking` is classified as a type (class).
    assert!(toks
        .data
        .iter()
        .any(|t| t.token_type == 1 && t.length == "HardBraking".len() as u32));
    c.shutdown();
}

#[test]

fn formatting_matches_drklc_fmt() {
    let (path, text) = file("events.drkl");
    let mut c = Client::start(&starter_root());
    let messy = text.replacen("    a: TrafficParticipant", "  a:TrafficParticipant", 1);
    c.open(&path, &messy);
    let edits: Option<Vec<lsp::TextEdit>> =
        c.result::<lsp::request::Formatting>(lsp::DocumentFormattingParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
            options: Default::default(),
            work_done_progress_params: Default::default(),
        });
    let edits = edits.expect("edits");
    assert_eq!(edits.len(), 1);
    assert_eq!(
        edits[0].new_text,
        drklc::fmt::format_source(&messy).unwrap()
    );
    assert_eq!(edits[0].new_text, drklc::fmt::format_source(&text).unwrap());
    c.shutdown();
}

#[test]
fn queued_requests_are_cancelled_or_marked_stale() {
    let (path, text) = file("events.drkl");
    let hover = |id: i32| {
        Message::Request(Request::new(
            RequestId::from(id),
            lsp::request::HoverRequest::METHOD.into(),
            lsp::HoverParams {
                text_document_position_params: pos_params(&path, &text, "HardBraking", 0),
                work_done_progress_params: Default::default(),
            },
        ))
    };
    let open = Message::Notification(Notification::new(
        lsp::notification::DidOpenTextDocument::METHOD.into(),
        lsp::DidOpenTextDocumentParams {
            text_document: lsp::TextDocumentItem::new(uri(&path), "drkl".into(), 1, text.clone()),
        },
    ));
    let cancel = Message::Notification(Notification::new(
        lsp::notification::Cancel::METHOD.into(),
        lsp::CancelParams {
            id: lsp::NumberOrString::Number(2),
        },
    ));
    let change = |v| {
        Message::Notification(Notification::new(
            lsp::notification::DidChangeTextDocument::METHOD.into(),
            change_params(&path, v, &text),
        ))
    };
    // All queued before the main loop starts: 2 is cancelled, 3 is stale (a change follows),
    // 4 is answered.
    let mut c = Client::start_with(
        &starter_root(),
        vec![open, hover(2), cancel, hover(3), change(2), hover(4)],
    );
    let r2 = c.response(RequestId::from(2));
    assert_eq!(
        r2.error.map(|e| e.code),
        Some(lsp_server::ErrorCode::RequestCanceled as i32)
    );
    let r3 = c.response(RequestId::from(3));
    assert_eq!(
        r3.error.map(|e| e.code),
        Some(lsp_server::ErrorCode::ContentModified as i32)
    );
    let r4 = c.response(RequestId::from(4));
    assert!(r4.error.is_none() && r4.result.is_some_and(|v| !v.is_null()));
    c.shutdown();
}

/// An edit to an ontology file re-checks the rule files against the new vocabulary, and
/// undoing it clears what it caused (the analysis never keeps a stale vocabulary).
#[test]
fn an_ontology_edit_rechecks_the_rules_against_the_new_vocabulary() {
    let (rules, text) = file("events.drkl");
    let ofn = starter_root().join("ontology/starter.ofn");
    let ontology = std::fs::read_to_string(&ofn).unwrap();
    let mut c = Client::start(&starter_root());
    c.open(&rules, &text);
    c.open(&ofn, &ontology);
    assert!(
        c.diagnostics_for(&rules).is_empty(),
        "the starter rules are clean"
    );

    c.change(&ofn, 2, &ontology.replace("TrafficParticipant", "RoadUser"));
    let diags = c.diagnostics_for(&rules);
    assert!(
        diags.iter().any(
            |d| d.code == Some(lsp::NumberOrString::String("E0101".into()))
                && d.message.contains("TrafficParticipant")
        ),
        "the class is gone from the vocabulary: {diags:#?}"
    );

    // A rule edit after it is checked against the edited vocabulary too: the new name is
    // known, the old one is not.
    let renamed = text.replace("TrafficParticipant", "RoadUser");
    c.change(&rules, 2, &renamed);
    assert!(
        c.diagnostics_for(&rules).is_empty(),
        "RoadUser is a class now"
    );

    c.change(&ofn, 3, &ontology);
    let diags = c.diagnostics_for(&rules);
    assert!(
        diags.iter().any(|d| d.message.contains("RoadUser")),
        "the edit is undone, so RoadUser is unknown again: {diags:#?}"
    );
    c.change(&rules, 3, &text);
    assert!(c.diagnostics_for(&rules).is_empty(), "both undone, cleared");
    c.shutdown();
}

#[test]
fn the_session_ends_cleanly_after_shutdown_even_without_exit() {
    // shutdown + exit: the normal end (every other test ends so).
    // shutdown, then a request, then the client hangs up without `exit`: still a clean end,
    // and the request is refused rather than answered.
    let mut c = Client::start(&starter_root());
    let resp = c.request::<lsp::request::Shutdown>(());
    assert!(resp.error.is_none(), "{resp:?}");
    let late = c.request::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(&starter_root()
            .join("rules")
            .join("events.drkl"))),
        work_done_progress_params: Default::default(),
        partial_result_params: Default::default(),
    });
    let err = late.error.expect("a request after shutdown is refused");
    assert_eq!(err.code, lsp_server::ErrorCode::InvalidRequest as i32);
    assert_eq!(c.hang_up(), Ok(()));
}

#[test]
fn exit_without_shutdown_is_an_error_and_a_hang_up_without_either_is_not() {
    // Each client first waits for an answer, so the server is past its start-up messages.
    let symbols = |c: &mut Client| {
        c.request::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&starter_root()
                .join("rules")
                .join("events.drkl"))),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        })
    };
    let mut c = Client::start(&starter_root());
    symbols(&mut c);
    c.notify(lsp::notification::Exit::METHOD, ());
    let ended = c.hang_up();
    assert!(
        ended
            .as_ref()
            .is_err_and(|e| e.contains("before `shutdown`")),
        "{ended:?}"
    );
    // A client that just goes away (the editor was killed) ends the session quietly.
    let mut c = Client::start(&starter_root());
    symbols(&mut c);
    assert_eq!(c.hang_up(), Ok(()));
}

#[test]
fn messages_sent_right_behind_shutdown_are_not_lost() {
    // shutdown, a request and exit in one burst: the server reads them together, answers
    // shutdown, refuses the request and ends at `exit` (rather than waiting for another).
    let mut c = Client::start(&starter_root());
    let shut = c.send_request::<lsp::request::Shutdown>(());
    let late = c.send_request::<lsp::request::DocumentSymbolRequest>(lsp::DocumentSymbolParams {
        text_document: lsp::TextDocumentIdentifier::new(uri(&starter_root()
            .join("rules")
            .join("events.drkl"))),
        work_done_progress_params: Default::default(),
        partial_result_params: Default::default(),
    });
    c.notify(lsp::notification::Exit::METHOD, ());
    let resp = c.response(shut);
    assert!(resp.error.is_none(), "{resp:?}");
    let err = c
        .response(late)
        .error
        .expect("a request after shutdown is refused");
    assert_eq!(err.code, lsp_server::ErrorCode::InvalidRequest as i32);
    assert_eq!(c.hang_up(), Ok(()));
}

/// A client that can register watchers dynamically is asked to watch rule and ontology
/// files and the project file; one that cannot is not asked.
#[test]
fn the_server_registers_file_watchers_where_the_client_can() {
    for dynamic in [true, false] {
        let (server, conn) = lsp_server::Connection::memory();
        let handle = std::thread::spawn(move || drkl_lsp::run(server).map_err(|e| e.to_string()));
        let init = serde_json::json!({
            "rootUri": uri(&starter_root()),
            "capabilities": {"workspace": {"didChangeWatchedFiles": {
                "dynamicRegistration": dynamic}}}});
        let send = |m: Message| conn.sender.send(m).unwrap();
        send(
            Request::new(
                RequestId::from(1),
                lsp::request::Initialize::METHOD.into(),
                init,
            )
            .into(),
        );
        send(
            Notification::new(
                lsp::notification::Initialized::METHOD.into(),
                serde_json::json!({}),
            )
            .into(),
        );
        send(
            Request::new(
                RequestId::from(2),
                lsp::request::Shutdown::METHOD.into(),
                (),
            )
            .into(),
        );
        let mut registrations = Vec::new();
        loop {
            match conn
                .receiver
                .recv_timeout(std::time::Duration::from_secs(60))
                .unwrap()
            {
                Message::Request(r) => {
                    assert_eq!(r.method, lsp::request::RegisterCapability::METHOD);
                    registrations.push(r.params.clone());
                    send(lsp_server::Response::new_ok(r.id, ()).into());
                }
                Message::Response(r) if r.id == RequestId::from(2) => break,
                _ => {}
            }
        }
        send(Notification::new(lsp::notification::Exit::METHOD.into(), ()).into());
        handle.join().unwrap().unwrap();
        if !dynamic {
            assert!(registrations.is_empty(), "{registrations:?}");
            continue;
        }
        let [params] = &registrations[..] else {
            panic!("one registration: {registrations:?}")
        };
        let params: lsp::RegistrationParams = serde_json::from_value(params.clone()).unwrap();
        let [registration] = &params.registrations[..] else {
            panic!("{params:?}")
        };
        assert_eq!(
            registration.method,
            lsp::notification::DidChangeWatchedFiles::METHOD
        );
        let options: lsp::DidChangeWatchedFilesRegistrationOptions =
            serde_json::from_value(registration.register_options.clone().unwrap()).unwrap();
        let globs: Vec<_> = options
            .watchers
            .iter()
            .map(|w| match &w.glob_pattern {
                lsp::GlobPattern::String(s) => s.as_str(),
                other => panic!("{other:?}"),
            })
            .collect();
        assert_eq!(globs, ["**/*.drkl", "**/*.ofn", "**/drkl.toml"]);
    }
}

fn references_at(
    c: &mut Client,
    path: &std::path::Path,
    text: &str,
    needle: &str,
    delta: usize,
    include_declaration: bool,
) -> Vec<lsp::Location> {
    let refs: Option<Vec<lsp::Location>> =
        c.result::<lsp::request::References>(lsp::ReferenceParams {
            text_document_position: pos_params(path, text, needle, delta),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
            context: lsp::ReferenceContext {
                include_declaration,
            },
        });
    refs.unwrap_or_default()
}

/// The text a location covers (a single-line range; UTF-16 columns in ASCII lines).
fn covered(text: &str, range: &lsp::Range) -> String {
    let line = text.lines().nth(range.start.line as usize).unwrap();
    line[range.start.character as usize..range.end.character as usize].to_string()
}

fn hover_text(c: &mut Client, params: lsp::TextDocumentPositionParams) -> Option<String> {
    let h: Option<lsp::Hover> = c.result::<lsp::request::HoverRequest>(lsp::HoverParams {
        text_document_position_params: params,
        work_done_progress_params: Default::default(),
    });
    h.map(|h| match h.contents {
        lsp::HoverContents::Markup(m) => m.value,
        other => panic!("{other:?}"),
    })
}

/// A rule variable's references include its `{name}` placeholders in the `describe`
/// template, which hover and go to definition also know.
#[test]
fn references_of_a_variable_include_its_describe_placeholders() {
    let (path, text) = file("risks.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let refs = references_at(&mut c, &path, &text, "lead: Vehicle", 0, true);
    // The declaration, `ahead_in_lane`, `HardBraking`, `lead != ego`, the head and `{lead}`.
    assert_eq!(refs.len(), 6, "{refs:#?}");
    let placeholder_line = text[..text.find("describe \"{lead}").unwrap()]
        .matches('\n')
        .count() as u32;
    let on_placeholder: Vec<_> = refs
        .iter()
        .filter(|l| l.range.start.line == placeholder_line)
        .collect();
    assert_eq!(on_placeholder.len(), 1, "{refs:#?}");
    assert_eq!(covered(&text, &on_placeholder[0].range), "lead");
    // Without the declaration: one fewer.
    let uses = references_at(&mut c, &path, &text, "lead: Vehicle", 0, false);
    assert_eq!(uses.len(), 5, "{uses:#?}");
    // From the placeholder: the same set.
    let from_placeholder = references_at(&mut c, &path, &text, "{lead}", 1, true);
    assert_eq!(from_placeholder, refs);
    // A `let` variable's placeholder too.
    let thw = references_at(&mut c, &path, &text, "{thw}", 2, true);
    assert_eq!(thw.len(), 3, "let, comparison, placeholder: {thw:#?}");

    let hover = hover_text(&mut c, pos_params(&path, &text, "{ego}", 1)).expect("a hover");
    assert!(hover.contains("**ego**: `EgoVehicle`"), "{hover}");
    let def: Option<lsp::GotoDefinitionResponse> =
        c.result::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
            text_document_position_params: pos_params(&path, &text, "{thw}", 1),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    let Some(lsp::GotoDefinitionResponse::Scalar(loc)) = def else {
        panic!("{def:?}")
    };
    let let_line = text[..text.find("let thw").unwrap()].matches('\n').count() as u32;
    assert_eq!(loc.range.start.line, let_line);
    c.shutdown();
}

/// A term's references include its declaration in the ontology (the name in the
/// `Declaration` axiom) when the declaration is asked for, and can be asked for from there.
#[test]
fn references_of_a_term_include_its_ontology_declaration() {
    let (path, text) = file("risks.drkl");
    let ofn_path = starter_root().join("ontology/starter.ofn");
    let ofn = std::fs::read_to_string(&ofn_path).unwrap();
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let in_ofn = |refs: &[lsp::Location]| -> Vec<lsp::Location> {
        refs.iter()
            .filter(|l| l.uri == uri(&ofn_path))
            .cloned()
            .collect()
    };
    let refs = references_at(&mut c, &path, &text, "HardBraking(lead", 1, true);
    let decl = in_ofn(&refs);
    assert_eq!(decl.len(), 1, "{refs:#?}");
    assert_eq!(covered(&ofn, &decl[0].range), "HardBraking");
    let decl_line = ofn.lines().nth(decl[0].range.start.line as usize).unwrap();
    assert!(decl_line.starts_with("Declaration(Class("), "{decl_line}");
    // Every rule file's uses are there too: events.drkl concludes it, risks.drkl uses it.
    let events = starter_root().join("rules/events.drkl");
    assert!(refs.iter().any(|l| l.uri == uri(&events)), "{refs:#?}");
    assert!(refs.iter().any(|l| l.uri == uri(&path)), "{refs:#?}");
    // Go to definition lands on the same name.
    let def: Option<lsp::GotoDefinitionResponse> =
        c.result::<lsp::request::GotoDefinition>(lsp::GotoDefinitionParams {
            text_document_position_params: pos_params(&path, &text, "HardBraking(lead", 1),
            work_done_progress_params: Default::default(),
            partial_result_params: Default::default(),
        });
    assert_eq!(
        def,
        Some(lsp::GotoDefinitionResponse::Scalar(decl[0].clone()))
    );

    let without = references_at(&mut c, &path, &text, "HardBraking(lead", 1, false);
    assert!(in_ofn(&without).is_empty(), "{without:#?}");
    assert_eq!(without.len(), refs.len() - 1);

    // Asked on the declaration in the ontology file: the same locations.
    c.open(&ofn_path, &ofn);
    let from_ofn = references_at(
        &mut c,
        &ofn_path,
        &ofn,
        "Declaration(Class(drkg:HardBraking",
        "Declaration(Class(drkg:".len() + 2,
        true,
    );
    let key = |l: &lsp::Location| (l.uri.to_string(), l.range.start, l.range.end);
    let mut a: Vec<_> = refs.iter().map(key).collect();
    let mut b: Vec<_> = from_ofn.iter().map(key).collect();
    a.sort();
    b.sort();
    assert_eq!(a, b);
    c.shutdown();
}

/// Hovering an individual of a test shows what the test asserts about it.
#[test]
fn hover_on_a_test_individual_shows_its_classes_and_facts() {
    let (path, text) = file("risks.drkl");
    let mut c = Client::start(&starter_root());
    c.open(&path, &text);
    let first_test = text.find("test lead_hard_braking_fires").unwrap();
    let at = |needle: &str, delta: usize| {
        let offset = first_test + text[first_test..].find(needle).unwrap();
        // Not `pos_params`, which finds the first match: the rules use the names too.
        let offset = offset + delta;
        let line = text[..offset].matches('\n').count() as u32;
        let col = (offset - text[..offset].rfind('\n').map_or(0, |i| i + 1)) as u32;
        lsp::TextDocumentPositionParams {
            text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
            position: lsp::Position::new(line, col),
        }
    };
    let decl = hover_text(&mut c, at("car1: Car", 1)).expect("a hover on the declaration");
    assert!(
        decl.starts_with("**car1** — individual of test `lead_hard_braking_fires`: `Car`"),
        "{decl}"
    );
    assert!(decl.contains("subclass of Vehicle"), "{decl}");
    for fact in [
        "car1 @ f0 { speed = 9 m/s, acceleration = -5 m/s^2 }",
        "ahead_in_lane(car1 @ f0, ego @ f0)",
    ] {
        assert!(decl.contains(&format!("`{fact}`")), "{fact} in {decl}");
    }
    assert!(
        decl.contains("`expect poses_risk_to(car1, ego) by lead_hard_braking`"),
        "{decl}"
    );
    assert!(
        !decl.contains("speed = 15 m/s"),
        "ego's data is not car1's: {decl}"
    );
    // A use (in a state term) shows the same; a frame individual too.
    let used = hover_text(&mut c, at("ahead_in_lane(car1", "ahead_in_lane(".len())).unwrap();
    assert_eq!(used, decl);
    let frame = hover_text(&mut c, at("f_1: Frame", 0)).unwrap();
    assert!(
        frame.contains("`Frame`") && frame.contains("`next_frame(f_1, f0)`"),
        "{frame}"
    );
    c.shutdown();
}

/// Inside a `describe` template whose string is not closed yet (the rule does not parse),
/// completion offers the rule's variables: names after `{`, whole `{name}`s elsewhere.
#[test]
fn completion_inside_an_unclosed_describe_string_offers_the_rules_variables() {
    let (path, text) = file("risks.drkl");
    let template =
        "describe \"{lead} ahead of {ego} brakes hard; time headway {thw} is under 2 s\"";
    let mut c = Client::start(&starter_root());
    let complete = |c: &mut Client, edited: &str, needle: &str| -> Vec<lsp::CompletionItem> {
        let r: Option<lsp::CompletionResponse> =
            c.result::<lsp::request::Completion>(lsp::CompletionParams {
                text_document_position: pos_params(&path, edited, needle, needle.len()),
                work_done_progress_params: Default::default(),
                partial_result_params: Default::default(),
                context: None,
            });
        match r.unwrap() {
            lsp::CompletionResponse::Array(items) => items,
            lsp::CompletionResponse::List(l) => l.items,
        }
    };
    let edited = text.replacen(template, "describe \"{lead} ahead of {", 1);
    c.open(&path, &edited);
    // The first list is the one published at start, for the file on disk.
    assert!(c.diagnostics_for(&path).is_empty());
    let diags = c.diagnostics_for(&path);
    assert!(
        diags
            .iter()
            .any(|d| d.code == Some(lsp::NumberOrString::String("E0001".into()))),
        "the rule does not parse: {diags:#?}"
    );
    let items = complete(&mut c, &edited, "describe \"{lead} ahead of {");
    let labels: Vec<&str> = items.iter().map(|i| i.label.as_str()).collect();
    for want in ["ego", "lead", "now", "thw"] {
        assert!(labels.contains(&want), "{want} in {labels:?}");
    }
    assert_eq!(labels.len(), 4, "only the rule's variables: {labels:?}");
    let ego = items.iter().find(|i| i.label == "ego").unwrap();
    assert_eq!(ego.detail.as_deref(), Some("EgoVehicle"));

    // Outside a placeholder: whole placeholders.
    let edited = text.replacen(template, "describe \"{lead} ahead of ", 1);
    c.change(&path, 2, &edited);
    let items = complete(&mut c, &edited, "describe \"{lead} ahead of ");
    let labels: Vec<&str> = items.iter().map(|i| i.label.as_str()).collect();
    assert!(
        labels.contains(&"{ego}") && labels.contains(&"{thw}"),
        "{labels:?}"
    );
    let ego = items.iter().find(|i| i.label == "{ego}").unwrap();
    assert_eq!(ego.insert_text.as_deref(), Some("{ego}"));
    // The next rule's variables are not this one's.
    assert!(
        !labels.contains(&"{light}") && !labels.contains(&"{decel}"),
        "{labels:?}"
    );
    c.shutdown();
}

/// A document with CRLF line ends is formatted with CRLF line ends.
#[test]
fn formatting_keeps_crlf_line_ends() {
    let (path, text) = file("events.drkl");
    let messy = text.replacen("    a: TrafficParticipant", "  a:TrafficParticipant", 1);
    let crlf = messy.replace('\n', "\r\n");
    let mut c = Client::start(&starter_root());
    c.open(&path, &crlf);
    let format = |c: &mut Client| -> Vec<lsp::TextEdit> {
        let edits: Option<Vec<lsp::TextEdit>> =
            c.result::<lsp::request::Formatting>(lsp::DocumentFormattingParams {
                text_document: lsp::TextDocumentIdentifier::new(uri(&path)),
                options: Default::default(),
                work_done_progress_params: Default::default(),
            });
        edits.expect("edits")
    };
    let edits = format(&mut c);
    assert_eq!(edits.len(), 1);
    let want = drklc::fmt::format_source(&messy)
        .unwrap()
        .replace('\n', "\r\n");
    assert_eq!(edits[0].new_text, want);
    assert_eq!(
        edits[0].new_text.matches('\n').count(),
        edits[0].new_text.matches("\r\n").count(),
        "every line ends in CRLF"
    );
    // The edit covers the whole CRLF document.
    let lines = crlf.matches('\n').count() as u32;
    assert_eq!(edits[0].range.end, lsp::Position::new(lines, 0));
    // Formatted already (in CRLF): nothing to do. LF documents stay LF.
    c.change(&path, 2, &want);
    assert!(format(&mut c).is_empty());
    c.change(&path, 3, &messy);
    let edits = format(&mut c);
    assert!(!edits[0].new_text.contains('\r'));
    c.shutdown();
}
