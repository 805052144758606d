//! Ontology loading: OWL 2 functional syntax files → [`Vocabulary`].
//!
//! Each file is outlined by [`crate::scan`], then every item is parsed by horned-owl on its
//! own (with the file's prefix declarations), so that each component keeps the byte range of
//! its text. Declarations are read first across all files, then the other axioms, so a term
//! may be used in one module and declared in another.

use std::io::Cursor;

use drkl_vocab::{
    Axiom, Class, DataProperty, Datatype, Individual, ObjectProperty, SourceLoc, TermInfo,
    UnsupportedAxiom, Vocabulary,
};
use horned_owl::error::{HornedError, Location};
use horned_owl::io::ParserConfiguration;
use horned_owl::model::{
    AnnotatedComponent, AnnotationSubject, AnnotationValue, Build, ClassExpression, Component,
    DataRange, Individual as OwlIndividual, Literal, ObjectPropertyExpression, RcStr,
    SubObjectPropertyExpression,
};
use horned_owl::ontology::set::SetOntology;

use crate::scan::{scan, Outline};

/// The IRI of the annotation property that gives a data property its unit.
pub const UNIT_IRI: &str = "https://w3id.org/drkl/drkg#unit";
const RDFS_LABEL: &str = "http://www.w3.org/2000/01/rdf-schema#label";
const RDFS_COMMENT: &str = "http://www.w3.org/2000/01/rdf-schema#comment";
const XSD: &str = "http://www.w3.org/2001/XMLSchema#";

/// An ontology file that cannot be read: the file, the byte range and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadError {
    pub file: String,
    pub start: usize,
    pub end: usize,
    pub message: String,
}

/// The local name of an IRI: the part after `#`, or after the last `/`.
pub fn local_name(iri: &str) -> &str {
    match iri.rfind('#') {
        Some(i) => &iri[i + 1..],
        None => iri.rsplit('/').next().unwrap_or(iri),
    }
}

/// One parsed component with the place of its text.
struct Located {
    component: AnnotatedComponent<RcStr>,
    loc: SourceLoc,
    module: String,
    /// The item's source text, whitespace collapsed (for unsupported-axiom messages).
    text: String,
}

/// Read every `(path, text)` pair as an OWL 2 functional-syntax ontology module and merge
/// them into one [`Vocabulary`]. Errors name the file and byte range; the files (and the
/// items of a file) that can be read are still loaded.
pub fn load_ontology_files(files: &[(String, String)]) -> (Vocabulary, Vec<LoadError>) {
    let mut vocab = Vocabulary::default();
    let mut errors = Vec::new();
    let mut located = Vec::new();
    let build: Build<RcStr> = Build::new();

    for (path, text) in files {
        let module = module_name(path);
        let outline = match scan(text) {
            Ok(o) => o,
            Err(e) => {
                errors.push(LoadError {
                    file: path.clone(),
                    start: e.start,
                    end: e.end,
                    message: e.message,
                });
                continue;
            }
        };
        for p in &outline.prefixes {
            vocab
                .prefixes
                .entry(p.name.clone())
                .or_insert_with(|| p.iri.clone());
        }
        if let Some(iri) = &outline.ontology_iri {
            vocab.modules.insert(module.clone(), expand(iri, &outline));
        }
        parse_items(
            path,
            &module,
            text,
            &outline,
            &build,
            &mut located,
            &mut errors,
        );
    }

    let mut loader = Loader { vocab: &mut vocab };
    for l in &located {
        loader.declare(l);
    }
    for l in &located {
        loader.axiom(l);
    }
    (vocab, errors)
}

fn module_name(path: &str) -> String {
    let file = path.rsplit(['/', '\\']).next().unwrap_or(path);
    file.strip_suffix(".ofn").unwrap_or(file).to_string()
}

/// Expand `<iri>` or `prefix:local` with the file's prefixes.
fn expand(written: &str, outline: &Outline) -> String {
    if let Some(iri) = written.strip_prefix('<').and_then(|s| s.strip_suffix('>')) {
        return iri.to_string();
    }
    if let Some((pfx, local)) = written.split_once(':') {
        if let Some(p) = outline.prefixes.iter().find(|p| p.name == pfx) {
            return format!("{}{local}", p.iri);
        }
    }
    written.to_string()
}

fn parse_items(
    path: &str,
    module: &str,
    text: &str,
    outline: &Outline,
    build: &Build<RcStr>,
    located: &mut Vec<Located>,
    errors: &mut Vec<LoadError>,
) {
    let mut header = String::new();
    for p in &outline.prefixes {
        header.push_str(&text[p.start..p.end]);
        header.push('\n');
    }
    header.push_str("Ontology(\n");
    for &(start, end) in &outline.items {
        let item = &text[start..end];
        let doc = format!("{header}{item}\n)");
        let config = ParserConfiguration::new(build);
        let parsed: Result<(SetOntology<RcStr>, _), HornedError> =
            horned_owl::io::ofn::reader::read(&mut Cursor::new(doc.as_bytes()), config);
        match parsed {
            Ok((ont, _)) => {
                for component in ont {
                    if matches!(component.component, Component::OntologyID(_)) {
                        continue;
                    }
                    located.push(Located {
                        component,
                        loc: SourceLoc {
                            file: path.to_string(),
                            start,
                            end,
                        },
                        module: module.to_string(),
                        text: collapse(item),
                    });
                }
            }
            Err(e) => {
                let (s, e_end, message) = describe_error(&e, header.len(), item);
                errors.push(LoadError {
                    file: path.to_string(),
                    start: start + s,
                    end: start + e_end,
                    message,
                });
            }
        }
    }
}

/// The error's range inside the item, on character boundaries (the parser reports bytes,
/// and a byte past a multi-byte character is not a place in the text), and a message
/// without the synthetic document's line numbers.
fn describe_error(e: &HornedError, offset: usize, item: &str) -> (usize, usize, String) {
    let len = item.len();
    let clamp = |p: u64| (p as usize).saturating_sub(offset).min(len);
    match e {
        HornedError::ParserError(inner, loc) => {
            let (s, end) = match loc {
                Location::BytePosition(p) => {
                    let s = floor_boundary(item, clamp(*p));
                    // The one character at the position.
                    (s, item[s..].chars().next().map_or(s, |c| s + c.len_utf8()))
                }
                Location::ByteSpan(r) => (
                    floor_boundary(item, clamp(r.start)),
                    ceil_boundary(item, clamp(r.end)),
                ),
                Location::Unknown => (0, len),
            };
            let message = match inner
                .downcast_ref::<pest::error::Error<horned_owl::io::ofn::reader::Rule>>()
            {
                Some(pe) => format!("cannot parse this axiom: {}", pe.variant.message()),
                None => format!("cannot parse this axiom: {inner}"),
            };
            (s, end.max(s), message)
        }
        HornedError::ValidityError(msg, _) => (0, len, format!("invalid axiom: {msg}")),
        other => (0, len, format!("cannot read this axiom: {other}")),
    }
}

/// The last character boundary of `s` at or before `i` (`i` ≤ `s.len()`).
fn floor_boundary(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The first character boundary of `s` at or after `i` (`i` ≤ `s.len()`).
fn ceil_boundary(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i += 1;
    }
    i
}

fn collapse(s: &str) -> String {
    let mut out = String::new();
    for w in s.split_whitespace() {
        if !out.is_empty() {
            out.push(' ');
        }
        out.push_str(w);
    }
    if out.chars().count() > 120 {
        out = out.chars().take(117).collect::<String>() + "...";
    }
    out
}

struct Loader<'v> {
    vocab: &'v mut Vocabulary,
}

fn info(iri: &str, l: &Located) -> TermInfo {
    TermInfo {
        iri: iri.to_string(),
        name: local_name(iri).to_string(),
        label: None,
        comment: None,
        module: l.module.clone(),
        loc: l.loc.clone(),
    }
}

fn named_class(ce: &ClassExpression<RcStr>) -> Option<String> {
    match ce {
        ClassExpression::Class(c) => Some(local_name(&c.0).to_string()),
        _ => None,
    }
}

/// A class expression that is a named class or an intersection of named classes.
fn named_conjuncts(ce: &ClassExpression<RcStr>) -> Option<Vec<String>> {
    match ce {
        ClassExpression::Class(_) => named_class(ce).map(|c| vec![c]),
        ClassExpression::ObjectIntersectionOf(v) => v.iter().map(named_class).collect(),
        _ => None,
    }
}

fn named_property(ope: &ObjectPropertyExpression<RcStr>) -> Option<String> {
    match ope {
        ObjectPropertyExpression::ObjectProperty(p) => Some(local_name(&p.0).to_string()),
        ObjectPropertyExpression::InverseObjectProperty(_) => None,
    }
}

fn datatype(iri: &str) -> Option<Datatype> {
    let local = iri.strip_prefix(XSD)?;
    match local {
        "double" => Some(Datatype::Double),
        "integer" | "int" | "long" | "nonNegativeInteger" | "positiveInteger" => {
            Some(Datatype::Integer)
        }
        "boolean" => Some(Datatype::Boolean),
        "string" => Some(Datatype::String),
        _ => None,
    }
}

fn literal_text(av: &AnnotationValue<RcStr>) -> String {
    match av {
        AnnotationValue::Literal(Literal::Simple { literal })
        | AnnotationValue::Literal(Literal::Language { literal, .. })
        | AnnotationValue::Literal(Literal::Datatype { literal, .. }) => literal.clone(),
        AnnotationValue::IRI(iri) => local_name(iri).to_string(),
        AnnotationValue::AnonymousIndividual(a) => a.0.to_string(),
    }
}

impl Loader<'_> {
    fn declare(&mut self, l: &Located) {
        let v = &mut *self.vocab;
        match &l.component.component {
            Component::DeclareClass(c) => {
                let i = info(&c.0, l);
                v.classes.entry(i.name.clone()).or_insert(Class {
                    info: i,
                    parents: vec![],
                });
            }
            Component::DeclareObjectProperty(p) => {
                let i = info(&p.0, l);
                v.object_properties
                    .entry(i.name.clone())
                    .or_insert(ObjectProperty {
                        info: i,
                        ..Default::default()
                    });
            }
            Component::DeclareDataProperty(p) => {
                let i = info(&p.0, l);
                v.data_properties
                    .entry(i.name.clone())
                    .or_insert(DataProperty {
                        info: i,
                        ..Default::default()
                    });
            }
            Component::DeclareNamedIndividual(n) => {
                let i = info(&n.0, l);
                v.individuals.entry(i.name.clone()).or_insert(Individual {
                    info: i,
                    ..Default::default()
                });
            }
            _ => {}
        }
    }

    fn unsupported(&mut self, l: &Located) {
        self.vocab.unsupported.push(UnsupportedAxiom {
            text: l.text.clone(),
            loc: l.loc.clone(),
        });
    }

    fn ensure_class(&mut self, name: &str, iri_of: impl FnOnce() -> String, l: &Located) {
        if !self.vocab.classes.contains_key(name) {
            let i = info(&iri_of(), l);
            self.vocab.classes.insert(
                name.to_string(),
                Class {
                    info: i,
                    parents: vec![],
                },
            );
        }
    }

    fn add_class_parent(&mut self, sub: &str, sup: &str) {
        if let Some(c) = self.vocab.classes.get_mut(sub) {
            if !c.parents.iter().any(|p| p == sup) && sub != sup {
                c.parents.push(sup.to_string());
            }
        }
    }

    fn axiom(&mut self, l: &Located) {
        use Component as C;
        match &l.component.component {
            C::DeclareClass(_)
            | C::DeclareObjectProperty(_)
            | C::DeclareDataProperty(_)
            | C::DeclareNamedIndividual(_)
            | C::DeclareAnnotationProperty(_)
            | C::DeclareDatatype(_)
            | C::OntologyAnnotation(_)
            | C::Import(_)
            | C::DocIRI(_)
            | C::OntologyID(_)
            | C::SubAnnotationPropertyOf(_)
            | C::AnnotationPropertyDomain(_)
            | C::AnnotationPropertyRange(_) => {}
            C::AnnotationAssertion(a) => self.annotation(&a.subject, &a.ann.ap.0, &a.ann.av),
            C::SubClassOf(a) => match (&a.sub, &a.sup) {
                (ClassExpression::Class(sub), ClassExpression::Class(sup)) => {
                    let (s, p) = (
                        local_name(&sub.0).to_string(),
                        local_name(&sup.0).to_string(),
                    );
                    self.ensure_class(&s, || sub.0.to_string(), l);
                    self.ensure_class(&p, || sup.0.to_string(), l);
                    self.add_class_parent(&s, &p);
                    self.vocab.axioms.push(Axiom::SubClassOf { sub: s, sup: p });
                }
                _ => self.unsupported(l),
            },
            C::EquivalentClasses(a) => {
                match a.0.iter().map(named_class).collect::<Option<Vec<_>>>() {
                    Some(names) => {
                        for (ce, n) in a.0.iter().zip(&names) {
                            if let ClassExpression::Class(c) = ce {
                                self.ensure_class(n, || c.0.to_string(), l);
                            }
                        }
                        for x in &names {
                            for y in &names {
                                self.add_class_parent(x, y);
                            }
                        }
                        self.vocab.axioms.push(Axiom::EquivalentClasses(names));
                    }
                    None => self.unsupported(l),
                }
            }
            C::DisjointClasses(a) => {
                match a.0.iter().map(named_class).collect::<Option<Vec<_>>>() {
                    Some(names) => self.vocab.axioms.push(Axiom::DisjointClasses(names)),
                    None => self.unsupported(l),
                }
            }
            C::SubObjectPropertyOf(a) => {
                let Some(sup) = named_property(&a.sup) else {
                    return self.unsupported(l);
                };
                match &a.sub {
                    SubObjectPropertyExpression::ObjectPropertyExpression(ope) => {
                        match named_property(ope) {
                            Some(sub) => {
                                if let Some(p) = self.vocab.object_properties.get_mut(&sub) {
                                    if !p.parents.contains(&sup) {
                                        p.parents.push(sup.clone());
                                    }
                                }
                                self.vocab
                                    .axioms
                                    .push(Axiom::SubObjectPropertyOf { sub, sup });
                            }
                            None => self.unsupported(l),
                        }
                    }
                    SubObjectPropertyExpression::ObjectPropertyChain(chain) => {
                        match chain.iter().map(named_property).collect::<Option<Vec<_>>>() {
                            Some(chain) => {
                                self.vocab.axioms.push(Axiom::PropertyChain { chain, sup })
                            }
                            None => self.unsupported(l),
                        }
                    }
                }
            }
            C::InverseObjectProperties(a) => {
                let (x, y) = (
                    local_name(&a.0 .0).to_string(),
                    local_name(&a.1 .0).to_string(),
                );
                if let Some(p) = self.vocab.object_properties.get_mut(&x) {
                    p.inverse_of = Some(y.clone());
                }
                if let Some(p) = self.vocab.object_properties.get_mut(&y) {
                    p.inverse_of = Some(x.clone());
                }
                self.vocab.axioms.push(Axiom::InverseObjectProperties(x, y));
            }
            C::SymmetricObjectProperty(a) => match named_property(&a.0) {
                Some(n) => {
                    if let Some(p) = self.vocab.object_properties.get_mut(&n) {
                        p.symmetric = true;
                    }
                    self.vocab.axioms.push(Axiom::SymmetricObjectProperty(n));
                }
                None => self.unsupported(l),
            },
            C::TransitiveObjectProperty(a) => match named_property(&a.0) {
                Some(n) => {
                    if let Some(p) = self.vocab.object_properties.get_mut(&n) {
                        p.transitive = true;
                    }
                    self.vocab.axioms.push(Axiom::TransitiveObjectProperty(n));
                }
                None => self.unsupported(l),
            },
            C::FunctionalObjectProperty(a) => match named_property(&a.0) {
                Some(n) => {
                    if let Some(p) = self.vocab.object_properties.get_mut(&n) {
                        p.functional = true;
                    }
                    self.vocab.axioms.push(Axiom::FunctionalObjectProperty(n));
                }
                None => self.unsupported(l),
            },
            C::ObjectPropertyDomain(a) => match (named_property(&a.ope), named_conjuncts(&a.ce)) {
                (Some(n), Some(classes)) => {
                    for class in classes {
                        if let Some(p) = self.vocab.object_properties.get_mut(&n) {
                            p.domain.push(class.clone());
                        }
                        self.vocab.axioms.push(Axiom::ObjectPropertyDomain {
                            property: n.clone(),
                            class,
                        });
                    }
                }
                _ => self.unsupported(l),
            },
            C::ObjectPropertyRange(a) => match (named_property(&a.ope), named_conjuncts(&a.ce)) {
                (Some(n), Some(classes)) => {
                    for class in classes {
                        if let Some(p) = self.vocab.object_properties.get_mut(&n) {
                            p.range.push(class.clone());
                        }
                        self.vocab.axioms.push(Axiom::ObjectPropertyRange {
                            property: n.clone(),
                            class,
                        });
                    }
                }
                _ => self.unsupported(l),
            },
            C::SubDataPropertyOf(a) => {
                let (sub, sup) = (
                    local_name(&a.sub.0).to_string(),
                    local_name(&a.sup.0).to_string(),
                );
                if let Some(p) = self.vocab.data_properties.get_mut(&sub) {
                    if !p.parents.contains(&sup) {
                        p.parents.push(sup.clone());
                    }
                }
                self.vocab
                    .axioms
                    .push(Axiom::SubDataPropertyOf { sub, sup });
            }
            C::DataPropertyDomain(a) => match named_conjuncts(&a.ce) {
                Some(classes) => {
                    let n = local_name(&a.dp.0).to_string();
                    for class in classes {
                        if let Some(p) = self.vocab.data_properties.get_mut(&n) {
                            p.domain.push(class.clone());
                        }
                        self.vocab.axioms.push(Axiom::DataPropertyDomain {
                            property: n.clone(),
                            class,
                        });
                    }
                }
                None => self.unsupported(l),
            },
            C::DataPropertyRange(a) => {
                let dt = match &a.dr {
                    DataRange::Datatype(d) => datatype(&d.0),
                    _ => None,
                };
                match (dt, self.vocab.data_properties.get_mut(local_name(&a.dp.0))) {
                    (Some(dt), Some(p)) => p.range = Some(dt),
                    _ => self.unsupported(l),
                }
            }
            C::FunctionalDataProperty(a) => {
                let n = local_name(&a.0 .0).to_string();
                if let Some(p) = self.vocab.data_properties.get_mut(&n) {
                    p.functional = true;
                }
                self.vocab.axioms.push(Axiom::FunctionalDataProperty(n));
            }
            C::ClassAssertion(a) => match (&a.ce, &a.i) {
                (ClassExpression::Class(c), OwlIndividual::Named(n)) => {
                    let class = local_name(&c.0).to_string();
                    let name = local_name(&n.0).to_string();
                    if !self.vocab.individuals.contains_key(&name) {
                        let i = info(&n.0, l);
                        self.vocab.individuals.insert(
                            name.clone(),
                            Individual {
                                info: i,
                                ..Default::default()
                            },
                        );
                    }
                    let ind = self
                        .vocab
                        .individuals
                        .get_mut(&name)
                        .expect("inserted above");
                    if !ind.types.contains(&class) {
                        ind.types.push(class);
                    }
                }
                _ => self.unsupported(l),
            },
            _ => self.unsupported(l),
        }
    }

    fn annotation(
        &mut self,
        subject: &AnnotationSubject<RcStr>,
        property: &str,
        value: &AnnotationValue<RcStr>,
    ) {
        let AnnotationSubject::IRI(iri) = subject else {
            return;
        };
        let name = local_name(iri);
        let text = literal_text(value);
        let v = &mut *self.vocab;
        let term: Option<&mut TermInfo> = if let Some(c) = v.classes.get_mut(name) {
            Some(&mut c.info)
        } else if let Some(p) = v.object_properties.get_mut(name) {
            Some(&mut p.info)
        } else if let Some(p) = v.data_properties.get_mut(name) {
            if property == UNIT_IRI {
                p.unit = Some(text);
                return;
            }
            Some(&mut p.info)
        } else if let Some(ind) = v.individuals.get_mut(name) {
            if property != RDFS_LABEL && property != RDFS_COMMENT {
                ind.annotations
                    .insert(local_name(property).to_string(), text);
                return;
            }
            Some(&mut ind.info)
        } else {
            None
        };
        if let Some(t) = term {
            match property {
                RDFS_LABEL => t.label = Some(text),
                RDFS_COMMENT => t.comment = Some(text),
                _ => {}
            }
        }
    }
}
