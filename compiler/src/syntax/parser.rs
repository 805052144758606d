//! Text → AST. The pest grammar (`grammar.pest`) is applied to one top-level item at a time;
//! a syntax error costs only the item it is in, and the names of broken items are kept so
//! that later passes do not report uses of them as unknown.

use super::ast::*;
use super::lexical;
use crate::diagnostics::{Code, Diagnostic};
use crate::source::FileId;
use pest::iterators::Pair;
use pest::Parser as _;
use std::cell::{Cell, RefCell};

#[derive(pest_derive::Parser)]
#[grammar = "syntax/grammar.pest"]
struct DrklParser;

/// An item that failed to parse, by the kind and name its first words announce.
#[derive(Debug, Clone, PartialEq)]
pub struct BrokenItem {
    /// `module`, `const`, `rule` or `test`.
    pub kind: &'static str,
    pub name: Option<String>,
}

#[derive(Debug, Clone, Default)]
pub struct Parsed {
    pub ast: SourceFile,
    pub diagnostics: Vec<Diagnostic>,
    pub broken: Vec<BrokenItem>,
    pub comments: Vec<lexical::Comment>,
}

pub fn parse(file: FileId, text: &str) -> Parsed {
    let scan = lexical::scan(text);
    let mut out = Parsed {
        comments: scan.comments.clone(),
        ..Parsed::default()
    };
    for chunk in &scan.items {
        let (start, src) = (chunk.span.start, &text[chunk.span.start..chunk.span.end]);
        // pest and the AST builder recurse once per pair of parentheses: the lexical scan
        // measured them. The item is skipped; its text outside the deep groups is still
        // parsed, for its other syntax errors.
        if let Some(first) = chunk.too_deep.first() {
            out.diagnostics
                .push(too_deep_parens(file, first.span.start, chunk.paren_depth));
            if let Some(masked) = mask_groups(src, start, &chunk.too_deep) {
                if let Err(e) = DrklParser::parse(Rule::item_only, &masked) {
                    let e = detailed_error(&masked, e);
                    out.diagnostics.push(syntax_error(file, start, &masked, &e));
                }
            }
            out.broken.push(broken_item(src));
            continue;
        }
        match DrklParser::parse(Rule::item_only, src) {
            Ok(mut pairs) => {
                let b = Builder::new(file, start, src);
                // item_only = ${ SOI ~ item_body }, item_body = !{ item ~ EOI }: the item is
                // the first pair inside item_body.
                let body = pairs.next().and_then(|p| p.into_inner().next());
                if let Some(item) = body.and_then(|p| p.into_inner().next()) {
                    let item = b.item(item);
                    // An expression past the nesting limit, or a name spaced from its `(`:
                    // the item is dropped as if it did not parse.
                    let problems = b.problems.into_inner();
                    if !problems.is_empty() {
                        out.diagnostics.extend(problems);
                        out.broken.push(broken_item(src));
                        continue;
                    }
                    out.ast.items.push(item);
                }
            }
            Err(e) => {
                let e = detailed_error(src, e);
                out.diagnostics.push(syntax_error(file, start, src, &e));
                out.broken.push(broken_item(src));
            }
        }
    }
    out
}

/// Serialises the parses that collect pest's error detail (see [`detailed_error`]).
static ERROR_DETAIL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// The error of an item that did not parse, parsed again with pest's error detail on: the
/// literal tokens the grammar expected, for the message. Collecting them costs every parse
/// (a third of the time of one that succeeds), so items parse without it first; most do.
/// pest's switch is one flag for the whole process, read as a parse starts: it is on only
/// while the lock is held, so another thread's parse of an item never switches it off under
/// this one (its own parse would only be slower while the flag is on, never different).
fn detailed_error(src: &str, plain: pest::error::Error<Rule>) -> pest::error::Error<Rule> {
    let _held = ERROR_DETAIL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    pest::set_error_detail(true);
    let result = DrklParser::parse(Rule::item_only, src);
    pest::set_error_detail(false);
    // Parsing does not depend on the flag, so the same text fails again; were it ever not
    // so, the error without detail still says where.
    result.err().unwrap_or(plain)
}

/// How deeply expressions may nest: each `(...)`, function call, `-` and binary operator is
/// one level (`a + b + c` is two). The AST builder, the type checker, lowering and the formatter
/// all recurse on expressions; at this depth they fit a 2 MiB thread's stack in a debug build
/// with room to spare (`tests/nesting.rs` runs them there on a 1 MiB one). Real rules nest a
/// handful of levels.
pub const MAX_NESTING: usize = 64;

const NESTING_HELP: &str =
    "name a part of the expression with `let` (`let part = ...`) and use `part` in its place";

fn too_deep_parens(file: FileId, at: usize, depth: usize) -> Diagnostic {
    Diagnostic::new(
        Code::E0002,
        format!("parentheses nest {depth} levels deep; at most {MAX_NESTING} are allowed"),
    )
    .at(
        file,
        Span::new(at, at + 1),
        format!("level {} opens here", MAX_NESTING + 1),
    )
    .with_help(NESTING_HELP)
}

/// The item's text with each too-deep group (absolute spans, `offset` the item's start) made
/// `(0)` padded with spaces, newlines kept: byte offsets and lines stay those of the file, and
/// the parentheses nest no deeper than the limit allows pest. `None` when a group is never
/// closed: the text after it is part of it, and no other error can be told apart.
fn mask_groups(src: &str, offset: usize, groups: &[lexical::DeepGroup]) -> Option<String> {
    let mut bytes = src.as_bytes().to_vec();
    for g in groups {
        if !g.closed {
            return None;
        }
        let (from, to) = (g.span.start - offset, g.span.end - offset);
        let mut zero = false;
        for b in &mut bytes[from + 1..to - 1] {
            if *b != b'\n' {
                *b = if zero { b' ' } else { b'0' };
                zero = true;
            }
        }
    }
    // Every byte of a group was replaced by an ASCII one, so no character was cut.
    String::from_utf8(bytes).ok()
}

fn broken_item(src: &str) -> BrokenItem {
    let words: Vec<&str> = src
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .flat_map(|l| l.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')))
        .filter(|w| !w.is_empty())
        .take(3)
        .collect();
    let (kind, name) = match words.as_slice() {
        ["module", n, ..] => ("module", Some(*n)),
        ["const", n, ..] => ("const", Some(*n)),
        ["test", n, ..] => ("test", Some(*n)),
        [_, "rule", n] => ("rule", Some(*n)),
        [w, ..] if *w == "module" || *w == "const" || *w == "test" => (
            if *w == "module" {
                "module"
            } else if *w == "const" {
                "const"
            } else {
                "test"
            },
            None,
        ),
        _ => ("rule", None),
    };
    BrokenItem {
        kind,
        name: name.map(str::to_string),
    }
}

/// The order in which kinds of expected things are listed in a syntax error.
const RULE_PRIORITY: &[&str] = &[
    "a comparison operator (`<`, `<=`, `>`, `>=`, `==`, `!=`)",
    "a name",
    "a number",
    "a string",
    "a unit",
    "`let`",
    "an expression",
];

fn describe_rule(r: &Rule) -> Option<&'static str> {
    Some(match r {
        Rule::ident | Rule::var_term => "a name",
        Rule::number | Rule::quantity | Rule::quantity_unsigned => "a number",
        Rule::string => "a string",
        Rule::cmp_op => "a comparison operator (`<`, `<=`, `>`, `>=`, `==`, `!=`)",
        Rule::add_op | Rule::mul_op => return None,
        Rule::expr | Rule::product | Rule::unary | Rule::paren | Rule::call => "an expression",
        Rule::module_decl => "`module`",
        Rule::const_decl => "`const`",
        Rule::rule_decl
        | Rule::rule_kind
        | Rule::kind_event
        | Rule::kind_relation
        | Rule::kind_risk => "`event rule`, `relation rule` or `risk rule`",
        Rule::test_decl => "`test`",
        Rule::doc | Rule::doc_line => return None,
        Rule::type_attr => "`type`",
        Rule::category_attr => "`category`",
        Rule::describe_attr => "`describe`",
        Rule::body => "`{`",
        Rule::head => "a head atom",
        Rule::let_item => "`let`",
        Rule::decl_item => "a declaration `x: Class`",
        Rule::comparison => "a comparison",
        Rule::atom => "an atom",
        Rule::term | Rule::state_term => "a term",
        Rule::source_attr => "`source`",
        Rule::facts_block => "`facts`",
        Rule::expect_item => "`expect`",
        Rule::by_clause => "`by`",
        Rule::not_kw => "`not`",
        Rule::data_block => "a data block",
        Rule::assign => "`prop = value`",
        Rule::fact_value | Rule::boolean => "a value",
        Rule::unit | Rule::unit_factor => "a unit",
        Rule::EOI => "the end of the item",
        _ => return None,
    })
}

/// What the user wrote at `pos`: a word, a symbol, or the end of input.
fn found_at(src: &str, pos: usize) -> String {
    let rest = &src[pos.min(src.len())..];
    let rest = rest.trim_start_matches([' ', '\t', '\r']);
    match rest.chars().next() {
        None => "the end of the file".into(),
        Some('\n') => "the end of the line".into(),
        Some(c) if c.is_ascii_alphanumeric() || c == '_' => {
            let w: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
                .collect();
            format!("`{w}`")
        }
        Some(c) if "=<>!".contains(c) => {
            let op: String = rest.chars().take_while(|c| "=<>!".contains(*c)).collect();
            format!("`{op}`")
        }
        Some(c) => format!("`{c}`"),
    }
}

fn syntax_error(
    file: FileId,
    offset: usize,
    src: &str,
    e: &pest::error::Error<Rule>,
) -> Diagnostic {
    use pest::error::{ErrorVariant, InputLocation};
    let pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let found = found_at(src, pos);
    // The structural tokens the grammar would have accepted (`}`, `=>`, `,`...), most telling
    // first, then the kinds of thing (a name, a number...). Operators and the characters that
    // start a name or number are left out: they are noise in a message.
    const STRUCTURAL: &[&str] = &["}", ")", "=>", ",", "{", ":", "=", "@"];
    let mut tokens: Vec<usize> = Vec::new();
    if let Some(attempts) = e.parse_attempts() {
        for t in attempts.expected_tokens() {
            if let Some(i) = STRUCTURAL.iter().position(|s| *s == t.to_string()) {
                tokens.push(i);
            }
        }
    }
    tokens.sort();
    tokens.dedup();
    let mut expected: Vec<String> = tokens
        .iter()
        .map(|i| format!("`{}`", STRUCTURAL[*i]))
        .collect();
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        let mut described: Vec<(usize, &str)> = positives
            .iter()
            .filter_map(describe_rule)
            .map(|d| {
                (
                    RULE_PRIORITY
                        .iter()
                        .position(|p| *p == d)
                        .unwrap_or(RULE_PRIORITY.len()),
                    d,
                )
            })
            .collect();
        described.sort();
        described.dedup();
        expected.extend(described.into_iter().map(|(_, d)| d.to_string()));
    }
    let mut seen = std::collections::HashSet::new();
    expected.retain(|x| seen.insert(x.clone()));
    const SHOWN: usize = 3;
    let more = expected.len() > SHOWN;
    expected.truncate(SHOWN);
    let message = match expected.as_slice() {
        [] => format!("unexpected {found}"),
        [one] => format!("expected {one}, found {found}"),
        many => {
            let (last, init) = many.split_last().unwrap_or((&many[0], &[]));
            let tail = if more { ", ..." } else { "" };
            format!(
                "expected {} or {last}{tail}, found {found}",
                init.join(", ")
            )
        }
    };
    // Point at the offending token rather than an empty range.
    let rest = &src[pos.min(src.len())..];
    let lead = rest.len() - rest.trim_start_matches([' ', '\t', '\r']).len();
    let abs = offset + pos + lead;
    let token = found.trim_matches('`');
    let len = if found.starts_with('`') {
        token.len()
    } else {
        0
    };
    let label = match expected.first() {
        Some(x) => format!("expected {x}"),
        None => "not expected here".to_string(),
    };
    let rest_of_line = rest
        .trim_start_matches([' ', '\t', '\r'])
        .lines()
        .next()
        .unwrap_or("");
    let unterminated = token == "\"" && !rest_of_line[1.min(rest_of_line.len())..].contains('"');
    // `Stopped (p)` where an atom must be: the name is there, its `(` is not next to it.
    let applied_expected = matches!(&e.variant,
        ErrorVariant::ParsingError { positives, .. } if positives.contains(&Rule::applied));
    let spaced_paren = rest_of_line
        .strip_prefix(token)
        .filter(|_| {
            applied_expected && token.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        })
        .and_then(|tail| {
            tail.trim_start_matches([' ', '\t'])
                .starts_with('(')
                .then_some(tail)
        })
        .filter(|tail| tail.starts_with([' ', '\t']));
    let mut d = if let Some(tail) = spaced_paren {
        let gap = tail.len() - tail.trim_start_matches([' ', '\t']).len();
        spaced_from_paren(file, token, Span::new(abs, abs + len + gap + 1))
    } else if unterminated {
        Diagnostic::new(Code::E0001, "unterminated string")
            .at(
                file,
                Span::new(abs, abs + 1),
                "this string is not closed on its line",
            )
            .with_help("close the string with `\"` before the end of the line")
    } else {
        Diagnostic::new(Code::E0001, message).at(file, Span::new(abs, abs + len), label)
    };
    if let Some(name) = spaced_name(&src[..pos + lead]).filter(|_| token == "(") {
        d = d.with_help(format!(
            "write `{name}(` without the space: a name and its `(` are written together"
        ));
    }
    // `a < b and c > d`: `and` reads as a name, and the error lands on what follows it.
    let joiner = spaced_name(&src[..pos + lead]).filter(|w| matches!(*w, "and" | "or"));
    match joiner {
        Some("and") => {
            d = d.with_help(
                "DRKL has no `and`: put each condition on a line of its own (all of a body's \
                 lines must hold)",
            )
        }
        Some(_) => {
            d = d.with_help(
                "DRKL has no `or`: write one rule per alternative (a fact holds when any rule \
                 derives it)",
            )
        }
        None => {}
    }
    let comparison_expected = matches!(&e.variant,
        ErrorVariant::ParsingError { positives, .. } if positives.contains(&Rule::cmp_op));
    match token {
        "not" if expected.iter().any(|x| x == "`let`") => {
            d = d.with_help(
                "a rule body has no `not`: rules are monotone, as SWRL and OWL 2 RL are, so state \
                 what holds instead (a comparison such as `acceleration(a @ f) > -0.5 m/s^2`, or \
                 a class that a rule asserts); `not` is for a test's `expect not`",
            )
        }
        "=<" => d = d.with_help("did you mean `<=`?"),
        "&&" | "&" => d = d.with_help("DRKL has no `&&`: put each condition on a line of its own"),
        "||" | "|" => d = d.with_help("DRKL has no `||`: write one rule per alternative"),
        "=" if comparison_expected => {
            d = d.with_help(
                "compare with `==`; a single `=` gives a value (`let x = ...`, a test's facts)",
            )
        }
        "=>" if expected.first().is_some_and(|x| x == "`}`") => {
            d = d.with_help("close the rule body with `}` before `=>`")
        }
        _ => {}
    }
    if pos == 0 && token == "rule" {
        return Diagnostic::new(Code::E0001, "a rule without its kind")
            .at(
                file,
                Span::new(abs, abs + len),
                "`event`, `relation` or `risk` goes here",
            )
            .with_help(
                "write `event rule` (it derives an event), `relation rule` (a relation between \
                 entities) or `risk rule` (a risk, with its `type` and `category`)",
            );
    }
    if pos == 0 && expected.iter().any(|x| x == "`module`") {
        d = d.with_help(
            "every item starts with `module`, `const`, `event rule`, `relation rule`, `risk rule` or `test`",
        );
    }
    d
}

/// E0001 for `name (`, `span` from the name to the `(`.
fn spaced_from_paren(file: FileId, name: &str, span: Span) -> Diagnostic {
    Diagnostic::new(Code::E0001, format!("a space between `{name}` and `(`"))
        .at(file, span, "a name and its `(` are written together")
        .with_help(format!(
            "write `{name}(`: after a space, `(` opens a new expression (to start a body line \
             with `(`, put it on a line of its own)"
        ))
}

/// The name that ends `before` after spaces or tabs (`speed ` → `speed`), if one does.
fn spaced_name(before: &str) -> Option<&str> {
    let trimmed = before.trim_end_matches([' ', '\t']);
    let name_start = trimmed
        .char_indices()
        .rev()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let name = &trimmed[name_start..];
    let starts_well = name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_');
    (trimmed.len() < before.len() && starts_well).then_some(name)
}

/// Builds one item's AST from its pest pairs, measuring expressions on the way down.
struct Builder<'s> {
    file: FileId,
    offset: usize,
    /// The item's text (pest's positions are into it).
    src: &'s str,
    /// E0002 and E0001 found while building: the item is dropped.
    problems: RefCell<Vec<Diagnostic>>,
    /// The nesting of the expression being built (see [`Builder::node`]).
    depth: Cell<Depth>,
}

#[derive(Clone, Copy, Default)]
struct Depth {
    /// The deepest level of a node with operands.
    max: usize,
    /// The first (in the text) of the nodes one level past [`MAX_NESTING`], and what it is.
    over: Option<(Span, &'static str)>,
}

impl<'s> Builder<'s> {
    fn new(file: FileId, offset: usize, src: &'s str) -> Self {
        Builder {
            file,
            offset,
            src,
            problems: RefCell::new(Vec::new()),
            depth: Cell::new(Depth::default()),
        }
    }

    fn span(&self, p: &Pair<Rule>) -> Span {
        let s = p.as_span();
        let len = trimmed_len(p.as_str());
        Span::new(self.offset + s.start(), self.offset + s.start() + len)
    }

    fn ident(&self, p: Pair<Rule>) -> Ident {
        Ident {
            name: p.as_str().to_string(),
            span: self.span(&p),
        }
    }

    fn doc(&self, p: Pair<Rule>) -> Doc {
        // Not `self.span`: that trims trailing comments, and a doc block is made of them.
        let s = p.as_span();
        let span = Span::new(
            self.offset + s.start(),
            self.offset + s.start() + s.as_str().trim_end().len(),
        );
        let lines: Vec<&str> = p
            .into_inner()
            .map(|l| {
                let t = l.as_str().trim_start_matches("///");
                t.strip_prefix(' ').unwrap_or(t).trim_end()
            })
            .collect();
        Doc {
            text: lines.join("\n"),
            span,
        }
    }

    fn string(&self, p: Pair<Rule>) -> StringLit {
        let span = self.span(&p);
        let raw = p
            .into_inner()
            .next()
            .map(|i| i.as_str().to_string())
            .unwrap_or_default();
        let mut value = String::new();
        let mut chars = raw.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                match chars.next() {
                    Some('n') => value.push('\n'),
                    Some('t') => value.push('\t'),
                    Some(o) => value.push(o),
                    None => {}
                }
            } else {
                value.push(c);
            }
        }
        StringLit { value, raw, span }
    }

    fn quantity(&self, p: Pair<Rule>) -> Quantity {
        let span = self.span(&p);
        let mut q = Quantity {
            negative: false,
            digits: String::new(),
            value: 0.0,
            unit: None,
            span,
        };
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::neg => q.negative = true,
                Rule::number => q.digits = i.as_str().to_string(),
                Rule::unit => {
                    q.unit = Some(UnitText {
                        text: i.as_str().to_string(),
                        span: self.span(&i),
                    })
                }
                _ => {}
            }
        }
        // The grammar admits only well-formed decimal numbers; overflow becomes infinity.
        let v: f64 = q.digits.parse().unwrap_or(f64::INFINITY);
        q.value = if q.negative { -v } else { v };
        q
    }

    fn item(&self, p: Pair<Rule>) -> Item {
        match p.as_rule() {
            Rule::module_decl => Item::Module(self.module(p)),
            Rule::const_decl => Item::Const(self.constant(p)),
            Rule::rule_decl => Item::Rule(self.rule(p)),
            _ => Item::Test(self.test(p)),
        }
    }

    fn module(&self, p: Pair<Rule>) -> ModuleDecl {
        let span = self.span(&p);
        let mut doc = None;
        let mut name = None;
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::doc => doc = Some(self.doc(i)),
                Rule::ident => name = Some(self.ident(i)),
                _ => {}
            }
        }
        ModuleDecl {
            doc,
            name: name.unwrap_or_else(|| empty_ident(span)),
            span,
        }
    }

    fn constant(&self, p: Pair<Rule>) -> ConstDecl {
        let span = self.span(&p);
        let (mut doc, mut name, mut value, mut source) = (None, None, None, None);
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::doc => doc = Some(self.doc(i)),
                Rule::ident => name = Some(self.ident(i)),
                Rule::quantity => value = Some(self.quantity(i)),
                Rule::source_attr => source = i.into_inner().next().map(|s| self.string(s)),
                _ => {}
            }
        }
        ConstDecl {
            doc,
            name: name.unwrap_or_else(|| empty_ident(span)),
            value: value.unwrap_or(Quantity {
                negative: false,
                digits: "0".into(),
                value: 0.0,
                unit: None,
                span,
            }),
            source,
            span,
        }
    }

    fn rule(&self, p: Pair<Rule>) -> RuleDecl {
        let span = self.span(&p);
        let mut r = RuleDecl {
            doc: None,
            kind: RuleKind::Event,
            name: empty_ident(span),
            attrs: Vec::new(),
            body: Vec::new(),
            body_span: span,
            head: Vec::new(),
            span,
        };
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::doc => r.doc = Some(self.doc(i)),
                Rule::rule_kind => {
                    r.kind = match i.into_inner().next().map(|k| k.as_rule()) {
                        Some(Rule::kind_relation) => RuleKind::Relation,
                        Some(Rule::kind_risk) => RuleKind::Risk,
                        _ => RuleKind::Event,
                    }
                }
                Rule::ident => r.name = self.ident(i),
                Rule::type_attr | Rule::category_attr | Rule::describe_attr => {
                    let aspan = self.span(&i);
                    let rule = i.as_rule();
                    let Some(v) = i.into_inner().next() else {
                        continue;
                    };
                    r.attrs.push(match rule {
                        Rule::type_attr => RuleAttr::Type {
                            value: self.ident(v),
                            span: aspan,
                        },
                        Rule::category_attr => RuleAttr::Category {
                            value: self.ident(v),
                            span: aspan,
                        },
                        _ => RuleAttr::Describe {
                            value: self.string(v),
                            span: aspan,
                        },
                    });
                }
                Rule::body => {
                    r.body_span = self.span(&i);
                    r.body = i.into_inner().map(|b| self.body_item(b)).collect();
                }
                Rule::head => r.head = i.into_inner().map(|a| self.atom(a)).collect(),
                _ => {}
            }
        }
        r
    }

    fn body_item(&self, p: Pair<Rule>) -> BodyItem {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::let_item => {
                let mut it = p.into_inner();
                let name = it
                    .next()
                    .map(|i| self.ident(i))
                    .unwrap_or_else(|| empty_ident(span));
                let value = it
                    .next()
                    .map(|e| self.root_expr(e))
                    .unwrap_or_else(|| zero_expr(span));
                BodyItem::Let { name, value, span }
            }
            Rule::decl_item => {
                let (var, class) = self.decl(p, span);
                BodyItem::Decl { var, class, span }
            }
            Rule::comparison => {
                let mut it = p.into_inner();
                let lhs = it
                    .next()
                    .map(|e| self.root_expr(e))
                    .unwrap_or_else(|| zero_expr(span));
                let (op, op_span) = it
                    .next()
                    .map(|o| (cmp_op(o.as_str()), self.span(&o)))
                    .unwrap_or((CmpOp::Eq, span));
                let rhs = it
                    .next()
                    .map(|e| self.root_expr(e))
                    .unwrap_or_else(|| zero_expr(span));
                BodyItem::Compare {
                    lhs,
                    op,
                    op_span,
                    rhs,
                    span,
                }
            }
            _ => BodyItem::Atom(self.atom(p)),
        }
    }

    fn decl(&self, p: Pair<Rule>, span: Span) -> (Ident, Ident) {
        let mut it = p.into_inner();
        let var = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        let class = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        (var, class)
    }

    fn atom(&self, p: Pair<Rule>) -> Atom {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let pred = it
            .next()
            .map(|a| self.applied(a))
            .unwrap_or_else(|| empty_ident(span));
        let args = it.map(|t| self.term(t)).collect();
        Atom { pred, args, span }
    }

    fn term(&self, p: Pair<Rule>) -> Term {
        // `term` wraps exactly one of its alternatives.
        let inner = if p.as_rule() == Rule::term {
            p.into_inner().next()
        } else {
            Some(p)
        };
        let Some(i) = inner else {
            return Term::Var(Ident {
                name: String::new(),
                span: Span::default(),
            });
        };
        match i.as_rule() {
            Rule::state_term => {
                let span = self.span(&i);
                let (entity, frame) = self.state(i, span);
                Term::State {
                    entity,
                    frame,
                    span,
                }
            }
            Rule::quantity => Term::Lit(self.quantity(i)),
            Rule::var_term => match i.clone().into_inner().next() {
                Some(id) => Term::Var(self.ident(id)),
                None => Term::Var(self.ident(i)),
            },
            _ => Term::Var(self.ident(i)),
        }
    }

    fn state(&self, p: Pair<Rule>, span: Span) -> (Ident, Ident) {
        let mut it = p.into_inner();
        let entity = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        let frame = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        (entity, frame)
    }

    /// A whole expression (a `let`'s value, a side of a comparison): E0002 when it nests past
    /// [`MAX_NESTING`], for the first such expression of the item.
    fn root_expr(&self, p: Pair<Rule>) -> Expr {
        self.depth.set(Depth::default());
        let e = self.expr(p, 1);
        let Depth { max, over } = self.depth.get();
        let mut problems = self.problems.borrow_mut();
        if let Some((at, what)) = over.filter(|_| !problems.iter().any(|d| d.code == Code::E0002)) {
            problems.push(
                Diagnostic::new(
                    Code::E0002,
                    format!("this expression nests {max} levels deep; at most {MAX_NESTING} are allowed"),
                )
                .at(self.file, at, format!("{what} is level {}", MAX_NESTING + 1))
                .with_note("each `(...)`, function call, `-` and binary operator is one level: `a + b + c` is two")
                .with_help(NESTING_HELP),
            );
        }
        e
    }

    /// An expression whose node, if it has operands, is `level` levels below the root (the
    /// root is level 1).
    fn expr(&self, p: Pair<Rule>, level: usize) -> Expr {
        // Step through the single-child `expr`, `product` and `unary` wrappers in a loop: one
        // pair of parentheses is four grammar levels, and recursing through each of them made
        // the builder the first stage to run out of stack on deep nesting.
        let mut p = p;
        while matches!(p.as_rule(), Rule::expr | Rule::product | Rule::unary) {
            let mut inner = p.clone().into_inner();
            match (inner.next(), inner.next()) {
                (Some(only), None) if only.as_rule() != Rule::neg_op => p = only,
                _ => break,
            }
        }
        match p.as_rule() {
            Rule::expr | Rule::product => self.binary_chain(p, level),
            Rule::unary => self.negation(p, level),
            Rule::paren => self.paren(p, level),
            Rule::call => self.call(p, level),
            _ => self.leaf(p),
        }
    }

    /// Measures a node with operands at `level`. Past the limit it becomes a leaf, so that
    /// the tree of a rejected item stays shallow (the drop glue of `Box<Expr>` recurses, and
    /// operator chains nest without parentheses, thousands of levels if written so).
    fn node(&self, level: usize, e: Expr, head: (Span, &'static str)) -> Expr {
        let mut d = self.depth.get();
        d.max = d.max.max(level);
        if level == MAX_NESTING + 1 && d.over.is_none_or(|(s, _)| head.0.start < s.start) {
            d.over = Some(head);
        }
        self.depth.set(d);
        if level > MAX_NESTING {
            zero_expr(e.span)
        } else {
            e
        }
    }

    /// `a + b - c` or `a * b / c`: left-associative, built in a loop; the first operator is
    /// the deepest node.
    fn binary_chain(&self, p: Pair<Rule>, level: usize) -> Expr {
        let span = self.span(&p);
        let parts: Vec<Pair<Rule>> = p.into_inner().collect();
        let mut op_level = level + parts.len().saturating_sub(1) / 2;
        let mut it = parts.into_iter();
        let Some(first) = it.next() else {
            return zero_expr(span);
        };
        let mut acc = self.expr(first, op_level);
        while let (Some(op), Some(rhs)) = (it.next(), it.next()) {
            op_level -= 1;
            let op_span = self.span(&op);
            let op = match op.as_str() {
                "+" => BinOp::Add,
                "-" => BinOp::Sub,
                "*" => BinOp::Mul,
                _ => BinOp::Div,
            };
            let rhs = self.expr(rhs, op_level + 1);
            let s = acc.span.to(rhs.span);
            let e = Expr {
                kind: ExprKind::Binary {
                    op,
                    op_span,
                    lhs: Box::new(acc),
                    rhs: Box::new(rhs),
                },
                span: s,
            };
            acc = self.node(op_level, e, (op_span, "this operator"));
        }
        acc
    }

    /// `- - x`: the negations wrap the primary, innermost last.
    fn negation(&self, p: Pair<Rule>, level: usize) -> Expr {
        let span = self.span(&p);
        let mut negs = Vec::new();
        let mut primary = None;
        for part in p.into_inner() {
            if part.as_rule() == Rule::neg_op {
                negs.push(self.span(&part));
            } else {
                primary = Some(part);
            }
        }
        let mut e = match primary {
            Some(part) => self.expr(part, level + negs.len()),
            None => zero_expr(span),
        };
        for (i, ns) in negs.into_iter().enumerate().rev() {
            let s = ns.to(e.span);
            let neg = Expr {
                kind: ExprKind::Neg(Box::new(e)),
                span: s,
            };
            e = self.node(
                level + i,
                neg,
                (Span::new(s.start, s.start + 1), "this `-`"),
            );
        }
        e
    }

    fn paren(&self, p: Pair<Rule>, level: usize) -> Expr {
        let span = self.span(&p);
        let inner = p
            .into_inner()
            .next()
            .map(|e| self.expr(e, level + 1))
            .unwrap_or_else(|| zero_expr(span));
        let e = Expr {
            kind: ExprKind::Paren(Box::new(inner)),
            span,
        };
        self.node(
            level,
            e,
            (Span::new(span.start, span.start + 1), "this `(`"),
        )
    }

    fn call(&self, p: Pair<Rule>, level: usize) -> Expr {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let func = it
            .next()
            .map(|a| self.applied(a))
            .unwrap_or_else(|| empty_ident(span));
        let args: Vec<Expr> = it.map(|a| self.expr(a, level + 1)).collect();
        // `f()` has no operands: a leaf, as a name is.
        if args.is_empty() {
            return Expr {
                kind: ExprKind::Call { func, args },
                span,
            };
        }
        let head = (func.span, "this call");
        let e = Expr {
            kind: ExprKind::Call { func, args },
            span,
        };
        self.node(level, e, head)
    }

    /// The name of `name(`: an atom's predicate or a call's function.
    fn applied(&self, p: Pair<Rule>) -> Ident {
        let span = self.span(&p);
        p.into_inner()
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span))
    }

    /// E0001 for a name followed by a space and `(` on its line: it reads as the name and then
    /// a new expression, which is seldom what was meant (`speed (a @ f)` for `speed(a @ f)`).
    fn spaced_paren(&self, id: &Ident) {
        let rest = &self.src[id.span.end - self.offset..];
        let after = rest.trim_start_matches([' ', '\t']);
        if after.len() == rest.len() || !after.starts_with('(') {
            return;
        }
        let paren = id.span.end + (rest.len() - after.len());
        self.problems.borrow_mut().push(spaced_from_paren(
            self.file,
            &id.name,
            Span::new(id.span.start, paren + 1),
        ));
    }

    /// A number, a state term or a name.
    fn leaf(&self, p: Pair<Rule>) -> Expr {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::quantity_unsigned | Rule::quantity => Expr {
                kind: ExprKind::Number(self.quantity(p)),
                span,
            },
            Rule::state_term => {
                let (entity, frame) = self.state(p, span);
                Expr {
                    kind: ExprKind::State { entity, frame },
                    span,
                }
            }
            _ => {
                let id = p
                    .into_inner()
                    .next()
                    .map(|i| self.ident(i))
                    .unwrap_or_else(|| empty_ident(span));
                self.spaced_paren(&id);
                Expr {
                    kind: ExprKind::Name(id),
                    span,
                }
            }
        }
    }

    fn test(&self, p: Pair<Rule>) -> TestDecl {
        let span = self.span(&p);
        let mut t = TestDecl {
            doc: None,
            name: empty_ident(span),
            entries: Vec::new(),
            span,
        };
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::doc => t.doc = Some(self.doc(i)),
                Rule::ident => t.name = self.ident(i),
                Rule::facts_block => {
                    let fspan = self.span(&i);
                    let items = i.into_inner().map(|f| self.fact_item(f)).collect();
                    t.entries.push(TestEntry::Facts { items, span: fspan });
                }
                Rule::expect_item => t.entries.push(TestEntry::Expect(self.expect(i))),
                _ => {}
            }
        }
        t
    }

    fn fact_item(&self, p: Pair<Rule>) -> FactItem {
        let span = self.span(&p);
        match p.as_rule() {
            Rule::decl_item => {
                let (var, class) = self.decl(p, span);
                FactItem::Decl { var, class, span }
            }
            Rule::data_block => {
                let mut it = p.into_inner();
                let subject = it
                    .next()
                    .map(|s| self.term(s))
                    .unwrap_or_else(|| Term::Var(empty_ident(span)));
                let assigns = it.map(|a| self.assign(a)).collect();
                FactItem::Data {
                    subject,
                    assigns,
                    span,
                }
            }
            _ => FactItem::Atom(self.atom(p)),
        }
    }

    fn assign(&self, p: Pair<Rule>) -> Assign {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let prop = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        let value = match it.next().and_then(|v| v.into_inner().next()) {
            Some(v) if v.as_rule() == Rule::boolean => {
                FactValue::Bool(v.as_str() == "true", self.span(&v))
            }
            Some(v) if v.as_rule() == Rule::string => FactValue::Str(self.string(v)),
            Some(v) => FactValue::Num(self.quantity(v)),
            None => FactValue::Bool(false, span),
        };
        Assign { prop, value, span }
    }

    fn expect(&self, p: Pair<Rule>) -> Expect {
        let span = self.span(&p);
        let mut e = Expect {
            negated: false,
            atom: Atom {
                pred: empty_ident(span),
                args: Vec::new(),
                span,
            },
            by: None,
            span,
        };
        for i in p.into_inner() {
            match i.as_rule() {
                Rule::not_kw => e.negated = true,
                Rule::atom => e.atom = self.atom(i),
                Rule::by_clause => e.by = i.into_inner().next().map(|r| self.ident(r)),
                _ => {}
            }
        }
        e
    }
}

/// The length of `text` without the whitespace and comments that pest's implicit skipping
/// leaves at the end of a node.
fn trimmed_len(text: &str) -> usize {
    let mut t = text.trim_end();
    loop {
        let line_start = t.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let line = &t[line_start..];
        let mut in_string = false;
        let mut cut = None;
        let bytes = line.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'\\' if in_string => i += 1,
                b'"' => in_string = !in_string,
                b'/' if !in_string && bytes.get(i + 1) == Some(&b'/') => {
                    cut = Some(i);
                    break;
                }
                _ => {}
            }
            i += 1;
        }
        match cut {
            Some(c) => t = t[..line_start + c].trim_end(),
            None => return t.len(),
        }
    }
}

fn cmp_op(s: &str) -> CmpOp {
    match s {
        "<" => CmpOp::Lt,
        "<=" => CmpOp::Le,
        ">" => CmpOp::Gt,
        ">=" => CmpOp::Ge,
        "==" => CmpOp::Eq,
        _ => CmpOp::Ne,
    }
}

fn empty_ident(span: Span) -> Ident {
    Ident {
        name: String::new(),
        span: Span::new(span.start, span.start),
    }
}

fn zero_expr(span: Span) -> Expr {
    Expr {
        kind: ExprKind::Number(Quantity {
            negative: false,
            digits: "0".into(),
            value: 0.0,
            unit: None,
            span,
        }),
        span,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn docs(src: &str) -> Vec<Option<String>> {
        let parsed = parse(FileId(0), src);
        assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
        parsed
            .ast
            .items
            .iter()
            .map(|item| {
                let doc = match item {
                    Item::Module(m) => &m.doc,
                    Item::Const(c) => &c.doc,
                    Item::Rule(r) => &r.doc,
                    Item::Test(t) => &t.doc,
                };
                doc.as_ref().map(|d| d.text.clone())
            })
            .collect()
    }

    const RULE: &str = "event rule r {\n    p: Pedestrian\n} => Stopped(p)\n";

    /// Every kind of item keeps the `///` lines above it, blank lines between them included
    /// (they were once skipped as plain comments, so no rule had a doc comment).
    #[test]
    fn items_keep_their_doc_comments() {
        let src = format!(
            "/// The module.\nmodule m\n\n/// A threshold.\nconst c = 1.0 m\n\n\
             /// First line,\n///\n/// second paragraph.\n{RULE}\n/// A test.\ntest t {{\n}}\n"
        );
        assert_eq!(
            docs(&src),
            [
                Some("The module.".to_string()),
                Some("A threshold.".into()),
                Some("First line,\n\nsecond paragraph.".into()),
                Some("A test.".into()),
            ]
        );
    }

    /// A plain comment ends a run of doc lines: the lines above it are plain comments, so
    /// the parser and the formatter agree on where the doc comment starts.
    #[test]
    fn a_plain_comment_ends_a_doc_run() {
        let src = format!("/// Not the doc.\n// plain\n/// The doc.\n{RULE}");
        assert_eq!(docs(&src), [Some("The doc.".to_string())]);
        let src = format!("/// Not a doc either.\n// plain\n{RULE}");
        assert_eq!(docs(&src), [None]);
    }

    fn codes(src: &str) -> Vec<String> {
        let parsed = parse(FileId(0), src);
        parsed
            .diagnostics
            .iter()
            .map(|d| d.code.to_string())
            .collect()
    }

    /// A group of parentheses that is never closed: E0002 alone (the text after it is part of
    /// it), and the next item is parsed as usual.
    #[test]
    fn an_unclosed_deep_group_is_e0002_alone() {
        let src = format!(
            "module m\nevent rule r {{\n    p: Pedestrian\n    x < {}\n}} => Stopped(p)\n{RULE}",
            "(".repeat(MAX_NESTING + 1)
        );
        let parsed = parse(FileId(0), &src);
        assert_eq!(codes(&src), ["E0002"]);
        assert_eq!(parsed.ast.items.len(), 2, "the module and the next rule");
    }

    /// With the deep group closed, the item's other syntax errors are reported beside E0002;
    /// the item itself is still dropped, and known by name.
    #[test]
    fn a_deep_item_reports_its_other_syntax_errors() {
        let deep = format!(
            "{}x{}",
            "(".repeat(MAX_NESTING + 1),
            ")".repeat(MAX_NESTING + 1)
        );
        let src = format!("event rule r {{\n    x < {deep}\n    = =\n}} => Stopped(p)\n");
        let parsed = parse(FileId(0), &src);
        assert_eq!(codes(&src), ["E0002", "E0001"]);
        assert!(parsed.diagnostics[1].message.contains("found `=`"));
        assert!(parsed.ast.items.is_empty());
        assert_eq!(parsed.broken[0].name.as_deref(), Some("r"));
        // Clean apart from the depth: E0002 alone.
        let src = format!("event rule r {{\n    x < {deep}\n}} => Stopped(p)\n");
        assert_eq!(codes(&src), ["E0002"]);
    }

    /// The name before a space, after any character (a multi-byte one once cut the text).
    #[test]
    fn the_name_before_a_space() {
        assert_eq!(spaced_name("x < speed "), Some("speed"));
        assert_eq!(spaced_name("é speed\t"), Some("speed"));
        assert_eq!(spaced_name("🚗 "), None);
        assert_eq!(spaced_name("speed"), None);
        assert_eq!(spaced_name("2 "), None);
    }

    /// A name spaced from its `(` is E0001 wherever it stands; `(` on a line of its own starts
    /// a new body item.
    #[test]
    fn names_take_their_parenthesis_without_a_space() {
        let body = |lines: &str| {
            format!("event rule r {{\n    p: Pedestrian\n{lines}\n}} => Stopped(p)\n")
        };
        assert!(codes(&body("    let v = x\n    (v + 1) > 2")).is_empty());
        assert_eq!(codes(&body("    let v = x (v + 1) > 2")), ["E0001"]);
        assert_eq!(codes(&body("    x (p) > 2")), ["E0001"]);
        assert_eq!(codes(&body("    Stopped (p)")), ["E0001"]);
        let parsed = parse(FileId(0), &body("    let v = x\n    (v + 1) > 2"));
        let Some(Item::Rule(r)) = parsed.ast.items.first() else {
            panic!("a rule");
        };
        assert!(
            matches!(&r.body[1], BodyItem::Let { value, .. } if matches!(value.kind, ExprKind::Name(_)))
        );
        assert!(
            matches!(&r.body[2], BodyItem::Compare { lhs, .. } if matches!(lhs.kind, ExprKind::Paren(_)))
        );
    }

    /// `////` is a plain comment, and `///` inside a body is one too.
    #[test]
    fn four_slashes_and_body_doc_lines_are_plain_comments() {
        assert_eq!(docs(&format!("//// banner\n{RULE}")), [None]);
        let body =
            "/// The doc.\nevent rule r {\n    /// in a body\n    p: Pedestrian\n} => Stopped(p)\n";
        assert_eq!(docs(body), [Some("The doc.".to_string())]);
    }
}
