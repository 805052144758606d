//! The language features, each a pure function of the [`World`] and a request's parameters.

use crate::index::{self, Occurrence, Role};
use crate::world::World;
use drkl_vocab::{TermKind, Vocabulary};
use drklc::hir::LocalKind;
use lsp_types as lsp;

/// Built-in functions of the language, with their hover text.
pub(crate) const BUILTINS: &[(&str, &str)] = &[
    (
        "abs",
        "`abs(x)`: absolute value; keeps the unit (swrlb:abs).",
    ),
    (
        "pow",
        "`pow(x, n)`: x to a literal integer power n; multiplies the unit's exponents (swrlb:pow).",
    ),
    (
        "round",
        "`round(x)`: nearest integer; keeps the unit (swrlb:round).",
    ),
    (
        "floor",
        "`floor(x)`: largest integer ≤ x; keeps the unit (swrlb:floor).",
    ),
    (
        "ceil",
        "`ceil(x)`: smallest integer ≥ x; keeps the unit (swrlb:ceiling).",
    ),
    (
        "min",
        "`min(a, b)`: the smaller value, exactly; both in one unit, which it keeps (a chain of swrlb arithmetic in SWRL, docs/owl-backend.md).",
    ),
    (
        "max",
        "`max(a, b)`: the larger value, exactly; both in one unit, which it keeps (a chain of swrlb arithmetic in SWRL, docs/owl-backend.md).",
    ),
];

/// The reserved words, offered by completion and highlighted as keywords: the compiler's list,
/// which its tests hold to the grammar.
pub use drklc::syntax::KEYWORDS;

const UNITS: &[&str] = &[
    "m", "s", "m/s", "m/s^2", "m/s^3", "rad", "rad/s", "rad/s^2", "1/m", "km/h", "deg", "ms", "g",
];

// ---------------------------------------------------------------------------------------------
// Diagnostics

pub fn to_lsp_diagnostic(world: &World, d: &drklc::Diagnostic, path: &str) -> lsp::Diagnostic {
    let rng = d.primary.as_ref().map_or_else(lsp::Range::default, |l| {
        world.range(path, l.span.start, l.span.end)
    });
    let mut message = d.message.clone();
    if let Some(l) = &d.primary {
        if !l.message.is_empty() && l.message != "here" {
            message.push_str(&format!("\n{}", l.message));
        }
    }
    if let Some(h) = &d.help {
        message.push_str(&format!("\nhelp: {h}"));
    }
    for n in &d.notes {
        message.push_str(&format!("\nnote: {n}"));
    }
    let related: Vec<lsp::DiagnosticRelatedInformation> = d
        .secondary
        .iter()
        .filter_map(|l| {
            let out = world.analysis.as_ref()?;
            let file = out.sources.get(l.file);
            let uri = world.uri(&file.path)?;
            Some(lsp::DiagnosticRelatedInformation {
                // Diagnostics are placed right after an analysis of the world's current
                // texts, so the file's cached index fits the span.
                location: lsp::Location::new(
                    uri,
                    world.range(&file.path, l.span.start, l.span.end),
                ),
                message: l.message.clone(),
            })
        })
        .collect();
    lsp::Diagnostic {
        range: rng,
        severity: Some(if d.is_error() {
            lsp::DiagnosticSeverity::ERROR
        } else {
            lsp::DiagnosticSeverity::WARNING
        }),
        code: Some(lsp::NumberOrString::String(d.code.as_str().to_string())),
        source: Some("drkl".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Hover

pub(crate) fn term_markdown(vocab: &Vocabulary, name: &str) -> Option<String> {
    let kind = vocab.kind_of(name)?;
    let (info, detail) = match kind {
        TermKind::Class => {
            let c = &vocab.classes[name];
            let parents = if c.parents.is_empty() {
                String::new()
            } else {
                format!("\n\nsubclass of {}", c.parents.join(", "))
            };
            (&c.info, format!("class{parents}"))
        }
        TermKind::ObjectProperty => {
            let p = &vocab.object_properties[name];
            let mut traits = Vec::new();
            if p.transitive {
                traits.push("transitive");
            }
            if p.symmetric {
                traits.push("symmetric");
            }
            if p.functional {
                traits.push("functional");
            }
            let traits = if traits.is_empty() {
                String::new()
            } else {
                format!(" ({})", traits.join(", "))
            };
            (
                &p.info,
                format!(
                    "object property{traits}\n\ndomain: {}  \nrange: {}",
                    or_any(&p.domain),
                    or_any(&p.range)
                ),
            )
        }
        TermKind::DataProperty => {
            let p = &vocab.data_properties[name];
            (
                &p.info,
                format!(
                    "data property\n\ndomain: {}  \nunit: {}",
                    or_any(&p.domain),
                    p.unit.as_deref().unwrap_or("dimensionless")
                ),
            )
        }
        TermKind::Individual => {
            let i = &vocab.individuals[name];
            (&i.info, format!("individual of {}", or_any(&i.types)))
        }
    };
    let mut md = format!("**{name}** — {detail}");
    if let Some(l) = &info.label {
        md.push_str(&format!("\n\n_{l}_"));
    }
    if let Some(c) = &info.comment {
        md.push_str(&format!("\n\n{c}"));
    }
    md.push_str(&format!("\n\nontology module `{}`", info.module));
    Some(md)
}

fn or_any(v: &[String]) -> String {
    if v.is_empty() {
        "any".to_string()
    } else {
        v.join(" ⊓ ")
    }
}

/// The occurrence under `pos` in `path`.
pub(crate) fn occurrence_at<'w>(
    world: &'w World,
    path: &str,
    pos: lsp::Position,
) -> Option<&'w Occurrence> {
    let offset = world.lines(path)?.offset(pos);
    index::at(world.occurrences.get(path)?, offset)
}

fn local_markdown(world: &World, path: &str, occ: &Occurrence) -> Option<String> {
    let out = world.analysis.as_ref()?;
    let file = out.sources.by_path(path)?;
    let rule =
        out.hir.rules.iter().find(|r| {
            r.file == file && r.span.start <= occ.span.start && occ.span.end <= r.span.end
        })?;
    let local = rule.locals.iter().find(|l| l.name == occ.name)?;
    Some(match &local.kind {
        LocalKind::Entity { class } => format!(
            "**{}**: `{class}` — variable of rule `{}`",
            local.name, rule.name
        ),
        LocalKind::Number { dim } => {
            let unit = dim.to_string();
            let unit = if unit.is_empty() {
                "dimensionless".to_string()
            } else {
                unit
            };
            format!(
                "**let {}**: number in `{unit}` — in rule `{}`",
                local.name, rule.name
            )
        }
    })
}

/// What a test says about one of its individuals: the classes it declares for it, the facts
/// and the expectations that name it (as written). Ontology individuals a test only uses
/// (`red`) are left to [`term_markdown`].
fn test_individual_markdown(world: &World, path: &str, occ: &Occurrence) -> Option<String> {
    use drklc::syntax::ast::{FactItem, Item, Term, TestEntry};
    let out = world.analysis.as_ref()?;
    let file = out.sources.by_path(path)?;
    let source = out.sources.get(file);
    let parsed = out.files.iter().find(|f| f.file == file)?;
    let Item::Test(test) = parsed.parsed.ast.items.get(occ.item)? else {
        return None;
    };
    let name = occ.name.as_str();
    let names = |t: &Term| match t {
        Term::Var(v) => v.name == name,
        Term::State { entity, frame, .. } => entity.name == name || frame.name == name,
        Term::Lit(_) => false,
    };
    let (mut classes, mut facts, mut expects) = (Vec::new(), Vec::new(), Vec::new());
    for entry in &test.entries {
        match entry {
            TestEntry::Facts { items, .. } => {
                for f in items {
                    match f {
                        FactItem::Decl { var, class, .. } if var.name == name => {
                            classes.push(class.name.clone())
                        }
                        FactItem::Decl { .. } => {}
                        FactItem::Data { subject, span, .. } if names(subject) => {
                            facts.push(source.slice(*span).trim().to_string())
                        }
                        FactItem::Data { .. } => {}
                        FactItem::Atom(a) if a.args.iter().any(names) => {
                            facts.push(source.slice(a.span).trim().to_string())
                        }
                        FactItem::Atom(_) => {}
                    }
                }
            }
            TestEntry::Expect(e) if e.atom.args.iter().any(names) => {
                expects.push(source.slice(e.span).trim().to_string())
            }
            TestEntry::Expect(_) => {}
        }
    }
    if classes.is_empty() && world.vocabulary.kind_of(name).is_some() {
        return None;
    }
    let classes = if classes.is_empty() {
        "no class declared in the test".to_string()
    } else {
        classes
            .iter()
            .map(|c| match world.vocabulary.classes.get(c) {
                Some(class) if !class.parents.is_empty() => {
                    format!("`{c}` (subclass of {})", class.parents.join(", "))
                }
                _ => format!("`{c}`"),
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut md = format!(
        "**{name}** — individual of test `{}`: {classes}",
        test.name.name
    );
    let list = |title: &str, lines: &[String]| -> String {
        if lines.is_empty() {
            return String::new();
        }
        let items: Vec<String> = lines.iter().map(|l| format!("- `{l}`")).collect();
        format!("\n\n{title}:\n{}", items.join("\n"))
    };
    md.push_str(&list("facts", &facts));
    md.push_str(&list("expected", &expects));
    Some(md)
}

fn constant_markdown(world: &World, name: &str) -> Option<String> {
    let c = world
        .analysis
        .as_ref()?
        .hir
        .constants
        .iter()
        .find(|c| c.name == name)?;
    let unit = c.dim.to_string();
    let mut md = format!("**const {}** = {} {}", c.name, c.value, unit);
    if let Some(d) = &c.doc {
        md.push_str(&format!("\n\n{d}"));
    }
    if let Some(s) = &c.source {
        md.push_str(&format!("\n\nsource: {s}"));
    }
    Some(md)
}

fn rule_markdown(world: &World, name: &str) -> Option<String> {
    let r = world
        .analysis
        .as_ref()?
        .hir
        .rules
        .iter()
        .find(|r| r.name == name)?;
    let mut md = format!("**{} rule {}**", r.kind.keyword(), r.name);
    if let (Some(t), Some(c)) = (&r.risk_type, &r.category) {
        md.push_str(&format!("\n\ntype `{t}`, category `{c}`"));
    }
    if let Some(d) = &r.doc {
        md.push_str(&format!("\n\n{d}"));
    }
    Some(md)
}

pub fn hover(world: &World, path: &str, pos: lsp::Position) -> Option<lsp::Hover> {
    if World::is_ontology(path) {
        return ontology_hover(world, path, pos);
    }
    let occ = occurrence_at(world, path, pos)?;
    let md = match occ.role {
        Role::Class | Role::Pred | Role::DataProp | Role::RiskType | Role::Category => {
            term_markdown(&world.vocabulary, &occ.name)
        }
        Role::Func => BUILTINS
            .iter()
            .find(|(n, _)| *n == occ.name)
            .map(|(_, d)| d.to_string())
            .or_else(|| term_markdown(&world.vocabulary, &occ.name)),
        Role::LocalDecl | Role::LocalRef | Role::Placeholder => local_markdown(world, path, occ)
            .or_else(|| test_individual_markdown(world, path, occ))
            .or_else(|| term_markdown(&world.vocabulary, &occ.name)),
        Role::Name => {
            local_markdown(world, path, occ).or_else(|| constant_markdown(world, &occ.name))
        }
        Role::ConstDef => constant_markdown(world, &occ.name),
        Role::RuleDef | Role::RuleRef => rule_markdown(world, &occ.name),
        Role::Module | Role::TestDef => None,
    }?;
    world.text(path)?;
    Some(lsp::Hover {
        contents: lsp::HoverContents::Markup(lsp::MarkupContent {
            kind: lsp::MarkupKind::Markdown,
            value: md,
        }),
        range: Some(world.range(path, occ.span.start, occ.span.end)),
    })
}

/// Hover on a name in an ontology file: what hovering the term in a rule file shows.
fn ontology_hover(world: &World, path: &str, pos: lsp::Position) -> Option<lsp::Hover> {
    let offset = world.lines(path)?.offset(pos);
    let (name, mention) = crate::rename::term_in_ontology_at(world, path, offset)?;
    let md = term_markdown(&world.vocabulary, &name)?;
    let (start, end) = mention.name.unwrap_or(mention.token);
    Some(lsp::Hover {
        contents: lsp::HoverContents::Markup(lsp::MarkupContent {
            kind: lsp::MarkupKind::Markdown,
            value: md,
        }),
        range: Some(world.range(path, start, end)),
    })
}

// ---------------------------------------------------------------------------------------------
// Definition and references

fn location(world: &World, path: &str, start: usize, end: usize) -> Option<lsp::Location> {
    world.text(path)?;
    // The client's URI for a document it opened (it may go through a symlink), so that the
    // answer names the document the client has, not a second one.
    Some(lsp::Location::new(
        world.uri(path)?,
        world.range(path, start, end),
    ))
}

/// Which namespace an occurrence's name lives in.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Namespace {
    Term,
    Rule,
    Constant,
    Local(usize),
}

pub(crate) fn namespace(world: &World, path: &str, occ: &Occurrence) -> Option<Namespace> {
    Some(match occ.role {
        Role::Class
        | Role::Pred
        | Role::Func
        | Role::DataProp
        | Role::RiskType
        | Role::Category => Namespace::Term,
        Role::RuleDef | Role::RuleRef => Namespace::Rule,
        Role::ConstDef => Namespace::Constant,
        Role::LocalDecl | Role::Placeholder => Namespace::Local(occ.item),
        // A term of an atom: the item's variable (or test individual) if it declares one of
        // that name, else an individual of the ontology (`red`).
        Role::LocalRef => {
            if declared_in_item(world, path, occ)? || world.vocabulary.kind_of(&occ.name).is_none()
            {
                Namespace::Local(occ.item)
            } else {
                Namespace::Term
            }
        }
        Role::Name => {
            if declared_in_item(world, path, occ)? {
                Namespace::Local(occ.item)
            } else {
                Namespace::Constant
            }
        }
        Role::Module | Role::TestDef => return None,
    })
}

/// Whether the item of `occ` declares a variable (or test individual) of its name.
fn declared_in_item(world: &World, path: &str, occ: &Occurrence) -> Option<bool> {
    Some(
        world
            .occurrences
            .get(path)?
            .iter()
            .any(|o| o.item == occ.item && o.role == Role::LocalDecl && o.name == occ.name),
    )
}

/// Where the ontology declares a term: the file, and the span of the term's name in its
/// declaring axiom (the whole axiom when the name cannot be found in it).
pub(crate) fn term_declaration<'w>(
    world: &'w World,
    name: &str,
) -> Option<(&'w str, usize, usize)> {
    let info = term_info(&world.vocabulary, name)?;
    let loc = &info.loc;
    let (start, end) = world
        .text(&loc.file)
        .and_then(|text| text.get(loc.start..loc.end))
        .and_then(|axiom| name_in_axiom(axiom, name))
        .map_or((loc.start, loc.end), |at| {
            (loc.start + at, loc.start + at + name.len())
        });
    Some((&loc.file, start, end))
}

pub(crate) fn term_info<'v>(vocab: &'v Vocabulary, name: &str) -> Option<&'v drkl_vocab::TermInfo> {
    Some(match vocab.kind_of(name)? {
        TermKind::Class => &vocab.classes[name].info,
        TermKind::ObjectProperty => &vocab.object_properties[name].info,
        TermKind::DataProperty => &vocab.data_properties[name].info,
        TermKind::Individual => &vocab.individuals[name].info,
    })
}

/// The offset of `name` as an IRI's local name in an axiom's text (`drkg:name`, `#name`,
/// `/name`, followed by no identifier character).
fn name_in_axiom(axiom: &str, name: &str) -> Option<usize> {
    let is_ident = |c: char| c.is_alphanumeric() || c == '_' || c == '-';
    axiom.match_indices(name).map(|(i, _)| i).find(|&i| {
        let before = axiom[..i].chars().next_back();
        let after = axiom[i + name.len()..].chars().next();
        matches!(before, Some(':' | '#' | '/')) && !after.is_some_and(is_ident)
    })
}

/// The term whose declaration's name is under `offset` in an ontology file.
fn term_declared_at(world: &World, path: &str, offset: usize) -> Option<String> {
    world.vocabulary.all_names().find_map(|(name, _)| {
        let (file, start, end) = term_declaration(world, name)?;
        (file == path && start <= offset && offset <= end).then(|| name.to_string())
    })
}

pub fn definition(world: &World, path: &str, pos: lsp::Position) -> Option<lsp::Location> {
    let occ = occurrence_at(world, path, pos)?;
    match namespace(world, path, occ)? {
        Namespace::Term => {
            let (file, start, end) = term_declaration(world, &occ.name)?;
            location(world, file, start, end)
        }
        Namespace::Rule => find_global(world, &occ.name, Role::RuleDef),
        Namespace::Constant => find_global(world, &occ.name, Role::ConstDef),
        Namespace::Local(item) => {
            let decl = world
                .occurrences
                .get(path)?
                .iter()
                .find(|o| o.item == item && o.role == Role::LocalDecl && o.name == occ.name)?;
            location(world, path, decl.span.start, decl.span.end)
        }
    }
}

fn find_global(world: &World, name: &str, role: Role) -> Option<lsp::Location> {
    world.occurrences.iter().find_map(|(path, occs)| {
        let o = occs.iter().find(|o| o.role == role && o.name == name)?;
        location(world, path, o.span.start, o.span.end)
    })
}

pub fn references(
    world: &World,
    path: &str,
    pos: lsp::Position,
    include_declaration: bool,
) -> Vec<lsp::Location> {
    // On a term's name in the ontology (its declaration or any other axiom), or on a name
    // in a rule file.
    let on_declaration = || {
        let offset = world.lines(path)?.offset(pos);
        crate::rename::term_in_ontology_at(world, path, offset)
            .map(|(name, _)| name)
            .or_else(|| term_declared_at(world, path, offset))
    };
    let (name, ns) = match occurrence_at(world, path, pos) {
        Some(occ) => match namespace(world, path, occ) {
            Some(ns) => (occ.name.clone(), ns),
            None => return Vec::new(),
        },
        None if World::is_ontology(path) => match on_declaration() {
            Some(name) => (name, Namespace::Term),
            None => return Vec::new(),
        },
        None => return Vec::new(),
    };
    let mut out = Vec::new();
    if ns == Namespace::Term && include_declaration {
        if let Some((file, start, end)) = term_declaration(world, &name) {
            out.extend(location(world, file, start, end));
        }
    }
    for (p, occs) in &world.occurrences {
        if let Namespace::Local(_) = ns {
            if p != path {
                continue;
            }
        }
        for o in occs {
            if o.name != name || namespace(world, p, o).as_ref() != Some(&ns) {
                continue;
            }
            let is_decl = matches!(o.role, Role::RuleDef | Role::ConstDef | Role::LocalDecl);
            if is_decl && !include_declaration {
                continue;
            }
            out.extend(location(world, p, o.span.start, o.span.end));
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Completion

fn item(label: &str, kind: lsp::CompletionItemKind, detail: Option<String>) -> lsp::CompletionItem {
    lsp::CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail,
        ..Default::default()
    }
}

fn term_item(vocab: &Vocabulary, name: &str, kind: TermKind) -> lsp::CompletionItem {
    let (ck, detail) = match kind {
        TermKind::Class => (lsp::CompletionItemKind::CLASS, "class".to_string()),
        TermKind::ObjectProperty => (
            lsp::CompletionItemKind::PROPERTY,
            "object property".to_string(),
        ),
        TermKind::DataProperty => {
            let unit = vocab.data_properties[name].unit.clone().unwrap_or_default();
            (
                lsp::CompletionItemKind::FIELD,
                format!("data property [{unit}]"),
            )
        }
        TermKind::Individual => (
            lsp::CompletionItemKind::ENUM_MEMBER,
            "individual".to_string(),
        ),
    };
    item(name, ck, Some(detail))
}

/// Completion by context: a class after `x:`, a rule id after `by`, a unit after a number,
/// risk types / categories after `type` / `category`, a rule variable inside a `describe`
/// placeholder, and otherwise terms, constants, variables of the enclosing item and keywords.
pub fn completion(world: &World, path: &str, pos: lsp::Position) -> Vec<lsp::CompletionItem> {
    let (Some(text), Some(lines)) = (world.text(path), world.lines(path)) else {
        return Vec::new();
    };
    let offset = lines.offset(pos);
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let before = &text[line_start..offset];
    // The identifier being typed starts after the last character that cannot be in one
    // (which may be several bytes long: `→`, `é`).
    let prefix_start = before
        .char_indices()
        .rfind(|&(_, c)| !(c.is_alphanumeric() || c == '_'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let head = before[..prefix_start].trim_end();
    let vocab = &world.vocabulary;
    let terms_of = |pred: &dyn Fn(&str, TermKind) -> bool| -> Vec<lsp::CompletionItem> {
        vocab
            .all_names()
            .filter(|(n, k)| pred(n, *k))
            .map(|(n, k)| term_item(vocab, n, k))
            .collect()
    };
    // Inside a string (its closing quote may not be typed yet): after an unclosed `{`, a
    // description placeholder; elsewhere in a `describe` template, a whole `{name}`.
    let in_string = before.matches('"').count() % 2 == 1;
    let string_start = before.rfind('"').unwrap_or(0);
    let in_placeholder = in_string && {
        let seg = &before[string_start..];
        seg.rfind('{') > seg.rfind('}')
    };
    let in_describe = in_string && before[..string_start].trim_end().ends_with("describe");
    if in_placeholder || in_describe {
        return template_names(world, path, offset)
            .into_iter()
            .map(|(n, class)| {
                let mut it = item(&n, lsp::CompletionItemKind::VARIABLE, Some(class));
                if !in_placeholder {
                    it.label = format!("{{{n}}}");
                    it.filter_text = Some(it.label.clone());
                    it.insert_text = Some(it.label.clone());
                }
                it
            })
            .collect();
    }
    if in_string {
        return Vec::new();
    }
    if head.ends_with(':') {
        return terms_of(&|_, k| k == TermKind::Class);
    }
    if head.ends_with(" by") || head == "by" || head.ends_with("\tby") {
        return world
            .occurrences
            .values()
            .flatten()
            .filter(|o| o.role == Role::RuleDef)
            .map(|o| {
                item(
                    &o.name,
                    lsp::CompletionItemKind::FUNCTION,
                    Some("rule".into()),
                )
            })
            .collect();
    }
    if head.ends_with("type") || head.ends_with("category") {
        let class = if head.ends_with("type") {
            "RiskType"
        } else {
            "RiskCategory"
        };
        return vocab
            .individuals
            .values()
            .filter(|i| i.types.iter().any(|t| vocab.is_subclass(t, class)))
            .map(|i| term_item(vocab, &i.info.name, TermKind::Individual))
            .collect();
    }
    if head.ends_with(|c: char| c.is_ascii_digit()) && prefix_start > 0 {
        return UNITS
            .iter()
            .map(|u| item(u, lsp::CompletionItemKind::UNIT, None))
            .collect();
    }
    // Inside `prop(`: the first argument's expected class is the property's domain.
    if let Some(open) = head.strip_suffix('(') {
        let prop = open
            .rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("");
        if let Some(domain) = domain_of(vocab, prop) {
            return typed_locals(world, path, offset)
                .into_iter()
                .filter(|(_, class)| {
                    // A property of states takes `x @ f` for any entity `x` (not a frame).
                    let on_states = !domain.is_empty() && domain.iter().all(|d| d == "State");
                    if on_states {
                        class != "number" && !vocab.is_subclass(class, "Frame")
                    } else {
                        domain.iter().all(|d| vocab.is_subclass(class, d))
                    }
                })
                .map(|(n, class)| item(&n, lsp::CompletionItemKind::VARIABLE, Some(class)))
                .collect();
        }
    }
    let mut items = terms_of(&|_, _| true);
    if let Some(out) = &world.analysis {
        items.extend(out.hir.constants.iter().map(|c| {
            item(
                &c.name,
                lsp::CompletionItemKind::CONSTANT,
                Some(format!("{} {}", c.value, c.dim)),
            )
        }));
    }
    items.extend(
        locals_at(world, path, offset)
            .into_iter()
            .map(|n| item(&n, lsp::CompletionItemKind::VARIABLE, None)),
    );
    items.extend(
        KEYWORDS
            .iter()
            .map(|k| item(k, lsp::CompletionItemKind::KEYWORD, None)),
    );
    items.extend(
        BUILTINS
            .iter()
            .map(|(b, _)| item(b, lsp::CompletionItemKind::FUNCTION, None)),
    );
    items
}

fn domain_of(vocab: &Vocabulary, prop: &str) -> Option<Vec<String>> {
    vocab
        .object_properties
        .get(prop)
        .map(|p| p.domain.clone())
        .or_else(|| vocab.data_properties.get(prop).map(|p| p.domain.clone()))
}

/// The item (rule or test) whose span holds `offset`, by index into the file's items.
fn item_at(world: &World, path: &str, offset: usize) -> Option<usize> {
    let out = world.analysis.as_ref()?;
    let file = out.sources.by_path(path)?;
    let parsed = out.files.iter().find(|f| f.file == file)?;
    parsed
        .parsed
        .ast
        .items
        .iter()
        .position(|i| i.span().start <= offset && offset <= i.span().end)
}

/// The names a description template at `offset` may use: the rule's variables and `let`s.
/// The template comes before the rule's body, so while it is being typed (an unclosed string
/// stops the rule from parsing) they are read off the whole rule's text, not only the text
/// before `offset`.
fn template_names(world: &World, path: &str, offset: usize) -> Vec<(String, String)> {
    let mut names = typed_locals(world, path, offset);
    if let Some(text) = world.text(path) {
        let (start, end) = item_bounds(text, offset);
        for (n, class) in declarations(&text[start..end]) {
            if !names.iter().any(|(m, _)| *m == n) {
                names.push((n, class));
            }
        }
    }
    names
}

fn locals_at(world: &World, path: &str, offset: usize) -> Vec<String> {
    typed_locals(world, path, offset)
        .into_iter()
        .map(|(n, _)| n)
        .collect()
}

/// Variables declared in the item at `offset`, with their class (or `number`). While the user
/// types, the item usually does not parse; then the declarations are read off the text.
fn typed_locals(world: &World, path: &str, offset: usize) -> Vec<(String, String)> {
    let parsed = item_at(world, path, offset).zip(world.occurrences.get(path));
    let Some((item, occs)) = parsed else {
        return world
            .text(path)
            .map(|t| declarations_in_text(t, offset))
            .unwrap_or_default();
    };
    let mut out: Vec<(String, String)> = Vec::new();
    for (i, o) in occs.iter().enumerate() {
        if o.item == item && o.role == Role::LocalDecl && !out.iter().any(|(n, _)| *n == o.name) {
            let class = occs
                .get(i + 1)
                .filter(|n| n.role == Role::Class && n.item == item)
                .map_or_else(|| "number".to_string(), |n| n.name.clone());
            out.push((o.name.clone(), class));
        }
    }
    out
}

/// How a line that opens an item with variables of its own starts: a rule of each kind, or a
/// test (a keyword of `drklc::syntax::KEYWORDS` and its space).
const ITEM_KEYWORDS: [&str; 4] = ["event ", "relation ", "risk ", "test "];

/// The bytes of the item holding `offset`, read off the text: from the last line at or
/// before it that starts with a rule or test keyword to the next such line (or the end).
fn item_bounds(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let starts_item = |i: usize| ITEM_KEYWORDS.iter().any(|k| text[i..].starts_with(k));
    let line_starts = std::iter::once(0).chain(text.match_indices('\n').map(|(i, _)| i + 1));
    let mut start = 0;
    let mut end = text.len();
    for i in line_starts.filter(|&i| starts_item(i)) {
        if i <= offset {
            start = i;
        } else {
            end = i;
            break;
        }
    }
    (start, end)
}

/// `name: Class` declarations between the start of the item holding `offset` and `offset`.
fn declarations_in_text(text: &str, offset: usize) -> Vec<(String, String)> {
    let offset = offset.min(text.len());
    let (start, _) = item_bounds(text, offset);
    declarations(&text[start..offset])
        .into_iter()
        .filter(|(_, class)| class != "number")
        .collect()
}

/// The `name: Class` declarations (with their class) and `let name =` bindings (class
/// `number`) written in `text`.
fn declarations(text: &str) -> Vec<(String, String)> {
    let is_ident = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_alphanumeric() || c == '_');
    let mut out: Vec<(String, String)> = Vec::new();
    for piece in text.split(['\n', ',', '{']) {
        let found = if let Some(rest) = piece.trim_start().strip_prefix("let ") {
            rest.split_once('=')
                .map(|(name, _)| (name.trim(), "number"))
                .filter(|(name, _)| is_ident(name))
        } else {
            piece
                .split_once(':')
                .map(|(name, class)| (name.trim(), class.trim()))
                .filter(|(name, class)| {
                    is_ident(name) && is_ident(class) && class.starts_with(char::is_uppercase)
                })
        };
        if let Some((name, class)) = found {
            if !out.iter().any(|(n, _)| n == name) {
                out.push((name.to_string(), class.to_string()));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Document symbols

#[allow(deprecated)] // `DocumentSymbol::deprecated` must still be written.
pub fn document_symbols(world: &World, path: &str) -> Vec<lsp::DocumentSymbol> {
    let (Some(out), Some(_)) = (world.analysis.as_ref(), world.text(path)) else {
        return Vec::new();
    };
    let Some(file) = out.sources.by_path(path) else {
        return Vec::new();
    };
    let Some(parsed) = out.files.iter().find(|f| f.file == file) else {
        return Vec::new();
    };
    use drklc::syntax::ast::Item;
    parsed
        .parsed
        .ast
        .items
        .iter()
        .map(|it| {
            let (name, kind, detail, sel) = match it {
                Item::Module(m) => (
                    m.name.name.clone(),
                    lsp::SymbolKind::MODULE,
                    None,
                    m.name.span,
                ),
                Item::Const(c) => (
                    c.name.name.clone(),
                    lsp::SymbolKind::CONSTANT,
                    None,
                    c.name.span,
                ),
                Item::Rule(r) => (
                    r.name.name.clone(),
                    lsp::SymbolKind::FUNCTION,
                    Some(format!("{} rule", r.kind.keyword())),
                    r.name.span,
                ),
                Item::Test(t) => (
                    t.name.name.clone(),
                    lsp::SymbolKind::METHOD,
                    Some("test".into()),
                    t.name.span,
                ),
            };
            lsp::DocumentSymbol {
                name,
                detail,
                kind,
                tags: None,
                deprecated: None,
                range: world.range(path, it.span().start, it.span().end),
                selection_range: world.range(path, sel.start, sel.end),
                children: None,
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Semantic tokens

pub const TOKEN_TYPES: &[lsp::SemanticTokenType] = &[
    lsp::SemanticTokenType::KEYWORD,
    lsp::SemanticTokenType::TYPE,
    lsp::SemanticTokenType::PROPERTY,
    lsp::SemanticTokenType::VARIABLE,
    lsp::SemanticTokenType::NUMBER,
    lsp::SemanticTokenType::STRING,
    lsp::SemanticTokenType::COMMENT,
    lsp::SemanticTokenType::ENUM_MEMBER,
    lsp::SemanticTokenType::FUNCTION,
    lsp::SemanticTokenType::NAMESPACE,
];

fn token_type(world: &World, path: &str, occ: Option<&Occurrence>, word: &str) -> Option<u32> {
    if KEYWORDS.contains(&word) {
        return Some(0);
    }
    let occ = occ?;
    let ty = match occ.role {
        Role::Module => 9,
        Role::RuleDef | Role::RuleRef | Role::TestDef => 8,
        Role::ConstDef => 3,
        Role::LocalDecl | Role::LocalRef | Role::Placeholder => 3,
        Role::Name => 3,
        Role::Func if BUILTINS.iter().any(|(b, _)| *b == word) => 8,
        Role::Class
        | Role::Pred
        | Role::Func
        | Role::DataProp
        | Role::RiskType
        | Role::Category => match world.vocabulary.kind_of(word) {
            Some(TermKind::Class) => 1,
            Some(TermKind::Individual) => 7,
            Some(_) => 2,
            None => return None,
        },
    };
    let _ = path;
    Some(ty)
}

/// Tokens in document order: comments, strings, numbers, keywords and identifiers classified by
/// what they name.
pub fn semantic_tokens(world: &World, path: &str) -> Vec<lsp::SemanticToken> {
    let (Some(text), Some(lines)) = (world.text(path), world.lines(path)) else {
        return Vec::new();
    };
    let occs = world
        .occurrences
        .get(path)
        .map(Vec::as_slice)
        .unwrap_or(&[]);
    // By start offset: a scan of the list per word would be quadratic in the file's size.
    let mut occ_at: std::collections::HashMap<usize, &Occurrence> =
        std::collections::HashMap::with_capacity(occs.len());
    for o in occs {
        occ_at.entry(o.span.start).or_insert(o);
    }
    let mut raw: Vec<(usize, usize, u32)> = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c == b'/' && bytes.get(i + 1) == Some(&b'/') {
            let end = text[i..].find('\n').map_or(text.len(), |e| i + e);
            raw.push((i, end, 6));
            i = end;
        } else if c == b'"' {
            let mut j = i + 1;
            while j < bytes.len() && bytes[j] != b'"' && bytes[j] != b'\n' {
                j += if bytes[j] == b'\\' { 2 } else { 1 };
            }
            let end = (j + 1).min(bytes.len());
            raw.push((i, end, 5));
            i = end;
        } else if c.is_ascii_digit() {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'.') {
                if bytes[j].is_ascii_alphabetic() && bytes[j] != b'e' {
                    break;
                }
                j += 1;
            }
            raw.push((i, j, 4));
            i = j.max(i + 1);
        } else if c.is_ascii_alphabetic() || c == b'_' {
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_alphanumeric() || bytes[j] == b'_') {
                j += 1;
            }
            let word = &text[i..j];
            let occ = occ_at.get(&i).copied();
            if let Some(ty) = token_type(world, path, occ, word) {
                raw.push((i, j, ty));
            }
            i = j;
        } else {
            i += if c < 0x80 {
                1
            } else {
                text[i..].chars().next().map_or(1, char::len_utf8)
            };
        }
    }
    let mut out = Vec::with_capacity(raw.len());
    let (mut prev_line, mut prev_col) = (0u32, 0u32);
    for (start, end, ty) in raw {
        // Tokens may not span lines; comments and strings never do here.
        let p = lines.position(start);
        let len: u32 = text[start..end].chars().map(|c| c.len_utf16() as u32).sum();
        let delta_line = p.line - prev_line;
        let delta_start = if delta_line == 0 {
            p.character - prev_col
        } else {
            p.character
        };
        out.push(lsp::SemanticToken {
            delta_line,
            delta_start,
            length: len,
            token_type: ty,
            token_modifiers_bitset: 0,
        });
        prev_line = p.line;
        prev_col = p.character;
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Formatting

/// The whole document re-formatted exactly as `drklc fmt` would; nothing when it does not parse
/// (the diagnostics already say why) or is already formatted.
///
/// `drklc fmt` writes `\n` line ends; a document whose lines end in `\r\n` (its first line
/// decides) is formatted with its line ends made `\n` and gets them back as `\r\n`, so that
/// formatting never changes a document's line ends.
pub fn formatting(world: &World, path: &str) -> Option<Vec<lsp::TextEdit>> {
    let text = world.text(path)?;
    let crlf = text.find('\n').is_some_and(|i| text[..i].ends_with('\r'));
    let formatted = if crlf {
        drklc::fmt::format_source(&text.replace("\r\n", "\n"))
            .ok()?
            .replace('\n', "\r\n")
    } else {
        drklc::fmt::format_source(text).ok()?
    };
    if formatted == text {
        return Some(Vec::new());
    }
    Some(vec![lsp::TextEdit::new(
        world.range(path, 0, text.len()),
        formatted,
    )])
}

// ---------------------------------------------------------------------------------------------
// Workspace symbols

/// How well `name` matches a workspace-symbol query, best first: the same name, a prefix,
/// a substring, then a subsequence (the query's characters in order, as `lhb` matches
/// `lead_hard_braking`), all ignoring case; `None` when it does not match. An empty query
/// matches everything.
pub fn query_rank(query: &str, name: &str) -> Option<u8> {
    let q: String = query
        .chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect();
    let n = name.to_lowercase();
    if q.is_empty() {
        return Some(3);
    }
    if n == q {
        return Some(0);
    }
    if n.starts_with(&q) {
        return Some(1);
    }
    if n.contains(&q) {
        return Some(2);
    }
    let mut chars = n.chars();
    q.chars().all(|c| chars.any(|d| d == c)).then_some(3)
}

/// `workspace/symbol`: the rules, constants and ontology terms of the project whose names
/// match `query` ([`query_rank`]), best matches first, then by name.
#[allow(deprecated)] // `SymbolInformation::deprecated` must still be written.
pub fn workspace_symbols(world: &World, query: &str) -> Vec<lsp::SymbolInformation> {
    let mut found: Vec<(u8, lsp::SymbolInformation)> = Vec::new();
    let mut push = |name: &str, kind, loc: Option<lsp::Location>, container: Option<String>| {
        if let (Some(rank), Some(location)) = (query_rank(query, name), loc) {
            found.push((
                rank,
                lsp::SymbolInformation {
                    name: name.to_string(),
                    kind,
                    tags: None,
                    deprecated: None,
                    location,
                    container_name: container,
                },
            ));
        }
    };
    for (path, occs) in &world.occurrences {
        let module = occs
            .iter()
            .find(|o| o.role == Role::Module)
            .map(|o| o.name.clone());
        for o in occs {
            let kind = match o.role {
                Role::RuleDef => lsp::SymbolKind::FUNCTION,
                Role::ConstDef => lsp::SymbolKind::CONSTANT,
                _ => continue,
            };
            let loc = location(world, path, o.span.start, o.span.end);
            push(&o.name, kind, loc, module.clone());
        }
    }
    let vocab = &world.vocabulary;
    for (name, kind) in vocab.all_names() {
        let kind = match kind {
            TermKind::Class => lsp::SymbolKind::CLASS,
            TermKind::ObjectProperty => lsp::SymbolKind::PROPERTY,
            TermKind::DataProperty => lsp::SymbolKind::FIELD,
            TermKind::Individual => lsp::SymbolKind::ENUM_MEMBER,
        };
        let loc = term_declaration(world, name)
            .and_then(|(file, start, end)| location(world, file, start, end));
        let module = term_info(vocab, name).map(|i| i.module.clone());
        push(name, kind, loc, module);
    }
    found.sort_by(|(ra, a), (rb, b)| ra.cmp(rb).then_with(|| a.name.cmp(&b.name)));
    found.into_iter().map(|(_, s)| s).collect()
}

#[cfg(test)]
mod tests {
    use super::{BUILTINS, ITEM_KEYWORDS};
    use drklc::syntax::ast::RuleKind;

    /// Hover and completion document every built-in the type checker knows, and no other.
    #[test]
    fn every_builtin_function_has_its_documentation() {
        let documented: Vec<&str> = BUILTINS.iter().map(|(n, _)| *n).collect();
        assert_eq!(documented, drklc::BUILTIN_FNS);
    }

    /// `item_bounds` finds rules and tests by their first keyword: those of the compiler.
    #[test]
    fn item_keywords_open_the_rules_and_tests_of_the_grammar() {
        let words: Vec<&str> = ITEM_KEYWORDS
            .iter()
            .map(|k| k.strip_suffix(' ').expect("a keyword and its space"))
            .collect();
        let mut opening: Vec<&str> = [RuleKind::Event, RuleKind::Relation, RuleKind::Risk]
            .map(RuleKind::keyword)
            .to_vec();
        opening.push("test");
        assert_eq!(words, opening);
        for w in words {
            assert!(drklc::syntax::KEYWORDS.contains(&w), "`{w}`");
        }
    }
}
