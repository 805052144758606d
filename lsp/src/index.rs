//! Every identifier occurrence of a rule file with the role it plays, for hover, definition,
//! references and semantic tokens. Built from the compiler's AST; nothing is re-parsed here.

use drklc::syntax::ast::{self, BodyItem, ExprKind, FactItem, Item, RuleAttr, Span, TestEntry};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Module,
    ConstDef,
    RuleDef,
    TestDef,
    /// `x: Class` or `let x = ...` (rules), `x: Class` (test facts).
    LocalDecl,
    /// A variable or test individual used as a term.
    LocalRef,
    /// A bare name in an expression: a `let` variable or a constant.
    Name,
    /// A class name after `x:`.
    Class,
    /// The predicate of an atom (class or property).
    Pred,
    /// A function applied in an expression: a data property or a built-in.
    Func,
    /// A data property on the left of `=` in a test's data block.
    DataProp,
    RiskType,
    Category,
    /// `by RULE` in a test.
    RuleRef,
    /// A `{name}` placeholder in a rule's `describe` template: a use of the rule's variable.
    Placeholder,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Occurrence {
    pub name: String,
    pub span: Span,
    pub role: Role,
    /// Index of the item the occurrence is in (locals are scoped to it).
    pub item: usize,
}

pub fn occurrences(file: &ast::SourceFile) -> Vec<Occurrence> {
    let mut out = Vec::new();
    for (index, item) in file.items.iter().enumerate() {
        let mut push = |id: &ast::Ident, role: Role| {
            out.push(Occurrence {
                name: id.name.clone(),
                span: id.span,
                role,
                item: index,
            })
        };
        match item {
            Item::Module(m) => push(&m.name, Role::Module),
            Item::Const(c) => push(&c.name, Role::ConstDef),
            Item::Rule(r) => {
                push(&r.name, Role::RuleDef);
                for attr in &r.attrs {
                    match attr {
                        RuleAttr::Type { value, .. } => push(value, Role::RiskType),
                        RuleAttr::Category { value, .. } => push(value, Role::Category),
                        RuleAttr::Describe { value, .. } => {
                            for id in placeholders(value) {
                                push(&id, Role::Placeholder);
                            }
                        }
                    }
                }
                for b in &r.body {
                    match b {
                        BodyItem::Decl { var, class, .. } => {
                            push(var, Role::LocalDecl);
                            push(class, Role::Class);
                        }
                        BodyItem::Let { name, value, .. } => {
                            push(name, Role::LocalDecl);
                            expr(value, &mut push);
                        }
                        BodyItem::Compare { lhs, rhs, .. } => {
                            expr(lhs, &mut push);
                            expr(rhs, &mut push);
                        }
                        BodyItem::Atom(a) => atom(a, &mut push),
                    }
                }
                for a in &r.head {
                    atom(a, &mut push);
                }
            }
            Item::Test(t) => {
                push(&t.name, Role::TestDef);
                for entry in &t.entries {
                    match entry {
                        TestEntry::Facts { items, .. } => {
                            for f in items {
                                match f {
                                    FactItem::Decl { var, class, .. } => {
                                        push(var, Role::LocalDecl);
                                        push(class, Role::Class);
                                    }
                                    FactItem::Data {
                                        subject, assigns, ..
                                    } => {
                                        term(subject, &mut push);
                                        for a in assigns {
                                            push(&a.prop, Role::DataProp);
                                        }
                                    }
                                    FactItem::Atom(a) => atom(a, &mut push),
                                }
                            }
                        }
                        TestEntry::Expect(e) => {
                            atom(&e.atom, &mut push);
                            if let Some(by) = &e.by {
                                push(by, Role::RuleRef);
                            }
                        }
                    }
                }
            }
        }
    }
    out.sort_by_key(|o| (o.span.start, o.span.end));
    out
}

/// The `{name}` placeholders of a description template, each spanning the name (within its
/// braces, blanks trimmed), read as the compiler's template check reads them: `\x` is an
/// escape, and an unclosed `{` ends the template.
pub fn placeholders(s: &ast::StringLit) -> Vec<ast::Ident> {
    let raw = &s.raw;
    let base = s.span.start + 1;
    let bytes = raw.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' => i += 2,
            b'{' => {
                let Some(close) = raw[i..].find('}') else {
                    break;
                };
                let inner = &raw[i + 1..i + close];
                let name = inner.trim();
                if !name.is_empty() {
                    let start = base + i + 1 + (inner.len() - inner.trim_start().len());
                    out.push(ast::Ident {
                        name: name.to_string(),
                        span: Span::new(start, start + name.len()),
                    });
                }
                i += close + 1;
            }
            _ => i += 1,
        }
    }
    out
}

fn atom(a: &ast::Atom, push: &mut impl FnMut(&ast::Ident, Role)) {
    push(&a.pred, Role::Pred);
    for t in &a.args {
        term(t, push);
    }
}

fn term(t: &ast::Term, push: &mut impl FnMut(&ast::Ident, Role)) {
    match t {
        ast::Term::Var(i) => push(i, Role::LocalRef),
        ast::Term::State { entity, frame, .. } => {
            push(entity, Role::LocalRef);
            push(frame, Role::LocalRef);
        }
        ast::Term::Lit(_) => {}
    }
}

fn expr(e: &ast::Expr, push: &mut impl FnMut(&ast::Ident, Role)) {
    match &e.kind {
        ExprKind::Number(_) => {}
        ExprKind::Name(i) => push(i, Role::Name),
        ExprKind::State { entity, frame } => {
            push(entity, Role::LocalRef);
            push(frame, Role::LocalRef);
        }
        ExprKind::Call { func, args } => {
            push(func, Role::Func);
            for a in args {
                expr(a, push);
            }
        }
        ExprKind::Neg(inner) | ExprKind::Paren(inner) => expr(inner, push),
        ExprKind::Binary { lhs, rhs, .. } => {
            expr(lhs, push);
            expr(rhs, push);
        }
    }
}

/// The occurrence under a byte offset (an identifier's end counts, so a cursor just after a
/// word still finds it).
pub fn at(occurrences: &[Occurrence], offset: usize) -> Option<&Occurrence> {
    occurrences
        .iter()
        .find(|o| o.span.start <= offset && offset <= o.span.end)
}
