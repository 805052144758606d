//! A plain OWL 2 + SWRL document model for the write side.
//!
//! Backends (drkl-swrl) build an [`OwlDoc`] with full IRIs and hand it to
//! [`crate::write`], which turns it into horned-owl components and renders it. Keeping this
//! model free of horned-owl types keeps horned-owl's generics out of every other crate.

/// The kind of a declared entity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EntityKind {
    Class,
    ObjectProperty,
    DataProperty,
    AnnotationProperty,
    NamedIndividual,
}

/// An annotation value: a plain string literal or an IRI.
#[derive(Debug, Clone, PartialEq)]
pub enum AnnValue {
    Text(String),
    Iri(String),
}

/// An annotation `property value`.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    pub property: String,
    pub value: AnnValue,
}

/// An individual argument of a SWRL atom.
#[derive(Debug, Clone, PartialEq)]
pub enum IArg {
    /// A rule variable, by its IRI.
    Var(String),
    /// A named individual, by its IRI.
    Ind(String),
}

/// A data argument of a SWRL atom.
#[derive(Debug, Clone, PartialEq)]
pub enum DArg {
    /// A rule variable, by its IRI.
    Var(String),
    /// An xsd:double literal.
    Double(f64),
}

/// A SWRL atom; predicates are full IRIs.
#[derive(Debug, Clone, PartialEq)]
pub enum SwrlAtom {
    Class(String, IArg),
    Object(String, IArg, IArg),
    Data(String, IArg, DArg),
    /// A `swrlb:` built-in by full IRI, its arguments in SWRL order (result first for
    /// arithmetic).
    Builtin(String, Vec<DArg>),
    Different(IArg, IArg),
    Same(IArg, IArg),
}

/// One item of the document; every name is a full IRI.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    Declare(EntityKind, String),
    SubClassOf {
        sub: String,
        sup: String,
    },
    EquivalentClasses(Vec<String>),
    DisjointClasses(Vec<String>),
    SubObjectPropertyOf {
        sub: String,
        sup: String,
    },
    PropertyChain {
        chain: Vec<String>,
        sup: String,
    },
    InverseObjectProperties(String, String),
    SymmetricObjectProperty(String),
    TransitiveObjectProperty(String),
    FunctionalObjectProperty(String),
    ObjectPropertyDomain {
        property: String,
        class: String,
    },
    ObjectPropertyRange {
        property: String,
        class: String,
    },
    SubDataPropertyOf {
        sub: String,
        sup: String,
    },
    DataPropertyDomain {
        property: String,
        class: String,
    },
    /// The range as an XSD datatype IRI.
    DataPropertyRange {
        property: String,
        datatype: String,
    },
    FunctionalDataProperty(String),
    ClassAssertion {
        class: String,
        individual: String,
    },
    ObjectPropertyAssertion {
        property: String,
        from: String,
        to: String,
    },
    DataPropertyAssertion {
        property: String,
        from: String,
        value: f64,
    },
    AnnotationAssertion {
        subject: String,
        annotation: Annotation,
    },
    /// A DL-safe SWRL rule with its annotations.
    Rule {
        annotations: Vec<Annotation>,
        body: Vec<SwrlAtom>,
        head: Vec<SwrlAtom>,
    },
}

/// A whole ontology document.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OwlDoc {
    pub ontology_iri: String,
    /// Named prefixes (`name`, namespace) for the functional and RDF/XML renderings. An empty
    /// name is not allowed: horned-owl's RDF/XML writer breaks on it.
    pub prefixes: Vec<(String, String)>,
    pub items: Vec<Item>,
}
