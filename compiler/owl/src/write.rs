//! Rendering an [`OwlDoc`] with horned-owl (functional syntax, RDF/XML, N-Triples) and
//! reading emitted files back into comparable components.

use std::collections::BTreeSet;
use std::io::Cursor;

use horned_owl::curie::PrefixMapping;
use horned_owl::io::ofn::writer::AsFunctional;
use horned_owl::io::{ParserConfiguration, RDFParserConfiguration};
use horned_owl::model::{
    AnnotatedComponent, Annotation as OwlAnnotation, AnnotationAssertion, AnnotationSubject,
    AnnotationValue, Atom, Build, ClassAssertion, ClassExpression, Component, DArgument,
    DataPropertyAssertion, DataPropertyDomain, DataPropertyRange, DataRange, Datatype,
    DeclareAnnotationProperty, DeclareClass, DeclareDataProperty, DeclareNamedIndividual,
    DeclareObjectProperty, DisjointClasses, EquivalentClasses, FunctionalDataProperty,
    FunctionalObjectProperty, IArgument, InverseObjectProperties, Literal, ObjectPropertyAssertion,
    ObjectPropertyDomain, ObjectPropertyExpression, ObjectPropertyRange, OntologyID, RcStr, Rule,
    SubClassOf, SubDataPropertyOf, SubObjectPropertyExpression, SubObjectPropertyOf,
    SymmetricObjectProperty, TransitiveObjectProperty,
};
use horned_owl::ontology::component_mapped::RcComponentMappedOntology;
use horned_owl::ontology::set::SetOntology;

use crate::doc::{AnnValue, Annotation, DArg, EntityKind, IArg, Item, OwlDoc, SwrlAtom};

/// The XSD double datatype, the type of every number DRKL emits.
pub const XSD_DOUBLE: &str = "http://www.w3.org/2001/XMLSchema#double";

/// An emitted file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// OWL 2 functional syntax (`.ofn`).
    Functional,
    /// RDF/XML (`.owl`).
    RdfXml,
    /// N-Triples (`.nt`).
    NTriples,
}

/// A rendering or re-reading failure, with horned-owl's message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriteError(pub String);

impl std::fmt::Display for WriteError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for WriteError {}

/// The shortest xsd:double lexical form that reads back to exactly `v`.
pub fn double_lexical(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "INF".into()
        } else {
            "-INF".into()
        }
    } else {
        // Debug prints `2.0`, `0.1`, `1e-7`: all valid xsd:double lexicals that round-trip.
        format!("{v:?}")
    }
}

struct Conv<'b> {
    b: &'b Build<RcStr>,
}

impl Conv<'_> {
    fn class(&self, iri: &str) -> ClassExpression<RcStr> {
        ClassExpression::Class(self.b.class(iri))
    }
    fn op(&self, iri: &str) -> ObjectPropertyExpression<RcStr> {
        ObjectPropertyExpression::ObjectProperty(self.b.object_property(iri))
    }
    fn double(&self, v: f64) -> Literal<RcStr> {
        Literal::Datatype {
            literal: double_lexical(v),
            datatype_iri: self.b.iri(XSD_DOUBLE),
        }
    }
    fn ann(&self, a: &Annotation) -> OwlAnnotation<RcStr> {
        OwlAnnotation {
            ap: self.b.annotation_property(a.property.as_str()),
            av: match &a.value {
                AnnValue::Text(t) => {
                    AnnotationValue::Literal(Literal::Simple { literal: t.clone() })
                }
                AnnValue::Iri(i) => AnnotationValue::IRI(self.b.iri(i.as_str())),
            },
            ann: BTreeSet::new(),
        }
    }
    fn iarg(&self, a: &IArg) -> IArgument<RcStr> {
        match a {
            IArg::Var(v) => IArgument::Variable(self.b.variable(v.as_str())),
            IArg::Ind(i) => IArgument::Individual(self.b.named_individual(i.as_str()).into()),
        }
    }
    fn darg(&self, a: &DArg) -> DArgument<RcStr> {
        match a {
            DArg::Var(v) => DArgument::Variable(self.b.variable(v.as_str())),
            DArg::Double(x) => DArgument::Literal(self.double(*x)),
        }
    }
    fn atom(&self, a: &SwrlAtom) -> Atom<RcStr> {
        match a {
            SwrlAtom::Class(c, x) => Atom::ClassAtom {
                pred: self.class(c),
                arg: self.iarg(x),
            },
            SwrlAtom::Object(p, x, y) => Atom::ObjectPropertyAtom {
                pred: self.op(p),
                args: (self.iarg(x), self.iarg(y)),
            },
            SwrlAtom::Data(p, x, v) => Atom::DataPropertyAtom {
                pred: self.b.data_property(p.as_str()),
                args: (self.iarg_as_darg(x), self.darg(v)),
            },
            SwrlAtom::Builtin(iri, args) => Atom::BuiltInAtom {
                pred: self.b.iri(iri.as_str()),
                args: args.iter().map(|a| self.darg(a)).collect(),
            },
            SwrlAtom::Different(x, y) => Atom::DifferentIndividualsAtom(self.iarg(x), self.iarg(y)),
            SwrlAtom::Same(x, y) => Atom::SameIndividualAtom(self.iarg(x), self.iarg(y)),
        }
    }
    /// horned-owl types a data property atom's subject as a `DArgument`, where only a variable
    /// fits; the SWRL backend rejects rules with a constant there before they reach this.
    fn iarg_as_darg(&self, a: &IArg) -> DArgument<RcStr> {
        match a {
            IArg::Var(v) | IArg::Ind(v) => DArgument::Variable(self.b.variable(v.as_str())),
        }
    }

    fn component(&self, item: &Item) -> AnnotatedComponent<RcStr> {
        let b = self.b;
        let mut ann = BTreeSet::new();
        let c: Component<RcStr> = match item {
            Item::Declare(kind, iri) => match kind {
                EntityKind::Class => DeclareClass(b.class(iri.as_str())).into(),
                EntityKind::ObjectProperty => {
                    DeclareObjectProperty(b.object_property(iri.as_str())).into()
                }
                EntityKind::DataProperty => {
                    DeclareDataProperty(b.data_property(iri.as_str())).into()
                }
                EntityKind::AnnotationProperty => {
                    DeclareAnnotationProperty(b.annotation_property(iri.as_str())).into()
                }
                EntityKind::NamedIndividual => {
                    DeclareNamedIndividual(b.named_individual(iri.as_str())).into()
                }
            },
            Item::SubClassOf { sub, sup } => SubClassOf {
                sub: self.class(sub),
                sup: self.class(sup),
            }
            .into(),
            Item::EquivalentClasses(cs) => {
                EquivalentClasses(cs.iter().map(|c| self.class(c)).collect()).into()
            }
            Item::DisjointClasses(cs) => {
                DisjointClasses(cs.iter().map(|c| self.class(c)).collect()).into()
            }
            Item::SubObjectPropertyOf { sub, sup } => SubObjectPropertyOf {
                sub: SubObjectPropertyExpression::ObjectPropertyExpression(self.op(sub)),
                sup: self.op(sup),
            }
            .into(),
            Item::PropertyChain { chain, sup } => SubObjectPropertyOf {
                sub: SubObjectPropertyExpression::ObjectPropertyChain(
                    chain.iter().map(|p| self.op(p)).collect(),
                ),
                sup: self.op(sup),
            }
            .into(),
            Item::InverseObjectProperties(x, y) => InverseObjectProperties(
                b.object_property(x.as_str()),
                b.object_property(y.as_str()),
            )
            .into(),
            Item::SymmetricObjectProperty(p) => SymmetricObjectProperty(self.op(p)).into(),
            Item::TransitiveObjectProperty(p) => TransitiveObjectProperty(self.op(p)).into(),
            Item::FunctionalObjectProperty(p) => FunctionalObjectProperty(self.op(p)).into(),
            Item::ObjectPropertyDomain { property, class } => ObjectPropertyDomain {
                ope: self.op(property),
                ce: self.class(class),
            }
            .into(),
            Item::ObjectPropertyRange { property, class } => ObjectPropertyRange {
                ope: self.op(property),
                ce: self.class(class),
            }
            .into(),
            Item::SubDataPropertyOf { sub, sup } => SubDataPropertyOf {
                sub: b.data_property(sub.as_str()),
                sup: b.data_property(sup.as_str()),
            }
            .into(),
            Item::DataPropertyDomain { property, class } => DataPropertyDomain {
                dp: b.data_property(property.as_str()),
                ce: self.class(class),
            }
            .into(),
            Item::DataPropertyRange { property, datatype } => DataPropertyRange {
                dp: b.data_property(property.as_str()),
                dr: DataRange::Datatype(Datatype(b.iri(datatype.as_str()))),
            }
            .into(),
            Item::FunctionalDataProperty(p) => {
                FunctionalDataProperty(b.data_property(p.as_str())).into()
            }
            Item::ClassAssertion { class, individual } => ClassAssertion {
                ce: self.class(class),
                i: b.named_individual(individual.as_str()).into(),
            }
            .into(),
            Item::ObjectPropertyAssertion { property, from, to } => ObjectPropertyAssertion {
                ope: self.op(property),
                from: b.named_individual(from.as_str()).into(),
                to: b.named_individual(to.as_str()).into(),
            }
            .into(),
            Item::DataPropertyAssertion {
                property,
                from,
                value,
            } => DataPropertyAssertion {
                dp: b.data_property(property.as_str()),
                from: b.named_individual(from.as_str()).into(),
                to: self.double(*value),
            }
            .into(),
            Item::AnnotationAssertion {
                subject,
                annotation,
            } => AnnotationAssertion {
                subject: AnnotationSubject::IRI(b.iri(subject.as_str())),
                ann: self.ann(annotation),
            }
            .into(),
            Item::Rule {
                annotations,
                body,
                head,
            } => {
                ann = annotations.iter().map(|a| self.ann(a)).collect();
                Rule {
                    body: body.iter().map(|a| self.atom(a)).collect(),
                    head: head.iter().map(|a| self.atom(a)).collect(),
                }
                .into()
            }
        };
        AnnotatedComponent::new(c, ann)
    }
}

fn ontology(doc: &OwlDoc, b: &Build<RcStr>) -> RcComponentMappedOntology {
    let conv = Conv { b };
    let mut components = vec![AnnotatedComponent::new(
        OntologyID {
            iri: Some(b.iri(doc.ontology_iri.as_str())),
            viri: None,
        },
        BTreeSet::new(),
    )];
    components.extend(normalized(&doc.items).iter().map(|i| conv.component(i)));
    components.into_iter().collect()
}

/// n-ary class axioms as pairs. horned-owl 4.0.0 writes `DisjointClasses(A B C)` in RDF as
/// `A disjointWith B`, `A disjointWith C` only, losing `B ⊥ C`; every pair stated on its own
/// means the same and survives every format. (Equivalences become pairs with the first
/// class, which is how the RDF reads back.)
fn normalized(items: &[Item]) -> Vec<Item> {
    let mut out = Vec::with_capacity(items.len());
    for item in items {
        match item {
            Item::DisjointClasses(cs) if cs.len() > 2 => {
                for (i, a) in cs.iter().enumerate() {
                    for b in &cs[i + 1..] {
                        out.push(Item::DisjointClasses(vec![a.clone(), b.clone()]));
                    }
                }
            }
            Item::EquivalentClasses(cs) if cs.len() > 2 => {
                for b in &cs[1..] {
                    out.push(Item::EquivalentClasses(vec![cs[0].clone(), b.clone()]));
                }
            }
            other => out.push(other.clone()),
        }
    }
    out
}

fn mapping(doc: &OwlDoc) -> Result<PrefixMapping, WriteError> {
    let mut m = PrefixMapping::default();
    for (name, ns) in &doc.prefixes {
        if name.is_empty() {
            return Err(WriteError(
                "the empty prefix `:` breaks horned-owl's RDF/XML writer; name every prefix".into(),
            ));
        }
        m.add_prefix(name, ns)
            .map_err(|e| WriteError(format!("prefix `{name}`: {e:?}")))?;
    }
    Ok(m)
}

/// Render the document in one format.
pub fn render(doc: &OwlDoc, format: Format) -> Result<String, WriteError> {
    let b = Build::new_rc();
    let ont = ontology(doc, &b);
    let m = mapping(doc)?;
    let bytes = match format {
        Format::Functional => horned_owl::io::ofn::writer::write(Vec::new(), &ont, Some(&m)),
        Format::RdfXml => {
            let nt = horned_owl::io::rdf::writer::write_to_rdf_format(Vec::new(), &ont, "nt")
                .map_err(|e| WriteError(format!("horned-owl cannot render the ontology: {e}")))?;
            return flat_rdfxml(&nt, doc);
        }
        Format::NTriples => {
            horned_owl::io::rdf::writer::write_to_rdf_format(Vec::new(), &ont, "nt")
        }
    }
    .map_err(|e| WriteError(format!("horned-owl cannot render the ontology: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| WriteError(format!("rendered text is not UTF-8: {e}")))?;
    Ok(match format {
        Format::Functional => layout_rules(&text),
        _ => text,
    })
}

/// RDF/XML with every blank node named (`rdf:nodeID`) and none nested.
///
/// horned-owl's own RDF/XML writer nests the blank nodes of an annotated SWRL rule inside
/// its `owl:Axiom`, and owlready2 0.49's RDF/XML parser crashes on that shape (a typed
/// literal inside a nested unnamed blank node). The same triples written flat load in
/// owlready2, Pellet and Protégé, and horned-owl reads them back to the same components.
fn flat_rdfxml(ntriples: &[u8], doc: &OwlDoc) -> Result<String, WriteError> {
    use oxrdfio::{RdfFormat, RdfParser, RdfSerializer};
    let mut triples = Vec::new();
    for quad in RdfParser::from_format(RdfFormat::NTriples).for_slice(ntriples) {
        let quad =
            quad.map_err(|e| WriteError(format!("horned-owl wrote invalid N-Triples: {e}")))?;
        triples.push(quad);
    }
    // Group each subject's triples so that each becomes one element.
    triples.sort_by_cached_key(|t| t.subject.to_string());
    let mut serializer = RdfSerializer::from_format(RdfFormat::RdfXml);
    for (name, ns) in &doc.prefixes {
        serializer = serializer
            .with_prefix(name, ns)
            .map_err(|e| WriteError(format!("prefix `{name}`: {e}")))?;
    }
    let mut writer = serializer.for_writer(Vec::new());
    for t in &triples {
        writer
            .serialize_quad(t)
            .map_err(|e| WriteError(format!("cannot write RDF/XML: {e}")))?;
    }
    let bytes = writer
        .finish()
        .map_err(|e| WriteError(format!("cannot write RDF/XML: {e}")))?;
    String::from_utf8(bytes).map_err(|e| WriteError(format!("rendered text is not UTF-8: {e}")))
}

/// horned-owl writes each rule on one line with no space between atoms; put its
/// annotations, `Body(`, `Head(` and every atom on a line of their own so that the golden
/// file reads (and diffs) one atom per line.
fn layout_rules(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + text.len() / 4);
    for line in text.lines() {
        if !line.starts_with("    DLSafeRule(") {
            out.push_str(line);
            out.push('\n');
            continue;
        }
        out.push_str("    ");
        // One entry per open parenthesis: the indent of its children when they go on lines.
        let mut stack: Vec<Option<usize>> = Vec::new();
        let mut word = String::new();
        let (mut in_string, mut escaped, mut need_break) = (false, false, false);
        for ch in line.trim_start().chars() {
            if in_string {
                out.push(ch);
                if escaped {
                    escaped = false;
                } else if ch == '\\' {
                    escaped = true;
                } else if ch == '"' {
                    in_string = false;
                }
                continue;
            }
            let lines_here = stack.last().copied().flatten();
            if let Some(indent) = lines_here {
                if need_break && ch == ' ' {
                    continue;
                }
                if need_break && ch != ')' {
                    out.push('\n');
                    out.push_str(&" ".repeat(indent));
                    need_break = false;
                }
            }
            match ch {
                '"' => {
                    in_string = true;
                    word.clear();
                }
                '(' => {
                    let frame = match word.as_str() {
                        "DLSafeRule" => Some(8),
                        "Body" | "Head" if lines_here == Some(8) => Some(12),
                        _ => None,
                    };
                    stack.push(frame);
                    need_break = frame.is_some();
                    word.clear();
                }
                ')' => {
                    if let Some(indent) = stack.pop().flatten() {
                        out.push('\n');
                        out.push_str(&" ".repeat(indent - 4));
                    }
                    need_break = stack.last().copied().flatten().is_some();
                    word.clear();
                }
                c if c.is_alphanumeric() || c == '_' => word.push(c),
                _ => word.clear(),
            }
            out.push(ch);
        }
        out.push('\n');
    }
    out
}

/// Read a file in `format` back with horned-owl and list its components (annotations
/// included) in functional syntax with full IRIs, sorted: two files with the same list hold
/// the same ontology. The ontology id is left out.
pub fn read_components(text: &str, format: Format) -> Result<Vec<String>, WriteError> {
    let b = Build::new_rc();
    let set: SetOntology<RcStr> = match format {
        Format::Functional => {
            horned_owl::io::ofn::reader::read::<_, _, SetOntology<RcStr>, _>(
                &mut Cursor::new(text.as_bytes()),
                ParserConfiguration::new(&b),
            )
            .map_err(|e| WriteError(format!("cannot read functional syntax back: {e}")))?
            .0
        }
        Format::RdfXml | Format::NTriples => {
            let rdf_format = if format == Format::RdfXml {
                oxrdfio::RdfFormat::RdfXml
            } else {
                oxrdfio::RdfFormat::NTriples
            };
            let config = RDFParserConfiguration {
                common: ParserConfiguration::new(&b),
                format: Some(rdf_format),
            };
            let (ont, incomplete) = horned_owl::io::rdf::reader::read::<
                RcStr,
                std::rc::Rc<AnnotatedComponent<RcStr>>,
                _,
                _,
            >(&mut Cursor::new(text.as_bytes()), config)
            .map_err(|e| WriteError(format!("cannot read RDF back: {e}")))?;
            if !incomplete.is_complete() {
                return Err(WriteError(format!(
                    "horned-owl could not map every triple back to OWL: {incomplete:?}"
                )));
            }
            ont.into()
        }
    };
    let mut out: Vec<String> = set
        .into_iter()
        .filter(|c| !matches!(c.component, Component::OntologyID(_) | Component::DocIRI(_)))
        .map(|c| c.as_functional().to_string())
        .collect();
    out.sort();
    Ok(out)
}

/// The components of a document as [`read_components`] lists them, without rendering.
pub fn doc_components(doc: &OwlDoc) -> Vec<String> {
    let b = Build::new_rc();
    let conv = Conv { b: &b };
    let mut out: Vec<String> = normalized(&doc.items)
        .iter()
        .map(|i| conv.component(i).as_functional().to_string())
        .collect();
    out.sort();
    out.dedup();
    out
}
