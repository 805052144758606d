//! Evidence extraction and the prompt on a real adapter run: the minimal scene (a car ahead
//! of the ego braking at −4 m/s²) through a small rule base in the IR's text form, evaluated
//! by the reference interpreter with full provenance.

use drkl_evidence::prompt::{self, Mode};
use drkl_evidence::{extract, Context, ExtractOptions, Naming};
use drkl_ir::closure::{Engine, ProvenanceLevel};
use drkl_ir::interp::Interpreter;
use drkl_ir::{RuleBase, RuleKind, TemplatePart, VarId};
use drkl_scene::adapter::{scene_facts, AdapterConfig};

const SCENE: &str = include_str!("../../scene/tests/fixtures/minimal.json");

const RULES: &str = r#"
class EgoVehicle Car Vehicle HardBraking CurrentFrame Frame
object has_state at_frame poses_risk_to directly_ahead_of in_lane
data acceleration speed gap_to_lead
rule car_is_vehicle: Car(?x) => Vehicle(?x)
rule hard_braking: acceleration(?s, ?a), ?a < -3.0 => HardBraking(?s)
rule lead_hard_braking: EgoVehicle(?e), Vehicle(?x), CurrentFrame(?f), has_state(?x, ?s), at_frame(?s, ?f), has_state(?e, ?t), at_frame(?t, ?f), directly_ahead_of(?s, ?t), HardBraking(?s), acceleration(?s, ?a), gap_to_lead(?t, ?g), ?g < 30.0 => poses_risk_to(?x, ?e)
"#;

fn var(rb: &RuleBase, rule: usize, name: &str) -> TemplatePart {
    let i = rb.rules[rule]
        .vars
        .iter()
        .position(|v| v.name == name)
        .unwrap();
    TemplatePart::Var(VarId(i as u32))
}

fn rule_base() -> RuleBase {
    let mut rb = drkl_ir::text::parse_rule_base(RULES).unwrap();
    // The subclass rule stands for an ontology axiom, as the compiler lowers SubClassOf.
    rb.rules[0].kind = RuleKind::Axiom;
    rb.rules[1].kind = RuleKind::Event;
    let risk = 2;
    assert_eq!(rb.rules[risk].kind, RuleKind::Risk);
    rb.rules[risk].meta.risk_type = Some("lead_vehicle_braking_risk".into());
    rb.rules[risk].meta.category = Some("vehicle_interaction".into());
    rb.rules[risk].meta.doc =
        Some("The vehicle ahead brakes hard while the ego follows closely.".into());
    let unit_of_a = rb.rules[risk]
        .vars
        .iter()
        .position(|v| v.name == "a")
        .unwrap();
    rb.rules[risk].vars[unit_of_a].unit = Some("m/s^2".into());
    rb.rules[risk].meta.describe = Some(vec![
        var(&rb, risk, "x"),
        TemplatePart::Text(" ahead of ".into()),
        var(&rb, risk, "e"),
        TemplatePart::Text(" brakes hard (".into()),
        var(&rb, risk, "a"),
        TemplatePart::Text(") at a gap of ".into()),
        var(&rb, risk, "g"),
        TemplatePart::Text(" m".into()),
    ]);
    rb
}

fn run() -> (RuleBase, drkl_evidence::Evidence, Context) {
    let rb = rule_base();
    let scene = drkl_scene::parse_scene(SCENE, "minimal.json").unwrap();
    let facts = scene_facts(&scene, &AdapterConfig::default(), "minimal.json").unwrap();
    let (ir, _missing) = facts.to_ir(&rb);
    let mut it = Interpreter::new(&rb).unwrap();
    for f in &ir {
        it.insert_fact(f).unwrap();
    }
    let closure = it.run(ProvenanceLevel::Full);
    let z = extract(
        &rb,
        &closure,
        &Naming::from_facts(&facts),
        &scene.id,
        &ExtractOptions::default(),
    );
    let ctx = Context::new(&scene, &facts);
    (rb, z, ctx)
}

#[test]
fn risks_carry_type_category_rendered_description_and_chain() {
    let (_, z, _) = run();
    assert_eq!(z.risks.len(), 1, "{z:#?}");
    let r = &z.risks[0];
    assert_eq!((r.source.as_str(), r.target.as_str()), ("car_7", "ego"));
    assert_eq!(r.risk_type, "lead_vehicle_braking_risk");
    assert_eq!(r.category, "vehicle_interaction");
    assert_eq!(
        r.description,
        "car 7 ahead of ego brakes hard (-4.00 m/s^2) at a gap of 19.75 m"
    );
    // Premises first; the axiom rule car_is_vehicle is ontology, not part of the chain.
    assert_eq!(r.chain, ["hard_braking", "lead_hard_braking"]);
}

#[test]
fn events_are_current_frame_event_classes_only() {
    let (_, z, _) = run();
    // car 7 brakes hard at f0 and f_1 (forward difference), but only f0 is the current frame;
    // Vehicle(car_7) comes from an axiom, not an event rule.
    let got: Vec<(&str, &str)> = z.events.iter().map(|e| (&*e.entity, &*e.event)).collect();
    assert_eq!(got, [("car_7", "HardBraking")]);
    assert_eq!(&*z.events[0].label, "hard braking");
    assert_eq!(z.events[0].frame.as_deref(), Some("f0"));
}

#[test]
fn evidence_json_and_text() {
    let (_, z, _) = run();
    insta::assert_snapshot!(serde_json::to_string_pretty(&z).unwrap());
    insta::assert_snapshot!(drkl_evidence::to_text(&z));
}

#[test]
fn prompts_in_every_mode() {
    let (rb, z, ctx) = run();
    let mut all = String::new();
    for mode in Mode::ALL {
        let retrieved = vec!["lead_hard_braking".to_string(), "hard_braking".to_string()];
        let p = prompt::prompt(
            prompt::TEMPLATE_V1,
            mode,
            &rb,
            &ctx,
            &z,
            &retrieved,
            "ANSWER FORMAT",
            "UNUSED BY V1",
        )
        .unwrap();
        assert!(!p.contains("{{"), "{p}");
        all.push_str(&format!("===== mode {} =====\n{p}", mode.as_str()));
    }
    insta::assert_snapshot!(all);
}

#[test]
fn modes_differ_in_what_they_carry() {
    let (rb, z, ctx) = run();
    let p = |m| prompt::prompt(prompt::TEMPLATE_V1, m, &rb, &ctx, &z, &[], "", "").unwrap();
    assert!(!p(Mode::None).contains("car 7"));
    assert!(
        p(Mode::Inferred).contains("car 7 poses a risk to ego")
            && !p(Mode::Inferred).contains("19.75")
    );
    assert!(
        p(Mode::Descriptions).contains("brakes hard while the ego follows")
            && !p(Mode::Descriptions).contains("car 7")
    );
    assert!(p(Mode::Both).contains("19.75 m"));
}

#[test]
fn template_errors_are_reported() {
    let (rb, z, ctx) = run();
    let bad = prompt::prompt(
        "{{context}} {{#evidence}} {{evidence}}",
        Mode::Both,
        &rb,
        &ctx,
        &z,
        &[],
        "",
        "",
    );
    assert!(bad.unwrap_err().contains("not closed"));
    let unknown = prompt::prompt(
        "{{context}} {{weather}}",
        Mode::None,
        &rb,
        &ctx,
        &z,
        &[],
        "",
        "",
    );
    assert!(unknown.unwrap_err().contains("{{weather}}"));
    let retrieved = prompt::prompt(
        prompt::TEMPLATE_V1,
        Mode::Retrieved,
        &rb,
        &ctx,
        &z,
        &["nope".into()],
        "",
        "",
    );
    assert!(retrieved.unwrap_err().contains("`nope`"));
}

/// A template is checked before it is filled: empty, a required placeholder missing or only
/// inside the evidence block, an unknown or unterminated tag, a stray block end; each error
/// says where and what to do.
#[test]
fn templates_are_checked_before_filling() {
    use prompt::{Template, TemplateError};
    let ok =
        "{{context}}\n{{#evidence}}{{evidence_title}}: {{evidence}}{{/evidence}}\n{{instructions}}";
    Template::parse(ok).unwrap();
    Template::parse(prompt::TEMPLATE_V1).unwrap();
    // `{{evidence}}` may stand outside a block (its text is empty in mode none).
    Template::parse("{{context}} {{evidence}} {{instructions}}").unwrap();
    let err = |t: &str| Template::parse(t).unwrap_err();
    assert_eq!(err(""), TemplateError::Empty);
    assert_eq!(err(" \n\t\n"), TemplateError::Empty);
    assert!(matches!(
        err("{{context}} {{evidence}}"),
        TemplateError::Missing {
            name: "instructions",
            ..
        }
    ));
    assert!(matches!(
        err("{{evidence}} {{instructions}}"),
        TemplateError::Missing {
            name: "context",
            ..
        }
    ));
    assert!(matches!(
        err("{{context}} {{instructions}}"),
        TemplateError::Missing {
            name: "evidence",
            ..
        }
    ));
    assert_eq!(
        err("{{context}}\n  {{weather}} {{evidence}} {{instructions}}"),
        TemplateError::Unknown {
            line: 2,
            column: 3,
            name: "weather".into()
        }
    );
    // Placeholders are spelt exactly.
    assert!(matches!(
        err("{{ context }} {{evidence}} {{instructions}}"),
        TemplateError::Unknown { .. }
    ));
    assert_eq!(
        err("{{context}} {{evidence}}\n{{instructions"),
        TemplateError::Unterminated { line: 2, column: 1 }
    );
    assert_eq!(
        err("{{context}} {{evidence}} {{instructions}} {{/evidence}}"),
        TemplateError::Unopened {
            line: 1,
            column: 43
        }
    );
    assert_eq!(
        err("{{context}} {{#evidence}}{{#evidence}}"),
        TemplateError::Nested {
            line: 1,
            column: 26
        }
    );
    assert_eq!(
        err("{{context}} {{#evidence}}{{evidence}}{{instructions}}{{/evidence}}"),
        TemplateError::InBlock {
            line: 1,
            column: 38,
            name: "instructions"
        }
    );
    let text = err("{{context}} {{evidence}}").to_string();
    assert!(
        text.starts_with("no {{instructions}} placeholder: ")
            && text.contains("add {{instructions}}"),
        "{text}"
    );
    let text = err("x {{foo}} y").to_string();
    assert!(
        text.starts_with("line 1, column 3: unknown placeholder `{{foo}}`")
            && text.contains("{{visual_input}}"),
        "{text}"
    );
    // The messages point at the default template, which has every placeholder.
    for e in [err(""), err("{{context}} {{evidence}}")] {
        let text = e.to_string();
        assert!(
            text.contains("(runtime/evidence/templates/prompt-v2.txt"),
            "{text}"
        );
        assert!(!text.contains("prompt-v1"), "{text}");
    }
    Template::parse(prompt::TEMPLATE_V2).unwrap();
    // {{visual_input}} is optional (v1 has none), and may stand anywhere.
    Template::parse("{{visual_input}} {{context}} {{evidence}} {{instructions}}").unwrap();
    Template::parse(
        "{{context}} {{#evidence}}{{visual_input}}{{evidence}}{{/evidence}} {{instructions}}",
    )
    .unwrap();
}

/// The texts filled in are not read as tags: a rule description with `{{` in it stays as it
/// is, and the template's comments and block markers go.
#[test]
fn filled_texts_are_not_read_for_tags() {
    let t = prompt::Template::parse(
        "{{! a comment }}\nC: {{context}}\n{{#evidence}}E: {{evidence}}\n{{/evidence}}I: {{instructions}}\n",
    )
    .unwrap();
    assert_eq!(
        t.fill("{{evidence}}", Some(("t", "{{x}}")), "fmt\n", "{{context}}"),
        "C: {{evidence}}\nE: {{x}}\nI: fmt\n"
    );
    assert_eq!(t.fill("c", None, "fmt", ""), "C: c\nI: fmt\n");
    let v =
        prompt::Template::parse("V: {{visual_input}}\n{{context}} {{evidence}} {{instructions}}")
            .unwrap();
    assert_eq!(
        v.fill("c", None, "i", "You see {{evidence}}.\n"),
        "V: You see {{evidence}}.\nc  i\n"
    );
}

/// The visual-input sentence of prompt-v1, as prompt-v2 gets it when the VLM is sent what v1
/// says it is.
const V1_SENTENCE: &str =
    "You see the current front-camera frame and four earlier frames sampled at 2 Hz.";

/// prompt-v1 stays as it was, byte for byte; prompt-v2 is v1 with the visual-input sentence
/// filled in: given v1's sentence, it makes v1's prompt in every mode.
#[test]
fn prompt_v2_is_v1_with_the_visual_input_filled_in() {
    use prompt::{PromptVersion, Template};
    let v1_line = format!("You are the decision module of an automated vehicle. {V1_SENTENCE}\n");
    assert!(prompt::TEMPLATE_V1.contains(&v1_line));
    assert!(!prompt::TEMPLATE_V1.contains("{{visual_input}}"));
    let v2_line = "You are the decision module of an automated vehicle. {{visual_input}}\n";
    assert!(prompt::TEMPLATE_V2.contains(v2_line));
    // The texts after the comment are the same but for that line.
    let body = |t: &str| t[t.find("}}\n").unwrap() + 3..].to_string();
    assert_eq!(
        body(prompt::TEMPLATE_V1).replace(&v1_line, ""),
        body(prompt::TEMPLATE_V2).replace(v2_line, "")
    );
    assert!(Template::parse(prompt::TEMPLATE_V2)
        .unwrap()
        .describes_visual_input());
    assert!(!Template::parse(prompt::TEMPLATE_V1)
        .unwrap()
        .describes_visual_input());

    let (rb, z, ctx) = run();
    let retrieved = vec!["lead_hard_braking".to_string()];
    for mode in Mode::ALL {
        let make = |v: PromptVersion, visual: &str| {
            prompt::prompt(v.text(), mode, &rb, &ctx, &z, &retrieved, "FMT", visual).unwrap()
        };
        let v1 = make(PromptVersion::V1, "ignored");
        assert_eq!(make(PromptVersion::V2, V1_SENTENCE), v1, "mode {mode:?}");
        assert_eq!(
            make(PromptVersion::V1, "other"),
            v1,
            "v1 ignores the visual input"
        );
        let v2 = make(PromptVersion::V2, "You see one image.");
        assert!(v2.starts_with(
            "You are the decision module of an automated vehicle. You see one image.\n"
        ));
    }
    // The versions' names, as records carry them; the default is v2.
    assert_eq!(prompt::TEMPLATE_VERSION, "prompt-v2");
    assert_eq!(PromptVersion::DEFAULT, PromptVersion::V2);
    assert_eq!(PromptVersion::parse("v1"), Some(PromptVersion::V1));
    assert_eq!(PromptVersion::parse("prompt-v2"), Some(PromptVersion::V2));
    assert_eq!(PromptVersion::parse("v3"), None);
    assert_eq!(
        serde_json::to_string(&PromptVersion::V1).unwrap(),
        "\"prompt-v1\""
    );
}
