//! Lowering: IR rules → DL-safe SWRL rules, and the Vocabulary → OWL axioms.
//!
//! Only DSL rules (event, relation, risk) become SWRL rules; the rule base's `Axiom` rules
//! are the ontology's own axioms, which the emitted ontology states as OWL axioms and Pellet
//! applies itself.

use std::collections::BTreeSet;

use drkl_ir::{
    ArithOp, Atom, BodyAtom, Builtin, CmpOp, PredKind, Rule, RuleBase, RuleKind, TemplatePart,
    Term, Value, VarId,
};
use drkl_owl::doc::{AnnValue, Annotation, DArg, EntityKind, IArg, Item, SwrlAtom};
use drkl_vocab::{Axiom, Datatype, Vocabulary};

use crate::names::{self, SWRLB};

/// A SWRL rule as DRKL emits it, with the metadata it is annotated with.
#[derive(Debug, Clone, PartialEq)]
pub struct SwrlRule {
    /// The DSL rule id (rdfs:label).
    pub id: String,
    pub kind: RuleKind,
    /// The doc comment (rdfs:comment).
    pub doc: Option<String>,
    /// Risk type individual (local name).
    pub risk_type: Option<String>,
    /// Risk category individual (local name).
    pub category: Option<String>,
    /// The description template with `{variable}` placeholders.
    pub template: Option<String>,
    pub module: Option<String>,
    pub body: Vec<BodyItem>,
    pub head: Vec<SwrlAtom>,
    /// The variables of the `min`/`max` encodings (`MIN_MAX_STEPS` per `min`/`max`), which
    /// the rule does not write.
    pub encoding_vars: BTreeSet<String>,
}

/// A body atom and where it comes from, so that the rule can be counted as written
/// (`crate::stats`).
#[derive(Debug, Clone, PartialEq)]
pub struct BodyItem {
    pub atom: SwrlAtom,
    pub origin: AtomOrigin,
}

/// What in the rule a SWRL body atom stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AtomOrigin {
    /// An atom, comparison or arithmetic step of the rule, one for one.
    Written,
    /// The `notEqual(?divisor, 0)` guard before a division, which no author writes: the
    /// front end's (the IR marks it: `Builtin::Compare { division_guard: true, .. }`) or this
    /// backend's (`RuleLowering::division_guard`).
    DivisionGuard,
    /// One of the atoms encoding a `min`/`max` (`RuleLowering::min_max`); the rule writes
    /// one atom, which `first` stands for.
    MinMax { first: bool },
}

impl AtomOrigin {
    /// Whether the atom is one the rule writes (a `min`/`max` counted once).
    pub fn is_written(self) -> bool {
        matches!(
            self,
            AtomOrigin::Written | AtomOrigin::MinMax { first: true }
        )
    }
}

/// A rule the backend cannot express (the front end should have rejected it).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LowerError {
    pub rule: String,
    pub message: String,
}

impl std::fmt::Display for LowerError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "rule `{}`: {}", self.rule, self.message)
    }
}

impl std::error::Error for LowerError {}

/// The rule kind's name in annotations and descriptions.
pub fn kind_name(kind: RuleKind) -> &'static str {
    match kind {
        RuleKind::Event => "event",
        RuleKind::Relation => "relation",
        RuleKind::Risk => "risk",
        RuleKind::Axiom => "axiom",
    }
}

/// The description template as text, placeholders written `{name}`.
pub fn template_text(rule: &Rule, parts: &[TemplatePart]) -> String {
    parts
        .iter()
        .map(|p| match p {
            TemplatePart::Text(t) => t.clone(),
            TemplatePart::Var(v) => format!("{{{}}}", rule.vars[v.0 as usize].name),
        })
        .collect()
}

/// Every DSL rule of the rule base as a SWRL rule, in rule-base order.
pub fn lower_rules(vocab: &Vocabulary, rb: &RuleBase) -> Result<Vec<SwrlRule>, LowerError> {
    rb.rules
        .iter()
        .filter(|r| r.kind != RuleKind::Axiom)
        .map(|r| RuleLowering::new(vocab, rb, r).lower())
        .collect()
}

struct RuleLowering<'a> {
    vocab: &'a Vocabulary,
    rb: &'a RuleBase,
    rule: &'a Rule,
    /// The IRIs of the rule's variables, then those of the `min`/`max` encodings' own
    /// variables (`MIN_MAX_STEPS` per `min`/`max`, in body order).
    var_iris: Vec<String>,
}

/// The variables of the `min`/`max` encoding (`min_max`), named after the result.
const MIN_MAX_STEPS: [&str; 9] = [
    "diff", "dist", "twice", "den", "ratio", "lt", "ge", "pa", "pb",
];

impl<'a> RuleLowering<'a> {
    fn new(vocab: &'a Vocabulary, rb: &'a RuleBase, rule: &'a Rule) -> Self {
        let helpers: Vec<String> = rule
            .body
            .iter()
            .filter_map(|b| match b {
                BodyAtom::Builtin(Builtin::Arith {
                    op: ArithOp::Min | ArithOp::Max,
                    out,
                    ..
                }) => Some(out),
                _ => None,
            })
            .flat_map(|out| {
                let base = rule
                    .vars
                    .get(out.0 as usize)
                    .map_or("m", |v| v.name.as_str())
                    .to_string();
                MIN_MAX_STEPS.iter().map(move |s| format!("{base}_{s}"))
            })
            .collect();
        let var_iris = names::variable_iris(
            rule.vars
                .iter()
                .map(|v| v.name.as_str())
                .chain(helpers.iter().map(String::as_str)),
        );
        RuleLowering {
            vocab,
            rb,
            rule,
            var_iris,
        }
    }

    fn err(&self, message: impl Into<String>) -> LowerError {
        LowerError {
            rule: self.rule.name.clone(),
            message: message.into(),
        }
    }

    fn iarg(&self, t: &Term) -> Result<IArg, LowerError> {
        match t {
            Term::Var(v) => Ok(IArg::Var(self.var(*v)?)),
            Term::Const(Value::Ind(name)) => Ok(IArg::Ind(names::individual_iri(self.vocab, name))),
            Term::Const(Value::Num(n)) => Err(self.err(format!(
                "the number {n} stands where an individual is required"
            ))),
        }
    }

    fn darg(&self, t: &Term) -> Result<DArg, LowerError> {
        match t {
            Term::Var(v) => Ok(DArg::Var(self.var(*v)?)),
            Term::Const(Value::Num(n)) => Ok(DArg::Double(*n)),
            Term::Const(Value::Ind(name)) => Err(self.err(format!(
                "the individual `{name}` stands where a number is required"
            ))),
        }
    }

    fn var(&self, v: VarId) -> Result<String, LowerError> {
        self.var_iris
            .get(v.0 as usize)
            .cloned()
            .ok_or_else(|| self.err(format!("variable #{} is not declared by the rule", v.0)))
    }

    fn atom(&self, a: &Atom) -> Result<SwrlAtom, LowerError> {
        let pred = self
            .rb
            .predicates
            .get(a.pred.0 as usize)
            .ok_or_else(|| self.err(format!("predicate #{} does not exist", a.pred.0)))?;
        if a.args.len() != pred.kind.arity() {
            return Err(self.err(format!(
                "`{}` takes {} argument(s), the atom has {}",
                pred.name,
                pred.kind.arity(),
                a.args.len()
            )));
        }
        Ok(match pred.kind {
            PredKind::Class => SwrlAtom::Class(pred.iri.clone(), self.iarg(&a.args[0])?),
            PredKind::ObjectProperty => SwrlAtom::Object(
                pred.iri.clone(),
                self.iarg(&a.args[0])?,
                self.iarg(&a.args[1])?,
            ),
            PredKind::DataProperty => {
                // horned-owl types this subject as a data argument: only a variable fits.
                if let Term::Const(c) = &a.args[0] {
                    return Err(self.err(format!(
                        "`{}` applied to the constant {c:?}: a data property atom's subject must be a variable",
                        pred.name
                    )));
                }
                SwrlAtom::Data(
                    pred.iri.clone(),
                    self.iarg(&a.args[0])?,
                    self.darg(&a.args[1])?,
                )
            }
        })
    }

    fn compare(&self, op: CmpOp, lhs: &Term, rhs: &Term) -> Result<SwrlAtom, LowerError> {
        Ok(SwrlAtom::Builtin(
            format!("{SWRLB}{}", compare_name(op)),
            vec![self.darg(lhs)?, self.darg(rhs)?],
        ))
    }

    fn builtin(
        &self,
        b: &Builtin,
        body: &[BodyAtom],
        min_max_index: &mut usize,
        out: &mut Vec<BodyItem>,
    ) -> Result<(), LowerError> {
        match b {
            Builtin::Compare {
                op,
                lhs,
                rhs,
                division_guard,
            } => out.push(BodyItem {
                atom: self.compare(*op, lhs, rhs)?,
                origin: if *division_guard {
                    AtomOrigin::DivisionGuard
                } else {
                    AtomOrigin::Written
                },
            }),
            Builtin::Arith {
                op,
                out: result,
                args,
            } => {
                if args.len() != op.arity() {
                    return Err(self.err(format!(
                        "{} takes {} input(s), has {}",
                        arith_name(*op),
                        op.arity(),
                        args.len()
                    )));
                }
                if matches!(op, ArithOp::Min | ArithOp::Max) {
                    let i = *min_max_index;
                    *min_max_index += 1;
                    return self.min_max(*op == ArithOp::Max, *result, args, i, out);
                }
                if *op == ArithOp::Div {
                    self.division_guard(&args[1], body, out)?;
                }
                let mut dargs = vec![DArg::Var(self.var(*result)?)];
                for a in args {
                    dargs.push(self.darg(a)?);
                }
                out.push(BodyItem {
                    atom: SwrlAtom::Builtin(format!("{SWRLB}{}", arith_name(*op)), dargs),
                    origin: AtomOrigin::Written,
                });
            }
            Builtin::Different(x, y) => out.push(BodyItem {
                atom: SwrlAtom::Different(self.iarg(x)?, self.iarg(y)?),
                origin: AtomOrigin::Written,
            }),
            Builtin::Same(x, y) => out.push(BodyItem {
                atom: SwrlAtom::Same(self.iarg(x)?, self.iarg(y)?),
                origin: AtomOrigin::Written,
            }),
        }
        Ok(())
    }

    /// `m = max(a, b)` or `min(a, b)` (`index`: which of the rule's `min`/`max`) in swrlb
    /// arithmetic that selects an input exactly, so that Pellet computes what the native
    /// engines do (`drkl_ir::builtins::min_max`):
    ///
    /// ```text
    /// d = a - b;  r = d / (2 |d| + 1)       r in [-1/2, 1/2], negative exactly when a < b
    /// lt = floor(r);  ge = lt + 1           lt = -1, ge = 0 when a < b; lt = 0, ge = 1 otherwise
    /// max: m = a * ge - b * lt              min: m = b * ge - a * lt
    /// ```
    ///
    /// `d` has the sign of `a - b` and is zero only when `a == b` (IEEE subtraction), `2 |d| + 1`
    /// is at least 1 (no division guard) and at least `2 |d|`, so `|r| <= 1/2`; one product is
    /// the selected input times 1 and the other a zero, so `m` is that input, unrounded. It
    /// overflows only when `|a - b| > MIN_MAX_SPAN`, where every engine fails the rule.
    fn min_max(
        &self,
        larger: bool,
        result: VarId,
        args: &[Term],
        index: usize,
        out: &mut Vec<BodyItem>,
    ) -> Result<(), LowerError> {
        let base = self.rule.vars.len() + index * MIN_MAX_STEPS.len();
        let v = |k: usize| -> Result<DArg, LowerError> {
            self.var_iris
                .get(base + k)
                .cloned()
                .map(DArg::Var)
                .ok_or_else(|| self.err("a min/max variable is missing"))
        };
        let (a, b) = (self.darg(&args[0])?, self.darg(&args[1])?);
        let (diff, dist, twice, den, ratio, lt, ge, pa, pb) = (
            v(0)?,
            v(1)?,
            v(2)?,
            v(3)?,
            v(4)?,
            v(5)?,
            v(6)?,
            v(7)?,
            v(8)?,
        );
        let (first, second) = if larger {
            (a.clone(), b.clone())
        } else {
            (b.clone(), a.clone())
        };
        let steps: [(&str, Vec<DArg>); 10] = [
            ("subtract", vec![diff.clone(), a, b]),
            ("abs", vec![dist.clone(), diff.clone()]),
            ("multiply", vec![twice.clone(), dist, DArg::Double(2.0)]),
            ("add", vec![den.clone(), twice, DArg::Double(1.0)]),
            ("divide", vec![ratio.clone(), diff, den]),
            ("floor", vec![lt.clone(), ratio]),
            ("add", vec![ge.clone(), lt.clone(), DArg::Double(1.0)]),
            ("multiply", vec![pa.clone(), first, ge]),
            ("multiply", vec![pb.clone(), second, lt]),
            ("subtract", vec![DArg::Var(self.var(result)?), pa, pb]),
        ];
        for (step, (name, dargs)) in steps.into_iter().enumerate() {
            out.push(BodyItem {
                atom: SwrlAtom::Builtin(format!("{SWRLB}{name}"), dargs),
                origin: AtomOrigin::MinMax { first: step == 0 },
            });
        }
        Ok(())
    }

    /// A division by zero must not satisfy the rule (Pellet would otherwise compute
    /// "Infinity" and declare the ontology inconsistent): `notEqual(?divisor, 0)` before it,
    /// unless the rule already says so (the front end's marked guard or a comparison the rule
    /// states) or the divisor is a non-zero literal.
    fn division_guard(
        &self,
        divisor: &Term,
        body: &[BodyAtom],
        out: &mut Vec<BodyItem>,
    ) -> Result<(), LowerError> {
        if let Term::Const(Value::Num(n)) = divisor {
            if *n != 0.0 {
                return Ok(());
            }
        }
        let zero = Term::Const(Value::Num(0.0));
        let stated = body.iter().any(|b| {
            matches!(b, BodyAtom::Builtin(Builtin::Compare { op: CmpOp::Ne, lhs, rhs, .. })
                if (lhs == divisor && *rhs == zero) || (rhs == divisor && *lhs == zero))
        });
        let guard = SwrlAtom::Builtin(
            format!("{SWRLB}notEqual"),
            vec![self.darg(divisor)?, DArg::Double(0.0)],
        );
        if !stated && !out.iter().any(|b| b.atom == guard) {
            out.push(BodyItem {
                atom: guard,
                origin: AtomOrigin::DivisionGuard,
            });
        }
        Ok(())
    }

    fn lower(&self) -> Result<SwrlRule, LowerError> {
        let mut body = Vec::new();
        let mut min_max_index = 0;
        for b in &self.rule.body {
            match b {
                BodyAtom::Atom(a) => body.push(BodyItem {
                    atom: self.atom(a)?,
                    origin: AtomOrigin::Written,
                }),
                BodyAtom::Builtin(bi) => {
                    self.builtin(bi, &self.rule.body, &mut min_max_index, &mut body)?
                }
            }
        }
        let head = self
            .rule
            .head
            .iter()
            .map(|a| self.atom(a))
            .collect::<Result<Vec<_>, _>>()?;
        if head.is_empty() {
            return Err(self.err("the rule has no head atom"));
        }
        let meta = &self.rule.meta;
        Ok(SwrlRule {
            id: self.rule.name.clone(),
            kind: self.rule.kind,
            doc: meta.doc.clone(),
            risk_type: meta.risk_type.clone(),
            category: meta.category.clone(),
            template: meta
                .describe
                .as_ref()
                .map(|parts| template_text(self.rule, parts)),
            module: meta.module.clone(),
            body,
            head,
            encoding_vars: self
                .var_iris
                .iter()
                .skip(self.rule.vars.len())
                .cloned()
                .collect(),
        })
    }
}

fn compare_name(op: CmpOp) -> &'static str {
    match op {
        CmpOp::Lt => "lessThan",
        CmpOp::Le => "lessThanOrEqual",
        CmpOp::Gt => "greaterThan",
        CmpOp::Ge => "greaterThanOrEqual",
        CmpOp::Eq => "equal",
        CmpOp::Ne => "notEqual",
    }
}

fn arith_name(op: ArithOp) -> &'static str {
    match op {
        ArithOp::Add => "add",
        ArithOp::Sub => "subtract",
        ArithOp::Mul => "multiply",
        ArithOp::Div => "divide",
        ArithOp::Abs => "abs",
        ArithOp::Neg => "unaryMinus",
        ArithOp::Pow => "pow",
        ArithOp::Round => "round",
        ArithOp::Floor => "floor",
        ArithOp::Ceil => "ceiling",
        ArithOp::Min => "min",
        ArithOp::Max => "max",
    }
}

/// The rule as a document item, annotated with its metadata.
pub fn rule_item(vocab: &Vocabulary, r: &SwrlRule) -> Item {
    let text = |property: String, t: &str| Annotation {
        property,
        value: AnnValue::Text(t.into()),
    };
    let mut annotations = vec![
        text(names::RDFS_LABEL.into(), &r.id),
        text(names::annotation(names::RULE_KIND), kind_name(r.kind)),
    ];
    if let Some(doc) = &r.doc {
        annotations.push(text(names::RDFS_COMMENT.into(), doc));
    }
    if let Some(t) = &r.risk_type {
        annotations.push(Annotation {
            property: names::annotation(names::RULE_RISK_TYPE),
            value: AnnValue::Iri(names::individual_iri(vocab, t)),
        });
    }
    if let Some(c) = &r.category {
        annotations.push(Annotation {
            property: names::annotation(names::RULE_CATEGORY),
            value: AnnValue::Iri(names::individual_iri(vocab, c)),
        });
    }
    if let Some(t) = &r.template {
        annotations.push(text(names::annotation(names::RULE_DESCRIPTION), t));
    }
    if let Some(m) = &r.module {
        annotations.push(text(names::annotation(names::RULE_MODULE), m));
    }
    Item::Rule {
        annotations,
        body: r.body.iter().map(|b| b.atom.clone()).collect(),
        head: r.head.clone(),
    }
}

/// The ontology (signature, annotations and TBox) as document items.
pub fn ontology_items(vocab: &Vocabulary, rb: &RuleBase) -> Vec<Item> {
    let mut items = Vec::new();
    let mut declared = BTreeSet::new();
    let mut declare = |items: &mut Vec<Item>, kind: EntityKind, iri: &str| {
        if declared.insert((kind, iri.to_string())) {
            items.push(Item::Declare(kind, iri.to_string()));
        }
    };
    let label_comment = |items: &mut Vec<Item>, info: &drkl_vocab::TermInfo| {
        for (p, v) in [
            (names::RDFS_LABEL, &info.label),
            (names::RDFS_COMMENT, &info.comment),
        ] {
            if let Some(v) = v {
                items.push(Item::AnnotationAssertion {
                    subject: info.iri.clone(),
                    annotation: Annotation {
                        property: p.into(),
                        value: AnnValue::Text(v.clone()),
                    },
                });
            }
        }
    };

    // Annotation properties: the unit, the rules' metadata, and the individuals' own.
    let mut ann_props: BTreeSet<String> = [
        names::UNIT,
        names::RULE_KIND,
        names::RULE_RISK_TYPE,
        names::RULE_CATEGORY,
        names::RULE_DESCRIPTION,
        names::RULE_MODULE,
    ]
    .into_iter()
    .map(names::annotation)
    .collect();
    for ind in vocab.individuals.values() {
        ann_props.extend(ind.annotations.keys().map(|k| names::annotation(k)));
    }
    for p in &ann_props {
        declare(&mut items, EntityKind::AnnotationProperty, p);
    }

    for c in vocab.classes.values() {
        declare(&mut items, EntityKind::Class, &c.info.iri);
        label_comment(&mut items, &c.info);
    }
    for p in vocab.object_properties.values() {
        declare(&mut items, EntityKind::ObjectProperty, &p.info.iri);
        label_comment(&mut items, &p.info);
    }
    for p in vocab.data_properties.values() {
        declare(&mut items, EntityKind::DataProperty, &p.info.iri);
        label_comment(&mut items, &p.info);
        if let Some(u) = &p.unit {
            items.push(Item::AnnotationAssertion {
                subject: p.info.iri.clone(),
                annotation: Annotation {
                    property: names::annotation(names::UNIT),
                    value: AnnValue::Text(u.clone()),
                },
            });
        }
        if let Some(dt) = p.range {
            items.push(Item::DataPropertyRange {
                property: p.info.iri.clone(),
                datatype: xsd(dt),
            });
        }
    }
    for ind in vocab.individuals.values() {
        declare(&mut items, EntityKind::NamedIndividual, &ind.info.iri);
        label_comment(&mut items, &ind.info);
        for t in &ind.types {
            items.push(Item::ClassAssertion {
                class: names::class_iri(vocab, t),
                individual: ind.info.iri.clone(),
            });
        }
        for (k, v) in &ind.annotations {
            // The loader keeps an IRI value by its local name; one naming an individual of
            // the ontology (a risk type's category) is written back as that IRI.
            let value = match vocab.individuals.get(v) {
                Some(target) => AnnValue::Iri(target.info.iri.clone()),
                None => AnnValue::Text(v.clone()),
            };
            items.push(Item::AnnotationAssertion {
                subject: ind.info.iri.clone(),
                annotation: Annotation {
                    property: names::annotation(k),
                    value,
                },
            });
        }
    }
    // Predicates the rules use that the vocabulary lacks (none in a checked rule base, but
    // the rules must never name an undeclared entity).
    for p in &rb.predicates {
        let kind = match p.kind {
            PredKind::Class => EntityKind::Class,
            PredKind::ObjectProperty => EntityKind::ObjectProperty,
            PredKind::DataProperty => EntityKind::DataProperty,
        };
        declare(&mut items, kind, &p.iri);
    }
    let mut seen = BTreeSet::new();
    for ax in vocab.axioms.iter().cloned().chain(term_axioms(vocab)) {
        let item = axiom_item(vocab, &ax);
        if seen.insert(format!("{item:?}")) {
            items.push(item);
        }
    }
    items
}

fn xsd(dt: Datatype) -> String {
    let local = match dt {
        Datatype::Double => "double",
        Datatype::Integer => "integer",
        Datatype::Boolean => "boolean",
        Datatype::String => "string",
    };
    format!("{}{local}", names::XSD)
}

/// Axioms implied by the per-term fields, so a vocabulary built without `axioms` (by hand,
/// in tests) still emits its hierarchy and characteristics.
fn term_axioms(vocab: &Vocabulary) -> Vec<Axiom> {
    let mut out = Vec::new();
    for c in vocab.classes.values() {
        for p in &c.parents {
            out.push(Axiom::SubClassOf {
                sub: c.info.name.clone(),
                sup: p.clone(),
            });
        }
    }
    for p in vocab.object_properties.values() {
        let n = &p.info.name;
        out.extend(p.parents.iter().map(|s| Axiom::SubObjectPropertyOf {
            sub: n.clone(),
            sup: s.clone(),
        }));
        if p.symmetric {
            out.push(Axiom::SymmetricObjectProperty(n.clone()));
        }
        if p.transitive {
            out.push(Axiom::TransitiveObjectProperty(n.clone()));
        }
        if p.functional {
            out.push(Axiom::FunctionalObjectProperty(n.clone()));
        }
        out.extend(p.domain.iter().map(|c| Axiom::ObjectPropertyDomain {
            property: n.clone(),
            class: c.clone(),
        }));
        out.extend(p.range.iter().map(|c| Axiom::ObjectPropertyRange {
            property: n.clone(),
            class: c.clone(),
        }));
    }
    for p in vocab.data_properties.values() {
        let n = &p.info.name;
        out.extend(p.parents.iter().map(|s| Axiom::SubDataPropertyOf {
            sub: n.clone(),
            sup: s.clone(),
        }));
        if p.functional {
            out.push(Axiom::FunctionalDataProperty(n.clone()));
        }
        out.extend(p.domain.iter().map(|c| Axiom::DataPropertyDomain {
            property: n.clone(),
            class: c.clone(),
        }));
    }
    out
}

fn axiom_item(vocab: &Vocabulary, ax: &Axiom) -> Item {
    let c = |n: &str| names::class_iri(vocab, n);
    let op = |n: &str| names::object_property_iri(vocab, n);
    let dp = |n: &str| names::data_property_iri(vocab, n);
    match ax {
        Axiom::SubClassOf { sub, sup } => Item::SubClassOf {
            sub: c(sub),
            sup: c(sup),
        },
        Axiom::EquivalentClasses(v) => Item::EquivalentClasses(v.iter().map(|n| c(n)).collect()),
        Axiom::DisjointClasses(v) => Item::DisjointClasses(v.iter().map(|n| c(n)).collect()),
        Axiom::SubObjectPropertyOf { sub, sup } => Item::SubObjectPropertyOf {
            sub: op(sub),
            sup: op(sup),
        },
        Axiom::SubDataPropertyOf { sub, sup } => Item::SubDataPropertyOf {
            sub: dp(sub),
            sup: dp(sup),
        },
        Axiom::PropertyChain { chain, sup } => Item::PropertyChain {
            chain: chain.iter().map(|n| op(n)).collect(),
            sup: op(sup),
        },
        Axiom::InverseObjectProperties(x, y) => Item::InverseObjectProperties(op(x), op(y)),
        Axiom::SymmetricObjectProperty(p) => Item::SymmetricObjectProperty(op(p)),
        Axiom::TransitiveObjectProperty(p) => Item::TransitiveObjectProperty(op(p)),
        Axiom::ObjectPropertyDomain { property, class } => Item::ObjectPropertyDomain {
            property: op(property),
            class: c(class),
        },
        Axiom::ObjectPropertyRange { property, class } => Item::ObjectPropertyRange {
            property: op(property),
            class: c(class),
        },
        Axiom::DataPropertyDomain { property, class } => Item::DataPropertyDomain {
            property: dp(property),
            class: c(class),
        },
        Axiom::FunctionalObjectProperty(p) => Item::FunctionalObjectProperty(op(p)),
        Axiom::FunctionalDataProperty(p) => Item::FunctionalDataProperty(dp(p)),
    }
}
