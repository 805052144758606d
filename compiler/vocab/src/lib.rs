//! The ontology's signature as plain data.
//!
//! `drkl-owl` fills a [`Vocabulary`] from `ontology/*.ofn` with horned-owl; everything else
//! (type checker, IR lowering, backends, language server) reads it without touching horned-owl,
//! whose generic code is slow to compile.
//!
//! Naming contract: a term's DSL name is exactly the local name of its IRI (the part after
//! `#`). Classes are `UpperCamelCase`, properties and individuals `snake_case`.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The default namespace of the DRKG ontology.
pub const DRKG_NS: &str = "https://w3id.org/drkl/drkg#";

/// A location inside an ontology file, for go-to-definition and diagnostics.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct SourceLoc {
    /// Path of the `.ofn` file, as given to the loader.
    pub file: String,
    /// Byte range of the declaration (or first axiom naming the term) in that file.
    pub start: usize,
    pub end: usize,
}

/// Human-facing annotations shared by every term.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TermInfo {
    /// Full IRI.
    pub iri: String,
    /// Local name (the DSL name).
    pub name: String,
    /// `rdfs:label`, if any.
    pub label: Option<String>,
    /// `rdfs:comment`, if any.
    pub comment: Option<String>,
    /// Which ontology module (file stem) declares it.
    pub module: String,
    pub loc: SourceLoc,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Class {
    pub info: TermInfo,
    /// Direct named superclasses (SubClassOf and EquivalentClasses between named classes).
    pub parents: Vec<String>,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ObjectProperty {
    pub info: TermInfo,
    /// Declared domain classes (intersection), by name.
    pub domain: Vec<String>,
    /// Declared range classes (intersection), by name.
    pub range: Vec<String>,
    /// Direct superproperties.
    pub parents: Vec<String>,
    pub inverse_of: Option<String>,
    pub transitive: bool,
    pub symmetric: bool,
    pub functional: bool,
}

/// XSD datatypes a data property may range over. DRKL's rules compare numbers as xsd:double.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Datatype {
    Double,
    Integer,
    Boolean,
    String,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DataProperty {
    pub info: TermInfo,
    pub domain: Vec<String>,
    pub range: Option<Datatype>,
    /// The raw `drkg:unit` annotation (e.g. `"m/s^2"`); the compiler parses it.
    pub unit: Option<String>,
    pub parents: Vec<String>,
    pub functional: bool,
}

/// A named individual declared by the ontology (risk types, risk categories, light states...).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Individual {
    pub info: TermInfo,
    /// Asserted classes.
    pub types: Vec<String>,
    /// Other annotation values keyed by annotation property local name.
    pub annotations: BTreeMap<String, String>,
}

/// TBox axioms that the rule IR turns into rules (OWL 2 RL), by term name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Axiom {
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
    SubDataPropertyOf {
        sub: String,
        sup: String,
    },
    /// `sub` is implied by the chain `chain[0] ∘ chain[1] ∘ ...`.
    PropertyChain {
        chain: Vec<String>,
        sup: String,
    },
    InverseObjectProperties(String, String),
    SymmetricObjectProperty(String),
    TransitiveObjectProperty(String),
    ObjectPropertyDomain {
        property: String,
        class: String,
    },
    ObjectPropertyRange {
        property: String,
        class: String,
    },
    DataPropertyDomain {
        property: String,
        class: String,
    },
    FunctionalObjectProperty(String),
    FunctionalDataProperty(String),
}

/// An axiom that lies outside the OWL 2 RL fragment DRKL supports; reported by the compiler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnsupportedAxiom {
    /// The axiom rendered in functional syntax, shortened.
    pub text: String,
    pub loc: SourceLoc,
}

/// The whole signature plus the TBox axioms, in declaration order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Vocabulary {
    pub classes: BTreeMap<String, Class>,
    pub object_properties: BTreeMap<String, ObjectProperty>,
    pub data_properties: BTreeMap<String, DataProperty>,
    pub individuals: BTreeMap<String, Individual>,
    pub axioms: Vec<Axiom>,
    pub unsupported: Vec<UnsupportedAxiom>,
    /// Prefix name → namespace, as declared in the files.
    pub prefixes: BTreeMap<String, String>,
    /// Ontology IRI of each module, by module name.
    pub modules: BTreeMap<String, String>,
}

/// What kind of term a name denotes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TermKind {
    Class,
    ObjectProperty,
    DataProperty,
    Individual,
}

impl Vocabulary {
    /// The kind of the term with this DSL name, if any.
    pub fn kind_of(&self, name: &str) -> Option<TermKind> {
        if self.classes.contains_key(name) {
            Some(TermKind::Class)
        } else if self.object_properties.contains_key(name) {
            Some(TermKind::ObjectProperty)
        } else if self.data_properties.contains_key(name) {
            Some(TermKind::DataProperty)
        } else if self.individuals.contains_key(name) {
            Some(TermKind::Individual)
        } else {
            None
        }
    }

    /// Every named superclass of `class`, itself included (reflexive-transitive closure).
    pub fn superclasses(&self, class: &str) -> Vec<String> {
        let mut out = vec![class.to_string()];
        let mut i = 0;
        while i < out.len() {
            if let Some(c) = self.classes.get(&out[i]) {
                for p in &c.parents {
                    if !out.contains(p) {
                        out.push(p.clone());
                    }
                }
            }
            i += 1;
        }
        out
    }

    /// Whether `sub` is `sup` or a (transitive) subclass of it.
    pub fn is_subclass(&self, sub: &str, sup: &str) -> bool {
        // The walk of `superclasses`, by reference and stopping at `sup` (type checking asks
        // this for every atom argument, so it allocates nothing).
        if sub == sup {
            return true;
        }
        let mut seen: Vec<&str> = vec![sub];
        let mut i = 0;
        while i < seen.len() {
            if let Some(c) = self.classes.get(seen[i]) {
                for p in &c.parents {
                    if p == sup {
                        return true;
                    }
                    if !seen.contains(&p.as_str()) {
                        seen.push(p);
                    }
                }
            }
            i += 1;
        }
        false
    }

    /// All term names, for did-you-mean suggestions and completion.
    pub fn all_names(&self) -> impl Iterator<Item = (&str, TermKind)> {
        self.classes
            .keys()
            .map(|k| (k.as_str(), TermKind::Class))
            .chain(
                self.object_properties
                    .keys()
                    .map(|k| (k.as_str(), TermKind::ObjectProperty)),
            )
            .chain(
                self.data_properties
                    .keys()
                    .map(|k| (k.as_str(), TermKind::DataProperty)),
            )
            .chain(
                self.individuals
                    .keys()
                    .map(|k| (k.as_str(), TermKind::Individual)),
            )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `is_subclass` walks without allocating; it must agree with `superclasses` on a
    /// hierarchy with a diamond, an equivalence cycle, an undeclared parent and a stranger.
    #[test]
    fn is_subclass_agrees_with_superclasses() {
        let mut v = Vocabulary::default();
        for (name, parents) in [
            ("Car", vec!["Vehicle", "Machine"]),
            ("Vehicle", vec!["Entity"]),
            ("Machine", vec!["Entity"]),
            ("Entity", vec!["Thing", "Being"]),
            ("Being", vec!["Entity"]),
            ("Thing", vec!["Undeclared"]),
            ("Stone", vec![]),
        ] {
            v.classes.insert(
                name.to_string(),
                Class {
                    info: TermInfo::default(),
                    parents: parents.into_iter().map(String::from).collect(),
                },
            );
        }
        let names = [
            "Car",
            "Vehicle",
            "Machine",
            "Entity",
            "Being",
            "Thing",
            "Stone",
            "Undeclared",
            "Nope",
        ];
        let mut related = 0;
        for sub in names {
            for sup in names {
                let want = v.superclasses(sub).iter().any(|c| c == sup);
                assert_eq!(v.is_subclass(sub, sup), want, "{sub} ⊑ {sup}");
                related += usize::from(want);
            }
        }
        assert!(v.is_subclass("Car", "Undeclared"));
        assert!(v.is_subclass("Being", "Being") && v.is_subclass("Being", "Thing"));
        assert!(!v.is_subclass("Stone", "Entity"));
        assert_eq!(related, 30, "7 for Car, 5 each for Vehicle and Machine, 4 each for Entity and Being, 2 for Thing, 1 for each of the rest");
    }
}
