//! Stage 3: typed HIR → rule IR ([`drkl_ir::RuleBase`]).
//!
//! - `x @ f` becomes `has_state(x, s) ∧ at_frame(s, f)` with one fresh state variable per
//!   distinct `(x, f)` pair of the rule;
//! - each distinct data property application `p(t)` becomes an atom `p(t, v)` with a fresh
//!   number variable (a `let` of exactly `p(t)` gives `v` the user's name);
//! - arithmetic becomes `Arith` built-ins, comparisons `Compare`; every division is preceded by
//!   a `divisor != 0` guard, marked as one ([`Builtin::division_guard`]); constants are already inlined as numbers and literal-only
//!   sub-expressions are folded;
//! - description placeholders become [`TemplatePart::Var`].

use crate::hir::{self, units::Dim, LocalKind, PredKind as HPred};
use crate::source::SourceMap;
use crate::syntax::ast::{BinOp, CmpOp as ACmp, RuleKind as AKind};
use drkl_ir::{
    ArithOp, Atom, BodyAtom, Builtin, CmpOp, Constant, Expectation, Fact, Origin, PredId, PredKind,
    Predicate, Rule, RuleBase, RuleKind, RuleMeta, Sort, TemplatePart, Term, TestCase, Value, Var,
    VarId,
};
use drkl_vocab::{Vocabulary, DRKG_NS};
use std::collections::HashMap;

pub const HAS_STATE: &str = "has_state";
pub const AT_FRAME: &str = "at_frame";

/// Interns predicates the vocabulary lacks (e.g. `has_state` in a test ontology without it).
pub struct Interner;

impl Interner {
    /// The id of a predicate, adding it (in the DRKG namespace) if the vocabulary lacks it.
    pub fn id(&self, rb: &mut RuleBase, name: &str, kind: PredKind) -> PredId {
        if let Some(id) = rb.pred_by_name(name) {
            return id;
        }
        push_pred(rb, name, &format!("{DRKG_NS}{name}"), kind, None, None)
    }
}

fn push_pred(
    rb: &mut RuleBase,
    name: &str,
    iri: &str,
    kind: PredKind,
    unit: Option<String>,
    label: Option<String>,
) -> PredId {
    if let Some(id) = rb.pred_by_name(name) {
        return id;
    }
    rb.predicates.push(Predicate {
        name: name.to_string(),
        iri: iri.to_string(),
        kind,
        unit,
        label,
    });
    PredId(rb.predicates.len() as u32 - 1)
}

fn pred_kind(k: HPred) -> PredKind {
    match k {
        HPred::Class => PredKind::Class,
        HPred::ObjectProperty => PredKind::ObjectProperty,
        HPred::DataProperty => PredKind::DataProperty,
    }
}

fn unit_of(d: Dim) -> Option<String> {
    (!d.is_none()).then(|| d.to_string())
}

/// Lowers the checked rule base. Ontology axioms are added by the caller.
pub fn lower(hir: &hir::Hir, vocab: &Vocabulary, sources: &SourceMap) -> RuleBase {
    // The vocabulary's predicates first, in the order drkl-ir's axiom lowering expects.
    let mut rb = RuleBase::from_vocabulary(vocab);
    let interner = Interner;
    for c in &hir.constants {
        rb.constants.push(Constant {
            name: c.name.clone(),
            value: c.value,
            unit: unit_of(c.dim),
            source: c.source.clone(),
            doc: c.doc.clone(),
        });
    }
    for r in &hir.rules {
        let rule = RuleLowering::new(&interner, r).run(&mut rb, sources);
        rb.rules.push(rule);
    }
    for t in &hir.tests {
        let tc = lower_test(&interner, &mut rb, t, sources);
        rb.tests.push(tc);
    }
    rb
}

fn origin(
    sources: &SourceMap,
    file: crate::source::FileId,
    span: crate::syntax::ast::Span,
) -> Origin {
    Origin::Source {
        file: sources.get(file).path.clone(),
        start: span.start,
        end: span.end,
    }
}

struct RuleLowering<'a> {
    interner: &'a Interner,
    rule: &'a hir::Rule,
    vars: Vec<Var>,
    body: Vec<BodyAtom>,
    /// IR variable of each HIR local (entities; lets bound to a variable).
    locals: HashMap<hir::LocalId, Term>,
    states: HashMap<(hir::LocalId, hir::LocalId), VarId>,
    data: HashMap<(String, TermKey), VarId>,
    /// A `let` whose value is exactly a data property application names that value.
    let_names: HashMap<(String, TermKey), (hir::LocalId, String)>,
    next_synthetic: u32,
}

/// A hashable form of a HIR term (numbers by their bits).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
enum TermKey {
    Local(hir::LocalId),
    State(hir::LocalId, hir::LocalId),
    Ind(String),
    Num(u64),
}

fn key(t: &hir::Term) -> TermKey {
    match t {
        hir::Term::Local(l) => TermKey::Local(*l),
        hir::Term::State { entity, frame } => TermKey::State(*entity, *frame),
        hir::Term::Individual(i) => TermKey::Ind(i.clone()),
        hir::Term::Number(n) => TermKey::Num(n.to_bits()),
    }
}

impl<'a> RuleLowering<'a> {
    fn new(interner: &'a Interner, rule: &'a hir::Rule) -> Self {
        RuleLowering {
            interner,
            rule,
            vars: Vec::new(),
            body: Vec::new(),
            locals: HashMap::new(),
            states: HashMap::new(),
            data: HashMap::new(),
            let_names: HashMap::new(),
            next_synthetic: 0,
        }
    }

    fn var(&mut self, name: String, sort: Sort, synthetic: bool, unit: Option<String>) -> VarId {
        self.vars.push(Var {
            name,
            sort,
            synthetic,
            unit,
        });
        VarId(self.vars.len() as u32 - 1)
    }

    fn synthetic(&mut self, prefix: &str, sort: Sort, unit: Option<String>) -> VarId {
        let n = self.next_synthetic;
        self.next_synthetic += 1;
        self.var(format!("_{prefix}{n}"), sort, true, unit)
    }

    fn run(mut self, rb: &mut RuleBase, sources: &SourceMap) -> Rule {
        let r = self.rule;
        // Entity variables keep the user's names and order.
        for (i, l) in r.locals.iter().enumerate() {
            if let LocalKind::Entity { .. } = l.kind {
                let v = self.var(l.name.clone(), Sort::Individual, false, None);
                self.locals.insert(hir::LocalId(i as u32), Term::Var(v));
            }
        }
        for item in &r.body {
            if let hir::BodyItem::Let {
                local,
                value: hir::Expr::Data { prop, subject },
            } = item
            {
                let name = r.locals[local.0 as usize].name.clone();
                self.let_names
                    .entry((prop.clone(), key(subject)))
                    .or_insert((*local, name));
            }
        }
        for item in &r.body {
            match item {
                hir::BodyItem::Atom(a) => {
                    let atom = self.atom(rb, a);
                    self.body.push(BodyAtom::Atom(atom));
                }
                hir::BodyItem::Let { local, .. } => {
                    self.let_term(rb, *local);
                }
                hir::BodyItem::Compare { op, lhs, rhs } => {
                    let l = self.expr(rb, lhs, None);
                    let r = self.expr(rb, rhs, None);
                    self.body
                        .push(BodyAtom::Builtin(Builtin::compare(cmp(*op), l, r)));
                }
                hir::BodyItem::Different(a, b) => {
                    let a = self.term(rb, a);
                    let b = self.term(rb, b);
                    self.body.push(BodyAtom::Builtin(Builtin::Different(a, b)));
                }
                hir::BodyItem::Same(a, b) => {
                    let a = self.term(rb, a);
                    let b = self.term(rb, b);
                    self.body.push(BodyAtom::Builtin(Builtin::Same(a, b)));
                }
            }
        }
        // Head state terms reuse the body's state variables; a pair used only in the head gets
        // its `has_state`/`at_frame` atoms added to the body (its entity and frame are bound).
        let head: Vec<Atom> = r.head.iter().map(|a| self.atom(rb, a)).collect();
        let describe = r.describe.as_ref().map(|parts| {
            parts
                .iter()
                .map(|p| match p {
                    hir::TemplatePart::Text(t) => TemplatePart::Text(t.clone()),
                    hir::TemplatePart::Local(l) => match self.local_term(rb, *l) {
                        Term::Var(v) => TemplatePart::Var(v),
                        Term::Const(Value::Num(n)) => {
                            let unit = match &r.locals[l.0 as usize].kind {
                                LocalKind::Number { dim } if !dim.is_none() => format!(" {dim}"),
                                _ => String::new(),
                            };
                            TemplatePart::Text(format!("{n:.2}{unit}"))
                        }
                        Term::Const(Value::Ind(i)) => TemplatePart::Text(i),
                    },
                })
                .collect()
        });
        Rule {
            name: r.name.clone(),
            kind: match r.kind {
                AKind::Event => RuleKind::Event,
                AKind::Relation => RuleKind::Relation,
                AKind::Risk => RuleKind::Risk,
            },
            origin: origin(sources, r.file, r.span),
            vars: self.vars,
            body: self.body,
            head,
            meta: RuleMeta {
                doc: r.doc.clone(),
                risk_type: r.risk_type.clone(),
                category: r.category.clone(),
                describe,
                module: r.module.clone(),
            },
        }
    }

    fn local_term(&mut self, rb: &mut RuleBase, l: hir::LocalId) -> Term {
        if let Some(t) = self.locals.get(&l) {
            return t.clone();
        }
        self.let_term(rb, l)
    }

    /// Lowers a `let` once; its term is what uses of the variable become.
    fn let_term(&mut self, rb: &mut RuleBase, l: hir::LocalId) -> Term {
        if let Some(t) = self.locals.get(&l) {
            return t.clone();
        }
        let Some((value, name)) = self.let_value(l) else {
            return Term::Const(Value::Num(0.0));
        };
        let t = self.expr(rb, value, Some(name));
        self.locals.insert(l, t.clone());
        t
    }

    /// A `let`'s value, and the name and unit of its result variable.
    fn let_value(&self, l: hir::LocalId) -> Option<(&'a hir::Expr, ResultName)> {
        let r = self.rule;
        let value = r.body.iter().find_map(|b| match b {
            hir::BodyItem::Let { local, value } if *local == l => Some(value),
            _ => None,
        })?;
        let local = &r.locals[l.0 as usize];
        let unit = match &local.kind {
            LocalKind::Number { dim } => unit_of(*dim),
            LocalKind::Entity { .. } => None,
        };
        Some((value, (local.name.clone(), unit)))
    }

    fn state(&mut self, rb: &mut RuleBase, entity: hir::LocalId, frame: hir::LocalId) -> VarId {
        if let Some(v) = self.states.get(&(entity, frame)) {
            return *v;
        }
        let s = self.synthetic("s", Sort::Individual, None);
        self.states.insert((entity, frame), s);
        let e = self.local_term(rb, entity);
        let f = self.local_term(rb, frame);
        let hs = self.interner.id(rb, HAS_STATE, PredKind::ObjectProperty);
        let af = self.interner.id(rb, AT_FRAME, PredKind::ObjectProperty);
        self.body.push(BodyAtom::Atom(Atom {
            pred: hs,
            args: vec![e, Term::Var(s)],
        }));
        self.body.push(BodyAtom::Atom(Atom {
            pred: af,
            args: vec![Term::Var(s), f],
        }));
        s
    }

    fn term(&mut self, rb: &mut RuleBase, t: &hir::Term) -> Term {
        match t {
            hir::Term::Local(l) => self.local_term(rb, *l),
            hir::Term::State { entity, frame } => Term::Var(self.state(rb, *entity, *frame)),
            hir::Term::Individual(i) => Term::Const(Value::Ind(i.clone())),
            hir::Term::Number(n) => Term::Const(Value::Num(*n)),
        }
    }

    fn atom(&mut self, rb: &mut RuleBase, a: &hir::Atom) -> Atom {
        let args = a.args.iter().map(|t| self.term(rb, t)).collect();
        let pred = self.interner.id(rb, &a.pred, pred_kind(a.kind));
        Atom { pred, args }
    }

    /// Lowers an expression to a term. `name` names the result variable (a `let`). A `let`
    /// it names is lowered where it is first used, in the middle of this expression, and so on
    /// down a chain of `let`s of any length: the work is kept on explicit stacks, not the
    /// thread's, in the order a recursive descent would do it (operands left to right).
    fn expr(&mut self, rb: &mut RuleBase, e: &'a hir::Expr, name: Option<ResultName>) -> Term {
        enum Task<'e> {
            Lower(&'e hir::Expr, Option<ResultName>),
            /// Apply an operation to the operands' terms on top of `terms`.
            Unary(ArithOp, Option<ResultName>),
            Pow(i32, Option<ResultName>),
            Binary(BinOp, Option<ResultName>),
            /// `min`/`max` of the two terms on top of `terms`.
            MinMax(ArithOp, Option<ResultName>),
            /// The term on top of `terms` is this `let`'s.
            Bind(hir::LocalId),
        }
        let mut tasks = vec![Task::Lower(e, name)];
        let mut terms: Vec<Term> = Vec::new();
        while let Some(task) = tasks.pop() {
            match task {
                Task::Lower(e, name) => {
                    if let Some(v) = fold(e) {
                        terms.push(Term::Const(Value::Num(v)));
                        continue;
                    }
                    match e {
                        hir::Expr::Number(n) => terms.push(Term::Const(Value::Num(*n))),
                        hir::Expr::Local(l) => match self.locals.get(l) {
                            Some(t) => terms.push(t.clone()),
                            None => match self.let_value(*l) {
                                Some((value, let_name)) => {
                                    tasks.push(Task::Bind(*l));
                                    tasks.push(Task::Lower(value, Some(let_name)));
                                }
                                None => terms.push(Term::Const(Value::Num(0.0))),
                            },
                        },
                        hir::Expr::Data { prop, subject } => {
                            let t = self.data(rb, prop, subject);
                            terms.push(t);
                        }
                        hir::Expr::Unary { op, arg } => {
                            let op = match op {
                                hir::UnaryFn::Neg => ArithOp::Neg,
                                hir::UnaryFn::Abs => ArithOp::Abs,
                                hir::UnaryFn::Round => ArithOp::Round,
                                hir::UnaryFn::Floor => ArithOp::Floor,
                                hir::UnaryFn::Ceil => ArithOp::Ceil,
                            };
                            tasks.push(Task::Unary(op, name));
                            tasks.push(Task::Lower(arg, None));
                        }
                        hir::Expr::Pow { base, exp } => {
                            tasks.push(Task::Pow(*exp, name));
                            tasks.push(Task::Lower(base, None));
                        }
                        hir::Expr::Binary { op, lhs, rhs } => {
                            tasks.push(Task::Binary(*op, name));
                            tasks.push(Task::Lower(rhs, None));
                            tasks.push(Task::Lower(lhs, None));
                        }
                        hir::Expr::MinMax { max, lhs, rhs } => {
                            let op = if *max { ArithOp::Max } else { ArithOp::Min };
                            tasks.push(Task::MinMax(op, name));
                            tasks.push(Task::Lower(rhs, None));
                            tasks.push(Task::Lower(lhs, None));
                        }
                    }
                }
                Task::Unary(op, name) => {
                    let a = pop(&mut terms);
                    let t = self.arith(op, vec![a], name);
                    terms.push(t);
                }
                Task::Pow(exp, name) => {
                    let b = pop(&mut terms);
                    let t = self.arith(
                        ArithOp::Pow,
                        vec![b, Term::Const(Value::Num(exp as f64))],
                        name,
                    );
                    terms.push(t);
                }
                Task::Binary(op, name) => {
                    let r = pop(&mut terms);
                    let l = pop(&mut terms);
                    let op = match op {
                        BinOp::Add => ArithOp::Add,
                        BinOp::Sub => ArithOp::Sub,
                        BinOp::Mul => ArithOp::Mul,
                        BinOp::Div => {
                            self.body
                                .push(BodyAtom::Builtin(Builtin::division_guard(r.clone())));
                            ArithOp::Div
                        }
                    };
                    let t = self.arith(op, vec![l, r], name);
                    terms.push(t);
                }
                Task::MinMax(op, name) => {
                    let r = pop(&mut terms);
                    let l = pop(&mut terms);
                    let t = self.arith(op, vec![l, r], name);
                    terms.push(t);
                }
                Task::Bind(l) => {
                    if let Some(t) = terms.last() {
                        self.locals.insert(l, t.clone());
                    }
                }
            }
        }
        pop(&mut terms)
    }

    /// The variable of a data property application `prop(subject)`, its atom added once.
    fn data(&mut self, rb: &mut RuleBase, prop: &str, subject: &hir::Term) -> Term {
        let k = (prop.to_string(), key(subject));
        if let Some(v) = self.data.get(&k) {
            return Term::Var(*v);
        }
        let subj = self.term(rb, subject);
        let unit = rb.pred_by_name(prop).and_then(|p| rb.pred(p).unit.clone());
        let v = match self.let_names.get(&k).cloned() {
            Some((l, n)) => {
                let v = self.var(n, Sort::Number, false, unit);
                self.locals.insert(l, Term::Var(v));
                v
            }
            None => self.synthetic("v", Sort::Number, unit),
        };
        self.data.insert(k, v);
        let pred = self.interner.id(rb, prop, PredKind::DataProperty);
        self.body.push(BodyAtom::Atom(Atom {
            pred,
            args: vec![subj, Term::Var(v)],
        }));
        Term::Var(v)
    }

    fn arith(&mut self, op: ArithOp, args: Vec<Term>, name: Option<ResultName>) -> Term {
        let out = match name {
            Some((n, unit)) => self.var(n, Sort::Number, false, unit),
            None => self.synthetic("t", Sort::Number, None),
        };
        self.body
            .push(BodyAtom::Builtin(Builtin::Arith { op, out, args }));
        Term::Var(out)
    }
}

/// The name and unit of a `let`'s result variable.
type ResultName = (String, Option<String>);

/// The top of a lowering's term stack; every task pushes the term it stands for.
fn pop(terms: &mut Vec<Term>) -> Term {
    terms.pop().unwrap_or(Term::Const(Value::Num(0.0)))
}

/// The value of a literal-only expression, if it has one that is finite.
fn fold(e: &hir::Expr) -> Option<f64> {
    let v = match e {
        hir::Expr::Number(n) => *n,
        hir::Expr::Local(_) | hir::Expr::Data { .. } => return None,
        hir::Expr::Unary { op, arg } => {
            let a = fold(arg)?;
            match op {
                hir::UnaryFn::Neg => -a,
                hir::UnaryFn::Abs => a.abs(),
                hir::UnaryFn::Round => a.round(),
                hir::UnaryFn::Floor => a.floor(),
                hir::UnaryFn::Ceil => a.ceil(),
            }
        }
        hir::Expr::Pow { base, exp } => fold(base)?.powi(*exp),
        hir::Expr::MinMax { max, lhs, rhs } => {
            let (l, r) = (fold(lhs)?, fold(rhs)?);
            drkl_ir::builtins::min_max(*max, l, r)?
        }
        hir::Expr::Binary { op, lhs, rhs } => {
            let (l, r) = (fold(lhs)?, fold(rhs)?);
            match op {
                BinOp::Add => l + r,
                BinOp::Sub => l - r,
                BinOp::Mul => l * r,
                BinOp::Div if r != 0.0 => l / r,
                BinOp::Div => return None,
            }
        }
    };
    v.is_finite().then_some(v)
}

fn cmp(op: ACmp) -> CmpOp {
    match op {
        ACmp::Lt => CmpOp::Lt,
        ACmp::Le => CmpOp::Le,
        ACmp::Gt => CmpOp::Gt,
        ACmp::Ge => CmpOp::Ge,
        ACmp::Eq => CmpOp::Eq,
        ACmp::Ne => CmpOp::Ne,
    }
}

fn value(v: &hir::Value) -> Value {
    match v {
        hir::Value::Individual(i) => Value::Ind(i.clone()),
        hir::Value::State { entity, frame } => Value::Ind(hir::state_name(entity, frame)),
        hir::Value::Number(n) => Value::Num(*n),
    }
}

fn lower_test(
    interner: &Interner,
    rb: &mut RuleBase,
    t: &hir::Test,
    sources: &SourceMap,
) -> TestCase {
    let mut facts = Vec::new();
    let hs = interner.id(rb, HAS_STATE, PredKind::ObjectProperty);
    let af = interner.id(rb, AT_FRAME, PredKind::ObjectProperty);
    for (e, f) in &t.states {
        let s = Value::Ind(hir::state_name(e, f));
        facts.push(Fact {
            pred: hs,
            args: vec![Value::Ind(e.clone()), s.clone()],
        });
        facts.push(Fact {
            pred: af,
            args: vec![s, Value::Ind(f.clone())],
        });
    }
    for f in &t.facts {
        let pred = interner.id(rb, &f.pred, pred_kind(f.kind));
        facts.push(Fact {
            pred,
            args: f.args.iter().map(value).collect(),
        });
    }
    let expects = t
        .expects
        .iter()
        .map(|x| {
            let pred = interner.id(rb, &x.fact.pred, pred_kind(x.fact.kind));
            let args: Vec<String> = x.fact.args.iter().map(hir::Value::to_string).collect();
            let mut text = format!(
                "{}{}({})",
                if x.negated { "not " } else { "" },
                x.fact.pred,
                args.join(", ")
            );
            if let Some(b) = &x.by {
                text.push_str(&format!(" by {b}"));
            }
            Expectation {
                fact: Fact {
                    pred,
                    args: x.fact.args.iter().map(value).collect(),
                },
                by: x.by.as_ref().and_then(|b| rb.rule_by_name(b)),
                negated: x.negated,
                origin: origin(sources, t.file, x.span),
                text,
            }
        })
        .collect();
    TestCase {
        name: t.name.clone(),
        origin: origin(sources, t.file, t.span),
        facts,
        expects,
    }
}
