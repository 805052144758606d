//! Resolution of rule-local names and type checking of rules and tests: AST → HIR.
//!
//! Every mistake is reported once. An unknown name is remembered ("poisoned") and its later
//! uses are silent; an expression that failed to check has the error type, which satisfies
//! every check. Only items that checked without errors become HIR.

use super::resolve::{quantity_value, Globals};
use super::units::{parse_unit, Dim};
use super::{
    state_name, Atom, BodyItem, Expect, Expr, Fact, Hir, Local, LocalId, LocalKind, PredKind, Rule,
    TemplatePart, Term, Test, UnaryFn, Value,
};
use crate::diagnostics::{did_you_mean, Code, Diagnostic};
use crate::source::FileId;
use crate::syntax::ast::{self, BinOp, CmpOp, ExprKind, Item, RuleKind, Span};
use crate::syntax::Parsed;
use drkl_vocab::{Datatype, TermKind, Vocabulary};
use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

/// The built-in functions of the language (all evaluated by Pellet).
pub const BUILTIN_FNS: &[&str] = &["abs", "pow", "round", "floor", "ceil", "min", "max"];
/// Functions users reach for that Pellet cannot evaluate (E0801), with the way around.
const NON_PELLET_FNS: &[(&str, &str)] = &[
    ("sqrt", "compare squares instead: `pow(x, 2) < pow(c, 2)`"),
    (
        "hypot",
        "compare squares instead: `pow(dx, 2) + pow(dy, 2) < pow(c, 2)`",
    ),
    (
        "exp",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "log",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "ln",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "sin",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "cos",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "tan",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "atan",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "atan2",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "asin",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "acos",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "mod",
        "have the scene adapter compute the value as a data property",
    ),
    (
        "concat",
        "rules compare numbers only; string built-ins are not supported",
    ),
    (
        "substring",
        "rules compare numbers only; string built-ins are not supported",
    ),
    (
        "contains",
        "rules compare numbers only; string built-ins are not supported",
    ),
    (
        "now",
        "time is explicit: use frames (`x @ f`) and `next_frame`/`precedes`",
    ),
    (
        "date",
        "time is explicit: use frames (`x @ f`) and `next_frame`/`precedes`",
    ),
];

const POSES_RISK_TO: &str = "poses_risk_to";

/// The type of an expression.
#[derive(Debug, Clone, PartialEq)]
enum Ty {
    Num {
        dim: Dim,
        lit: Lit,
    },
    /// Already reported; satisfies every check.
    Error,
}

/// Whether a number is a literal written without a unit (which adapts to no unit but `0`).
#[derive(Debug, Clone, PartialEq)]
enum Lit {
    No,
    Bare { text: String },
    Zero,
}

/// Where two operands that must share a unit meet: an operator, or a `min`/`max` call (the
/// span of its name).
#[derive(Debug, Clone, Copy)]
enum Between {
    Op(Span),
    Args(Span),
}

/// What a term denotes, for domain and range checks.
#[derive(Debug, Clone)]
enum TermTy {
    /// An entity with its known classes (empty when its class is unknown).
    Entity {
        name: String,
        classes: Vec<String>,
    },
    State {
        entity: String,
    },
    Num {
        dim: Dim,
        lit: Lit,
    },
    Error,
}

fn unit_text(d: Dim) -> String {
    if d.is_none() {
        "no unit".to_string()
    } else {
        format!("`{d}`")
    }
}

fn in_unit(d: Dim) -> String {
    if d.is_none() {
        "a plain number (no unit)".to_string()
    } else {
        match d.describe() {
            Some(w) => format!("`{d}` ({w})"),
            None => format!("`{d}`"),
        }
    }
}

fn kind_word(k: TermKind) -> &'static str {
    match k {
        TermKind::Class => "a class",
        TermKind::ObjectProperty => "an object property",
        TermKind::DataProperty => "a data property",
        TermKind::Individual => "an individual",
    }
}

pub struct Checker<'a> {
    vocab: &'a Vocabulary,
    globals: &'a Globals,
    diags: &'a mut Vec<Diagnostic>,
    /// Data properties whose unit annotation was reported as unknown.
    bad_unit_props: BTreeSet<String>,
    /// Unknown ontology names already reported: the diagnostic's index and the uses since.
    unknown_terms: HashMap<String, (usize, usize)>,
    /// An ontology file failed to load (E0902): names it would have declared are unknown, and
    /// reporting each of them would bury the one real mistake.
    ontology_broken: bool,
    /// Unknown names not reported because the ontology is broken; the item still fails.
    suppressed: usize,
    has_state_class: bool,
    /// What the check of the current file read of the other files.
    reads: Vec<GlobalRead>,
}

/// A file's checked items: its rules (those that are the first definition of their name) and
/// its tests, as [`check`] puts them in the HIR.
#[derive(Debug, Clone, Default)]
pub struct FileItems {
    pub rules: Vec<Rule>,
    pub tests: Vec<Test>,
    /// What its check read of the other files.
    pub reads: Vec<GlobalRead>,
}

/// One answer the check of a file had from the rest of the rule base ([`Globals`]): a file's
/// items depend on the other files only through these. A file whose text is unchanged, that
/// checked without any diagnostic, and whose every read still [`holds`](GlobalRead::holds)
/// checks the same again (with the same vocabulary), so its items can be reused
/// ([`check_reusing`]). Other files' spans are never read, so an edit that only moves them
/// leaves every read holding.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum GlobalRead {
    /// A constant's value (its bits) and dimension, or that there is none of this name.
    Constant(String, Option<(u64, [i8; 4])>),
    PoisonedConstant(String, bool),
    BrokenConstant(String, bool),
    /// Whether a rule of this name is defined.
    Rule(String, bool),
    BrokenRule(String, bool),
    /// Whether this file's rule at `span` is the first definition of its name.
    FirstDefinition {
        name: String,
        file: FileId,
        span: (usize, usize),
        first: bool,
    },
}

impl GlobalRead {
    /// Whether `globals` gives the same answer.
    pub fn holds(&self, globals: &Globals) -> bool {
        match self {
            GlobalRead::Constant(name, found) => {
                globals.constants.get(name).map(constant_key) == *found
            }
            GlobalRead::PoisonedConstant(name, b) => {
                globals.poisoned_constants.contains(name) == *b
            }
            GlobalRead::BrokenConstant(name, b) => globals.broken_constants.contains(name) == *b,
            GlobalRead::Rule(name, b) => globals.rules.contains_key(name) == *b,
            GlobalRead::BrokenRule(name, b) => globals.broken_rules.contains(name) == *b,
            GlobalRead::FirstDefinition {
                name,
                file,
                span,
                first,
            } => is_first_definition(globals, name, *file, Span::new(span.0, span.1)) == *first,
        }
    }
}

/// A constant as a read records it: its value's bits and its dimension's exponents.
fn constant_key(c: &super::Constant) -> (u64, [i8; 4]) {
    (c.value.to_bits(), [c.dim.m, c.dim.kg, c.dim.s, c.dim.rad])
}

/// Only the first definition of a duplicated rule name is checked as that rule.
fn is_first_definition(globals: &Globals, name: &str, file: FileId, span: Span) -> bool {
    globals
        .rules
        .get(name)
        .is_some_and(|d| d.file == file && d.span == span)
}

fn ontology_broken(diags: &[Diagnostic]) -> bool {
    diags.iter().any(|d| d.code == Code::E0902)
}

/// Checks every rule and test of every file.
pub fn check(
    vocab: &Vocabulary,
    globals: &Globals,
    files: &[(FileId, &Parsed)],
    diags: &mut Vec<Diagnostic>,
) -> Hir {
    check_reusing(vocab, globals, files, &vec![None; files.len()], diags).0
}

/// Where each file's items are in the HIR's lists, and what its check read of the others.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ItemRanges {
    pub rules: std::ops::Range<usize>,
    pub tests: std::ops::Range<usize>,
    /// Sorted, without repeats.
    pub reads: Vec<GlobalRead>,
}

impl ItemRanges {
    /// The file's items, copied out of `hir`, with its reads.
    pub fn items(&self, hir: &Hir) -> FileItems {
        FileItems {
            rules: hir.rules[self.rules.clone()].to_vec(),
            tests: hir.tests[self.tests.clone()].to_vec(),
            reads: self.reads.clone(),
        }
    }
}

/// [`check`], taking the items of the files that `reuse` gives (by the files' places) as they
/// are instead of checking them again, and saying where each file's items are. The caller
/// vouches that each reused file's text is the one its items were checked from, that it had
/// no diagnostic, that its reads still hold and that the vocabulary and the ontology's state
/// are as they were then: such a file adds nothing to what the check keeps across files (the
/// unknown names reported once, the broken unit annotations), so skipping it changes no other
/// file's diagnostics.
pub fn check_reusing(
    vocab: &Vocabulary,
    globals: &Globals,
    files: &[(FileId, &Parsed)],
    reuse: &[Option<&FileItems>],
    diags: &mut Vec<Diagnostic>,
) -> (Hir, Vec<ItemRanges>) {
    let ontology_broken = ontology_broken(diags);
    let mut c = Checker {
        vocab,
        globals,
        diags,
        bad_unit_props: BTreeSet::new(),
        unknown_terms: HashMap::new(),
        has_state_class: vocab.classes.contains_key("State"),
        ontology_broken,
        suppressed: 0,
        reads: Vec::new(),
    };
    let mut hir = Hir::default();
    let mut consts: Vec<_> = globals.constants.values().cloned().collect();
    consts.sort_by_key(|c| (c.file, c.span.start));
    hir.constants = consts;
    let mut ranges = Vec::with_capacity(files.len());
    for (i, (file, parsed)) in files.iter().enumerate() {
        let (rules_from, tests_from) = (hir.rules.len(), hir.tests.len());
        let range = |hir: &Hir| ItemRanges {
            rules: rules_from..hir.rules.len(),
            tests: tests_from..hir.tests.len(),
            reads: Vec::new(),
        };
        if let Some(items) = reuse.get(i).copied().flatten() {
            hir.rules.extend(items.rules.iter().cloned());
            hir.tests.extend(items.tests.iter().cloned());
            ranges.push(ItemRanges {
                reads: items.reads.clone(),
                ..range(&hir)
            });
            continue;
        }
        for item in &parsed.ast.items {
            match item {
                Item::Rule(r) => {
                    let first = is_first_definition(globals, &r.name.name, *file, r.name.span);
                    c.reads.push(GlobalRead::FirstDefinition {
                        name: r.name.name.clone(),
                        file: *file,
                        span: (r.name.span.start, r.name.span.end),
                        first,
                    });
                    if let Some(rule) = c.rule(*file, r) {
                        if first {
                            hir.rules.push(rule);
                        }
                    }
                }
                Item::Test(t) => {
                    if let Some(test) = c.test(*file, t) {
                        hir.tests.push(test);
                    }
                }
                _ => {}
            }
        }
        let mut reads = std::mem::take(&mut c.reads);
        reads.sort();
        reads.dedup();
        ranges.push(ItemRanges {
            reads,
            ..range(&hir)
        });
    }
    (hir, ranges)
}

impl<'a> Checker<'a> {
    fn emit(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    // The rule base's names, as a file's check reads them: each answer is recorded
    // ([`GlobalRead`]), so a later check knows whether the file would check the same.

    fn constant(&mut self, name: &str) -> Option<(f64, Dim)> {
        let found = self.globals.constants.get(name);
        self.reads.push(GlobalRead::Constant(
            name.to_string(),
            found.map(constant_key),
        ));
        found.map(|c| (c.value, c.dim))
    }

    fn is_poisoned_constant(&mut self, name: &str) -> bool {
        let b = self.globals.poisoned_constants.contains(name);
        self.reads
            .push(GlobalRead::PoisonedConstant(name.to_string(), b));
        b
    }

    fn is_broken_constant(&mut self, name: &str) -> bool {
        let b = self.globals.broken_constants.contains(name);
        self.reads
            .push(GlobalRead::BrokenConstant(name.to_string(), b));
        b
    }

    fn is_rule(&mut self, name: &str) -> bool {
        let b = self.globals.rules.contains_key(name);
        self.reads.push(GlobalRead::Rule(name.to_string(), b));
        b
    }

    fn is_broken_rule(&mut self, name: &str) -> bool {
        let b = self.globals.broken_rules.contains(name);
        self.reads.push(GlobalRead::BrokenRule(name.to_string(), b));
        b
    }

    /// For an unknown ontology name: whether it was reported before. A name missing from the
    /// ontology is one mistake however often it is used, so later uses become labels of the
    /// first report instead of errors of their own.
    fn seen_unknown(&mut self, file: FileId, name: &str, span: Span) -> bool {
        const MAX_LABELS: usize = 4;
        if self.ontology_broken {
            self.suppressed += 1;
            return true;
        }
        let Some((idx, uses)) = self.unknown_terms.get_mut(name) else {
            self.unknown_terms
                .insert(name.to_string(), (self.diags.len(), 0));
            return false;
        };
        *uses += 1;
        let (idx, uses) = (*idx, *uses);
        if let Some(d) = self.diags.get_mut(idx) {
            if uses <= MAX_LABELS {
                d.secondary
                    .push(crate::diagnostics::Label::new(file, span, "also used here"));
            } else {
                d.notes
                    .retain(|n| !n.starts_with("and ") || !n.ends_with(" more uses"));
                d.notes.push(format!("and {} more uses", uses - MAX_LABELS));
            }
        }
        true
    }

    fn is_state_class(&self, c: &str) -> bool {
        self.has_state_class && self.vocab.is_subclass(c, "State")
    }

    fn is_frame_class(&self, c: &str) -> bool {
        !self.vocab.classes.contains_key("Frame") || self.vocab.is_subclass(c, "Frame")
    }

    /// Resolves a class name (`x: Class`); reports unknown names and wrong kinds.
    fn class_name(&mut self, file: FileId, id: &ast::Ident) -> Option<String> {
        match self.vocab.kind_of(&id.name) {
            Some(TermKind::Class) => Some(id.name.clone()),
            Some(k) => {
                self.emit(
                    Diagnostic::new(
                        Code::E0102,
                        format!("`{}` is {}, not a class", id.name, kind_word(k)),
                    )
                    .at(file, id.span, "expected a class")
                    .with_help(
                        "a declaration `x: Class` needs a class of the ontology, e.g. `x: Vehicle`",
                    ),
                );
                None
            }
            None => {
                if self.seen_unknown(file, &id.name, id.span) {
                    return None;
                }
                let mut d = Diagnostic::new(Code::E0101, format!("unknown class `{}`", id.name))
                    .at(file, id.span, "not a class of the ontology");
                if let Some(s) =
                    did_you_mean(&id.name, self.vocab.classes.keys().map(String::as_str))
                {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.emit(d);
                None
            }
        }
    }

    /// The dimension of a data property's values, from its unit annotation.
    fn prop_dim(&mut self, file: FileId, prop: &str, span: Span) -> Option<Dim> {
        let dp = self.vocab.data_properties.get(prop)?;
        let Some(u) = &dp.unit else {
            return Some(Dim::NONE);
        };
        match parse_unit(u) {
            Ok(unit) => Some(unit.dim),
            Err(e) => {
                if self.bad_unit_props.insert(prop.to_string()) {
                    self.emit(
                        Diagnostic::new(
                            Code::E0104,
                            format!("data property `{prop}` has the unit annotation `{u}`, which is not a unit"),
                        )
                        .at(file, span, format!("`{prop}` is used here"))
                        .with_help(format!(
                            "fix the `drkg:unit` annotation of `{prop}` in the ontology (`{}` is not a unit)",
                            e.factor
                        )),
                    );
                }
                None
            }
        }
    }

    /// Checks a term against a property's domain or range (or a class atom's class).
    #[allow(clippy::too_many_arguments)]
    fn check_fit(
        &mut self,
        file: FileId,
        span: Span,
        got: &TermTy,
        expected: &[String],
        pred: &str,
        role: Role,
    ) {
        let expected: Vec<&String> = expected
            .iter()
            .filter(|d| self.vocab.classes.contains_key(*d))
            .collect();
        for d in expected {
            let d_state = self.is_state_class(d);
            match got {
                TermTy::Error => return,
                TermTy::Num { .. } => {
                    self.emit(
                        Diagnostic::new(
                            Code::E0102,
                            format!("`{pred}` expects an individual here, not a number"),
                        )
                        .at(file, span, "this is a number"),
                    );
                    return;
                }
                TermTy::State { entity } => {
                    if self.has_state_class && !d_state {
                        self.emit(
                            Diagnostic::new(
                                Code::E0205,
                                format!(
                                    "`{pred}` {} an entity, but this is the state of `{entity}`",
                                    role.verb()
                                ),
                            )
                            .at(file, span, "a state term")
                            .with_help(format!("write `{entity}` instead of `{entity} @ ...`")),
                        );
                        return;
                    }
                }
                TermTy::Entity { name, classes } => {
                    if classes.is_empty() {
                        return;
                    }
                    if d_state && !classes.iter().any(|c| self.is_state_class(c)) {
                        self.emit(
                            Diagnostic::new(
                                Code::E0205,
                                format!(
                                    "`{pred}` {} a state, but `{name}` is an entity",
                                    role.verb()
                                ),
                            )
                            .at(file, span, "an entity, not a state")
                            .with_help(format!(
                                "write `{name} @ f` for the state of `{name}` at frame `f`"
                            )),
                        );
                        return;
                    }
                    if role == Role::Class {
                        continue;
                    }
                    let fits = classes
                        .iter()
                        .any(|c| self.vocab.is_subclass(c, d) || self.vocab.is_subclass(d, c));
                    if !fits {
                        let code = if role == Role::Range {
                            Code::E0204
                        } else {
                            Code::E0203
                        };
                        let what = if role == Role::Range {
                            "range"
                        } else {
                            "domain"
                        };
                        self.emit(
                            Diagnostic::new(
                                code,
                                format!(
                                    "`{name}` is a `{}`, but the {what} of `{pred}` is `{d}`",
                                    classes[0]
                                ),
                            )
                            .at(file, span, format!("expected a `{d}`"))
                            .with_help(format!(
                                "`{pred}` {} a `{d}`; use a variable of that class",
                                role.verb()
                            )),
                        );
                        return;
                    }
                }
            }
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Domain,
    Range,
    Class,
}

impl Role {
    fn verb(self) -> &'static str {
        match self {
            Role::Domain | Role::Class => "applies to",
            Role::Range => "points to",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Place {
    Body,
    Head,
}

enum LetState {
    Pending,
    InProgress,
    Done(Ty, Expr),
}

/// Checking state of one rule.
struct RuleCx<'r> {
    file: FileId,
    rule_name: String,
    kind: RuleKind,
    locals: Vec<Local>,
    by_name: HashMap<String, LocalId>,
    /// Unknown names already reported in this rule.
    poisoned: HashSet<String>,
    uses: Vec<usize>,
    /// Classes asserted on each entity local (its declaration and `Class(x)` atoms).
    classes: HashMap<LocalId, Vec<String>>,
    lets: HashMap<LocalId, &'r ast::Expr>,
    let_state: HashMap<LocalId, LetState>,
    /// Names used as arguments of class atoms without being declared, with the class.
    class_atom_args: HashMap<String, String>,
    errors: usize,
}

impl<'a> Checker<'a> {
    fn rule(&mut self, file: FileId, r: &ast::RuleDecl) -> Option<Rule> {
        let before = self.diags.iter().filter(|d| d.is_error()).count();
        let suppressed_before = self.suppressed;
        let mut cx = RuleCx {
            file,
            rule_name: r.name.name.clone(),
            kind: r.kind,
            locals: Vec::new(),
            by_name: HashMap::new(),
            poisoned: HashSet::new(),
            uses: Vec::new(),
            classes: HashMap::new(),
            lets: HashMap::new(),
            let_state: HashMap::new(),
            class_atom_args: HashMap::new(),
            errors: 0,
        };
        self.declare_locals(&mut cx, &r.body);
        self.check_lets(&mut cx, &r.body);
        let mut body = Vec::new();
        for item in &r.body {
            match item {
                ast::BodyItem::Decl { var, .. } => {
                    if let Some(&id) = cx.by_name.get(&var.name) {
                        if let LocalKind::Entity { class } = &cx.locals[id.0 as usize].kind {
                            if cx.locals[id.0 as usize].span == item.span() && !class.is_empty() {
                                body.push(BodyItem::Atom(Atom {
                                    pred: class.clone(),
                                    kind: PredKind::Class,
                                    args: vec![Term::Local(id)],
                                }));
                            }
                        }
                    }
                }
                ast::BodyItem::Let { name, .. } => {
                    let Some(&id) = cx.by_name.get(&name.name) else {
                        continue;
                    };
                    if cx.locals[id.0 as usize].span != item.span() {
                        continue;
                    }
                    self.let_type(&mut cx, id);
                    if let Some(LetState::Done(_, e)) = cx.let_state.get(&id) {
                        body.push(BodyItem::Let {
                            local: id,
                            value: e.clone(),
                        });
                    }
                }
                ast::BodyItem::Compare {
                    lhs,
                    op,
                    op_span,
                    rhs,
                    span,
                } => {
                    if let Some(b) = self.compare(&mut cx, lhs, *op, *op_span, rhs, *span) {
                        body.push(b);
                    }
                }
                ast::BodyItem::Atom(a) => {
                    if let Some(a) = self.atom(&mut cx, a, Place::Body) {
                        body.push(BodyItem::Atom(a));
                    }
                }
            }
        }
        let mut head = Vec::new();
        for a in &r.head {
            if let Some(h) = self.atom(&mut cx, a, Place::Head) {
                head.push(h);
            }
        }
        let (risk_type, category, describe) = self.rule_attrs(&mut cx, r);
        self.kind_contract(&cx, r, &head);
        self.doc_contract(&cx, r);
        self.unused(&cx);
        let after = self.diags.iter().filter(|d| d.is_error()).count();
        if after > before || cx.errors > 0 || self.suppressed > suppressed_before {
            return None;
        }
        Some(Rule {
            name: r.name.name.clone(),
            kind: r.kind,
            file,
            span: r.span,
            name_span: r.name.span,
            doc: r.doc.as_ref().map(|d| d.text.clone()),
            module: self.globals.modules.get(&file).cloned(),
            risk_type,
            category,
            describe,
            locals: cx.locals,
            body,
            head,
        })
    }

    /// Declarations `x: Class` and `let v = ...` introduce the rule's variables, in any order.
    fn declare_locals<'r>(&mut self, cx: &mut RuleCx<'r>, body: &'r [ast::BodyItem]) {
        for item in body {
            match item {
                ast::BodyItem::Decl { var, class, span } => {
                    if let Some(&prev) = cx.by_name.get(&var.name) {
                        let p = &cx.locals[prev.0 as usize];
                        self.emit(
                            Diagnostic::new(
                                Code::E0202,
                                format!("variable `{}` is declared twice", var.name),
                            )
                            .at(cx.file, var.span, "declared again here")
                            .with_secondary(cx.file, p.span, "first declared here")
                            .with_help(format!(
                                "declare `{}` once; to add a class, write `{}({})`",
                                var.name, class.name, var.name
                            )),
                        );
                        continue;
                    }
                    let class_name = self.class_name(cx.file, class).unwrap_or_default();
                    let id = LocalId(cx.locals.len() as u32);
                    cx.locals.push(Local {
                        name: var.name.clone(),
                        kind: LocalKind::Entity {
                            class: class_name.clone(),
                        },
                        span: *span,
                    });
                    cx.uses.push(0);
                    cx.by_name.insert(var.name.clone(), id);
                    cx.classes.insert(
                        id,
                        if class_name.is_empty() {
                            Vec::new()
                        } else {
                            vec![class_name]
                        },
                    );
                }
                ast::BodyItem::Let { name, value, span } => {
                    if let Some(&prev) = cx.by_name.get(&name.name) {
                        let p = &cx.locals[prev.0 as usize];
                        self.emit(
                            Diagnostic::new(
                                Code::E0202,
                                format!("variable `{}` is bound twice", name.name),
                            )
                            .at(cx.file, name.span, "bound again here")
                            .with_secondary(cx.file, p.span, "first bound here")
                            .with_help("give the `let` a name of its own"),
                        );
                        continue;
                    }
                    let id = LocalId(cx.locals.len() as u32);
                    cx.locals.push(Local {
                        name: name.name.clone(),
                        kind: LocalKind::Number { dim: Dim::NONE },
                        span: *span,
                    });
                    cx.uses.push(0);
                    cx.by_name.insert(name.name.clone(), id);
                    cx.lets.insert(id, value);
                    cx.let_state.insert(id, LetState::Pending);
                }
                _ => {}
            }
        }
        // `Class(x)` atoms add classes to declared variables, and hint at a missing declaration.
        for item in body {
            if let ast::BodyItem::Atom(a) = item {
                if a.args.len() == 1 && self.vocab.kind_of(&a.pred.name) == Some(TermKind::Class) {
                    if let ast::Term::Var(v) = &a.args[0] {
                        match cx.by_name.get(&v.name) {
                            Some(id) => {
                                cx.classes.entry(*id).or_default().push(a.pred.name.clone())
                            }
                            None => {
                                cx.class_atom_args
                                    .entry(v.name.clone())
                                    .or_insert(a.pred.name.clone());
                            }
                        }
                    }
                }
            }
        }
    }

    /// Checks every `let` before the rest of the body, each after the `let`s its value names
    /// (a depth-first order over those uses, kept on an explicit stack): the lets may be
    /// written in any order, and a chain of any length is checked without one check running
    /// inside another. A `let` reached again while its own uses are followed is on a cycle.
    fn check_lets(&mut self, cx: &mut RuleCx, body: &[ast::BodyItem]) {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            Open,
            Closed,
        }
        let mut marks: HashMap<LocalId, Mark> = HashMap::new();
        let mut order = Vec::new();
        let mut cyclic = HashSet::new();
        for item in body {
            let ast::BodyItem::Let { name, .. } = item else {
                continue;
            };
            let Some(&root) = cx.by_name.get(&name.name) else {
                continue;
            };
            if marks.contains_key(&root) || !cx.lets.contains_key(&root) {
                continue;
            }
            marks.insert(root, Mark::Open);
            let mut stack = vec![(root, let_uses(cx, root), 0usize)];
            while let Some((id, uses, next)) = stack.last_mut() {
                let Some(&used) = uses.get(*next) else {
                    marks.insert(*id, Mark::Closed);
                    order.push(*id);
                    stack.pop();
                    continue;
                };
                *next += 1;
                match marks.get(&used) {
                    None => {
                        marks.insert(used, Mark::Open);
                        stack.push((used, let_uses(cx, used), 0));
                    }
                    Some(Mark::Open) => {
                        if cyclic.insert(used) {
                            self.report_let_cycle(cx, used);
                        }
                    }
                    Some(Mark::Closed) => {}
                }
            }
        }
        for id in order {
            if cyclic.contains(&id) {
                // Its value is still checked, for its own errors and uses; its type stays the
                // error type set by the report.
                if let Some(value) = cx.lets.get(&id).copied() {
                    self.expr(cx, value);
                }
            } else {
                self.let_type(cx, id);
            }
        }
    }

    fn report_let_cycle(&mut self, cx: &mut RuleCx, id: LocalId) {
        let l = &cx.locals[id.0 as usize];
        self.emit(
            Diagnostic::new(
                Code::E0402,
                format!("`{}` is defined in terms of itself", l.name),
            )
            .at(cx.file, l.span, "this `let` depends on its own value")
            .with_help(
                "every input of a computation must be bound by the body's atoms; break the cycle",
            ),
        );
        cx.let_state
            .insert(id, LetState::Done(Ty::Error, Expr::Number(0.0)));
        cx.errors += 1;
    }

    fn let_type(&mut self, cx: &mut RuleCx, id: LocalId) -> Ty {
        match cx.let_state.get(&id) {
            Some(LetState::Done(t, _)) => return t.clone(),
            Some(LetState::InProgress) => {
                // Not reached: `check_lets` checks the lets a value names first, and reports
                // those on a cycle.
                return Ty::Error;
            }
            Some(LetState::Pending) => {}
            None => return Ty::Error,
        }
        cx.let_state.insert(id, LetState::InProgress);
        let Some(expr) = cx.lets.get(&id).copied() else {
            return Ty::Error;
        };
        let (e, t) = self.expr(cx, expr);
        if let Some(LetState::Done(..)) = cx.let_state.get(&id) {
            // A cycle through this let was reported while checking its value.
            return Ty::Error;
        }
        if let Ty::Num { dim, .. } = &t {
            cx.locals[id.0 as usize].kind = LocalKind::Number { dim: *dim };
        }
        // A let's value is a named quantity, no longer a bare literal.
        let t = match t {
            Ty::Num {
                dim,
                lit: Lit::Bare { .. },
            } => Ty::Num { dim, lit: Lit::No },
            other => other,
        };
        cx.let_state.insert(id, LetState::Done(t.clone(), e));
        t
    }

    fn unknown_var(&mut self, cx: &mut RuleCx, id: &ast::Ident, place: Place) {
        if !cx.poisoned.insert(id.name.clone()) {
            return;
        }
        let mut candidates: Vec<&str> = cx.locals.iter().map(|l| l.name.as_str()).collect();
        if place == Place::Body {
            candidates.extend(self.vocab.individuals.keys().map(String::as_str));
            candidates.extend(self.globals.constants.keys().map(String::as_str));
        }
        let suggestion = did_you_mean(&id.name, candidates);
        let mut d =
            match place {
                Place::Head => Diagnostic::new(
                    Code::E0401,
                    format!(
                        "head variable `{}` is not bound in the rule's body",
                        id.name
                    ),
                )
                .at(cx.file, id.span, "not bound by any atom of the body"),
                Place::Body => match cx.class_atom_args.get(&id.name) {
                    Some(class) => Diagnostic::new(
                        Code::E0202,
                        format!("variable `{}` is never declared", id.name),
                    )
                    .at(cx.file, id.span, "used without a declaration")
                    .with_help(format!("declare it in the body: `{}: {class}`", id.name)),
                    None => Diagnostic::new(Code::E0201, format!("unknown variable `{}`", id.name))
                        .at(cx.file, id.span, "not a variable, constant or individual"),
                },
            };
        if d.help.is_none() {
            d = match (suggestion, place) {
                (Some(s), _) => d.with_help(format!("did you mean `{s}`?")),
                (None, Place::Head) => d.with_help(format!(
                    "every head variable must be bound in the body (DL-safety): declare it there, e.g. `{}: Vehicle`",
                    id.name
                )),
                (None, Place::Body) => d.with_help(format!("declare it in the body, e.g. `{}: Vehicle`", id.name)),
            };
        }
        self.emit(d);
    }

    fn use_local(cx: &mut RuleCx, id: LocalId) {
        cx.uses[id.0 as usize] += 1;
    }

    /// An entity term: a declared variable or an individual of the ontology.
    fn entity_ident(
        &mut self,
        cx: &mut RuleCx,
        id: &ast::Ident,
        place: Place,
    ) -> Option<(Term, TermTy)> {
        if let Some(&l) = cx.by_name.get(&id.name) {
            Self::use_local(cx, l);
            return Some(match &cx.locals[l.0 as usize].kind {
                LocalKind::Entity { .. } => (
                    Term::Local(l),
                    TermTy::Entity {
                        name: id.name.clone(),
                        classes: cx.classes.get(&l).cloned().unwrap_or_default(),
                    },
                ),
                LocalKind::Number { .. } => {
                    let t = self.let_type(cx, l);
                    match t {
                        Ty::Num { dim, lit } => (Term::Local(l), TermTy::Num { dim, lit }),
                        Ty::Error => (Term::Local(l), TermTy::Error),
                    }
                }
            });
        }
        if cx.poisoned.contains(&id.name) {
            return None;
        }
        if let Some(ind) = self.vocab.individuals.get(&id.name) {
            return Some((
                Term::Individual(id.name.clone()),
                TermTy::Entity {
                    name: id.name.clone(),
                    classes: ind.types.clone(),
                },
            ));
        }
        if let Some((value, dim)) = self.constant(&id.name) {
            if self.is_poisoned_constant(&id.name) {
                return None;
            }
            return Some((Term::Number(value), TermTy::Num { dim, lit: Lit::No }));
        }
        if self.is_broken_constant(&id.name) {
            return None;
        }
        self.unknown_var(cx, id, place);
        None
    }

    fn state_term(
        &mut self,
        cx: &mut RuleCx,
        entity: &ast::Ident,
        frame: &ast::Ident,
        place: Place,
    ) -> Option<(Term, TermTy)> {
        let e = self.entity_ident(cx, entity, place);
        let f = self.entity_ident(cx, frame, place);
        let (Some((et, ety)), Some((ft, fty))) = (e, f) else {
            return None;
        };
        let (Term::Local(el), TermTy::Entity { .. }) = (&et, &ety) else {
            self.emit(
                Diagnostic::new(
                    Code::E0205,
                    format!(
                        "`@` needs an entity variable on its left; `{}` is not one",
                        entity.name
                    ),
                )
                .at(cx.file, entity.span, "not an entity variable")
                .with_help("write `x @ f` with `x` declared as `x: SomeClass`"),
            );
            return None;
        };
        match (&ft, &fty) {
            (Term::Local(fl), TermTy::Entity { classes, .. }) => {
                if !classes.is_empty() && !classes.iter().any(|c| self.is_frame_class(c)) {
                    self.emit(
                        Diagnostic::new(
                            Code::E0205,
                            format!("`@` needs a frame on its right, but `{}` is a `{}`", frame.name, classes[0]),
                        )
                        .at(cx.file, frame.span, "not a frame")
                        .with_help("declare the frame variable with a frame class, e.g. `now: CurrentFrame`"),
                    );
                    return None;
                }
                Some((
                    Term::State {
                        entity: *el,
                        frame: *fl,
                    },
                    TermTy::State {
                        entity: entity.name.clone(),
                    },
                ))
            }
            _ => {
                self.emit(
                    Diagnostic::new(
                        Code::E0205,
                        format!(
                            "`@` needs a frame variable on its right; `{}` is not one",
                            frame.name
                        ),
                    )
                    .at(cx.file, frame.span, "not a frame variable")
                    .with_help(
                        "declare the frame variable with a frame class, e.g. `now: CurrentFrame`",
                    ),
                );
                None
            }
        }
    }

    fn term(&mut self, cx: &mut RuleCx, t: &ast::Term, place: Place) -> Option<(Term, TermTy)> {
        match t {
            ast::Term::Var(id) => self.entity_ident(cx, id, place),
            ast::Term::State { entity, frame, .. } => self.state_term(cx, entity, frame, place),
            ast::Term::Lit(q) => {
                self.warn_literal(cx, q, place);
                let (v, dim) = quantity_value(cx.file, q, self.diags)?;
                let lit = literal_kind(q, v);
                Some((Term::Number(v), TermTy::Num { dim, lit }))
            }
        }
    }

    fn warn_literal(&mut self, cx: &RuleCx, q: &ast::Quantity, place: Place) {
        if cx.kind == RuleKind::Risk && place == Place::Body && q.unit.is_some() && q.value != 0.0 {
            self.emit(
                Diagnostic::new(Code::W0101, "threshold written as a literal in a risk rule")
                    .at(cx.file, q.span, "name this threshold")
                    .with_help("declare it once as `const my_threshold = ... source \"...\"` and use the name"),
            );
        }
    }

    /// Looks up the predicate of an atom; reports unknown names and non-predicates.
    fn pred(&mut self, file: FileId, a: &ast::Atom) -> Option<PredKind> {
        match self.vocab.kind_of(&a.pred.name) {
            Some(TermKind::Class) => Some(PredKind::Class),
            Some(TermKind::ObjectProperty) => Some(PredKind::ObjectProperty),
            Some(TermKind::DataProperty) => Some(PredKind::DataProperty),
            Some(TermKind::Individual) => {
                self.emit(
                    Diagnostic::new(
                        Code::E0102,
                        format!(
                            "`{}` is an individual, not a class or property",
                            a.pred.name
                        ),
                    )
                    .at(file, a.pred.span, "cannot be applied to arguments"),
                );
                None
            }
            None => {
                if self.seen_unknown(file, &a.pred.name, a.pred.span) {
                    return None;
                }
                let (what, cands): (&str, Vec<&str>) = if a.args.len() == 1 {
                    (
                        "class",
                        self.vocab.classes.keys().map(String::as_str).collect(),
                    )
                } else {
                    (
                        "property",
                        self.vocab
                            .object_properties
                            .keys()
                            .chain(self.vocab.data_properties.keys())
                            .map(String::as_str)
                            .collect(),
                    )
                };
                let mut d = Diagnostic::new(
                    Code::E0101,
                    format!("unknown {what} `{}`", a.pred.name),
                )
                .at(file, a.pred.span, format!("not a {what} of the ontology"));
                let sugg = did_you_mean(&a.pred.name, cands)
                    .or_else(|| did_you_mean(&a.pred.name, self.vocab.all_names().map(|(n, _)| n)));
                if let Some(s) = sugg {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.emit(d);
                None
            }
        }
    }

    fn atom(&mut self, cx: &mut RuleCx, a: &ast::Atom, place: Place) -> Option<Atom> {
        let kind = self.pred(cx.file, a);
        if kind == Some(PredKind::DataProperty) && place == Place::Body {
            self.emit(
                Diagnostic::new(
                    Code::E0102,
                    format!(
                        "`{}` is a data property; in a body it is a function of its subject",
                        a.pred.name
                    ),
                )
                .at(cx.file, a.pred.span, "not a condition by itself")
                .with_help(format!(
                    "compare its value, e.g. `{}(x @ f) > 0`",
                    a.pred.name
                )),
            );
            for t in &a.args {
                self.term(cx, t, place);
            }
            return None;
        }
        let args: Vec<Option<(Term, TermTy)>> =
            a.args.iter().map(|t| self.term(cx, t, place)).collect();
        let kind = kind?;
        if !self.atom_arity_ok(cx.file, a, kind) {
            return None;
        }
        let args: Vec<(Term, TermTy)> = args.into_iter().collect::<Option<Vec<_>>>()?;
        let tys: Vec<&TermTy> = args.iter().map(|(_, t)| t).collect();
        self.check_signature(cx.file, a, kind, &tys);
        Some(Atom {
            pred: a.pred.name.clone(),
            kind,
            args: args.into_iter().map(|(t, _)| t).collect(),
        })
    }

    /// E0103 unless the atom has as many arguments as its predicate takes: a rule's atom and
    /// a test's fact alike.
    fn atom_arity_ok(&mut self, file: FileId, a: &ast::Atom, kind: PredKind) -> bool {
        let arity = if kind == PredKind::Class { 1 } else { 2 };
        if a.args.len() == arity {
            return true;
        }
        let shape = match kind {
            PredKind::Class => format!("`{}(x)`", a.pred.name),
            PredKind::ObjectProperty => format!("`{}(subject, object)`", a.pred.name),
            PredKind::DataProperty => format!("`{}(subject, value)`", a.pred.name),
        };
        self.emit(
            Diagnostic::new(
                Code::E0103,
                format!(
                    "`{}` takes {arity} argument{}, but {}",
                    a.pred.name,
                    if arity == 1 { "" } else { "s" },
                    given(a.args.len())
                ),
            )
            .at(file, a.span, format!("expected {arity}"))
            .with_help(format!("write {shape}")),
        );
        false
    }

    /// Each argument of an atom of the right arity against its predicate's signature: the
    /// class, the property's domain and range, a data value's unit. `tys` are the arguments'
    /// types, in order; a rule's atom and a test's fact are checked alike.
    fn check_signature(&mut self, file: FileId, a: &ast::Atom, kind: PredKind, tys: &[&TermTy]) {
        let name = a.pred.name.as_str();
        match kind {
            PredKind::Class => {
                self.check_fit(
                    file,
                    a.args[0].span(),
                    tys[0],
                    &[name.to_string()],
                    name,
                    Role::Class,
                );
            }
            PredKind::ObjectProperty => {
                let p = self
                    .vocab
                    .object_properties
                    .get(name)
                    .cloned()
                    .unwrap_or_default();
                self.check_fit(
                    file,
                    a.args[0].span(),
                    tys[0],
                    &p.domain,
                    name,
                    Role::Domain,
                );
                self.check_fit(file, a.args[1].span(), tys[1], &p.range, name, Role::Range);
            }
            PredKind::DataProperty => {
                let p = self
                    .vocab
                    .data_properties
                    .get(name)
                    .cloned()
                    .unwrap_or_default();
                self.check_fit(
                    file,
                    a.args[0].span(),
                    tys[0],
                    &p.domain,
                    name,
                    Role::Domain,
                );
                let want = self.prop_dim(file, name, a.pred.span);
                self.check_value(file, name, want, tys[1], a.args[1].span());
            }
        }
    }

    /// A data value given to a data property must be a number in the property's unit.
    fn check_value(
        &mut self,
        file: FileId,
        prop: &str,
        want: Option<Dim>,
        got: &TermTy,
        span: Span,
    ) {
        let Some(want) = want else { return };
        match got {
            TermTy::Num { dim, lit } => {
                let fits = *dim == want
                    || *lit == Lit::Zero
                    || (matches!(lit, Lit::Bare { .. }) && want.is_none());
                if !fits {
                    let mut d = Diagnostic::new(
                        Code::E0301,
                        format!(
                            "unit mismatch: `{prop}` is in {}, but this value has {}",
                            unit_text(want),
                            unit_text(*dim)
                        ),
                    )
                    .at(file, span, format!("expected {}", in_unit(want)));
                    d = match lit {
                        Lit::Bare { text } => d.with_help(format!("write `{text} {want}`")),
                        _ => d.with_help(format!("give a value in `{want}`")),
                    };
                    self.emit(d);
                }
            }
            TermTy::Error => {}
            _ => self.emit(
                Diagnostic::new(
                    Code::E0302,
                    format!("`{prop}` takes a number as its value, not an individual"),
                )
                .at(file, span, "expected a number"),
            ),
        }
    }

    fn compare(
        &mut self,
        cx: &mut RuleCx,
        lhs: &ast::Expr,
        op: CmpOp,
        op_span: Span,
        rhs: &ast::Expr,
        span: Span,
    ) -> Option<BodyItem> {
        // `a != b` / `a == b` between entities: differentFrom / sameAs.
        let lent = self.entity_operand(cx, lhs);
        let rent = self.entity_operand(cx, rhs);
        if lent || rent {
            let l = self.entity_side(cx, lhs, lent)?;
            let r = self.entity_side(cx, rhs, rent)?;
            return match op {
                CmpOp::Ne => Some(BodyItem::Different(l, r)),
                CmpOp::Eq => Some(BodyItem::Same(l, r)),
                _ => {
                    self.emit(
                        Diagnostic::new(Code::E0302, format!("entities cannot be compared with `{}`", op.as_str()))
                            .at(cx.file, op_span, "only `==` and `!=` compare entities")
                            .with_help("compare a data property of them instead, e.g. `speed(a @ f) < speed(b @ f)`"),
                    );
                    None
                }
            };
        }
        let (l, lt) = self.expr(cx, lhs);
        let (r, rt) = self.expr(cx, rhs);
        self.same_units(
            cx.file,
            (&lt, lhs),
            (&rt, rhs),
            Between::Op(op_span),
            "compared with",
        )?;
        let _ = span;
        Some(BodyItem::Compare { op, lhs: l, rhs: r })
    }

    /// Whether an operand of a comparison names an entity (a variable, state or individual).
    fn entity_operand(&self, cx: &RuleCx, e: &ast::Expr) -> bool {
        match &e.kind {
            ExprKind::Name(id) => match cx.by_name.get(&id.name) {
                Some(l) => matches!(cx.locals[l.0 as usize].kind, LocalKind::Entity { .. }),
                None => self.vocab.individuals.contains_key(&id.name),
            },
            ExprKind::State { .. } => true,
            _ => false,
        }
    }

    fn entity_side(&mut self, cx: &mut RuleCx, e: &ast::Expr, is_entity: bool) -> Option<Term> {
        if !is_entity {
            let (_, t) = self.expr(cx, e);
            if t != Ty::Error {
                self.emit(
                    Diagnostic::new(Code::E0302, "an entity is compared with a number")
                        .at(cx.file, e.span, "this is a number")
                        .with_help("compare two entities (`a != b`) or two numbers (`speed(a @ f) > 1 m/s`)"),
                );
            }
            return None;
        }
        match &e.kind {
            ExprKind::Name(id) => self.entity_ident(cx, id, Place::Body).map(|t| t.0),
            ExprKind::State { entity, frame } => {
                self.state_term(cx, entity, frame, Place::Body).map(|t| t.0)
            }
            _ => None,
        }
    }

    /// Checks that two sides of `+`, `-` or a comparison, or the two arguments of `min` or
    /// `max`, have the same dimension.
    fn same_units(
        &mut self,
        file: FileId,
        l: (&Ty, &ast::Expr),
        r: (&Ty, &ast::Expr),
        between: Between,
        verb: &str,
    ) -> Option<Dim> {
        let (op_span, both, second) = match between {
            Between::Op(s) => (
                s,
                "so both sides must have the same unit",
                "the right-hand side",
            ),
            Between::Args(s) => (
                s,
                "so both arguments must have the same unit",
                "the second argument",
            ),
        };
        let (Ty::Num { dim: ld, lit: ll }, Ty::Num { dim: rd, lit: rl }) = (l.0, r.0) else {
            return None;
        };
        if ld == rd {
            return Some(*ld);
        }
        // `0` adapts to any unit.
        if *ll == Lit::Zero {
            return Some(*rd);
        }
        if *rl == Lit::Zero {
            return Some(*ld);
        }
        let (lit_side, other_side, other_dim, text) = match (ll, rl) {
            (_, Lit::Bare { text }) if rd.is_none() => (r.1, l.1, *ld, text.clone()),
            (Lit::Bare { text }, _) if ld.is_none() => (l.1, r.1, *rd, text.clone()),
            _ => {
                let ratio = ld.per(*rd);
                let mut help = format!("{second} must be in `{ld}` to fit", ld = display_dim(*ld));
                if !ld.is_none() && !rd.is_none() {
                    if let Some(w) = ratio.describe() {
                        if !ratio.is_none() {
                            help.push_str(&format!(
                                "; the two {} differ by `{}` ({w}): multiply {second} by {w}, or use a quantity in `{ld}`",
                                if matches!(between, Between::Op(_)) { "sides" } else { "arguments" },
                                display_dim(ratio),
                                ld = display_dim(*ld)
                            ));
                        }
                    }
                }
                if let Some(digits) = literal_digits(r.1) {
                    let unit = display_dim(*ld);
                    help = format!("write the value in `{unit}`, e.g. `{digits} {unit}`");
                } else if let Some(digits) = literal_digits(l.1) {
                    let unit = display_dim(*rd);
                    help = format!("write the value in `{unit}`, e.g. `{digits} {unit}`");
                }
                self.emit(
                    Diagnostic::new(
                        Code::E0301,
                        format!(
                            "unit mismatch: {} {verb} {}",
                            unit_text(*ld),
                            unit_text(*rd)
                        ),
                    )
                    .at(file, r.1.span, format!("this is in {}", in_unit(*rd)))
                    .with_secondary(file, l.1.span, format!("this is in {}", in_unit(*ld)))
                    .with_secondary(file, op_span, both)
                    .with_help(help),
                );
                return None;
            }
        };
        self.emit(
            Diagnostic::new(
                Code::E0301,
                format!("`{text}` has no unit, but it is {verb} a quantity in `{other_dim}`"),
            )
            .at(file, lit_side.span, "a number without a unit")
            .with_secondary(
                file,
                other_side.span,
                format!("this is in {}", in_unit(other_dim)),
            )
            .with_help(format!("write `{text} {other_dim}`")),
        );
        None
    }

    // On the stack once per level of nesting, which the parser bounds (`MAX_NESTING`); a
    // `let` it names was checked before (`check_lets`). Each arm's work is in a
    // function of its own, so that this frame stays small.
    fn expr(&mut self, cx: &mut RuleCx, e: &ast::Expr) -> (Expr, Ty) {
        match &e.kind {
            ExprKind::Number(q) => self.number_expr(cx, q),
            ExprKind::Paren(inner) => self.expr(cx, inner),
            ExprKind::Neg(inner) => {
                let (x, t) = self.expr(cx, inner);
                negated(x, t)
            }
            ExprKind::Name(id) => self.name_expr(cx, id),
            ExprKind::State { entity, .. } => {
                self.report_state_as_number(cx, entity, e.span);
                (Expr::Number(0.0), Ty::Error)
            }
            ExprKind::Binary {
                op,
                op_span,
                lhs,
                rhs,
            } => {
                let (l, lt) = self.expr(cx, lhs);
                let (r, rt) = self.expr(cx, rhs);
                let ty = self.binary_type(cx, *op, *op_span, (lhs, lt), (rhs, rt));
                (
                    Expr::Binary {
                        op: *op,
                        lhs: Box::new(l),
                        rhs: Box::new(r),
                    },
                    ty,
                )
            }
            ExprKind::Call { func, args } => self.call(cx, e, func, args),
        }
    }

    fn number_expr(&mut self, cx: &mut RuleCx, q: &ast::Quantity) -> (Expr, Ty) {
        self.warn_literal(cx, q, Place::Body);
        match quantity_value(cx.file, q, self.diags) {
            Some((v, dim)) => (
                Expr::Number(v),
                Ty::Num {
                    dim,
                    lit: literal_kind(q, v),
                },
            ),
            None => (Expr::Number(0.0), Ty::Error),
        }
    }

    fn report_state_as_number(&mut self, cx: &RuleCx, entity: &ast::Ident, span: Span) {
        self.emit(
            Diagnostic::new(
                Code::E0302,
                format!("the state `{} @ ...` is not a number", entity.name),
            )
            .at(cx.file, span, "a state, not a number")
            .with_help(format!(
                "use one of its data properties, e.g. `speed({} @ f)`",
                entity.name
            )),
        );
    }

    /// The type of `lhs op rhs`, once both sides are checked (kept out of `expr`, which is
    /// on the stack once per level of nesting).
    fn binary_type(
        &mut self,
        cx: &RuleCx,
        op: BinOp,
        op_span: Span,
        (lhs, lt): (&ast::Expr, Ty),
        (rhs, rt): (&ast::Expr, Ty),
    ) -> Ty {
        match op {
            BinOp::Add | BinOp::Sub => {
                let verb = if op == BinOp::Add { "plus" } else { "minus" };
                match self.same_units(cx.file, (&lt, lhs), (&rt, rhs), Between::Op(op_span), verb) {
                    Some(dim) => {
                        let lit = if matches!(
                            lt,
                            Ty::Num {
                                lit: Lit::Bare { .. },
                                ..
                            }
                        ) && matches!(
                            rt,
                            Ty::Num {
                                lit: Lit::Bare { .. },
                                ..
                            }
                        ) {
                            Lit::Bare {
                                text: source_number(lhs, rhs, op),
                            }
                        } else {
                            Lit::No
                        };
                        Ty::Num { dim, lit }
                    }
                    None => Ty::Error,
                }
            }
            BinOp::Mul | BinOp::Div => match (&lt, &rt) {
                (Ty::Num { dim: ld, lit: ll }, Ty::Num { dim: rd, lit: rl }) => {
                    let dim = if op == BinOp::Mul {
                        ld.times(*rd)
                    } else {
                        ld.per(*rd)
                    };
                    let bare = |l: &Lit| matches!(l, Lit::Bare { .. } | Lit::Zero);
                    let lit = if bare(ll) && bare(rl) {
                        Lit::Bare {
                            text: source_number(lhs, rhs, op),
                        }
                    } else {
                        Lit::No
                    };
                    Ty::Num { dim, lit }
                }
                _ => Ty::Error,
            },
        }
    }

    // On the stack once per `let` checked inside another: the rest is in `global_name_expr`.
    fn name_expr(&mut self, cx: &mut RuleCx, id: &ast::Ident) -> (Expr, Ty) {
        let Some(&l) = cx.by_name.get(&id.name) else {
            return self.global_name_expr(cx, id);
        };
        Self::use_local(cx, l);
        if let LocalKind::Number { .. } = cx.locals[l.0 as usize].kind {
            let t = self.let_type(cx, l);
            return (Expr::Local(l), t);
        }
        self.report_entity_as_number(cx, id);
        (Expr::Number(0.0), Ty::Error)
    }

    fn report_entity_as_number(&mut self, cx: &RuleCx, id: &ast::Ident) {
        self.emit(
            Diagnostic::new(
                Code::E0302,
                format!("`{}` is an entity, not a number", id.name),
            )
            .at(cx.file, id.span, "an entity")
            .with_help(format!(
                "use one of its data properties, e.g. `speed({} @ f)`",
                id.name
            )),
        );
    }

    /// A name that is not a rule variable: a constant, or a mistake.
    fn global_name_expr(&mut self, cx: &mut RuleCx, id: &ast::Ident) -> (Expr, Ty) {
        let err = (Expr::Number(0.0), Ty::Error);
        if cx.poisoned.contains(&id.name)
            || self.is_broken_constant(&id.name)
            || self.is_poisoned_constant(&id.name)
        {
            return err;
        }
        if let Some((value, dim)) = self.constant(&id.name) {
            return (Expr::Number(value), Ty::Num { dim, lit: Lit::No });
        }
        if let Some(k) = self.vocab.kind_of(&id.name) {
            cx.poisoned.insert(id.name.clone());
            let d = if k == TermKind::DataProperty {
                Diagnostic::new(
                    Code::E0102,
                    format!("`{}` is a data property; apply it to its subject", id.name),
                )
                .at(cx.file, id.span, "not a value by itself")
                .with_help(format!("write `{}(x @ f)`", id.name))
            } else {
                Diagnostic::new(
                    Code::E0302,
                    format!("`{}` is {}, not a number", id.name, kind_word(k)),
                )
                .at(cx.file, id.span, "expected a number")
            };
            self.emit(d);
            return err;
        }
        if cx.poisoned.insert(id.name.clone()) {
            let cands = cx
                .locals
                .iter()
                .map(|l| l.name.as_str())
                .chain(self.globals.constants.keys().map(String::as_str));
            let mut d = Diagnostic::new(
                Code::E0201,
                format!("unknown variable or constant `{}`", id.name),
            )
            .at(cx.file, id.span, "not a `let` variable or a constant");
            d = match did_you_mean(&id.name, cands) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d.with_help(format!(
                    "bind it with `let {} = ...` or declare `const {} = ...`",
                    id.name, id.name
                )),
            };
            self.emit(d);
        }
        err
    }

    // `call` and `builtin_call` are on the stack once per nested call: the diagnostics and the
    // `pow` exponent live in functions of their own, so that these frames stay small.
    fn call(
        &mut self,
        cx: &mut RuleCx,
        e: &ast::Expr,
        func: &ast::Ident,
        args: &[ast::Expr],
    ) -> (Expr, Ty) {
        let name = func.name.as_str();
        if let Some((_, help)) = NON_PELLET_FNS.iter().find(|(n, _)| *n == name) {
            self.report_non_pellet(cx, func, help);
            return self.failed_call(cx, args);
        }
        if name == "min" || name == "max" {
            return self.min_max_call(cx, e, func, args);
        }
        if BUILTIN_FNS.contains(&name) {
            return self.builtin_call(cx, e, name, args);
        }
        self.property_call(cx, e, func, args)
    }

    fn report_non_pellet(&mut self, cx: &RuleCx, func: &ast::Ident, help: &str) {
        let name = func.name.as_str();
        self.emit(
            Diagnostic::new(Code::E0801, format!("`{name}` is not a built-in that Pellet can evaluate"))
                .at(cx.file, func.span, "not supported by the SWRL backend")
                .with_help(help)
                .with_note("the built-ins are + - * /, abs, pow (integer exponent), round, floor, ceil, min, max and comparisons"),
        );
    }

    fn builtin_call(
        &mut self,
        cx: &mut RuleCx,
        e: &ast::Expr,
        name: &str,
        args: &[ast::Expr],
    ) -> (Expr, Ty) {
        if !self.builtin_arity_ok(cx, e, name, args) {
            return self.failed_call(cx, args);
        }
        let (x, t) = self.expr(cx, &args[0]);
        if name == "pow" {
            return self.pow(cx, &args[1], x, t);
        }
        let op = match name {
            "abs" => UnaryFn::Abs,
            "round" => UnaryFn::Round,
            "floor" => UnaryFn::Floor,
            _ => UnaryFn::Ceil,
        };
        let t = match t {
            Ty::Num { dim, .. } => Ty::Num { dim, lit: Lit::No },
            Ty::Error => Ty::Error,
        };
        (
            Expr::Unary {
                op,
                arg: Box::new(x),
            },
            t,
        )
    }

    /// `min(a, b)` / `max(a, b)`: two arguments in one unit (as `a + b`), the result in it.
    fn min_max_call(
        &mut self,
        cx: &mut RuleCx,
        e: &ast::Expr,
        func: &ast::Ident,
        args: &[ast::Expr],
    ) -> (Expr, Ty) {
        let name = func.name.as_str();
        if !self.builtin_arity_ok(cx, e, name, args) {
            return self.failed_call(cx, args);
        }
        let (l, lt) = self.expr(cx, &args[0]);
        let (r, rt) = self.expr(cx, &args[1]);
        let ty = match self.same_units(
            cx.file,
            (&lt, &args[0]),
            (&rt, &args[1]),
            Between::Args(func.span),
            "compared with",
        ) {
            Some(dim) => Ty::Num { dim, lit: Lit::No },
            None => Ty::Error,
        };
        (
            Expr::MinMax {
                max: name == "max",
                lhs: Box::new(l),
                rhs: Box::new(r),
            },
            ty,
        )
    }

    /// A call that cannot be typed: its arguments are still checked, for their own
    /// diagnostics, and the call stands for an error value.
    fn failed_call(&mut self, cx: &mut RuleCx, args: &[ast::Expr]) -> (Expr, Ty) {
        for a in args {
            self.expr(cx, a);
        }
        (Expr::Number(0.0), Ty::Error)
    }

    /// Whether a call of the built-in `name` (one of `BUILTIN_FNS`) has as many arguments as
    /// the built-in takes; reports E0103 when not. The one place for that diagnostic.
    fn builtin_arity_ok(
        &mut self,
        cx: &RuleCx,
        e: &ast::Expr,
        name: &str,
        args: &[ast::Expr],
    ) -> bool {
        let want = match name {
            "pow" | "min" | "max" => 2,
            _ => 1,
        };
        let got = args.len();
        if got == want {
            return true;
        }
        self.emit(
            Diagnostic::new(
                Code::E0103,
                format!(
                    "`{name}` takes {want} argument{}, but {}",
                    if want == 1 { "" } else { "s" },
                    given(got)
                ),
            )
            .at(cx.file, e.span, format!("expected {want}"))
            .with_help(match name {
                "pow" => "write `pow(x, 2)`".to_string(),
                "min" | "max" => format!("write `{name}(a, b)`: two values in one unit"),
                _ => format!("write `{name}(x)`"),
            }),
        );
        false
    }

    /// `pow(x, n)` once `x` is checked: `n` must be a literal integer.
    fn pow(&mut self, cx: &RuleCx, exponent: &ast::Expr, x: Expr, t: Ty) -> (Expr, Ty) {
        let exp = match &exponent.kind {
            ExprKind::Number(q)
                if q.unit.is_none() && q.value.fract() == 0.0 && q.value.abs() < 64.0 =>
            {
                Some(q.value as i32)
            }
            ExprKind::Neg(inner) => match &inner.kind {
                ExprKind::Number(q)
                    if q.unit.is_none() && q.value.fract() == 0.0 && q.value.abs() < 64.0 =>
                {
                    Some(-(q.value as i32))
                }
                _ => None,
            },
            _ => None,
        };
        let Some(n) = exp else {
            self.emit(
                Diagnostic::new(
                    Code::E0103,
                    "the exponent of `pow` must be a literal integer",
                )
                .at(cx.file, exponent.span, "expected an integer such as `2`")
                .with_help(
                    "units of `pow(x, n)` are those of `x` to the power `n`, so `n` must be known",
                ),
            );
            return (Expr::Number(0.0), Ty::Error);
        };
        let t = match t {
            Ty::Num { dim, .. } => Ty::Num {
                dim: dim.pow(n),
                lit: Lit::No,
            },
            Ty::Error => Ty::Error,
        };
        (
            Expr::Pow {
                base: Box::new(x),
                exp: n,
            },
            t,
        )
    }

    /// `prop(x @ f)`: a data property's value.
    fn property_call(
        &mut self,
        cx: &mut RuleCx,
        e: &ast::Expr,
        func: &ast::Ident,
        args: &[ast::Expr],
    ) -> (Expr, Ty) {
        let err = (Expr::Number(0.0), Ty::Error);
        let name = func.name.as_str();
        match self.vocab.kind_of(name) {
            Some(TermKind::DataProperty) => {}
            Some(k) => {
                self.emit(
                    Diagnostic::new(Code::E0102, format!("`{name}` is {}, not a data property", kind_word(k)))
                        .at(cx.file, func.span, "has no numeric value")
                        .with_help(match k {
                            TermKind::Class => format!("to require the class, write `{name}(x)` as a line of its own"),
                            TermKind::ObjectProperty => {
                                format!("to require the relation, write `{name}(a, b)` as a line of its own")
                            }
                            _ => "only data properties have values".to_string(),
                        }),
                );
                return err;
            }
            None => {
                if self.seen_unknown(cx.file, name, func.span) {
                    return err;
                }
                let cands = self
                    .vocab
                    .data_properties
                    .keys()
                    .map(String::as_str)
                    .chain(BUILTIN_FNS.iter().copied());
                let mut d = Diagnostic::new(
                    Code::E0101,
                    format!("unknown function or data property `{name}`"),
                )
                .at(cx.file, func.span, "not a data property or built-in");
                if let Some(s) = did_you_mean(name, cands) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.emit(d);
                return err;
            }
        }
        if args.len() != 1 {
            self.emit(
                Diagnostic::new(
                    Code::E0103,
                    format!(
                        "`{name}` takes 1 argument (its subject), but {}",
                        given(args.len())
                    ),
                )
                .at(cx.file, e.span, "expected 1")
                .with_help(format!("write `{name}(x @ f)`")),
            );
            return err;
        }
        let subject = match &args[0].kind {
            ExprKind::Name(id) => self.entity_ident(cx, id, Place::Body),
            ExprKind::State { entity, frame } => self.state_term(cx, entity, frame, Place::Body),
            _ => {
                self.emit(
                    Diagnostic::new(
                        Code::E0102,
                        format!("the argument of `{name}` must be an entity or a state"),
                    )
                    .at(cx.file, args[0].span, "not an entity or state")
                    .with_help(format!("write `{name}(x @ f)`")),
                );
                return err;
            }
        };
        let Some((term, tty)) = subject else {
            return err;
        };
        if matches!(tty, TermTy::Num { .. }) {
            self.emit(
                Diagnostic::new(
                    Code::E0102,
                    format!("the argument of `{name}` must be an entity or a state, not a number"),
                )
                .at(cx.file, args[0].span, "a number")
                .with_help(format!("write `{name}(x @ f)`")),
            );
            return err;
        }
        let p = self
            .vocab
            .data_properties
            .get(name)
            .cloned()
            .unwrap_or_default();
        self.check_fit(cx.file, args[0].span, &tty, &p.domain, name, Role::Domain);
        if matches!(p.range, Some(Datatype::Boolean) | Some(Datatype::String)) {
            self.emit(
                Diagnostic::new(
                    Code::E0302,
                    format!("`{name}` has no numeric value (its range is not a number)"),
                )
                .at(cx.file, func.span, "not a number")
                .with_help("rules compute and compare numbers only"),
            );
            return err;
        }
        match self.prop_dim(cx.file, name, func.span) {
            Some(dim) => (
                Expr::Data {
                    prop: name.to_string(),
                    subject: term,
                },
                Ty::Num { dim, lit: Lit::No },
            ),
            None => err,
        }
    }

    fn rule_attrs(
        &mut self,
        cx: &mut RuleCx,
        r: &ast::RuleDecl,
    ) -> (Option<String>, Option<String>, Option<Vec<TemplatePart>>) {
        let (mut ty, mut cat, mut desc) = (None, None, None);
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        for a in &r.attrs {
            let key = match a {
                RuleAttr::Type { .. } => "type",
                RuleAttr::Category { .. } => "category",
                RuleAttr::Describe { .. } => "describe",
            };
            if let Some(prev) = seen.get(key) {
                let code = match key {
                    "type" => Code::E0602,
                    "category" => Code::E0603,
                    _ => Code::E0604,
                };
                self.emit(
                    Diagnostic::new(code, format!("`{key}` is given twice"))
                        .at(cx.file, a.span(), "given again here")
                        .with_secondary(cx.file, *prev, "first given here"),
                );
                continue;
            }
            seen.insert(key, a.span());
            match a {
                RuleAttr::Type { value, span } => {
                    if r.kind != RuleKind::Risk {
                        self.not_for_kind(cx, r, "type", *span);
                    } else {
                        ty = self.risk_individual(
                            cx.file,
                            value,
                            "RiskType",
                            Code::E0602,
                            "risk type",
                        );
                    }
                }
                RuleAttr::Category { value, span } => {
                    if r.kind != RuleKind::Risk {
                        self.not_for_kind(cx, r, "category", *span);
                    } else {
                        cat = self.risk_individual(
                            cx.file,
                            value,
                            "RiskCategory",
                            Code::E0603,
                            "risk category",
                        );
                    }
                }
                RuleAttr::Describe { value, .. } => desc = self.template(cx, value),
            }
        }
        (ty, cat, desc)
    }

    fn not_for_kind(&mut self, cx: &RuleCx, r: &ast::RuleDecl, key: &str, span: Span) {
        self.emit(
            Diagnostic::new(Code::E0605, format!("only risk rules carry a `{key}`"))
                .at(
                    cx.file,
                    span,
                    format!("not allowed on an {} rule", r.kind.keyword()),
                )
                .with_secondary(
                    cx.file,
                    r.name.span,
                    format!("`{}` is an {} rule", r.name.name, r.kind.keyword()),
                )
                .with_help(format!(
                    "remove the `{key}` line, or make this a `risk rule`"
                )),
        );
    }

    fn risk_individual(
        &mut self,
        file: FileId,
        id: &ast::Ident,
        class: &str,
        code: Code,
        what: &str,
    ) -> Option<String> {
        let members: Vec<&str> = self
            .vocab
            .individuals
            .values()
            .filter(|i| i.types.iter().any(|t| self.vocab.is_subclass(t, class)))
            .map(|i| i.info.name.as_str())
            .collect();
        let have_class = self.vocab.classes.contains_key(class);
        match self.vocab.individuals.get(&id.name) {
            Some(ind)
                if !have_class || ind.types.iter().any(|t| self.vocab.is_subclass(t, class)) =>
            {
                Some(id.name.clone())
            }
            found => {
                let mut d = Diagnostic::new(
                    code,
                    if found.is_some() {
                        format!("`{}` is not a {what} (an individual of `{class}`)", id.name)
                    } else {
                        format!("unknown {what} `{}`", id.name)
                    },
                )
                .at(
                    file,
                    id.span,
                    format!("expected an individual of `{class}`"),
                );
                d = match did_you_mean(&id.name, members.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None if !members.is_empty() => {
                        let mut m = members.clone();
                        m.truncate(6);
                        d.with_help(format!(
                            "the ontology's {what}s include {}",
                            m.iter()
                                .map(|n| format!("`{n}`"))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ))
                    }
                    None => d.with_help(format!(
                        "declare it in the ontology as an individual of `{class}`"
                    )),
                };
                self.emit(d);
                None
            }
        }
    }

    fn template(&mut self, cx: &mut RuleCx, s: &ast::StringLit) -> Option<Vec<TemplatePart>> {
        let raw = &s.raw;
        let base = s.span.start + 1;
        let mut parts = Vec::new();
        let mut text = String::new();
        let mut ok = true;
        let mut i = 0;
        let bytes = raw.as_bytes();
        while i < bytes.len() {
            match bytes[i] {
                b'\\' if i + 1 < bytes.len() => {
                    text.push(match bytes[i + 1] {
                        b'n' => '\n',
                        b't' => '\t',
                        c => c as char,
                    });
                    i += 2;
                }
                b'{' => {
                    let Some(close) = raw[i..].find('}') else {
                        self.emit(
                            Diagnostic::new(Code::E0501, "unclosed `{` in the description")
                                .at(cx.file, Span::new(base + i, base + i + 1), "opened here")
                                .with_help("close the placeholder: `{name}`"),
                        );
                        ok = false;
                        break;
                    };
                    let name = raw[i + 1..i + close].trim();
                    let span = Span::new(base + i, base + i + close + 1);
                    match cx.by_name.get(name) {
                        Some(&l) => {
                            Self::use_local(cx, l);
                            if !text.is_empty() {
                                parts.push(TemplatePart::Text(std::mem::take(&mut text)));
                            }
                            parts.push(TemplatePart::Local(l));
                        }
                        None => {
                            ok = false;
                            let mut d = Diagnostic::new(
                                Code::E0501,
                                format!(
                                    "placeholder `{{{name}}}` names no variable of rule `{}`",
                                    cx.rule_name
                                ),
                            )
                            .at(cx.file, span, "no such rule variable");
                            d = match did_you_mean(name, cx.locals.iter().map(|l| l.name.as_str()))
                            {
                                Some(sug) => d.with_help(format!("did you mean `{{{sug}}}`?")),
                                None => d.with_help(format!(
                                    "placeholders name the rule's variables: {}",
                                    cx.locals
                                        .iter()
                                        .map(|l| format!("`{{{}}}`", l.name))
                                        .collect::<Vec<_>>()
                                        .join(", ")
                                )),
                            };
                            self.emit(d);
                        }
                    }
                    i += close + 1;
                }
                _ => {
                    let ch_len = raw[i..].chars().next().map(char::len_utf8).unwrap_or(1);
                    text.push_str(&raw[i..i + ch_len]);
                    i += ch_len;
                }
            }
        }
        if !text.is_empty() {
            parts.push(TemplatePart::Text(text));
        }
        ok.then_some(parts)
    }

    /// W0103: a risk rule's doc comment is its meaning for reviewers, and becomes its
    /// `rdfs:comment` and description, so docs/language.md requires one.
    fn doc_contract(&mut self, cx: &RuleCx, r: &ast::RuleDecl) {
        let documented = r.doc.as_ref().is_some_and(|d| !d.text.trim().is_empty());
        if r.kind != RuleKind::Risk || documented {
            return;
        }
        let what = if r.doc.is_some() { "an empty" } else { "no" };
        self.emit(
            Diagnostic::new(
                Code::W0103,
                format!("risk rule `{}` has {what} doc comment", r.name.name),
            )
            .at(
                cx.file,
                r.name.span,
                "say what this risk is in a `///` comment above the rule",
            )
            .with_help(
                "a doc comment is the run of `///` lines directly above the rule; a plain `//` \
                 line ends the run, and `////` is a plain comment",
            ),
        );
    }

    fn kind_contract(&mut self, cx: &RuleCx, r: &ast::RuleDecl, head: &[Atom]) {
        let file = cx.file;
        let head_span = r
            .head
            .first()
            .map(|a| a.span.to(r.head.last().map(|l| l.span).unwrap_or(a.span)))
            .unwrap_or(r.span);
        match r.kind {
            RuleKind::Risk => {
                if !r.head.iter().any(|a| a.pred.name == POSES_RISK_TO) {
                    self.emit(
                        Diagnostic::new(Code::E0601, format!("risk rule `{}` does not conclude `poses_risk_to`", r.name.name))
                            .at(file, head_span, "the head of a risk rule")
                            .with_help("a risk rule concludes `poses_risk_to(source, target)`; other conclusions belong to event or relation rules"),
                    );
                }
                let has = |k: &str| {
                    r.attrs.iter().any(|a| match a {
                        RuleAttr::Type { .. } => k == "type",
                        RuleAttr::Category { .. } => k == "category",
                        RuleAttr::Describe { .. } => k == "describe",
                    })
                };
                for (key, code, example) in [
                    ("type", Code::E0602, "type lead_vehicle_braking_risk"),
                    ("category", Code::E0603, "category vehicle_interaction"),
                    (
                        "describe",
                        Code::E0604,
                        "describe \"{lead} ahead of {ego} brakes hard\"",
                    ),
                ] {
                    if !has(key) {
                        self.emit(
                            Diagnostic::new(
                                code,
                                format!("risk rule `{}` has no `{key}`", r.name.name),
                            )
                            .at(file, r.name.span, format!("missing `{key}`"))
                            .with_help(format!(
                                "add a line after the rule's name, e.g. `{example}`"
                            )),
                        );
                    }
                }
            }
            RuleKind::Event => {
                for (a, h) in r
                    .head
                    .iter()
                    .zip(head.iter().map(Some).chain(std::iter::repeat(None)))
                {
                    let kind =
                        h.map(|h| h.kind)
                            .or_else(|| match self.vocab.kind_of(&a.pred.name) {
                                Some(TermKind::ObjectProperty) => Some(PredKind::ObjectProperty),
                                Some(TermKind::DataProperty) => Some(PredKind::DataProperty),
                                Some(TermKind::Class) => Some(PredKind::Class),
                                _ => None,
                            });
                    if matches!(
                        kind,
                        Some(PredKind::ObjectProperty | PredKind::DataProperty)
                    ) {
                        self.emit(
                            Diagnostic::new(Code::E0605, format!("event rule `{}` concludes the property `{}`", r.name.name, a.pred.name))
                                .at(file, a.span, "an event rule concludes classes")
                                .with_help("make this a `relation rule`, or conclude a class such as `HardBraking(x @ f)`"),
                        );
                    }
                }
            }
            RuleKind::Relation => {
                for a in &r.head {
                    match self.vocab.kind_of(&a.pred.name) {
                        Some(TermKind::Class) => self.emit(
                            Diagnostic::new(Code::E0605, format!("relation rule `{}` concludes the class `{}`", r.name.name, a.pred.name))
                                .at(file, a.span, "a relation rule concludes properties")
                                .with_help("make this an `event rule`"),
                        ),
                        _ if a.pred.name == POSES_RISK_TO => self.emit(
                            Diagnostic::new(Code::E0605, format!("relation rule `{}` concludes `poses_risk_to`", r.name.name))
                                .at(file, a.span, "risks are concluded by risk rules")
                                .with_help("make this a `risk rule` with a `type`, a `category` and a `describe`"),
                        ),
                        _ => {}
                    }
                }
            }
        }
    }

    fn unused(&mut self, cx: &RuleCx) {
        for (i, l) in cx.locals.iter().enumerate() {
            // A declaration whose class was reported unknown is not also reported unused.
            let poisoned = matches!(&l.kind, LocalKind::Entity { class } if class.is_empty());
            if cx.uses[i] == 0 && !l.name.starts_with('_') && !poisoned {
                let what = match l.kind {
                    LocalKind::Entity { .. } => "declared",
                    LocalKind::Number { .. } => "bound",
                };
                self.emit(
                    Diagnostic::new(
                        Code::W0102,
                        format!("variable `{}` is {what} but never used", l.name),
                    )
                    .at(cx.file, l.span, "unused")
                    .with_help(format!(
                        "remove it, or name it `_{}` if it is there on purpose",
                        l.name
                    )),
                );
            }
        }
    }
}

use ast::RuleAttr;

/// The `let`s a `let`'s value names, in the order they appear.
fn let_uses(cx: &RuleCx, id: LocalId) -> Vec<LocalId> {
    let mut uses = Vec::new();
    let mut stack: Vec<&ast::Expr> = cx.lets.get(&id).copied().into_iter().collect();
    while let Some(e) = stack.pop() {
        match &e.kind {
            ExprKind::Name(n) => {
                if let Some(&l) = cx.by_name.get(&n.name).filter(|l| cx.lets.contains_key(l)) {
                    uses.push(l);
                }
            }
            ExprKind::Paren(inner) | ExprKind::Neg(inner) => stack.push(inner),
            // Pushed last operand first, so that they are taken in the order written.
            ExprKind::Binary { lhs, rhs, .. } => stack.extend([&**rhs, &**lhs]),
            ExprKind::Call { args, .. } => stack.extend(args.iter().rev()),
            ExprKind::Number(_) | ExprKind::State { .. } => {}
        }
    }
    uses
}

fn display_dim(d: Dim) -> String {
    if d.is_none() {
        "1".to_string()
    } else {
        d.to_string()
    }
}

fn literal_kind(q: &ast::Quantity, v: f64) -> Lit {
    if v == 0.0 {
        Lit::Zero
    } else if q.unit.is_none() {
        Lit::Bare {
            text: format!("{}{}", if q.negative { "-" } else { "" }, q.digits),
        }
    } else {
        Lit::No
    }
}

/// `-x` once `x` is checked: a literal folds, a bare literal keeps its text.
fn negated(x: Expr, t: Ty) -> (Expr, Ty) {
    let t = match t {
        Ty::Num {
            dim,
            lit: Lit::Bare { text },
        } => Ty::Num {
            dim,
            lit: Lit::Bare {
                text: format!("-{text}"),
            },
        },
        t => t,
    };
    match x {
        Expr::Number(v) => (Expr::Number(-v), t),
        x => (
            Expr::Unary {
                op: UnaryFn::Neg,
                arg: Box::new(x),
            },
            t,
        ),
    }
}

/// The text of a literal-only expression, for "write `2 s`" help.
fn source_number(lhs: &ast::Expr, rhs: &ast::Expr, op: BinOp) -> String {
    fn text(e: &ast::Expr) -> String {
        match &e.kind {
            ExprKind::Number(q) => format!("{}{}", if q.negative { "-" } else { "" }, q.digits),
            ExprKind::Neg(i) => format!("-{}", text(i)),
            ExprKind::Paren(i) => format!("({})", text(i)),
            ExprKind::Binary { op, lhs, rhs, .. } => {
                format!("{} {} {}", text(lhs), op.as_str(), text(rhs))
            }
            _ => "…".to_string(),
        }
    }
    format!("({} {} {})", text(lhs), op.as_str(), text(rhs))
}

// ---- tests ------------------------------------------------------------------------------

struct TestCx {
    file: FileId,
    individuals: BTreeMap<String, (String, Span)>,
    poisoned: HashSet<String>,
    states: Vec<(String, String)>,
    /// The value each subject was given for each functional data property, and where.
    functional_values: HashMap<(String, String), (f64, Span)>,
}

impl<'a> Checker<'a> {
    fn test(&mut self, file: FileId, t: &ast::TestDecl) -> Option<Test> {
        let before = self.diags.iter().filter(|d| d.is_error()).count();
        let suppressed_before = self.suppressed;
        let mut cx = TestCx {
            file,
            individuals: BTreeMap::new(),
            poisoned: HashSet::new(),
            states: Vec::new(),
            functional_values: HashMap::new(),
        };
        let mut out = Test {
            name: t.name.name.clone(),
            file,
            span: t.span,
            individuals: Vec::new(),
            states: Vec::new(),
            facts: Vec::new(),
            expects: Vec::new(),
        };
        // Declarations first, so facts may use individuals declared further down.
        for e in &t.entries {
            if let ast::TestEntry::Facts { items, .. } = e {
                for f in items {
                    if let ast::FactItem::Decl { var, class, span } = f {
                        if let Some((_, prev)) = cx.individuals.get(&var.name) {
                            let prev = *prev;
                            self.emit(
                                Diagnostic::new(
                                    Code::E0202,
                                    format!("test individual `{}` is declared twice", var.name),
                                )
                                .at(file, var.span, "declared again here")
                                .with_secondary(
                                    file,
                                    prev,
                                    "first declared here",
                                ),
                            );
                            continue;
                        }
                        let c = self.class_name(file, class).unwrap_or_default();
                        cx.individuals.insert(var.name.clone(), (c.clone(), *span));
                        out.individuals.push((var.name.clone(), c.clone()));
                        if !c.is_empty() {
                            out.facts.push(Fact {
                                pred: c,
                                kind: PredKind::Class,
                                args: vec![Value::Individual(var.name.clone())],
                            });
                        }
                    }
                }
            }
        }
        for e in &t.entries {
            match e {
                ast::TestEntry::Facts { items, .. } => {
                    for f in items {
                        match f {
                            ast::FactItem::Decl { .. } => {}
                            ast::FactItem::Atom(a) => {
                                if let Some(fact) = self.fact_atom(&mut cx, a) {
                                    out.facts.push(fact);
                                }
                            }
                            ast::FactItem::Data {
                                subject, assigns, ..
                            } => {
                                let Some((sv, sty)) = self.test_term(&mut cx, subject) else {
                                    continue;
                                };
                                for asg in assigns {
                                    if let Some(fact) =
                                        self.data_assign(&mut cx, &sv, &sty, subject.span(), asg)
                                    {
                                        out.facts.push(fact);
                                    }
                                }
                            }
                        }
                    }
                }
                ast::TestEntry::Expect(x) => {
                    let fact = self.fact_atom(&mut cx, &x.atom);
                    let by = match &x.by {
                        Some(r) if self.is_rule(&r.name) => Some(r.name.clone()),
                        Some(r) if self.is_broken_rule(&r.name) => None,
                        Some(r) => {
                            let mut d =
                                Diagnostic::new(Code::E0101, format!("unknown rule `{}`", r.name))
                                    .at(file, r.span, "no rule of this name");
                            if let Some(s) =
                                did_you_mean(&r.name, self.globals.rules.keys().map(String::as_str))
                            {
                                d = d.with_help(format!("did you mean `{s}`?"));
                            }
                            self.emit(d);
                            None
                        }
                        None => None,
                    };
                    if let Some(fact) = fact {
                        out.expects.push(Expect {
                            fact,
                            by,
                            negated: x.negated,
                            text: String::new(),
                            span: x.span,
                        });
                    }
                }
            }
        }
        out.states = cx.states;
        let after = self.diags.iter().filter(|d| d.is_error()).count();
        (after == before && self.suppressed == suppressed_before).then_some(out)
    }

    /// A name in a test; `example` is the class its E0201 help declares it with (`Car`, or
    /// `CurrentFrame` for the frame of `x @ f`).
    fn test_ident(
        &mut self,
        cx: &mut TestCx,
        id: &ast::Ident,
        example: &str,
    ) -> Option<(Value, TermTy)> {
        if let Some((class, _)) = cx.individuals.get(&id.name) {
            let classes = if class.is_empty() {
                Vec::new()
            } else {
                vec![class.clone()]
            };
            return Some((
                Value::Individual(id.name.clone()),
                TermTy::Entity {
                    name: id.name.clone(),
                    classes,
                },
            ));
        }
        if let Some(ind) = self.vocab.individuals.get(&id.name) {
            return Some((
                Value::Individual(id.name.clone()),
                TermTy::Entity {
                    name: id.name.clone(),
                    classes: ind.types.clone(),
                },
            ));
        }
        if let Some((value, dim)) = self.constant(&id.name) {
            return Some((Value::Number(value), TermTy::Num { dim, lit: Lit::No }));
        }
        if cx.poisoned.insert(id.name.clone()) && !self.is_broken_constant(&id.name) {
            let cands = cx
                .individuals
                .keys()
                .map(String::as_str)
                .chain(self.vocab.individuals.keys().map(String::as_str));
            let mut d = Diagnostic::new(
                Code::E0201,
                format!("unknown individual `{}` in test", id.name),
            )
            .at(cx.file, id.span, "not declared in the `facts` block");
            d = match did_you_mean(&id.name, cands) {
                Some(s) => d.with_help(format!("did you mean `{s}`?")),
                None => d.with_help(format!(
                    "declare it in `facts`, e.g. `{}: {example}`",
                    id.name
                )),
            };
            self.emit(d);
        }
        None
    }

    fn test_term(&mut self, cx: &mut TestCx, t: &ast::Term) -> Option<(Value, TermTy)> {
        match t {
            ast::Term::Var(id) => self.test_ident(cx, id, "Car"),
            ast::Term::Lit(q) => {
                let (v, dim) = quantity_value(cx.file, q, self.diags)?;
                Some((
                    Value::Number(v),
                    TermTy::Num {
                        dim,
                        lit: literal_kind(q, v),
                    },
                ))
            }
            ast::Term::State { entity, frame, .. } => {
                let e = self.test_ident(cx, entity, "Car");
                let f = self.test_ident(cx, frame, "CurrentFrame");
                let (Some((Value::Individual(en), _)), Some((Value::Individual(fr), fty))) = (e, f)
                else {
                    return None;
                };
                if let TermTy::Entity { classes, .. } = &fty {
                    if !classes.is_empty() && !classes.iter().any(|c| self.is_frame_class(c)) {
                        self.emit(
                            Diagnostic::new(
                                Code::E0205,
                                format!(
                                    "`@` needs a frame on its right, but `{fr}` is a `{}`",
                                    classes[0]
                                ),
                            )
                            .at(cx.file, frame.span, "not a frame")
                            .with_help(format!("declare it as a frame: `{fr}: Frame`")),
                        );
                        return None;
                    }
                }
                if !cx.states.contains(&(en.clone(), fr.clone())) {
                    cx.states.push((en.clone(), fr.clone()));
                }
                let _ = state_name;
                Some((
                    Value::State {
                        entity: en.clone(),
                        frame: fr,
                    },
                    TermTy::State { entity: en },
                ))
            }
        }
    }

    fn fact_atom(&mut self, cx: &mut TestCx, a: &ast::Atom) -> Option<Fact> {
        let kind = self.pred(cx.file, a);
        let args: Vec<Option<(Value, TermTy)>> =
            a.args.iter().map(|t| self.test_term(cx, t)).collect();
        let kind = kind?;
        if !self.atom_arity_ok(cx.file, a, kind) {
            return None;
        }
        let args: Vec<(Value, TermTy)> = args.into_iter().collect::<Option<Vec<_>>>()?;
        let tys: Vec<&TermTy> = args.iter().map(|(_, t)| t).collect();
        self.check_signature(cx.file, a, kind, &tys);
        let name = a.pred.name.as_str();
        Some(Fact {
            pred: name.to_string(),
            kind,
            args: args.into_iter().map(|(v, _)| v).collect(),
        })
    }

    fn data_assign(
        &mut self,
        cx: &mut TestCx,
        subject: &Value,
        sty: &TermTy,
        sspan: Span,
        asg: &ast::Assign,
    ) -> Option<Fact> {
        let name = asg.prop.name.as_str();
        match self.vocab.kind_of(name) {
            Some(TermKind::DataProperty) => {}
            Some(k) => {
                self.emit(
                    Diagnostic::new(
                        Code::E0102,
                        format!("`{name}` is {}, not a data property", kind_word(k)),
                    )
                    .at(cx.file, asg.prop.span, "a data block sets data properties")
                    .with_help(format!(
                        "write it as a fact of its own, e.g. `{name}(a, b)`"
                    )),
                );
                return None;
            }
            None => {
                if self.seen_unknown(cx.file, name, asg.prop.span) {
                    return None;
                }
                let mut d = Diagnostic::new(Code::E0101, format!("unknown data property `{name}`"))
                    .at(
                        cx.file,
                        asg.prop.span,
                        "not a data property of the ontology",
                    );
                if let Some(s) =
                    did_you_mean(name, self.vocab.data_properties.keys().map(String::as_str))
                {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.emit(d);
                return None;
            }
        }
        let p = self
            .vocab
            .data_properties
            .get(name)
            .cloned()
            .unwrap_or_default();
        self.check_fit(cx.file, sspan, sty, &p.domain, name, Role::Domain);
        let (value, vty) = match &asg.value {
            ast::FactValue::Num(q) => {
                let (v, dim) = quantity_value(cx.file, q, self.diags)?;
                (
                    v,
                    TermTy::Num {
                        dim,
                        lit: literal_kind(q, v),
                    },
                )
            }
            ast::FactValue::Bool(b, _) => (
                if *b { 1.0 } else { 0.0 },
                TermTy::Num {
                    dim: Dim::NONE,
                    lit: Lit::No,
                },
            ),
            ast::FactValue::Str(s) => {
                self.emit(
                    Diagnostic::new(Code::E0302, format!("`{name}` cannot take a string value"))
                        .at(cx.file, s.span, "a string")
                        .with_help("data values in tests are numbers (with units) or booleans"),
                );
                return None;
            }
        };
        let want = self.prop_dim(cx.file, name, asg.prop.span);
        self.check_value(cx.file, name, want, &vty, asg.value.span());
        if p.functional {
            let shown = subject.to_string();
            let here = asg.value.span();
            match cx.functional_values.get(&(shown.clone(), name.to_string())) {
                Some(&(first, at)) if first != value => {
                    self.emit(
                        Diagnostic::new(
                            Code::E0702,
                            format!("`{shown}` is given more than one value of `{name}`"),
                        )
                        .at(cx.file, here, "another value")
                        .with_secondary(cx.file, at, "the first")
                        .with_help(format!(
                            "`{name}` is functional (one value per subject): keep one, or give \
                             the other to another state (another frame)"
                        )),
                    );
                    return None;
                }
                Some(_) => {}
                None => {
                    cx.functional_values
                        .insert((shown, name.to_string()), (value, here));
                }
            }
        }
        Some(Fact {
            pred: name.to_string(),
            kind: PredKind::DataProperty,
            args: vec![subject.clone(), Value::Number(value)],
        })
    }
}

/// The number of a literal (`3`, `-4`), without its unit.
fn literal_digits(e: &ast::Expr) -> Option<String> {
    match &e.kind {
        ExprKind::Number(q) => Some(format!("{}{}", if q.negative { "-" } else { "" }, q.digits)),
        ExprKind::Neg(inner) => literal_digits(inner).map(|d| format!("-{d}")),
        ExprKind::Paren(inner) => literal_digits(inner),
        _ => None,
    }
}

/// "1 was given", "3 were given".
fn given(n: usize) -> String {
    if n == 1 {
        "1 was given".to_string()
    } else {
        format!("{n} were given")
    }
}
