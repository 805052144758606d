//! The abstract syntax tree: what the user wrote, with a byte span on every node.
//!
//! Spans are absolute byte offsets into the file's text. Nothing here is resolved: names are
//! plain identifiers and units are the text the user typed.

use std::fmt;

/// A byte range `start..end` in one source file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub fn new(start: usize, end: usize) -> Self {
        Span { start, end }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span::new(self.start.min(other.start), self.end.max(other.end))
    }
}

impl fmt::Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}..{}", self.start, self.end)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Ident {
    pub name: String,
    pub span: Span,
}

/// A `///` doc comment block, with the `///` markers stripped.
#[derive(Debug, Clone, PartialEq)]
pub struct Doc {
    pub text: String,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct StringLit {
    /// The value, escapes resolved.
    pub value: String,
    /// The text between the quotes, as written.
    pub raw: String,
    pub span: Span,
}

/// The unit text after a number, e.g. `m/s^2`.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitText {
    pub text: String,
    pub span: Span,
}

/// A number with an optional unit: `-3 m/s^2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantity {
    pub negative: bool,
    /// The digits as written (`1.0`, `2e-3`), for the formatter.
    pub digits: String,
    /// The value as written (sign included), before unit conversion.
    pub value: f64,
    pub unit: Option<UnitText>,
    pub span: Span,
}

/// One `.drkl` file.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceFile {
    pub items: Vec<Item>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Module(ModuleDecl),
    Const(ConstDecl),
    Rule(RuleDecl),
    Test(TestDecl),
}

impl Item {
    pub fn span(&self) -> Span {
        match self {
            Item::Module(m) => m.span,
            Item::Const(c) => c.span,
            Item::Rule(r) => r.span,
            Item::Test(t) => t.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ModuleDecl {
    pub doc: Option<Doc>,
    pub name: Ident,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub struct ConstDecl {
    pub doc: Option<Doc>,
    pub name: Ident,
    pub value: Quantity,
    pub source: Option<StringLit>,
    pub span: Span,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RuleKind {
    Event,
    Relation,
    Risk,
}

impl RuleKind {
    pub fn keyword(self) -> &'static str {
        match self {
            RuleKind::Event => "event",
            RuleKind::Relation => "relation",
            RuleKind::Risk => "risk",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum RuleAttr {
    Type { value: Ident, span: Span },
    Category { value: Ident, span: Span },
    Describe { value: StringLit, span: Span },
}

impl RuleAttr {
    pub fn span(&self) -> Span {
        match self {
            RuleAttr::Type { span, .. }
            | RuleAttr::Category { span, .. }
            | RuleAttr::Describe { span, .. } => *span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct RuleDecl {
    pub doc: Option<Doc>,
    pub kind: RuleKind,
    pub name: Ident,
    pub attrs: Vec<RuleAttr>,
    pub body: Vec<BodyItem>,
    /// From `{` to `}`.
    pub body_span: Span,
    pub head: Vec<Atom>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum BodyItem {
    /// `x: Class`
    Decl {
        var: Ident,
        class: Ident,
        span: Span,
    },
    /// `let v = expr`
    Let {
        name: Ident,
        value: Expr,
        span: Span,
    },
    /// `lhs op rhs`
    Compare {
        lhs: Expr,
        op: CmpOp,
        op_span: Span,
        rhs: Expr,
        span: Span,
    },
    /// `Class(t)` or `prop(t1, t2)`
    Atom(Atom),
}

impl BodyItem {
    pub fn span(&self) -> Span {
        match self {
            BodyItem::Decl { span, .. }
            | BodyItem::Let { span, .. }
            | BodyItem::Compare { span, .. } => *span,
            BodyItem::Atom(a) => a.span,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

impl CmpOp {
    pub fn as_str(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Le => "<=",
            CmpOp::Gt => ">",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "==",
            CmpOp::Ne => "!=",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    pub pred: Ident,
    pub args: Vec<Term>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    Var(Ident),
    /// `entity @ frame`
    State {
        entity: Ident,
        frame: Ident,
        span: Span,
    },
    Lit(Quantity),
}

impl Term {
    pub fn span(&self) -> Span {
        match self {
            Term::Var(i) => i.span,
            Term::State { span, .. } => *span,
            Term::Lit(q) => q.span,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
}

impl BinOp {
    pub fn as_str(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
        }
    }

    /// Binding strength, for printing with the fewest parentheses.
    pub fn precedence(self) -> u8 {
        match self {
            BinOp::Add | BinOp::Sub => 1,
            BinOp::Mul | BinOp::Div => 2,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    pub kind: ExprKind,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExprKind {
    Number(Quantity),
    /// A variable or a constant.
    Name(Ident),
    /// `entity @ frame` (only meaningful as the argument of a data property).
    State {
        entity: Ident,
        frame: Ident,
    },
    /// `f(args)`: a data property application or a built-in function.
    Call {
        func: Ident,
        args: Vec<Expr>,
    },
    Neg(Box<Expr>),
    Binary {
        op: BinOp,
        op_span: Span,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Paren(Box<Expr>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct TestDecl {
    pub doc: Option<Doc>,
    pub name: Ident,
    pub entries: Vec<TestEntry>,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum TestEntry {
    Facts { items: Vec<FactItem>, span: Span },
    Expect(Expect),
}

#[derive(Debug, Clone, PartialEq)]
pub enum FactItem {
    /// `name: Class`
    Decl {
        var: Ident,
        class: Ident,
        span: Span,
    },
    /// `entity [@ frame] { prop = value, ... }`
    Data {
        subject: Term,
        assigns: Vec<Assign>,
        span: Span,
    },
    Atom(Atom),
}

impl FactItem {
    pub fn span(&self) -> Span {
        match self {
            FactItem::Decl { span, .. } | FactItem::Data { span, .. } => *span,
            FactItem::Atom(a) => a.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Assign {
    pub prop: Ident,
    pub value: FactValue,
    pub span: Span,
}

#[derive(Debug, Clone, PartialEq)]
pub enum FactValue {
    Bool(bool, Span),
    Num(Quantity),
    Str(StringLit),
}

impl FactValue {
    pub fn span(&self) -> Span {
        match self {
            FactValue::Bool(_, s) => *s,
            FactValue::Num(q) => q.span,
            FactValue::Str(s) => s.span,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Expect {
    pub negated: bool,
    pub atom: Atom,
    pub by: Option<Ident>,
    pub span: Span,
}
