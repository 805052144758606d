//! `drklc fmt`: prints a parsed file in canonical layout, keeping every comment.
//!
//! Layout: one body item per line, four spaces per level, attributes of a risk rule on lines of
//! their own, single spaces around operators, blank lines kept (at most one in a row).
//! Comments are not in the AST; they come from the lexical scan and are placed by position:
//! a comment on a line of its own stays before the next item at that item's indentation, a
//! comment after code stays at the end of that code's line.

use crate::diagnostics::Diagnostic;
use crate::source::FileId;
use crate::syntax::ast::*;
use crate::syntax::lexical::Comment;
use crate::syntax::parse;

/// Formats one file. Files with syntax errors are not formatted: their diagnostics come back.
pub fn format_source(text: &str) -> Result<String, Vec<Diagnostic>> {
    let parsed = parse(FileId(0), text);
    if !parsed.diagnostics.is_empty() {
        return Err(parsed.diagnostics);
    }
    let mut p = Printer {
        text,
        comments: &parsed.comments,
        next: 0,
        out: String::new(),
        docs: Vec::new(),
    };
    for item in &parsed.ast.items {
        if let Some(d) = item_doc(item) {
            p.docs.push(d.span);
        }
    }
    p.file(&parsed.ast);
    // Line endings follow the file's first one, as rustfmt's `Auto` does: a checkout with
    // CRLF (git's `autocrlf` on Windows) is formatted as it stands, not reported as unformatted
    // in every file. The printer itself writes `\n` only.
    if first_line_ends_crlf(text) {
        p.out = p.out.replace('\n', "\r\n");
    }
    // A byte-order mark stays: the file's encoding is its author's choice, not layout.
    if text.starts_with('\u{FEFF}') {
        p.out.insert(0, '\u{FEFF}');
    }
    Ok(p.out)
}

fn first_line_ends_crlf(text: &str) -> bool {
    text.find('\n').is_some_and(|i| text[..i].ends_with('\r'))
}

fn item_doc(item: &Item) -> Option<&Doc> {
    match item {
        Item::Module(m) => m.doc.as_ref(),
        Item::Const(c) => c.doc.as_ref(),
        Item::Rule(r) => r.doc.as_ref(),
        Item::Test(t) => t.doc.as_ref(),
    }
}

const INDENT: &str = "    ";

struct Printer<'a> {
    text: &'a str,
    comments: &'a [Comment],
    /// Index of the first comment not yet printed.
    next: usize,
    out: String,
    /// Doc comment blocks, printed from the AST rather than as comments.
    docs: Vec<Span>,
}

impl<'a> Printer<'a> {
    fn is_doc(&self, c: &Comment) -> bool {
        self.docs
            .iter()
            .any(|d| c.span.start >= d.start && c.span.start < d.end)
    }

    fn skip_docs(&mut self) {
        while self.next < self.comments.len() && self.is_doc(&self.comments[self.next]) {
            self.next += 1;
        }
    }

    fn comment_text(&self, c: &Comment) -> &'a str {
        self.text[c.span.start..c.span.end].trim_end()
    }

    /// Whether the source has a blank line just before `pos`.
    fn blank_before(&self, pos: usize) -> bool {
        let before = &self.text[..pos.min(self.text.len())];
        let trimmed = before.trim_end_matches([' ', '\t', '\r']);
        let Some(rest) = trimmed.strip_suffix('\n') else {
            return false;
        };
        rest.trim_end_matches([' ', '\t', '\r']).ends_with('\n')
    }

    fn line(&mut self, indent: usize, s: &str) {
        for _ in 0..indent {
            self.out.push_str(INDENT);
        }
        self.out.push_str(s);
        self.out.push('\n');
    }

    fn blank(&mut self) {
        if !self.out.is_empty() && !self.out.ends_with("\n\n") {
            self.out.push('\n');
        }
    }

    /// Prints the comments that stand before `pos` on lines of their own.
    fn leading(&mut self, pos: usize, indent: usize, keep_blank: bool) {
        self.skip_docs();
        let mut first = true;
        while self.next < self.comments.len() && self.comments[self.next].span.start < pos {
            let c = self.comments[self.next].clone();
            if self.is_doc(&c) {
                self.next += 1;
                continue;
            }
            if (keep_blank || !first) && self.blank_before(c.span.start) {
                self.blank();
            }
            first = false;
            let t = self.comment_text(&c);
            self.line(indent, t);
            self.next += 1;
        }
        if (keep_blank || !first) && self.blank_before(pos) {
            self.blank();
        }
    }

    /// Prints a line of code, followed by the comments inside its span (`end`) or after it on
    /// the same source line, before `limit`.
    fn code_line(&mut self, indent: usize, code: &str, end: usize, limit: usize) {
        self.skip_docs();
        let mut trailing: Vec<&'a str> = Vec::new();
        while self.next < self.comments.len() {
            let c = &self.comments[self.next];
            let same_line = c.span.start >= end && !self.text[end..c.span.start].contains('\n');
            let inside = c.span.start < end;
            if c.span.start < limit && (inside || same_line) {
                if !self.is_doc(c) {
                    trailing.push(self.comment_text(c));
                }
                self.next += 1;
            } else {
                break;
            }
        }
        let mut s = code.to_string();
        if let Some(first) = trailing.first() {
            s.push(' ');
            s.push_str(first);
        }
        self.line(indent, &s);
        for t in trailing.iter().skip(1) {
            self.line(indent, t);
        }
    }

    fn doc(&mut self, doc: &Option<Doc>, indent: usize) {
        if let Some(d) = doc {
            for l in d.text.split('\n') {
                if l.is_empty() {
                    self.line(indent, "///");
                } else {
                    self.line(indent, &format!("/// {l}"));
                }
            }
        }
    }

    fn file(&mut self, f: &SourceFile) {
        let n = f.items.len();
        for (i, item) in f.items.iter().enumerate() {
            let start = item.span().start;
            let limit = f
                .items
                .get(i + 1)
                .map(|x| x.span().start)
                .unwrap_or(self.text.len());
            if i > 0 {
                let spaced = !matches!((&f.items[i - 1], item), (Item::Const(_), Item::Const(_)));
                let first = self.first_comment_or(start);
                if spaced || self.blank_before(first) {
                    self.blank();
                }
            }
            self.leading(start, 0, false);
            self.item(item, limit);
            let _ = n;
        }
        // Comments after the last item.
        self.leading(self.text.len() + 1, 0, true);
        while self.out.ends_with("\n\n") {
            self.out.pop();
        }
    }

    /// The start of the first pending comment before `pos`, or `pos`.
    fn first_comment_or(&mut self, pos: usize) -> usize {
        self.skip_docs();
        match self.comments.get(self.next) {
            Some(c) if c.span.start < pos => c.span.start,
            _ => pos,
        }
    }

    fn item(&mut self, item: &Item, limit: usize) {
        match item {
            Item::Module(m) => {
                self.doc(&m.doc, 0);
                self.code_line(0, &format!("module {}", m.name.name), m.span.end, limit);
            }
            Item::Const(c) => {
                self.doc(&c.doc, 0);
                let mut s = format!("const {} = {}", c.name.name, quantity(&c.value));
                if let Some(src) = &c.source {
                    s.push_str(&format!(" source \"{}\"", src.raw));
                }
                self.code_line(0, &s, c.span.end, limit);
            }
            Item::Rule(r) => self.rule(r, limit),
            Item::Test(t) => self.test(t, limit),
        }
    }

    fn rule(&mut self, r: &RuleDecl, limit: usize) {
        self.doc(&r.doc, 0);
        let header = format!("{} rule {}", r.kind.keyword(), r.name.name);
        let body_open = r.body_span.start;
        if r.attrs.is_empty() {
            self.code_line(0, &format!("{header} {{"), r.name.span.end, body_open + 1);
        } else {
            let first = r.attrs[0].span().start;
            self.code_line(0, &header, r.name.span.end, first);
            for (i, a) in r.attrs.iter().enumerate() {
                let next = r
                    .attrs
                    .get(i + 1)
                    .map(|x| x.span().start)
                    .unwrap_or(body_open);
                self.leading(a.span().start, 1, false);
                let s = match a {
                    RuleAttr::Type { value, .. } => format!("type {}", value.name),
                    RuleAttr::Category { value, .. } => format!("category {}", value.name),
                    RuleAttr::Describe { value, .. } => format!("describe \"{}\"", value.raw),
                };
                self.code_line(1, &s, a.span().end, next);
            }
            self.leading(body_open, 0, false);
            self.code_line(
                0,
                "{",
                body_open + 1,
                r.body
                    .first()
                    .map(|b| b.span().start)
                    .unwrap_or(body_open + 1),
            );
        }
        for (i, b) in r.body.iter().enumerate() {
            let next = r
                .body
                .get(i + 1)
                .map(|x| x.span().start)
                .unwrap_or(r.body_span.end);
            self.leading(b.span().start, 1, i > 0);
            self.code_line(1, &body_item(b), b.span().end, next);
        }
        // Comments before the closing brace stay inside the body.
        self.leading(r.body_span.end.saturating_sub(1), 1, false);
        let head: Vec<String> = r.head.iter().map(atom).collect();
        let end = r.head.last().map(|a| a.span.end).unwrap_or(r.span.end);
        self.code_line(0, &format!("}} => {}", head.join(", ")), end, limit);
    }

    fn test(&mut self, t: &TestDecl, limit: usize) {
        self.doc(&t.doc, 0);
        let first = t
            .entries
            .first()
            .map(|e| entry_span(e).start)
            .unwrap_or(t.span.end);
        self.code_line(
            0,
            &format!("test {} {{", t.name.name),
            t.name.span.end,
            first,
        );
        for (i, e) in t.entries.iter().enumerate() {
            let span = entry_span(e);
            let next = t
                .entries
                .get(i + 1)
                .map(|x| entry_span(x).start)
                .unwrap_or(t.span.end);
            self.leading(span.start, 1, i > 0);
            match e {
                TestEntry::Facts { items, span } => {
                    let first = items.first().map(|f| f.span().start).unwrap_or(span.end);
                    self.code_line(1, "facts {", span.start + "facts".len(), first);
                    for (j, f) in items.iter().enumerate() {
                        let next = items.get(j + 1).map(|x| x.span().start).unwrap_or(span.end);
                        self.leading(f.span().start, 2, j > 0);
                        self.code_line(2, &fact_item(f), f.span().end, next);
                    }
                    self.leading(span.end.saturating_sub(1), 2, false);
                    self.code_line(1, "}", span.end, next);
                }
                TestEntry::Expect(x) => {
                    let mut s = format!(
                        "expect {}{}",
                        if x.negated { "not " } else { "" },
                        atom(&x.atom)
                    );
                    if let Some(b) = &x.by {
                        s.push_str(&format!(" by {}", b.name));
                    }
                    self.code_line(1, &s, x.span.end, next);
                }
            }
        }
        self.leading(t.span.end.saturating_sub(1), 1, false);
        self.code_line(0, "}", t.span.end, limit);
    }
}

fn entry_span(e: &TestEntry) -> Span {
    match e {
        TestEntry::Facts { span, .. } => *span,
        TestEntry::Expect(x) => x.span,
    }
}

fn quantity(q: &Quantity) -> String {
    let mut s = format!("{}{}", if q.negative { "-" } else { "" }, q.digits);
    if let Some(u) = &q.unit {
        s.push(' ');
        s.push_str(&u.text);
    }
    s
}

fn term(t: &Term) -> String {
    match t {
        Term::Var(i) => i.name.clone(),
        Term::State { entity, frame, .. } => format!("{} @ {}", entity.name, frame.name),
        Term::Lit(q) => quantity(q),
    }
}

fn atom(a: &Atom) -> String {
    let args: Vec<String> = a.args.iter().map(term).collect();
    format!("{}({})", a.pred.name, args.join(", "))
}

pub fn expr(e: &Expr) -> String {
    match &e.kind {
        ExprKind::Number(q) => quantity(q),
        ExprKind::Name(i) => i.name.clone(),
        ExprKind::State { entity, frame } => format!("{} @ {}", entity.name, frame.name),
        ExprKind::Call { func, args } => {
            let args: Vec<String> = args.iter().map(expr).collect();
            format!("{}({})", func.name, args.join(", "))
        }
        ExprKind::Neg(inner) => format!("-{}", expr(inner)),
        ExprKind::Binary { op, lhs, rhs, .. } => {
            format!("{} {} {}", expr(lhs), op.as_str(), expr(rhs))
        }
        ExprKind::Paren(inner) => format!("({})", expr(inner)),
    }
}

fn body_item(b: &BodyItem) -> String {
    match b {
        BodyItem::Decl { var, class, .. } => format!("{}: {}", var.name, class.name),
        BodyItem::Let { name, value, .. } => format!("let {} = {}", name.name, expr(value)),
        BodyItem::Compare { lhs, op, rhs, .. } => {
            format!("{} {} {}", expr(lhs), op.as_str(), expr(rhs))
        }
        BodyItem::Atom(a) => atom(a),
    }
}

fn fact_item(f: &FactItem) -> String {
    match f {
        FactItem::Decl { var, class, .. } => format!("{}: {}", var.name, class.name),
        FactItem::Atom(a) => atom(a),
        FactItem::Data {
            subject, assigns, ..
        } => {
            let a: Vec<String> = assigns
                .iter()
                .map(|a| {
                    let v = match &a.value {
                        FactValue::Bool(b, _) => b.to_string(),
                        FactValue::Num(q) => quantity(q),
                        FactValue::Str(s) => format!("\"{}\"", s.raw),
                    };
                    format!("{} = {v}", a.prop.name)
                })
                .collect();
            if a.is_empty() {
                format!("{} {{}}", term(subject))
            } else {
                format!("{} {{ {} }}", term(subject), a.join(", "))
            }
        }
    }
}
