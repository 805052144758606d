//! The prompt template T(c_s, Z_s): a versioned text file with placeholders, filled in one of
//! the paper's evidence modes (none, inferred results, rule descriptions, both) or with a list
//! of retrieved rules (the retrieval baselines).

use crate::evidence::{words, Evidence};
use drkl_ir::{RuleBase, RuleKind, TemplatePart};
use drkl_scene::adapter::facts::SceneFacts;
use drkl_scene::{Category, RouteCommand, Scene};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write;

/// Template version 1 (`prompt-v1`), the text the paper's template had: it says the VLM sees
/// "the current front-camera frame and four earlier frames sampled at 2 Hz" whatever is sent.
/// Kept byte for byte so that its prompts can be made again (`--prompt-version v1`).
pub const TEMPLATE_V1: &str = include_str!("../templates/prompt-v1.txt");
/// Template version 2 (`prompt-v2`, the default): version 1 with the visual-input sentence
/// filled from what is actually sent (`{{visual_input}}`).
pub const TEMPLATE_V2: &str = include_str!("../templates/prompt-v2.txt");
/// The name of the default template's version ([`PromptVersion::DEFAULT`]), as records carry it.
pub const TEMPLATE_VERSION: &str = PromptVersion::DEFAULT.as_str();
/// Where the default template lies in the repository (the error messages point at it).
pub const DEFAULT_TEMPLATE_FILE: &str = PromptVersion::DEFAULT.file();

/// The built-in templates. Each prompt is made by one; its [`PromptVersion::as_str`] names it
/// in what `drkl decide` prints and records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PromptVersion {
    /// `prompt-v1`: the fixed sentence "the current front-camera frame and four earlier frames
    /// sampled at 2 Hz", whatever the VLM is sent.
    #[serde(rename = "prompt-v1")]
    V1,
    /// `prompt-v2`: the visual-input sentence says what the VLM is sent.
    #[serde(rename = "prompt-v2")]
    V2,
}

impl PromptVersion {
    pub const ALL: [PromptVersion; 2] = [PromptVersion::V1, PromptVersion::V2];
    /// The version the commands use unless told otherwise.
    pub const DEFAULT: PromptVersion = PromptVersion::V2;

    /// `prompt-v1`, `prompt-v2`.
    pub const fn as_str(self) -> &'static str {
        match self {
            PromptVersion::V1 => "prompt-v1",
            PromptVersion::V2 => "prompt-v2",
        }
    }

    /// The template's text.
    pub const fn text(self) -> &'static str {
        match self {
            PromptVersion::V1 => TEMPLATE_V1,
            PromptVersion::V2 => TEMPLATE_V2,
        }
    }

    /// The template's file in the repository.
    pub const fn file(self) -> &'static str {
        match self {
            PromptVersion::V1 => "runtime/evidence/templates/prompt-v1.txt",
            PromptVersion::V2 => "runtime/evidence/templates/prompt-v2.txt",
        }
    }

    /// Reads `prompt-v1`, `v1`, `prompt-v2` or `v2`.
    pub fn parse(s: &str) -> Option<PromptVersion> {
        PromptVersion::ALL
            .into_iter()
            .find(|v| v.as_str() == s || v.as_str().strip_prefix("prompt-") == Some(s))
    }
}

/// What risk information the prompt carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// No risk evidence.
    None,
    /// Recognised events and bound risk relations (source, target, type, category).
    Inferred,
    /// The activated risk rules' general descriptions, without scene bindings.
    Descriptions,
    /// Both: bound relations with their rendered descriptions.
    Both,
    /// Rules chosen by a retrieval baseline, listed with their descriptions.
    Retrieved,
}

impl Mode {
    pub const ALL: [Mode; 5] = [
        Mode::None,
        Mode::Inferred,
        Mode::Descriptions,
        Mode::Both,
        Mode::Retrieved,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            Mode::None => "none",
            Mode::Inferred => "inferred",
            Mode::Descriptions => "descriptions",
            Mode::Both => "both",
            Mode::Retrieved => "retrieved",
        }
    }

    pub fn parse(s: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.as_str() == s)
    }
}

/// The ego and scene context c_s, measured from the scene and the adapter's facts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Context {
    pub ego_speed: f64,
    pub ego_acceleration: Option<f64>,
    pub speed_limit: Option<f64>,
    pub route_command: Option<String>,
    pub in_intersection: bool,
    /// Participants within 50 m of the ego, by kind.
    pub nearby: BTreeMap<String, usize>,
    pub traffic_light: Option<String>,
}

impl Context {
    pub fn new(scene: &Scene, facts: &SceneFacts) -> Self {
        let now = scene
            .ego
            .states
            .iter()
            .find(|s| s.frame == scene.current_frame);
        let pos = now.map_or([0.0, 0.0], |s| s.position);
        let mut nearby = BTreeMap::new();
        for a in &scene.agents {
            if let Some(st) = a.states.iter().find(|s| s.frame == scene.current_frame) {
                if (st.position[0] - pos[0]).hypot(st.position[1] - pos[1]) <= 50.0 {
                    *nearby
                        .entry(kind_words(a.category).to_string())
                        .or_insert(0) += 1;
                }
            }
        }
        let ego_state = "ego_at_f0";
        let lane = facts.facts.iter().find_map(|f| match (&f.args[..], f.pred) {
            ([drkl_scene::adapter::facts::Arg::Ind(s), drkl_scene::adapter::facts::Arg::Ind(l)], "in_lane") if s == ego_state => Some(l.clone()),
            _ => None,
        });
        let light = facts.facts.iter().find_map(|f| match (&f.args[..], f.pred) {
            ([drkl_scene::adapter::facts::Arg::Ind(s), drkl_scene::adapter::facts::Arg::Ind(c)], "light_colour") if s.ends_with("_at_f0") => Some(c.clone()),
            _ => None,
        });
        Context {
            ego_speed: now.map_or(0.0, |s| s.speed()),
            ego_acceleration: facts.value("acceleration", ego_state),
            speed_limit: lane.as_deref().and_then(|l| facts.value("speed_limit", l)),
            route_command: scene.route.as_ref().map(|r| command_words(r.command).to_string()),
            in_intersection: facts.facts.iter().any(|f| f.pred == "in_intersection" && matches!(&f.args[0], drkl_scene::adapter::facts::Arg::Ind(s) if s == ego_state)),
            nearby,
            traffic_light: light,
        }
    }

    /// The context as prompt lines.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = write!(
            s,
            "- ego speed {:.1} m/s ({:.0} km/h)",
            self.ego_speed,
            self.ego_speed * 3.6
        );
        if let Some(a) = self.ego_acceleration {
            let _ = write!(s, ", acceleration {a:.1} m/s^2");
        }
        s.push('\n');
        if let Some(v) = self.speed_limit {
            let _ = writeln!(s, "- speed limit {:.1} m/s ({:.0} km/h)", v, v * 3.6);
        }
        if let Some(c) = &self.route_command {
            let _ = writeln!(s, "- navigation command: {c}");
        }
        if self.in_intersection {
            s.push_str("- the ego is inside an intersection\n");
        }
        if let Some(c) = &self.traffic_light {
            let _ = writeln!(s, "- traffic light state: {c}");
        }
        if self.nearby.is_empty() {
            s.push_str("- no other traffic participant within 50 m\n");
        } else {
            let parts: Vec<String> = self
                .nearby
                .iter()
                .map(|(k, n)| format!("{n} {k}"))
                .collect();
            let _ = writeln!(s, "- within 50 m: {}", parts.join(", "));
        }
        s.trim_end().to_string()
    }
}

fn kind_words(c: Category) -> &'static str {
    match c {
        Category::Car => "car(s)",
        Category::Truck => "truck(s)",
        Category::Bus => "bus(es)",
        Category::Motorcycle => "motorcycle(s)",
        Category::Bicycle => "cyclist(s)",
        Category::Pedestrian => "pedestrian(s)",
        Category::Vehicle => "vehicle(s)",
        Category::Animal => "animal(s)",
        _ => "static obstacle(s)",
    }
}

fn command_words(c: RouteCommand) -> &'static str {
    match c {
        RouteCommand::FollowLane => "follow the lane",
        RouteCommand::GoStraight => "go straight",
        RouteCommand::TurnLeft => "turn left",
        RouteCommand::TurnRight => "turn right",
        RouteCommand::ChangeLaneLeft => "change to the left lane",
        RouteCommand::ChangeLaneRight => "change to the right lane",
        RouteCommand::Stop => "stop",
    }
}

/// A rule's general description (no scene bindings): its doc comment, else its template with
/// placeholders shown by variable name.
pub fn rule_description(rb: &RuleBase, rule: drkl_ir::RuleId) -> String {
    let r = rb.rule(rule);
    if let Some(doc) = &r.meta.doc {
        return doc.trim().to_string();
    }
    match &r.meta.describe {
        Some(parts) => parts
            .iter()
            .map(|p| match p {
                TemplatePart::Text(t) => t.clone(),
                TemplatePart::Var(v) => format!("<{}>", r.vars[v.0 as usize].name),
            })
            .collect(),
        None => words(&r.name),
    }
}

/// The evidence text of a mode; `None` when the mode supplies none.
pub fn evidence_text(
    mode: Mode,
    rb: &RuleBase,
    z: &Evidence,
    retrieved: &[String],
) -> Result<Option<String>, String> {
    let mut s = String::new();
    let events = |s: &mut String| {
        if z.events.is_empty() {
            s.push_str("Recognised events: none\n");
        } else {
            s.push_str("Recognised events:\n");
            for e in &z.events {
                let _ = writeln!(s, "- {}: {}", e.entity_name, e.label);
            }
        }
    };
    let risk_head = |r: &crate::evidence::Risk| {
        format!(
            "{} poses a risk to {} ({}; {})",
            r.source_name,
            r.target_name,
            words(&r.risk_type),
            words(&r.category)
        )
    };
    match mode {
        Mode::None => return Ok(None),
        Mode::Inferred => {
            events(&mut s);
            if z.risks.is_empty() {
                s.push_str("Risk relations: none\n");
            } else {
                s.push_str("Risk relations:\n");
                for r in dedup_relations(z) {
                    let _ = writeln!(s, "- {}", risk_head(r));
                }
            }
        }
        Mode::Descriptions => {
            let mut rules: Vec<&str> = z.risks.iter().map(|r| r.rule.as_str()).collect();
            rules.sort();
            rules.dedup();
            if rules.is_empty() {
                s.push_str("No risk rule applies to this scene.\n");
            }
            for name in rules {
                let id = rb
                    .rule_by_name(name)
                    .ok_or_else(|| format!("unknown rule `{name}`"))?;
                let _ = writeln!(s, "- {}", rule_description(rb, id));
            }
        }
        Mode::Both => {
            events(&mut s);
            if z.risks.is_empty() {
                s.push_str("Risk relations: none\n");
            } else {
                s.push_str("Risk relations, each with the rule that establishes it:\n");
                for r in &z.risks {
                    let _ = writeln!(s, "- {}: {}", risk_head(r), r.description);
                }
            }
        }
        Mode::Retrieved => {
            if retrieved.is_empty() {
                s.push_str("No rule was retrieved.\n");
            }
            for name in retrieved {
                let id = rb
                    .rule_by_name(name)
                    .ok_or_else(|| format!("retrieved rule `{name}` is not in the rule base"))?;
                let r = rb.rule(id);
                let tag = match (r.kind, &r.meta.risk_type) {
                    (RuleKind::Risk, Some(t)) => format!(" [{}]", words(t)),
                    _ => String::new(),
                };
                let _ = writeln!(s, "- {}{tag}", rule_description(rb, id));
            }
        }
    }
    Ok(Some(s.trim_end().to_string()))
}

/// One line per (source, target, risk type) for the inferred mode, which carries no rules.
fn dedup_relations(z: &Evidence) -> Vec<&crate::evidence::Risk> {
    let mut seen = std::collections::BTreeSet::new();
    z.risks
        .iter()
        .filter(|r| seen.insert((&r.source, &r.target, &r.risk_type)))
        .collect()
}

fn evidence_title(mode: Mode) -> &'static str {
    match mode {
        Mode::Inferred => "Scene-grounded risk evidence (inferred events and risk relations)",
        Mode::Descriptions => "Descriptions of the risk rules that apply to this scene",
        Mode::Both => "Scene-grounded risk evidence",
        Mode::Retrieved => "Retrieved risk rules (not checked against the scene)",
        Mode::None => "",
    }
}

/// The placeholders of the template format, each replaced by its text: the context c_s, the
/// evidence block's title and text, the answer-format instructions, and the sentence that says
/// what images the VLM is sent (`drkl_vlm::request::VisualInput::describe`).
pub const PLACEHOLDERS: [&str; 5] = [
    "context",
    "evidence_title",
    "evidence",
    "instructions",
    "visual_input",
];

/// The placeholders every template must have: without one of them the prompt would silently
/// lack the scene context, the risk evidence, or the answer format the VLM's answer is parsed
/// in. `{{evidence_title}}`, `{{visual_input}}` and the `{{#evidence}}…{{/evidence}}` block are
/// optional (`prompt-v2` has `{{visual_input}}`; a template without it describes the visual
/// input in its own words, or not at all).
pub const REQUIRED_PLACEHOLDERS: [&str; 3] = ["context", "evidence", "instructions"];

/// What is wrong with a template, with the line and column (1-based) of the tag at fault.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TemplateError {
    #[error("the template is empty; start from the built-in one ({file}), which has every placeholder", file = DEFAULT_TEMPLATE_FILE)]
    Empty,
    #[error("line {line}, column {column}: `{{{{` opens a tag that no `}}}}` closes; close it, e.g. `{{{{context}}}}`")]
    Unterminated { line: usize, column: usize },
    #[error("line {line}, column {column}: unknown placeholder `{{{{{name}}}}}`; the template format has {{{{context}}}}, {{{{evidence_title}}}}, {{{{evidence}}}}, {{{{instructions}}}}, {{{{visual_input}}}}, the block {{{{#evidence}}}}…{{{{/evidence}}}} and comments {{{{! … }}}}")]
    Unknown {
        line: usize,
        column: usize,
        name: String,
    },
    #[error("line {line}, column {column}: the prompt template's {{{{#evidence}}}} block is not closed; end it with {{{{/evidence}}}}")]
    Unclosed { line: usize, column: usize },
    #[error("line {line}, column {column}: {{{{#evidence}}}} inside the {{{{#evidence}}}} block; blocks do not nest")]
    Nested { line: usize, column: usize },
    #[error(
        "line {line}, column {column}: {{{{/evidence}}}} without a {{{{#evidence}}}} before it"
    )]
    Unopened { line: usize, column: usize },
    #[error("no {{{{{name}}}}} placeholder: {why}; add {{{{{name}}}}} where it goes ({file} shows every placeholder)", file = DEFAULT_TEMPLATE_FILE)]
    Missing {
        name: &'static str,
        why: &'static str,
    },
    #[error("line {line}, column {column}: {{{{{name}}}}} is inside the {{{{#evidence}}}} block, which mode none drops, and the prompt would then lack it; move it out of the block")]
    InBlock {
        line: usize,
        column: usize,
        name: &'static str,
    },
}

/// One piece of a parsed template.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Part {
    Text(String),
    /// An index into [`PLACEHOLDERS`].
    Placeholder(usize),
    /// The `{{#evidence}}…{{/evidence}}` block: kept only when there is evidence.
    Evidence(Vec<Part>),
}

/// A checked prompt template: every tag known, the evidence block closed, the required
/// placeholders present. [`Template::parse`] says what is wrong, and where, otherwise.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Template {
    parts: Vec<Part>,
}

impl Template {
    /// Reads a template. `{{! ...}}` comments (up to the first closing `}}`, with the line
    /// break right after it) are dropped; `{{#evidence}}…{{/evidence}}` blocks are kept only
    /// when the mode supplies evidence; every other tag must be one of [`PLACEHOLDERS`], and
    /// each of [`REQUIRED_PLACEHOLDERS`] must appear outside the blocks (`{{evidence}}`
    /// anywhere).
    pub fn parse(text: &str) -> Result<Template, TemplateError> {
        if text.trim().is_empty() {
            return Err(TemplateError::Empty);
        }
        let at = |i: usize| {
            let before = &text[..i];
            let line = before.matches('\n').count() + 1;
            let column = before.len() - before.rfind('\n').map_or(0, |n| n + 1) + 1;
            (line, column)
        };
        let mut top: Vec<Part> = Vec::new();
        // The open block, with where it opened.
        let mut block: Option<(Vec<Part>, usize)> = None;
        // Where each placeholder first appears, and whether outside a block.
        let mut seen: [Option<(usize, bool)>; PLACEHOLDERS.len()] = [None; PLACEHOLDERS.len()];
        let mut rest = 0;
        while let Some(open) = text[rest..].find("{{").map(|i| i + rest) {
            let parts = match &mut block {
                Some((b, _)) => b,
                None => &mut top,
            };
            if open > rest {
                parts.push(Part::Text(text[rest..open].to_string()));
            }
            let Some(close) = text[open + 2..].find("}}").map(|i| i + open + 2) else {
                let (line, column) = at(open);
                return Err(TemplateError::Unterminated { line, column });
            };
            let tag = &text[open + 2..close];
            rest = close + 2;
            let (line, column) = at(open);
            if tag.starts_with('!') {
                if text[rest..].starts_with('\n') {
                    rest += 1;
                }
            } else if tag == "#evidence" {
                if block.is_some() {
                    return Err(TemplateError::Nested { line, column });
                }
                block = Some((Vec::new(), open));
            } else if tag == "/evidence" {
                let Some((b, _)) = block.take() else {
                    return Err(TemplateError::Unopened { line, column });
                };
                top.push(Part::Evidence(b));
            } else if let Some(i) = PLACEHOLDERS.iter().position(|p| *p == tag) {
                parts.push(Part::Placeholder(i));
                let outside = block.is_none();
                match &mut seen[i] {
                    Some((_, o)) => *o |= outside,
                    s @ None => *s = Some((open, outside)),
                }
            } else {
                return Err(TemplateError::Unknown {
                    line,
                    column,
                    name: tag.to_string(),
                });
            }
        }
        if let Some((_, opened)) = block {
            let (line, column) = at(opened);
            return Err(TemplateError::Unclosed { line, column });
        }
        if rest < text.len() {
            top.push(Part::Text(text[rest..].to_string()));
        }
        for name in REQUIRED_PLACEHOLDERS {
            let i = PLACEHOLDERS.iter().position(|p| *p == name).unwrap_or(0);
            match seen[i] {
                None => {
                    let why = match name {
                        "context" => "the prompt would not describe the ego and the scene (c_s)",
                        "evidence" => "the prompt would not carry the risk evidence of the mode",
                        _ => "the prompt would not tell the VLM the answer format its answer is read in",
                    };
                    return Err(TemplateError::Missing { name, why });
                }
                Some((first, false)) if name != "evidence" => {
                    let (line, column) = at(first);
                    return Err(TemplateError::InBlock { line, column, name });
                }
                Some(_) => {}
            }
        }
        Ok(Template { parts: top })
    }

    /// Whether the template has `{{visual_input}}`, i.e. words the visual input from what is
    /// sent.
    pub fn describes_visual_input(&self) -> bool {
        fn has(parts: &[Part]) -> bool {
            parts.iter().any(|p| match p {
                Part::Placeholder(i) => PLACEHOLDERS[*i] == "visual_input",
                Part::Evidence(inner) => has(inner),
                Part::Text(_) => false,
            })
        }
        has(&self.parts)
    }

    /// The template with its placeholders replaced; the evidence blocks are kept only when
    /// `evidence` (title, text) is given. `visual_input` is the sentence saying what images
    /// the VLM is sent (unused by a template without `{{visual_input}}`, such as
    /// `prompt-v1`). Runs of blank lines a dropped block leaves become one. The texts put in
    /// are not read for tags.
    pub fn fill(
        &self,
        context: &str,
        evidence: Option<(&str, &str)>,
        instructions: &str,
        visual_input: &str,
    ) -> String {
        let (title, text) = evidence.unwrap_or(("", ""));
        let values = [
            context,
            title,
            text,
            instructions.trim_end(),
            visual_input.trim(),
        ];
        let mut out = String::new();
        fn put(
            parts: &[Part],
            values: &[&str; PLACEHOLDERS.len()],
            keep_blocks: bool,
            out: &mut String,
        ) {
            for p in parts {
                match p {
                    Part::Text(t) => out.push_str(t),
                    Part::Placeholder(i) => out.push_str(values[*i]),
                    Part::Evidence(inner) if keep_blocks => put(inner, values, false, out),
                    Part::Evidence(_) => {}
                }
            }
        }
        put(&self.parts, &values, evidence.is_some(), &mut out);
        // Collapse the blank lines a dropped block leaves.
        let mut clean = String::new();
        let mut blank = 0;
        for line in out.lines() {
            if line.trim().is_empty() {
                blank += 1;
                if blank > 1 {
                    continue;
                }
            } else {
                blank = 0;
            }
            clean.push_str(line);
            clean.push('\n');
        }
        clean
    }
}

/// Fills a template text ([`Template::parse`], then [`Template::fill`]).
pub fn fill(
    template: &str,
    context: &str,
    evidence: Option<(&str, &str)>,
    instructions: &str,
    visual_input: &str,
) -> Result<String, String> {
    let t = Template::parse(template).map_err(|e| e.to_string())?;
    Ok(t.fill(context, evidence, instructions, visual_input))
}

/// Builds the prompt p_s = T(c_s, Z_s) in a mode. `visual_input` is the sentence saying what
/// images go with the prompt (`drkl_vlm::request::VisualInput::describe` of the frames sent);
/// templates without `{{visual_input}}` (`prompt-v1`) leave it out.
#[allow(clippy::too_many_arguments)]
pub fn prompt(
    template: &str,
    mode: Mode,
    rb: &RuleBase,
    context: &Context,
    z: &Evidence,
    retrieved: &[String],
    instructions: &str,
    visual_input: &str,
) -> Result<String, String> {
    let text = evidence_text(mode, rb, z, retrieved)?;
    fill(
        template,
        &context.render(),
        text.as_deref().map(|t| (evidence_title(mode), t)),
        instructions,
        visual_input,
    )
}
