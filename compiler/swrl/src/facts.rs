//! Scene facts as OWL: initial facts → N-Triples in the ontology's IRIs (what Pellet reads
//! beside `drkg.owl`), and closure facts → JSON lines (what the conformance harness compares
//! with Pellet's entailments).
//!
//! Scene individuals (entities, states, frames) live in a per-scene namespace
//! ([`names::scene_namespace`]); names the ontology declares as individuals (risk types, light
//! states...) keep their ontology IRI. Numbers are xsd:double.

use std::collections::BTreeSet;

use drkl_ir::{Fact, PredKind, RuleBase, Value};
use drkl_owl::double_lexical;
use drkl_vocab::Vocabulary;
use serde::{Deserialize, Serialize};

use crate::names;

/// A fact that cannot be written (the engines never produce one).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FactError(pub String);

impl std::fmt::Display for FactError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FactError {}

/// What an assertion is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AssertionKind {
    Class,
    Object,
    Data,
}

/// The object of an assertion: an IRI or a number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Object {
    Iri(String),
    Number(f64),
}

/// One closure assertion about a named individual, as a JSON line:
/// `{"kind":"class","predicate":rdf:type,"subject":IRI,"object":class IRI}`,
/// `{"kind":"object","predicate":property IRI,"subject":IRI,"object":IRI}` or
/// `{"kind":"data","predicate":property IRI,"subject":IRI,"object":number}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assertion {
    pub kind: AssertionKind,
    pub predicate: String,
    pub subject: String,
    pub object: Object,
}

const RDF_TYPE: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#type";
const RDF_FIRST: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#first";
const RDF_REST: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#rest";
const RDF_NIL: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#nil";
const OWL_NAMED_INDIVIDUAL: &str = "http://www.w3.org/2002/07/owl#NamedIndividual";
const OWL_ALL_DIFFERENT: &str = "http://www.w3.org/2002/07/owl#AllDifferent";
const OWL_DISTINCT_MEMBERS: &str = "http://www.w3.org/2002/07/owl#distinctMembers";

/// How one scene's individuals are named.
pub struct SceneIris<'a> {
    vocab: &'a Vocabulary,
    rb: &'a RuleBase,
    namespace: String,
}

impl<'a> SceneIris<'a> {
    pub fn new(vocab: &'a Vocabulary, rb: &'a RuleBase, scene_id: &str) -> Self {
        SceneIris {
            vocab,
            rb,
            namespace: names::scene_namespace(scene_id),
        }
    }

    /// The IRI of an individual named in a fact.
    pub fn individual(&self, name: &str) -> String {
        match self.vocab.individuals.get(name) {
            Some(i) => names::individual_iri(self.vocab, &i.info.name),
            None => format!("{}{}", self.namespace, encode_local(name)),
        }
    }

    /// Whether an IRI names a scene individual (not an ontology one).
    pub fn is_scene(&self, iri: &str) -> bool {
        iri.starts_with(&self.namespace)
    }

    /// The fact as an assertion.
    pub fn assertion(&self, fact: &Fact) -> Result<Assertion, FactError> {
        let pred = self
            .rb
            .predicates
            .get(fact.pred.0 as usize)
            .ok_or_else(|| FactError(format!("predicate #{} does not exist", fact.pred.0)))?;
        let ind = |v: &Value| match v {
            Value::Ind(n) => Ok(self.individual(n)),
            Value::Num(x) => Err(FactError(format!(
                "`{}` needs an individual, the fact has the number {x}",
                pred.name
            ))),
        };
        if fact.args.len() != pred.kind.arity() {
            return Err(FactError(format!(
                "`{}` takes {} argument(s), the fact has {}",
                pred.name,
                pred.kind.arity(),
                fact.args.len()
            )));
        }
        Ok(match pred.kind {
            PredKind::Class => Assertion {
                kind: AssertionKind::Class,
                predicate: RDF_TYPE.into(),
                subject: ind(&fact.args[0])?,
                object: Object::Iri(pred.iri.clone()),
            },
            PredKind::ObjectProperty => Assertion {
                kind: AssertionKind::Object,
                predicate: pred.iri.clone(),
                subject: ind(&fact.args[0])?,
                object: Object::Iri(ind(&fact.args[1])?),
            },
            PredKind::DataProperty => match &fact.args[1] {
                Value::Num(x) if x.is_finite() => Assertion {
                    kind: AssertionKind::Data,
                    predicate: pred.iri.clone(),
                    subject: ind(&fact.args[0])?,
                    object: Object::Number(*x),
                },
                other => {
                    return Err(FactError(format!(
                        "`{}` needs a finite number, the fact has {other:?}",
                        pred.name
                    )))
                }
            },
        })
    }
}

/// Percent-encode every byte outside `[A-Za-z0-9_.~-]`, so any scene-local name makes a
/// valid IRI in N-Triples.
fn encode_local(name: &str) -> String {
    let mut out = String::new();
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"_.~-".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

fn triple(out: &mut String, s: &str, p: &str, o: &str) {
    out.push_str(&format!("<{s}> <{p}> {o} .\n"));
}

/// The initial facts of one scene as N-Triples: every individual typed
/// owl:NamedIndividual, the facts, and one owl:AllDifferent over every individual named and
/// every individual of the ontology (SWRL's differentFrom needs it: OWL makes no unique-name
/// assumption, DRKL's closure does).
pub fn facts_to_ntriples(
    vocab: &Vocabulary,
    rb: &RuleBase,
    scene_id: &str,
    facts: &[Fact],
) -> Result<String, FactError> {
    let iris = SceneIris::new(vocab, rb, scene_id);
    let mut individuals = BTreeSet::new();
    let mut body = String::new();
    for fact in facts {
        let a = iris.assertion(fact)?;
        individuals.insert(a.subject.clone());
        let object = match &a.object {
            Object::Iri(iri) => {
                if a.kind == AssertionKind::Object {
                    individuals.insert(iri.clone());
                }
                format!("<{iri}>")
            }
            Object::Number(x) => {
                format!("\"{}\"^^<{}>", double_lexical(*x), drkl_owl::XSD_DOUBLE)
            }
        };
        triple(&mut body, &a.subject, &a.predicate, &object);
    }
    let mut out = String::new();
    for i in &individuals {
        triple(&mut out, i, RDF_TYPE, &format!("<{OWL_NAMED_INDIVIDUAL}>"));
    }
    out.push_str(&body);
    // The ontology's own individuals (light colours, risk types...) are distinct too.
    individuals.extend(vocab.individuals.keys().map(|n| iris.individual(n)));
    if individuals.len() > 1 {
        out.push_str(&format!(
            "_:alldifferent <{RDF_TYPE}> <{OWL_ALL_DIFFERENT}> .\n"
        ));
        out.push_str(&format!("_:alldifferent <{OWL_DISTINCT_MEMBERS}> _:m0 .\n"));
        let n = individuals.len();
        for (k, i) in individuals.iter().enumerate() {
            out.push_str(&format!("_:m{k} <{RDF_FIRST}> <{i}> .\n"));
            let rest = if k + 1 == n {
                format!("<{RDF_NIL}>")
            } else {
                format!("_:m{}", k + 1)
            };
            out.push_str(&format!("_:m{k} <{RDF_REST}> {rest} .\n"));
        }
    }
    Ok(out)
}

/// The closure's assertions about named individuals as JSON lines, sorted and without
/// duplicates, so two closures compare as text.
pub fn closure_to_jsonl(
    vocab: &Vocabulary,
    rb: &RuleBase,
    scene_id: &str,
    facts: &[Fact],
) -> Result<String, FactError> {
    let iris = SceneIris::new(vocab, rb, scene_id);
    let mut lines = BTreeSet::new();
    for fact in facts {
        let a = iris.assertion(fact)?;
        lines.insert(serde_json::to_string(&a).map_err(|e| FactError(e.to_string()))?);
    }
    let mut out = String::new();
    for l in lines {
        out.push_str(&l);
        out.push('\n');
    }
    Ok(out)
}
