//! Stage 2: the typed HIR. Names are resolved against the [`drkl_vocab::Vocabulary`] and the
//! rule base's own items (`resolve`), every term and expression is type- and unit-checked
//! (`typeck`, `units`). A HIR item exists only for AST items that checked clean enough to lower;
//! the lowering (`crate::lower`) never sees a name it has to look up again.

pub mod contradictions;
pub mod resolve;
pub mod typeck;
pub mod units;

use crate::source::FileId;
use crate::syntax::ast::{BinOp, CmpOp, RuleKind, Span};
use units::Dim;

/// The checked rule base.
#[derive(Debug, Clone, Default)]
pub struct Hir {
    pub constants: Vec<Constant>,
    pub rules: Vec<Rule>,
    pub tests: Vec<Test>,
}

#[derive(Debug, Clone)]
pub struct Constant {
    pub name: String,
    /// In SI units.
    pub value: f64,
    pub dim: Dim,
    pub source: Option<String>,
    pub doc: Option<String>,
    pub file: FileId,
    pub span: Span,
}

/// Index of a rule-local variable in [`Rule::locals`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LocalId(pub u32);

#[derive(Debug, Clone, PartialEq)]
pub enum LocalKind {
    /// Declared with `x: Class`.
    Entity { class: String },
    /// Bound by `let`.
    Number { dim: Dim },
}

#[derive(Debug, Clone)]
pub struct Local {
    pub name: String,
    pub kind: LocalKind,
    /// The declaration (`x: Class` or `let x = ...`).
    pub span: Span,
}

/// Which kind of predicate an atom applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PredKind {
    Class,
    ObjectProperty,
    DataProperty,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Term {
    Local(LocalId),
    /// `entity @ frame`
    State {
        entity: LocalId,
        frame: LocalId,
    },
    /// An individual of the ontology.
    Individual(String),
    /// A number in SI units (a literal or an inlined constant).
    Number(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Atom {
    pub pred: String,
    pub kind: PredKind,
    pub args: Vec<Term>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnaryFn {
    Neg,
    Abs,
    Round,
    Floor,
    Ceil,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    Number(f64),
    Local(LocalId),
    /// `prop(subject)`: the value of a data property.
    Data {
        prop: String,
        subject: Term,
    },
    Unary {
        op: UnaryFn,
        arg: Box<Expr>,
    },
    Binary {
        op: BinOp,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
    Pow {
        base: Box<Expr>,
        exp: i32,
    },
    /// `min(lhs, rhs)` / `max(lhs, rhs)`, both sides in one unit.
    MinMax {
        max: bool,
        lhs: Box<Expr>,
        rhs: Box<Expr>,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub enum BodyItem {
    Atom(Atom),
    Let {
        local: LocalId,
        value: Expr,
    },
    Compare {
        op: CmpOp,
        lhs: Expr,
        rhs: Expr,
    },
    /// `a != b` between entities.
    Different(Term, Term),
    /// `a == b` between entities.
    Same(Term, Term),
}

#[derive(Debug, Clone, PartialEq)]
pub enum TemplatePart {
    Text(String),
    Local(LocalId),
}

#[derive(Debug, Clone)]
pub struct Rule {
    pub name: String,
    pub kind: RuleKind,
    pub file: FileId,
    pub span: Span,
    /// The rule's name in its source, where diagnostics about the whole rule point.
    pub name_span: Span,
    pub doc: Option<String>,
    pub module: Option<String>,
    pub risk_type: Option<String>,
    pub category: Option<String>,
    pub describe: Option<Vec<TemplatePart>>,
    pub locals: Vec<Local>,
    pub body: Vec<BodyItem>,
    pub head: Vec<Atom>,
}

/// A ground value in a test.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A test individual or an ontology individual.
    Individual(String),
    /// The state individual of `entity @ frame`.
    State {
        entity: String,
        frame: String,
    },
    Number(f64),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Fact {
    pub pred: String,
    pub kind: PredKind,
    pub args: Vec<Value>,
}

#[derive(Debug, Clone)]
pub struct Expect {
    pub fact: Fact,
    pub by: Option<String>,
    pub negated: bool,
    pub text: String,
    pub span: Span,
}

#[derive(Debug, Clone)]
pub struct Test {
    pub name: String,
    pub file: FileId,
    pub span: Span,
    /// Declared test individuals with their class, in order.
    pub individuals: Vec<(String, String)>,
    /// `(entity, frame)` pairs whose state individual the test creates.
    pub states: Vec<(String, String)>,
    pub facts: Vec<Fact>,
    pub expects: Vec<Expect>,
}

/// The scene-local name of the state individual of `entity @ frame` in tests.
/// A test value as the test writes it: `car1`, `car1 @ f0`, `3`.
impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Individual(i) => f.write_str(i),
            Value::State { entity, frame } => write!(f, "{entity} @ {frame}"),
            Value::Number(n) => write!(f, "{n}"),
        }
    }
}

pub fn state_name(entity: &str, frame: &str) -> String {
    format!("{entity}@{frame}")
}
