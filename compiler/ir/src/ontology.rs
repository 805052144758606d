//! The ontology's OWL 2 RL axioms as IR rules (ARCHITECTURE §2).
//!
//! Every axiom in the supported fragment becomes one or more `RuleKind::Axiom` rules, so the
//! closure applies the ontology before and between DSL rules exactly as the least fixpoint
//! says. Disjointness and functional data properties are checks on the closure, not rules.

use crate::ir::*;
use drkl_vocab::{Axiom, Vocabulary};
use std::collections::HashSet;

impl RuleBase {
    /// A rule base holding every class and property of `vocab` as a predicate, in a fixed
    /// order (classes, object properties, data properties, each sorted by name), so the front
    /// end and the axiom lowering agree on PredIds. It has no rules yet.
    pub fn from_vocabulary(vocab: &Vocabulary) -> RuleBase {
        let mut rb = RuleBase::default();
        for c in vocab.classes.values() {
            push_pred(&mut rb, &c.info, PredKind::Class, None);
        }
        for p in vocab.object_properties.values() {
            push_pred(&mut rb, &p.info, PredKind::ObjectProperty, None);
        }
        for p in vocab.data_properties.values() {
            push_pred(&mut rb, &p.info, PredKind::DataProperty, p.unit.clone());
        }
        rb
    }
}

fn push_pred(rb: &mut RuleBase, info: &drkl_vocab::TermInfo, kind: PredKind, unit: Option<String>) {
    if rb.pred_by_name(&info.name).is_some() {
        return;
    }
    let iri = if info.iri.is_empty() {
        format!("{}{}", drkl_vocab::DRKG_NS, info.name)
    } else {
        info.iri.clone()
    };
    rb.predicates.push(Predicate {
        name: info.name.clone(),
        iri,
        kind,
        unit,
        label: info.label.clone(),
    });
}

/// Adds the ontology's axioms to `rb` as `RuleKind::Axiom` rules (after the rules already
/// there), records disjoint classes and functional data properties, and interns any predicate
/// an axiom names that `rb` lacks. Axioms come from `vocab.axioms` and from the per-term fields
/// (parents, domain, range, inverse, characteristics); an axiom stated both ways yields one rule.
///
/// Returns one message per axiom it cannot lower (outside the OWL 2 RL fragment DRKL supports,
/// or naming a term of the wrong kind), each naming the axiom in functional syntax.
/// `FunctionalObjectProperty` yields no rule and no message: the scene adapter guarantees one
/// value per subject (ARCHITECTURE §2), so no equality reasoning is needed; the property is
/// listed in `functional_objects` for the join planner.
pub fn lower_axioms(vocab: &Vocabulary, rb: &mut RuleBase) -> Vec<String> {
    let mut lowering = Lowering {
        vocab,
        rb,
        seen: HashSet::new(),
        messages: Vec::new(),
        count: 0,
    };
    for axiom in &vocab.axioms {
        lowering.axiom(axiom);
    }
    for axiom in term_axioms(vocab) {
        lowering.axiom(&axiom);
    }
    for u in &vocab.unsupported {
        lowering.messages.push(format!(
            "{}: axiom outside the supported OWL 2 RL fragment: {}",
            u.loc.file, u.text
        ));
    }
    lowering.messages
}

/// The axioms implied by the per-term fields of the vocabulary, in a fixed order.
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
        let name = &p.info.name;
        for sup in &p.parents {
            out.push(Axiom::SubObjectPropertyOf {
                sub: name.clone(),
                sup: sup.clone(),
            });
        }
        if let Some(inv) = &p.inverse_of {
            out.push(Axiom::InverseObjectProperties(name.clone(), inv.clone()));
        }
        if p.symmetric {
            out.push(Axiom::SymmetricObjectProperty(name.clone()));
        }
        if p.transitive {
            out.push(Axiom::TransitiveObjectProperty(name.clone()));
        }
        for c in &p.domain {
            out.push(Axiom::ObjectPropertyDomain {
                property: name.clone(),
                class: c.clone(),
            });
        }
        for c in &p.range {
            out.push(Axiom::ObjectPropertyRange {
                property: name.clone(),
                class: c.clone(),
            });
        }
    }
    for p in vocab.data_properties.values() {
        let name = &p.info.name;
        for sup in &p.parents {
            out.push(Axiom::SubDataPropertyOf {
                sub: name.clone(),
                sup: sup.clone(),
            });
        }
        for c in &p.domain {
            out.push(Axiom::DataPropertyDomain {
                property: name.clone(),
                class: c.clone(),
            });
        }
        if p.functional {
            out.push(Axiom::FunctionalDataProperty(name.clone()));
        }
    }
    out
}

/// Renders an axiom in OWL functional syntax with the default prefix (`SubClassOf(:Car :Vehicle)`).
pub fn axiom_text(axiom: &Axiom) -> String {
    let names = |v: &[String]| {
        v.iter()
            .map(|n| format!(":{n}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    match axiom {
        Axiom::SubClassOf { sub, sup } => format!("SubClassOf(:{sub} :{sup})"),
        Axiom::EquivalentClasses(v) => format!("EquivalentClasses({})", names(v)),
        Axiom::DisjointClasses(v) => format!("DisjointClasses({})", names(v)),
        Axiom::SubObjectPropertyOf { sub, sup } => format!("SubObjectPropertyOf(:{sub} :{sup})"),
        Axiom::SubDataPropertyOf { sub, sup } => format!("SubDataPropertyOf(:{sub} :{sup})"),
        Axiom::PropertyChain { chain, sup } => {
            format!(
                "SubObjectPropertyOf(ObjectPropertyChain({}) :{sup})",
                names(chain)
            )
        }
        Axiom::InverseObjectProperties(a, b) => format!("InverseObjectProperties(:{a} :{b})"),
        Axiom::SymmetricObjectProperty(p) => format!("SymmetricObjectProperty(:{p})"),
        Axiom::TransitiveObjectProperty(p) => format!("TransitiveObjectProperty(:{p})"),
        Axiom::ObjectPropertyDomain { property, class } => {
            format!("ObjectPropertyDomain(:{property} :{class})")
        }
        Axiom::ObjectPropertyRange { property, class } => {
            format!("ObjectPropertyRange(:{property} :{class})")
        }
        Axiom::DataPropertyDomain { property, class } => {
            format!("DataPropertyDomain(:{property} :{class})")
        }
        Axiom::FunctionalObjectProperty(p) => format!("FunctionalObjectProperty(:{p})"),
        Axiom::FunctionalDataProperty(p) => format!("FunctionalDataProperty(:{p})"),
    }
}

struct Lowering<'a> {
    vocab: &'a Vocabulary,
    rb: &'a mut RuleBase,
    /// Logical content of every rule emitted so far: (body, head) with canonical variables.
    seen: HashSet<String>,
    messages: Vec<String>,
    count: usize,
}

impl Lowering<'_> {
    fn axiom(&mut self, axiom: &Axiom) {
        let text = axiom_text(axiom);
        match axiom {
            Axiom::SubClassOf { sub, sup } => self.sub_class(&text, sub, sup),
            Axiom::EquivalentClasses(classes) => {
                for a in classes {
                    for b in classes {
                        if a != b {
                            self.sub_class(&text, a, b);
                        }
                    }
                }
            }
            Axiom::DisjointClasses(classes) => {
                let Some(ids) = self.preds(&text, classes, PredKind::Class) else {
                    return;
                };
                for (i, &a) in ids.iter().enumerate() {
                    for &b in &ids[i + 1..] {
                        if a != b && !self.rb.disjoint_classes.contains(&(a, b)) {
                            self.rb.disjoint_classes.push((a, b));
                        }
                    }
                }
            }
            Axiom::SubObjectPropertyOf { sub, sup } => {
                self.sub_property(&text, sub, sup, PredKind::ObjectProperty)
            }
            Axiom::SubDataPropertyOf { sub, sup } => {
                self.sub_property(&text, sub, sup, PredKind::DataProperty)
            }
            Axiom::PropertyChain { chain, sup } => {
                if chain.is_empty() {
                    self.messages.push(format!(
                        "{text}: a property chain needs at least one property"
                    ));
                    return;
                }
                let Some(links) = self.preds(&text, chain, PredKind::ObjectProperty) else {
                    return;
                };
                let Some(head) = self.pred(&text, sup, PredKind::ObjectProperty) else {
                    return;
                };
                let mut r = RuleBuilder::new();
                let vars: Vec<VarId> = (0..=links.len()).map(|i| r.ind(&format!("x{i}"))).collect();
                for (i, &p) in links.iter().enumerate() {
                    r.body(p, &[vars[i], vars[i + 1]]);
                }
                r.head(head, &[vars[0], vars[links.len()]]);
                self.emit(&text, sup, r);
            }
            Axiom::InverseObjectProperties(a, b) => {
                let k = PredKind::ObjectProperty;
                let (Some(pa), Some(pb)) = (self.pred(&text, a, k), self.pred(&text, b, k)) else {
                    return;
                };
                self.emit(&text, a, RuleBuilder::binary(pa, pb, true));
                self.emit(&text, a, RuleBuilder::binary(pb, pa, true));
            }
            Axiom::SymmetricObjectProperty(p) => {
                let Some(id) = self.pred(&text, p, PredKind::ObjectProperty) else {
                    return;
                };
                self.emit(&text, p, RuleBuilder::binary(id, id, true));
            }
            Axiom::TransitiveObjectProperty(p) => {
                let Some(id) = self.pred(&text, p, PredKind::ObjectProperty) else {
                    return;
                };
                let mut r = RuleBuilder::new();
                let (x, y, z) = (r.ind("x"), r.ind("y"), r.ind("z"));
                r.body(id, &[x, y]);
                r.body(id, &[y, z]);
                r.head(id, &[x, z]);
                self.emit(&text, p, r);
            }
            Axiom::ObjectPropertyDomain { property, class } => {
                self.domain_range(&text, property, class, PredKind::ObjectProperty, 0)
            }
            Axiom::ObjectPropertyRange { property, class } => {
                self.domain_range(&text, property, class, PredKind::ObjectProperty, 1)
            }
            Axiom::DataPropertyDomain { property, class } => {
                self.domain_range(&text, property, class, PredKind::DataProperty, 0)
            }
            Axiom::FunctionalObjectProperty(p) => {
                let Some(id) = self.pred(&text, p, PredKind::ObjectProperty) else {
                    return;
                };
                if !self.rb.functional_objects.contains(&id) {
                    self.rb.functional_objects.push(id);
                }
            }
            Axiom::FunctionalDataProperty(p) => {
                let Some(id) = self.pred(&text, p, PredKind::DataProperty) else {
                    return;
                };
                if !self.rb.functional.contains(&id) {
                    self.rb.functional.push(id);
                }
            }
        }
    }

    fn sub_class(&mut self, text: &str, sub: &str, sup: &str) {
        let (Some(a), Some(b)) = (
            self.pred(text, sub, PredKind::Class),
            self.pred(text, sup, PredKind::Class),
        ) else {
            return;
        };
        if a == b {
            return;
        }
        let mut r = RuleBuilder::new();
        let x = r.ind("x");
        r.body(a, &[x]);
        r.head(b, &[x]);
        self.emit(text, sub, r);
    }

    fn sub_property(&mut self, text: &str, sub: &str, sup: &str, kind: PredKind) {
        let (Some(a), Some(b)) = (self.pred(text, sub, kind), self.pred(text, sup, kind)) else {
            return;
        };
        if a == b {
            return;
        }
        let r = if kind == PredKind::DataProperty {
            let mut r = RuleBuilder::new();
            let x = r.ind("x");
            let v = r.num("v");
            r.body(a, &[x, v]);
            r.head(b, &[x, v]);
            r
        } else {
            RuleBuilder::binary(a, b, false)
        };
        self.emit(text, sub, r);
    }

    /// `p(x, y) ⇒ C(x)` (`column == 0`, domain) or `⇒ C(y)` (range).
    fn domain_range(
        &mut self,
        text: &str,
        property: &str,
        class: &str,
        kind: PredKind,
        column: usize,
    ) {
        let (Some(p), Some(c)) = (
            self.pred(text, property, kind),
            self.pred(text, class, PredKind::Class),
        ) else {
            return;
        };
        let mut r = RuleBuilder::new();
        let x = r.ind("x");
        let y = if kind == PredKind::DataProperty {
            r.num("v")
        } else {
            r.ind("y")
        };
        r.body(p, &[x, y]);
        r.head(c, &[[x, y][column]]);
        self.emit(text, property, r);
    }

    fn preds(&mut self, text: &str, names: &[String], kind: PredKind) -> Option<Vec<PredId>> {
        names.iter().map(|n| self.pred(text, n, kind)).collect()
    }

    /// The predicate for `name`, interned if missing; a message (and `None`) when the name
    /// already denotes a predicate of another kind.
    fn pred(&mut self, text: &str, name: &str, kind: PredKind) -> Option<PredId> {
        let id = self.rb.intern(name, kind);
        let found = self.rb.pred(id).kind;
        if found != kind {
            self.messages.push(format!(
                "{text}: `{name}` is {} here but {} in the ontology",
                kind_words(kind),
                kind_words(found)
            ));
            return None;
        }
        Some(id)
    }

    fn emit(&mut self, text: &str, subject: &str, r: RuleBuilder) {
        let key = format!("{:?} => {:?}", r.body, r.head);
        if !self.seen.insert(key) {
            return;
        }
        let file = self.file_of(subject);
        let n = self.count;
        self.count += 1;
        self.rb.rules.push(Rule {
            name: format!("axiom:{n}:{text}"),
            kind: RuleKind::Axiom,
            origin: Origin::Ontology {
                axiom: text.to_string(),
                file,
            },
            vars: r.vars,
            body: r.body.into_iter().map(BodyAtom::Atom).collect(),
            head: r.head,
            meta: RuleMeta::default(),
        });
    }

    fn file_of(&self, name: &str) -> String {
        let v = self.vocab;
        let info = v
            .classes
            .get(name)
            .map(|c| &c.info)
            .or_else(|| v.object_properties.get(name).map(|p| &p.info))
            .or_else(|| v.data_properties.get(name).map(|p| &p.info));
        info.map(|i| i.loc.file.clone()).unwrap_or_default()
    }
}

fn kind_words(kind: PredKind) -> &'static str {
    match kind {
        PredKind::Class => "a class",
        PredKind::ObjectProperty => "an object property",
        PredKind::DataProperty => "a data property",
    }
}

/// Builds the small rules an axiom turns into.
struct RuleBuilder {
    vars: Vec<Var>,
    body: Vec<Atom>,
    head: Vec<Atom>,
}

impl RuleBuilder {
    fn new() -> Self {
        RuleBuilder {
            vars: Vec::new(),
            body: Vec::new(),
            head: Vec::new(),
        }
    }

    /// `a(x, y) ⇒ b(x, y)`, or `⇒ b(y, x)` when `swap`.
    fn binary(a: PredId, b: PredId, swap: bool) -> Self {
        let mut r = RuleBuilder::new();
        let (x, y) = (r.ind("x"), r.ind("y"));
        r.body(a, &[x, y]);
        let args = if swap { [y, x] } else { [x, y] };
        r.head(b, &args);
        r
    }

    fn var(&mut self, name: &str, sort: Sort) -> VarId {
        self.vars.push(Var {
            name: name.to_string(),
            sort,
            synthetic: false,
            unit: None,
        });
        VarId(self.vars.len() as u32 - 1)
    }

    fn ind(&mut self, name: &str) -> VarId {
        self.var(name, Sort::Individual)
    }

    fn num(&mut self, name: &str) -> VarId {
        self.var(name, Sort::Number)
    }

    fn atom(pred: PredId, args: &[VarId]) -> Atom {
        Atom {
            pred,
            args: args.iter().map(|&v| Term::Var(v)).collect(),
        }
    }

    fn body(&mut self, pred: PredId, args: &[VarId]) {
        self.body.push(Self::atom(pred, args));
    }

    fn head(&mut self, pred: PredId, args: &[VarId]) {
        self.head.push(Self::atom(pred, args));
    }
}
