//! Symbols under the cursor and every place that names them: rename (with prepareRename)
//! and document highlights.
//!
//! A symbol is a term of the ontology (class, property, individual), a rule, a constant, or
//! a variable of one rule or test (its `let`s and `{x}` placeholders included). A rename
//! rewrites every use in every rule file of the project, open or not (the client's URI for
//! open documents), and, for a term, every token in the ontology's `.ofn` files that spells
//! its IRI (`drkg:Name`, `:Name`, `<...#Name>`; comments and strings are left alone).
//!
//! The checked-in files generated from the rules (descriptions/, the join planner's
//! statistics) are edited too, where that is mechanical (see the `generated` submodule), so that
//! `drklc check` does not report them stale after the rename.
//!
//! A rename is refused, with a message saying why, when the new name is not an identifier
//! of the grammar, is a keyword or built-in, breaks the naming convention of its kind
//! (docs/language.md: classes `UpperCamelCase`; properties, individuals, rules, constants
//! and variables `snake_case`), or is taken by another name that a use could then mean; and
//! when a rule file has a syntax error, since the uses in the item that does not parse
//! cannot be found.

mod generated;

use crate::features::{self, Namespace};
use crate::index::Role;
use crate::ofn::{self, Mention};
use crate::world::World;
use drkl_vocab::TermKind;
use lsp_types as lsp;
use std::collections::{BTreeSet, HashMap};

/// What a name under the cursor stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Symbol {
    Term(String),
    Rule(String),
    Constant(String),
    /// A variable of a rule, or an individual of a test: scoped to one item of one file.
    Local {
        path: String,
        item: usize,
        name: String,
    },
}

impl Symbol {
    pub fn name(&self) -> &str {
        match self {
            Symbol::Term(n) | Symbol::Rule(n) | Symbol::Constant(n) => n,
            Symbol::Local { name, .. } => name,
        }
    }
}

/// One place that names a symbol.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct Place {
    pub path: String,
    pub start: usize,
    pub end: usize,
    /// A definition, a declaration, or a conclusion in a rule's head.
    pub write: bool,
}

/// The term of the ontology that an `.ofn` token at `offset` spells, with that token.
pub fn term_in_ontology_at(world: &World, path: &str, offset: usize) -> Option<(String, Mention)> {
    let mention = ofn::mention_at(world.text(path)?, offset)?;
    let name = term_of_iri(world, &mention.iri)?;
    Some((name, mention))
}

/// The vocabulary's name for an IRI, when the IRI is that term's.
fn term_of_iri(world: &World, iri: &str) -> Option<String> {
    let name = ofn::local_name(iri);
    let info = features::term_info(&world.vocabulary, name)?;
    (info.iri == iri).then(|| name.to_string())
}

/// The symbol under `pos` and the bytes of its name there, or why there is none that can be
/// renamed.
pub fn symbol_at(
    world: &World,
    path: &str,
    pos: lsp::Position,
) -> Result<(Symbol, (usize, usize)), String> {
    let text = world
        .text(path)
        .ok_or("this document is not part of the rule base's analysis")?;
    let offset = world.lines(path).map_or(0, |l| l.offset(pos));
    if World::is_ontology(path) {
        let mention = ofn::mention_at(text, offset)
            .ok_or("nothing here names a term of the ontology (an IRI such as `drkg:Vehicle`)")?;
        let name = term_of_iri(world, &mention.iri).ok_or_else(|| {
            format!(
                "`{}` is not a class, property or individual declared in the ontology: only \
                 those can be renamed",
                &text[mention.token.0..mention.token.1]
            )
        })?;
        let span = mention.name.unwrap_or(mention.token);
        return Ok((Symbol::Term(name), span));
    }
    let Some(occ) = features::occurrence_at(world, path, pos) else {
        let word = word_at(text, offset);
        if features::KEYWORDS.contains(&word) {
            return Err(format!(
                "`{word}` is a keyword of DRKL and cannot be renamed"
            ));
        }
        return Err(if world.analysis.is_none() {
            "the rule base has not been analysed yet".to_string()
        } else if word.is_empty() {
            "nothing here can be renamed: put the cursor on a rule, constant, variable or term"
                .to_string()
        } else {
            format!(
                "`{word}` cannot be renamed here: it is not a rule, constant, variable or term \
                 of a rule that parses"
            )
        });
    };
    let span = (occ.span.start, occ.span.end);
    let name = occ.name.clone();
    let symbol = match occ.role {
        Role::Module => {
            return Err(format!(
                "`{name}` is a module name: modules are not renamed"
            ))
        }
        Role::TestDef => return Err(format!("`{name}` is a test name: tests are not renamed")),
        Role::Func if features::BUILTINS.iter().any(|(b, _)| *b == name) => {
            return Err(format!(
                "`{name}` is a built-in function of DRKL and cannot be renamed"
            ))
        }
        _ => match features::namespace(world, path, occ) {
            Some(Namespace::Term) => {
                if world.vocabulary.kind_of(&name).is_none() {
                    return Err(format!(
                        "`{name}` is not a term of the ontology (see its diagnostic): there is \
                         nothing to rename"
                    ));
                }
                Symbol::Term(name)
            }
            Some(Namespace::Rule) => {
                if !defined(world, &name, Role::RuleDef) {
                    return Err(format!("there is no rule `{name}` to rename"));
                }
                Symbol::Rule(name)
            }
            Some(Namespace::Constant) => {
                if !defined(world, &name, Role::ConstDef) {
                    return Err(format!("there is no constant `{name}` to rename"));
                }
                Symbol::Constant(name)
            }
            Some(Namespace::Local(item)) => {
                let declared = world.occurrences.get(path).is_some_and(|occs| {
                    occs.iter()
                        .any(|o| o.item == item && o.role == Role::LocalDecl && o.name == name)
                });
                if !declared {
                    return Err(format!(
                        "`{name}` is not declared in this item (see its diagnostic): there is \
                         nothing to rename"
                    ));
                }
                Symbol::Local {
                    path: path.to_string(),
                    item,
                    name,
                }
            }
            None => return Err(format!("`{name}` cannot be renamed")),
        },
    };
    Ok((symbol, span))
}

fn word_at(text: &str, offset: usize) -> &str {
    let offset = offset.min(text.len());
    let is_word = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let start = text[..offset]
        .char_indices()
        .rev()
        .take_while(|&(_, c)| is_word(c))
        .last()
        .map_or(offset, |(i, _)| i);
    let end = text[offset..]
        .char_indices()
        .find(|&(_, c)| !is_word(c))
        .map_or(text.len(), |(i, _)| offset + i);
    &text[start..end]
}

fn defined(world: &World, name: &str, role: Role) -> bool {
    world
        .occurrences
        .values()
        .flatten()
        .any(|o| o.role == role && o.name == name)
}

/// The byte offsets of the predicates of rule heads in a file (conclusions: writes).
fn head_predicates(world: &World, path: &str) -> BTreeSet<usize> {
    use drklc::syntax::ast::Item;
    let mut out = BTreeSet::new();
    let Some(analysis) = &world.analysis else {
        return out;
    };
    let Some(file) = analysis.sources.by_path(path) else {
        return out;
    };
    for parsed in analysis.files.iter().filter(|f| f.file == file) {
        for item in &parsed.parsed.ast.items {
            if let Item::Rule(r) = item {
                out.extend(r.head.iter().map(|a| a.pred.span.start));
            }
        }
    }
    out
}

/// Every place that names `symbol`, in the rule files and (for a term) the ontology files;
/// only in `only` when given.
pub fn places(world: &World, symbol: &Symbol, only: Option<&str>) -> Vec<Place> {
    let mut out = Vec::new();
    let ns = match symbol {
        Symbol::Term(_) => Namespace::Term,
        Symbol::Rule(_) => Namespace::Rule,
        Symbol::Constant(_) => Namespace::Constant,
        Symbol::Local { item, .. } => Namespace::Local(*item),
    };
    let name = symbol.name();
    for (path, occs) in &world.occurrences {
        if only.is_some_and(|o| o != path) {
            continue;
        }
        if let Symbol::Local { path: p, .. } = symbol {
            if p != path {
                continue;
            }
        }
        let heads = head_predicates(world, path);
        for o in occs {
            if o.name != name || features::namespace(world, path, o).as_ref() != Some(&ns) {
                continue;
            }
            if o.role == Role::Func && features::BUILTINS.iter().any(|(b, _)| *b == o.name) {
                continue;
            }
            let write = matches!(o.role, Role::RuleDef | Role::ConstDef | Role::LocalDecl)
                || (o.role == Role::Pred && heads.contains(&o.span.start));
            out.push(Place {
                path: path.clone(),
                start: o.span.start,
                end: o.span.end,
                write,
            });
        }
    }
    if let Symbol::Term(name) = symbol {
        if let Some(info) = features::term_info(&world.vocabulary, name) {
            for (path, file) in &world.ontology {
                if only.is_some_and(|o| o != path) {
                    continue;
                }
                for m in ofn::mentions(&file.text) {
                    if m.iri != info.iri {
                        continue;
                    }
                    let (start, end) = m.name.unwrap_or(m.token);
                    out.push(Place {
                        path: path.clone(),
                        start,
                        end,
                        write: m.declaration,
                    });
                }
            }
        }
    }
    out.sort();
    out.dedup();
    out
}

/// `textDocument/documentHighlight`: the places in this document that name the symbol
/// under the cursor; definitions, declarations and rule-head conclusions are writes.
pub fn highlight(world: &World, path: &str, pos: lsp::Position) -> Vec<lsp::DocumentHighlight> {
    let Ok((symbol, _)) = symbol_at(world, path, pos) else {
        return Vec::new();
    };
    places(world, &symbol, Some(path))
        .into_iter()
        .map(|p| lsp::DocumentHighlight {
            range: world.range(&p.path, p.start, p.end),
            kind: Some(if p.write {
                lsp::DocumentHighlightKind::WRITE
            } else {
                lsp::DocumentHighlightKind::READ
            }),
        })
        .collect()
}

/// `file:line` of a byte offset, for messages.
fn at(world: &World, path: &str, offset: usize) -> String {
    let line = world.lines(path).map_or(0, |l| l.position(offset).line) + 1;
    let file = std::path::Path::new(path)
        .file_name()
        .map_or(path.to_string(), |f| f.to_string_lossy().into_owned());
    format!("{file}:{line}")
}

/// Why a rename of `symbol` cannot be done whatever the new name (or nothing).
fn blocked(world: &World, symbol: &Symbol, places: &[Place]) -> Result<(), String> {
    let Some(analysis) = &world.analysis else {
        return Err("the rule base has not been analysed yet".into());
    };
    // The uses in an item that does not parse cannot be found. A variable lives in an item
    // that parsed (the cursor found it there); a global name may be used anywhere.
    if !matches!(symbol, Symbol::Local { .. }) {
        let syntax = analysis.diagnostics.iter().find(|d| {
            matches!(d.code.as_str(), "E0001" | "E0002")
                && d.primary
                    .as_ref()
                    .is_some_and(|l| !World::is_ontology(&analysis.sources.get(l.file).path))
        });
        if let Some(d) = syntax {
            let l = d.primary.as_ref().expect("filtered on it");
            let path = &analysis.sources.get(l.file).path;
            return Err(format!(
                "{} has a syntax error: fix it first, since the uses of `{}` in an item that \
                 does not parse cannot be found",
                at(world, path, l.span.start),
                symbol.name()
            ));
        }
    }
    if let Symbol::Term(name) = symbol {
        for (path, file) in &world.ontology {
            let info = features::term_info(&world.vocabulary, name);
            for m in ofn::mentions(&file.text) {
                if Some(m.iri.as_str()) == info.map(|i| i.iri.as_str()) && m.name.is_none() {
                    return Err(format!(
                        "{} writes `{}` with a prefix that holds part of the name: rewrite it \
                         as `{}` or a full IRI first",
                        at(world, path, m.token.0),
                        &file.text[m.token.0..m.token.1],
                        name
                    ));
                }
            }
        }
        if !places.iter().any(|p| World::is_ontology(&p.path)) {
            return Err(format!(
                "the ontology files that declare `{name}` are not part of the project: it \
                 cannot be renamed here"
            ));
        }
    }
    Ok(())
}

/// What kind of name a symbol has, for the naming rules.
fn kind_word(world: &World, symbol: &Symbol) -> &'static str {
    match symbol {
        Symbol::Term(n) => match world.vocabulary.kind_of(n) {
            Some(TermKind::Class) => "class",
            Some(TermKind::ObjectProperty) => "object property",
            Some(TermKind::DataProperty) => "data property",
            Some(TermKind::Individual) => "individual",
            None => "term",
        },
        Symbol::Rule(_) => "rule",
        Symbol::Constant(_) => "constant",
        Symbol::Local { .. } => "variable",
    }
}

/// Whether `new` may name a symbol of this kind: an identifier of the grammar, no keyword or
/// built-in, and the documented case convention.
fn check_name(world: &World, symbol: &Symbol, new: &str) -> Result<(), String> {
    if !drklc::syntax::is_identifier(new) {
        return Err(if features::KEYWORDS.contains(&new) {
            format!("`{new}` is a keyword of DRKL")
        } else {
            format!(
                "`{new}` is not a DRKL identifier: a name is ASCII letters, digits and `_`, and \
                 does not start with a digit"
            )
        });
    }
    if features::BUILTINS.iter().any(|(b, _)| *b == new) {
        return Err(format!("`{new}` is a built-in function of DRKL"));
    }
    let kind = kind_word(world, symbol);
    if kind == "class" {
        let camel = new.starts_with(|c: char| c.is_ascii_uppercase()) && !new.contains('_');
        if !camel {
            return Err(format!(
                "`{new}` does not fit the naming of classes: they are UpperCamelCase, e.g. \
                 `HardBraking` (docs/language.md)"
            ));
        }
    } else {
        let snake = new.starts_with(|c: char| c.is_ascii_lowercase() || c == '_')
            && new
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
        if !snake {
            return Err(format!(
                "`{new}` does not fit the naming of {kind} names: they are snake_case, e.g. \
                 `{}` (docs/language.md)",
                match kind {
                    "object property" | "data property" => "poses_risk_to",
                    "individual" => "red_light_risk",
                    "rule" => "lead_hard_braking",
                    "constant" => "lead_braking_thw",
                    _ => "lead",
                }
            ));
        }
    }
    Ok(())
}

/// Where `name` is already defined as `role`, as `file:line`.
fn defined_at(world: &World, name: &str, role: Role) -> Option<String> {
    world.occurrences.iter().find_map(|(path, occs)| {
        occs.iter()
            .find(|o| o.role == role && o.name == name)
            .map(|o| at(world, path, o.span.start))
    })
}

/// The items (file, index) where `places` are.
fn items_of(world: &World, places: &[Place]) -> BTreeSet<(String, usize)> {
    let mut out = BTreeSet::new();
    for p in places {
        if let Some(o) = world
            .occurrences
            .get(&p.path)
            .and_then(|occs| occs.iter().find(|o| o.span.start == p.start))
        {
            out.insert((p.path.clone(), o.item));
        }
    }
    out
}

/// A variable or test individual named `name` in item `item` of `path`, as `file:line`.
fn local_in(world: &World, path: &str, item: usize, name: &str) -> Option<String> {
    world.occurrences.get(path)?.iter().find_map(|o| {
        (o.item == item && o.role == Role::LocalDecl && o.name == name)
            .then(|| at(world, path, o.span.start))
    })
}

/// Whether `new` would collide with a name a use could then mean.
fn check_collisions(
    world: &World,
    symbol: &Symbol,
    places: &[Place],
    new: &str,
) -> Result<(), String> {
    let vocab = &world.vocabulary;
    let term_taken = || -> Option<String> {
        let kind = vocab.kind_of(new)?;
        let what = match kind {
            TermKind::Class => "class",
            TermKind::ObjectProperty => "object property",
            TermKind::DataProperty => "data property",
            TermKind::Individual => "individual",
        };
        Some(format!("`{new}` is already a {what} of the ontology"))
    };
    match symbol {
        Symbol::Term(old) => {
            if let Some(why) = term_taken() {
                return Err(why);
            }
            // Another IRI of the namespace with that name (an annotation property such as
            // `drkg:unit`, an undeclared name).
            let ns = features::term_info(vocab, old)
                .map(|i| i.iri[..i.iri.len() - ofn::local_name(&i.iri).len()].to_string());
            for (path, file) in &world.ontology {
                for m in ofn::mentions(&file.text) {
                    if m.local_name() == new && Some(m.namespace()) == ns.as_deref() {
                        return Err(format!(
                            "`{}` is already used in the ontology ({})",
                            &file.text[m.token.0..m.token.1],
                            at(world, path, m.token.0)
                        ));
                    }
                }
            }
            // An individual is written where a rule's variables are: where it is used, a
            // variable of the new name would take its place.
            if vocab.kind_of(old) == Some(TermKind::Individual) {
                for (path, item) in items_of(world, places) {
                    if let Some(place) = local_in(world, &path, item, new) {
                        return Err(format!(
                            "`{new}` is a variable of the item at {place}, which uses `{old}`: \
                             the individual would be taken for the variable"
                        ));
                    }
                }
            }
        }
        Symbol::Rule(_) => {
            if let Some(place) = defined_at(world, new, Role::RuleDef) {
                return Err(format!("a rule `{new}` exists already ({place})"));
            }
        }
        Symbol::Constant(old) => {
            if let Some(place) = defined_at(world, new, Role::ConstDef) {
                return Err(format!("a constant `{new}` exists already ({place})"));
            }
            for (path, item) in items_of(world, places) {
                if let Some(place) = local_in(world, &path, item, new) {
                    return Err(format!(
                        "`{new}` is a variable of the item at {place}, which uses `{old}`: the \
                         constant would be hidden by it"
                    ));
                }
            }
        }
        Symbol::Local { path, item, .. } => {
            if let Some(place) = local_in(world, path, *item, new) {
                return Err(format!(
                    "`{new}` is already declared in this item ({place})"
                ));
            }
            if let Some(place) = defined_at(world, new, Role::ConstDef) {
                return Err(format!(
                    "a constant `{new}` exists ({place}): the variable would hide it"
                ));
            }
            if vocab.kind_of(new) == Some(TermKind::Individual) {
                return Err(format!(
                    "`{new}` is an individual of the ontology: the variable would hide it"
                ));
            }
        }
    }
    Ok(())
}

/// `textDocument/prepareRename`: the name under the cursor, or why it cannot be renamed.
pub fn prepare(
    world: &World,
    path: &str,
    pos: lsp::Position,
) -> Result<lsp::PrepareRenameResponse, String> {
    let (symbol, (start, end)) = symbol_at(world, path, pos)?;
    let places = places(world, &symbol, None);
    blocked(world, &symbol, &places)?;
    Ok(lsp::PrepareRenameResponse::RangeWithPlaceholder {
        range: world.range(path, start, end),
        placeholder: symbol.name().to_string(),
    })
}

/// `textDocument/rename`: the edits of every file that names the symbol under the cursor.
pub fn rename(
    world: &World,
    path: &str,
    pos: lsp::Position,
    new: &str,
) -> Result<lsp::WorkspaceEdit, String> {
    let (symbol, _) = symbol_at(world, path, pos)?;
    let places = places(world, &symbol, None);
    blocked(world, &symbol, &places)?;
    let mut changes: HashMap<lsp::Url, Vec<lsp::TextEdit>> = HashMap::new();
    if new == symbol.name() {
        return Ok(lsp::WorkspaceEdit {
            changes: Some(changes),
            ..Default::default()
        });
    }
    check_name(world, &symbol, new)?;
    check_collisions(world, &symbol, &places, new)?;
    for p in &places {
        let uri = world
            .uri(&p.path)
            .ok_or_else(|| format!("{} has no URI to edit", p.path))?;
        changes.entry(uri).or_default().push(lsp::TextEdit::new(
            world.range(&p.path, p.start, p.end),
            new.to_string(),
        ));
    }
    let term = match &symbol {
        Symbol::Term(old) => Some(old.as_str()),
        _ => None,
    };
    for (uri, edits) in generated::edits(world, &places, new, term) {
        changes.entry(uri).or_default().extend(edits);
    }
    Ok(lsp::WorkspaceEdit {
        changes: Some(changes),
        ..Default::default()
    })
}
