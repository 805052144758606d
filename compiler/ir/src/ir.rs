//! IR data types.

use serde::{Deserialize, Serialize};

/// Index of a predicate in [`RuleBase::predicates`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct PredId(pub u32);

/// Index of a rule in [`RuleBase::rules`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RuleId(pub u32);

/// Index of a variable in [`Rule::vars`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct VarId(pub u32);

/// What an IR predicate is in OWL terms. Arity follows: classes are unary, properties binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum PredKind {
    /// `C(x)`: x is an individual.
    Class,
    /// `p(x, y)`: both individuals.
    ObjectProperty,
    /// `p(x, v)`: x an individual, v a number (xsd:double).
    DataProperty,
}

impl PredKind {
    pub fn arity(self) -> usize {
        match self {
            PredKind::Class => 1,
            _ => 2,
        }
    }
}

/// An interned predicate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Predicate {
    /// DSL name = IRI local name (e.g. `HardBraking`, `poses_risk_to`, `speed`).
    pub name: String,
    /// Full IRI.
    pub iri: String,
    pub kind: PredKind,
    /// The unit of a data property's value, in canonical text (`m/s^2`), if it has one.
    pub unit: Option<String>,
    /// `rdfs:label` of the term, for descriptions.
    pub label: Option<String>,
}

/// The sort of a rule variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sort {
    Individual,
    Number,
}

/// A rule variable. Variables introduced by lowering (states of `x @ f`, data values,
/// `let` temporaries) have `synthetic = true` and a name that users never see in messages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Var {
    pub name: String,
    pub sort: Sort,
    pub synthetic: bool,
    /// The unit of a numeric variable (canonical text), if known.
    pub unit: Option<String>,
}

/// A ground value.
#[derive(Debug, Clone, PartialEq, PartialOrd, Serialize, Deserialize)]
pub enum Value {
    /// A named individual, by local name (ontology individuals such as risk types) or by
    /// scene-local name (entities, states, frames).
    Ind(String),
    Num(f64),
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Term {
    Var(VarId),
    Const(Value),
}

/// A predicate applied to terms (`args.len() == kind.arity()`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Atom {
    pub pred: PredId,
    pub args: Vec<Term>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CmpOp {
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

/// Arithmetic built-ins, each of which Pellet evaluates (swrlb:add, subtract, multiply,
/// divide, abs, unaryMinus, pow, round, floor, ceiling). `Min` and `Max` have no swrlb
/// built-in: the SWRL backend writes them as a chain of the others that selects the smaller or
/// larger input exactly (docs/owl-backend.md), so every engine computes the exact minimum or
/// maximum (`builtins::min_max`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ArithOp {
    Add,
    Sub,
    Mul,
    /// Fails (the rule is not satisfied) when the divisor is zero.
    Div,
    Abs,
    Neg,
    /// `pow(x, n)` with a literal integer exponent.
    Pow,
    Round,
    Floor,
    Ceil,
    /// `min(a, b)`: the smaller input, exactly.
    Min,
    /// `max(a, b)`: the larger input, exactly.
    Max,
}

impl ArithOp {
    /// Number of inputs.
    pub fn arity(self) -> usize {
        match self {
            ArithOp::Add
            | ArithOp::Sub
            | ArithOp::Mul
            | ArithOp::Div
            | ArithOp::Pow
            | ArithOp::Min
            | ArithOp::Max => 2,
            _ => 1,
        }
    }
}

/// A built-in atom. Inputs must be bound before it runs (DL-safety, checked by the front end
/// and re-checked by analysis); `Arith` binds `out`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Builtin {
    Compare {
        op: CmpOp,
        lhs: Term,
        rhs: Term,
        /// This is the `divisor != 0` guard the front end puts before a division (see
        /// [`Builtin::division_guard`]), not a comparison the rule states. It is a mark only:
        /// every engine evaluates the comparison as any other, and the backends that count or
        /// render the rule as written (the SWRL lowering's `AtomOrigin`, `drklc stats`) read it.
        ///
        /// A flag rather than a `NonZero` built-in of its own, so that the interpreter, the
        /// analysis and the code generator keep one path for every comparison and cannot
        /// drift apart on the guard's meaning. Serialised only when set, so the JSON of every
        /// other comparison is as before, and a rule base read back from JSON (the one the
        /// generated reasoner embeds) equals the one lowered from the sources.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        division_guard: bool,
    },
    Arith {
        op: ArithOp,
        out: VarId,
        args: Vec<Term>,
    },
    /// owl:differentFrom / swrl DifferentIndividualsAtom between two individuals.
    Different(Term, Term),
    /// owl:sameAs / swrl SameIndividualAtom (only as an equality test, never derived).
    Same(Term, Term),
}

impl Builtin {
    /// `lhs op rhs` as the rule states it.
    pub fn compare(op: CmpOp, lhs: Term, rhs: Term) -> Builtin {
        Builtin::Compare {
            op,
            lhs,
            rhs,
            division_guard: false,
        }
    }

    /// `divisor != 0`, the guard that keeps a division by zero from satisfying the rule
    /// ([`ArithOp::Div`]), marked as such.
    pub fn division_guard(divisor: Term) -> Builtin {
        Builtin::Compare {
            op: CmpOp::Ne,
            lhs: divisor,
            rhs: Term::Const(Value::Num(0.0)),
            division_guard: true,
        }
    }

    /// Whether this is a division guard ([`Builtin::division_guard`]).
    pub fn is_division_guard(&self) -> bool {
        matches!(
            self,
            Builtin::Compare {
                division_guard: true,
                ..
            }
        )
    }
}

/// One conjunct of a rule body, in source order (the analysis picks the evaluation order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum BodyAtom {
    Atom(Atom),
    Builtin(Builtin),
}

/// Rule kinds of the language, plus rules that come from ontology axioms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RuleKind {
    /// Concludes a class on a state or entity (module 3/4 events).
    Event,
    /// Concludes an object or data property (relations, causes).
    Relation,
    /// Concludes `poses_risk_to`; carries a risk type, a category and a description.
    Risk,
    /// An OWL 2 RL axiom of the ontology turned into a rule (subclass, domain, inverse...).
    Axiom,
}

/// Where a rule came from, for diagnostics and go-to-definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Origin {
    /// A DSL rule: file path and byte span of the rule.
    Source {
        file: String,
        start: usize,
        end: usize,
    },
    /// An ontology axiom, rendered in functional syntax (`SubClassOf(:Car :Vehicle)`).
    Ontology { axiom: String, file: String },
}

/// A piece of a description template: `"{lead} brakes; headway {thw}"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum TemplatePart {
    Text(String),
    /// A placeholder naming a rule variable; at run time it renders as the bound entity's
    /// display name or the number with its unit.
    Var(VarId),
}

/// Metadata that backends and the runtime render; none of it affects the closure.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RuleMeta {
    /// Doc comment (`///`), becomes rdfs:comment.
    pub doc: Option<String>,
    /// Risk type individual (local name), risk rules only.
    pub risk_type: Option<String>,
    /// Risk category individual (local name), risk rules only.
    pub category: Option<String>,
    /// The description template, risk rules (optional on others).
    pub describe: Option<Vec<TemplatePart>>,
    /// DSL module name (`vehicle_interaction`).
    pub module: Option<String>,
}

/// A Horn rule `body ⇒ head₁ ∧ … ∧ headₙ`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Unique id: the DSL rule name, or `axiom:<n>:<text>` for ontology rules.
    pub name: String,
    pub kind: RuleKind,
    pub origin: Origin,
    pub vars: Vec<Var>,
    pub body: Vec<BodyAtom>,
    /// Head atoms use only variables bound in the body (DL-safe) and constants.
    pub head: Vec<Atom>,
    pub meta: RuleMeta,
}

/// A named threshold: every constant used in rules has a unit and a source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Constant {
    pub name: String,
    /// Value in SI base units (after unit conversion, e.g. `50 km/h` → 13.888…).
    pub value: f64,
    pub unit: Option<String>,
    pub source: Option<String>,
    pub doc: Option<String>,
}

/// A whole lowered rule base: predicates, rules (DSL rules first, in source order, then the
/// ontology's rules), and the constants the rules used (already inlined as literals).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RuleBase {
    pub predicates: Vec<Predicate>,
    pub rules: Vec<Rule>,
    pub constants: Vec<Constant>,
    /// Pairs of classes declared disjoint: a closure with an individual in both is inconsistent.
    pub disjoint_classes: Vec<(PredId, PredId)>,
    /// Data properties declared functional (the adapter guarantees one value per subject).
    pub functional: Vec<PredId>,
    /// Object properties declared functional (one object per subject, which the adapter
    /// guarantees; nothing checks it). Join plans use it: a bound subject is a lookup.
    #[serde(default)]
    pub functional_objects: Vec<PredId>,
    /// The rule base's `test` blocks.
    pub tests: Vec<TestCase>,
    /// Measured sizes of the predicates, by [`PredId`], for the join planner: empty when the
    /// project has no statistics (the planner then orders atoms by what it knows statically);
    /// `None` for a predicate the measurement did not see.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub row_estimates: Vec<Option<RowEstimate>>,
}

/// How large a predicate is in a typical scene's closure: the join planner's estimate of how
/// many rows an atom matches (rows / distinct values of each bound column).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RowEstimate {
    /// Mean rows per scene.
    pub rows: f64,
    /// Mean distinct values per column (a class has one column; the second is then 0).
    pub distinct: [f64; 2],
}

/// The predicates of a rule base by name ([`RuleBase::predicate_index`]); it does not follow
/// later changes to the rule base.
#[derive(Debug, Clone, Default)]
pub struct PredicateIndex(rustc_hash::FxHashMap<String, PredId>);

impl PredicateIndex {
    pub fn get(&self, name: &str) -> Option<PredId> {
        self.0.get(name).copied()
    }
}

impl RuleBase {
    pub fn pred(&self, id: PredId) -> &Predicate {
        &self.predicates[id.0 as usize]
    }

    pub fn rule(&self, id: RuleId) -> &Rule {
        &self.rules[id.0 as usize]
    }

    pub fn pred_by_name(&self, name: &str) -> Option<PredId> {
        self.predicates
            .iter()
            .position(|p| p.name == name)
            .map(|i| PredId(i as u32))
    }

    /// A name index of the predicates, for callers that look up many names: this method scans.
    pub fn predicate_index(&self) -> PredicateIndex {
        PredicateIndex(
            self.predicates
                .iter()
                .enumerate()
                .map(|(i, p)| (p.name.clone(), PredId(i as u32)))
                .collect(),
        )
    }

    pub fn rule_by_name(&self, name: &str) -> Option<RuleId> {
        self.rules
            .iter()
            .position(|r| r.name == name)
            .map(|i| RuleId(i as u32))
    }

    pub fn rule_ids(&self) -> impl Iterator<Item = RuleId> {
        (0..self.rules.len() as u32).map(RuleId)
    }
}

/// A ground fact: a predicate and its values.
#[derive(Debug, Clone, PartialEq, PartialOrd, Serialize, Deserialize)]
pub struct Fact {
    pub pred: PredId,
    pub args: Vec<Value>,
}

/// A `test` block lowered to ground facts and expectations; `drklc test` runs it through the
/// reference interpreter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestCase {
    pub name: String,
    pub origin: Origin,
    /// The initial facts (state individuals and their `has_state`/`at_frame` facts included).
    pub facts: Vec<Fact>,
    pub expects: Vec<Expectation>,
}

/// `expect [not] ATOM [by RULE]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Expectation {
    /// The expected ground atom. State terms `x @ f` in a test resolve to the state individual
    /// the `facts` block created for that pair.
    pub fact: Fact,
    /// With `by`: the rule that must (or, negated, must not) derive it.
    pub by: Option<RuleId>,
    pub negated: bool,
    pub origin: Origin,
    /// The expectation as written, for messages (`poses_risk_to(car1, ego) by lead_hard_braking`).
    pub text: String,
}

impl RuleBase {
    /// The predicate named `name`, interned with `kind` if it is not there yet. An existing
    /// predicate keeps its kind (the caller checks kinds; interning never changes a PredId).
    pub fn intern(&mut self, name: &str, kind: PredKind) -> PredId {
        if let Some(id) = self.pred_by_name(name) {
            return id;
        }
        self.predicates.push(Predicate {
            name: name.to_string(),
            iri: format!("{}{}", drkl_vocab::DRKG_NS, name),
            kind,
            unit: None,
            label: None,
        });
        PredId(self.predicates.len() as u32 - 1)
    }
}
