//! Text → AST. The pest grammar (`grammar.pest`) is applied to one top-level item at a time;
//! a syntax error costs only the item it is in, and the names of broken items are kept so
//! that later passes do not report uses of them as unknown.

use super::ast::*;
use super::lexical;
use crate::diagnostics::{Code, Diagnostic};
use crate::source::FileId;
use pest::iterators::Pair;
use pest::Parser as _;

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
    // Collect the literal tokens the grammar expected, for error messages.
    pest::set_error_detail(true);
    let scan = lexical::scan(text);
    let mut out = Parsed {
        comments: scan.comments.clone(),
        ..Parsed::default()
    };
    for chunk in &scan.items {
        let src = &text[chunk.start..chunk.end];
        // pest and the AST builder recurse once per pair of parentheses: measure them first.
        if let Some((depth, at)) = paren_depth(src) {
            out.diagnostics
                .push(too_deep_parens(file, chunk.start + at, depth));
            out.broken.push(broken_item(src));
            continue;
        }
        match DrklParser::parse(Rule::item_only, src) {
            Ok(mut pairs) => {
                let b = Builder {
                    offset: chunk.start,
                };
                // item_only = ${ SOI ~ item_body }, item_body = !{ item ~ EOI }: the item is
                // the first pair inside item_body.
                let body = pairs.next().and_then(|p| p.into_inner().next());
                if let Some(item) = body.and_then(|p| p.into_inner().next()) {
                    let item = b.item(item);
                    // Operator chains and `-` runs nest without parentheses; every later stage
                    // recurses on them, so the item is dropped as if it did not parse.
                    if let Some(d) = too_deep_expr(file, &item) {
                        out.diagnostics.push(d);
                        out.broken.push(broken_item(src));
                        drop_flat(item);
                        continue;
                    }
                    out.ast.items.push(item);
                }
            }
            Err(e) => {
                out.diagnostics
                    .push(syntax_error(file, chunk.start, src, &e));
                out.broken.push(broken_item(src));
            }
        }
    }
    out
}

/// How deeply expressions may nest: each `(...)`, function call, `-` and binary operator is
/// one level (`a + b + c` is two). The AST builder, the type checker, lowering and the formatter
/// all recurse on expressions; at this depth they fit a 2 MiB thread's stack in a debug build
/// with room to spare (`tests/nesting.rs` runs them there on a 1 MiB one). Real rules nest a
/// handful of levels.
pub const MAX_NESTING: usize = 64;

const NESTING_HELP: &str =
    "name a part of the expression with `let` (`let part = ...`) and use `part` in its place";

/// The deepest nesting of parentheses in an item's text (comments and strings skipped, as the
/// lexical scan skips them) and where the first one past [`MAX_NESTING`] opens, if any does.
fn paren_depth(src: &str) -> Option<(usize, usize)> {
    let bytes = src.as_bytes();
    let (mut depth, mut max, mut first_over) = (0usize, 0usize, None);
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
            }
            b'(' => {
                depth += 1;
                max = max.max(depth);
                if depth > MAX_NESTING && first_over.is_none() {
                    first_over = Some(i);
                }
            }
            b')' => depth = depth.saturating_sub(1),
            _ => {}
        }
        i += 1;
    }
    first_over.map(|at| (max, at))
}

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

/// E0002 for the first expression of a rule that nests deeper than [`MAX_NESTING`], found
/// without recursion (the tree may be thousands of levels deep).
fn too_deep_expr(file: FileId, item: &Item) -> Option<Diagnostic> {
    let Item::Rule(r) = item else {
        return None;
    };
    let roots = r.body.iter().flat_map(|b| match b {
        BodyItem::Let { value, .. } => vec![value],
        BodyItem::Compare { lhs, rhs, .. } => vec![lhs, rhs],
        BodyItem::Decl { .. } | BodyItem::Atom(_) => Vec::new(),
    });
    for root in roots {
        let mut stack = vec![(root, 0usize)];
        // The deepest level, and the first (in the text) of the nodes one past the limit.
        let (mut max, mut over): (usize, Option<(Span, &str)>) = (0, None);
        while let Some((e, level)) = stack.pop() {
            let children: Vec<&Expr> = match &e.kind {
                ExprKind::Call { args, .. } => args.iter().collect(),
                ExprKind::Neg(inner) | ExprKind::Paren(inner) => vec![inner],
                ExprKind::Binary { lhs, rhs, .. } => vec![lhs, rhs],
                ExprKind::Number(_) | ExprKind::Name(_) | ExprKind::State { .. } => Vec::new(),
            };
            if children.is_empty() {
                continue;
            }
            let level = level + 1;
            max = max.max(level);
            if level == MAX_NESTING + 1 {
                // What opens the level: the operator, the function name, the `-` or the `(`.
                let first = Span::new(e.span.start, e.span.start + 1);
                let head = match &e.kind {
                    ExprKind::Binary { op_span, .. } => (*op_span, "this operator"),
                    ExprKind::Call { func, .. } => (func.span, "this call"),
                    ExprKind::Neg(_) => (first, "this `-`"),
                    _ => (first, "this `(`"),
                };
                if over.is_none_or(|(s, _)| head.0.start < s.start) {
                    over = Some(head);
                }
            }
            stack.extend(children.into_iter().map(|c| (c, level)));
        }
        let Some((at, what)) = over else {
            continue;
        };
        return Some(
            Diagnostic::new(
                Code::E0002,
                format!("this expression nests {max} levels deep; at most {MAX_NESTING} are allowed"),
            )
            .at(file, at, format!("{what} is level {}", MAX_NESTING + 1))
            .with_note("each `(...)`, function call, `-` and binary operator is one level: `a + b + c` is two")
            .with_help(NESTING_HELP),
        );
    }
    None
}

/// Drops an item's expressions without recursing: the drop glue of `Box<Expr>` recurses once
/// per level, and a rejected expression may be thousands of levels deep.
fn drop_flat(item: Item) {
    let Item::Rule(r) = item else {
        return;
    };
    let mut stack: Vec<Expr> = Vec::new();
    for b in r.body {
        match b {
            BodyItem::Let { value, .. } => stack.push(value),
            BodyItem::Compare { lhs, rhs, .. } => stack.extend([lhs, rhs]),
            BodyItem::Decl { .. } | BodyItem::Atom(_) => {}
        }
    }
    while let Some(mut e) = stack.pop() {
        let leaf = ExprKind::Name(empty_ident(Span::default()));
        match std::mem::replace(&mut e.kind, leaf) {
            ExprKind::Call { args, .. } => stack.extend(args),
            ExprKind::Neg(inner) | ExprKind::Paren(inner) => stack.push(*inner),
            ExprKind::Binary { lhs, rhs, .. } => stack.extend([*lhs, *rhs]),
            ExprKind::Number(_) | ExprKind::Name(_) | ExprKind::State { .. } => {}
        }
    }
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
    let mut d = if unterminated {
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
    match token {
        "=<" => d = d.with_help("did you mean `<=`?"),
        "=>" if expected.first().is_some_and(|x| x == "`}`") => {
            d = d.with_help("close the rule body with `}` before `=>`")
        }
        _ => {}
    }
    if pos == 0 && expected.iter().any(|x| x == "`module`") {
        d = d.with_help(
            "every item starts with `module`, `const`, `event rule`, `relation rule`, `risk rule` or `test`",
        );
    }
    d
}

struct Builder {
    offset: usize,
}

impl Builder {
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
                    .map(|e| self.expr(e))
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
                    .map(|e| self.expr(e))
                    .unwrap_or_else(|| zero_expr(span));
                let (op, op_span) = it
                    .next()
                    .map(|o| (cmp_op(o.as_str()), self.span(&o)))
                    .unwrap_or((CmpOp::Eq, span));
                let rhs = it
                    .next()
                    .map(|e| self.expr(e))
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
            .map(|i| self.ident(i))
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

    fn expr(&self, p: Pair<Rule>) -> Expr {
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
            Rule::expr | Rule::product => self.binary_chain(p),
            Rule::unary => self.negation(p),
            Rule::paren => self.paren(p),
            Rule::call => self.call(p),
            _ => self.leaf(p),
        }
    }

    /// `a + b - c` or `a * b / c`: left-associative, built in a loop.
    fn binary_chain(&self, p: Pair<Rule>) -> Expr {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let Some(first) = it.next() else {
            return zero_expr(span);
        };
        let mut acc = self.expr(first);
        while let (Some(op), Some(rhs)) = (it.next(), it.next()) {
            let op_span = self.span(&op);
            let op = match op.as_str() {
                "+" => BinOp::Add,
                "-" => BinOp::Sub,
                "*" => BinOp::Mul,
                _ => BinOp::Div,
            };
            let rhs = self.expr(rhs);
            let s = acc.span.to(rhs.span);
            acc = Expr {
                kind: ExprKind::Binary {
                    op,
                    op_span,
                    lhs: Box::new(acc),
                    rhs: Box::new(rhs),
                },
                span: s,
            };
        }
        acc
    }

    /// `- - x`: the negations wrap the primary, innermost last.
    fn negation(&self, p: Pair<Rule>) -> Expr {
        let span = self.span(&p);
        let mut negs = Vec::new();
        let mut primary = None;
        for part in p.into_inner() {
            if part.as_rule() == Rule::neg_op {
                negs.push(self.span(&part));
            } else {
                primary = Some(self.expr(part));
            }
        }
        let mut e = primary.unwrap_or_else(|| zero_expr(span));
        for ns in negs.into_iter().rev() {
            let s = ns.to(e.span);
            e = Expr {
                kind: ExprKind::Neg(Box::new(e)),
                span: s,
            };
        }
        e
    }

    fn paren(&self, p: Pair<Rule>) -> Expr {
        let span = self.span(&p);
        let inner = p
            .into_inner()
            .next()
            .map(|e| self.expr(e))
            .unwrap_or_else(|| zero_expr(span));
        Expr {
            kind: ExprKind::Paren(Box::new(inner)),
            span,
        }
    }

    fn call(&self, p: Pair<Rule>) -> Expr {
        let span = self.span(&p);
        let mut it = p.into_inner();
        let func = it
            .next()
            .map(|i| self.ident(i))
            .unwrap_or_else(|| empty_ident(span));
        let args = it.map(|a| self.expr(a)).collect();
        Expr {
            kind: ExprKind::Call { func, args },
            span,
        }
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

    /// `////` is a plain comment, and `///` inside a body is one too.
    #[test]
    fn four_slashes_and_body_doc_lines_are_plain_comments() {
        assert_eq!(docs(&format!("//// banner\n{RULE}")), [None]);
        let body =
            "/// The doc.\nevent rule r {\n    /// in a body\n    p: Pedestrian\n} => Stopped(p)\n";
        assert_eq!(docs(body), [Some("The doc.".to_string())]);
    }
}
