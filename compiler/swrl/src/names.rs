//! IRIs: namespaces, the rules' annotation properties, and how DSL names become IRIs.

use drkl_vocab::{Vocabulary, DRKG_NS};

pub const RDF: &str = "http://www.w3.org/1999/02/22-rdf-syntax-ns#";
pub const RDFS: &str = "http://www.w3.org/2000/01/rdf-schema#";
pub const RDFS_LABEL: &str = "http://www.w3.org/2000/01/rdf-schema#label";
pub const RDFS_COMMENT: &str = "http://www.w3.org/2000/01/rdf-schema#comment";
pub const OWL: &str = "http://www.w3.org/2002/07/owl#";
pub const XSD: &str = "http://www.w3.org/2001/XMLSchema#";
pub const SWRLB: &str = "http://www.w3.org/2003/11/swrlb#";
/// SWRL variables are IRIs; DRKL puts them in one namespace of their own.
pub const VAR_NS: &str = "urn:swrl:var#";
/// The IRI of the emitted ontology.
pub const ONTOLOGY_IRI: &str = "https://w3id.org/drkl/drkg";

/// Local names (in the drkg namespace) of the annotation properties DRKL uses.
pub const UNIT: &str = "unit";
pub const RULE_KIND: &str = "rule_kind";
pub const RULE_RISK_TYPE: &str = "rule_risk_type";
pub const RULE_CATEGORY: &str = "rule_category";
pub const RULE_DESCRIPTION: &str = "rule_description";
pub const RULE_MODULE: &str = "rule_module";

/// An annotation property of the drkg namespace.
pub fn annotation(local: &str) -> String {
    format!("{DRKG_NS}{local}")
}

/// The IRIs of a rule's variables, in order: the name with every character outside
/// `[A-Za-z0-9_]` replaced by `_`, made unique within the rule.
pub fn variable_iris<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut used: Vec<String> = Vec::new();
    for name in names {
        let mut clean: String = name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        if clean.is_empty() || clean.starts_with(|c: char| c.is_ascii_digit()) {
            clean.insert(0, 'v');
        }
        let mut candidate = clean.clone();
        let mut n = 2;
        while used.contains(&candidate) {
            candidate = format!("{clean}_{n}");
            n += 1;
        }
        used.push(candidate);
    }
    used.into_iter().map(|n| format!("{VAR_NS}{n}")).collect()
}

fn term_iri(found: Option<&str>, name: &str) -> String {
    match found {
        Some(iri) if !iri.is_empty() => iri.to_string(),
        _ => format!("{DRKG_NS}{name}"),
    }
}

pub fn individual_iri(vocab: &Vocabulary, name: &str) -> String {
    term_iri(
        vocab.individuals.get(name).map(|i| i.info.iri.as_str()),
        name,
    )
}

pub fn class_iri(vocab: &Vocabulary, name: &str) -> String {
    term_iri(vocab.classes.get(name).map(|i| i.info.iri.as_str()), name)
}

pub fn object_property_iri(vocab: &Vocabulary, name: &str) -> String {
    term_iri(
        vocab
            .object_properties
            .get(name)
            .map(|i| i.info.iri.as_str()),
        name,
    )
}

pub fn data_property_iri(vocab: &Vocabulary, name: &str) -> String {
    term_iri(
        vocab.data_properties.get(name).map(|i| i.info.iri.as_str()),
        name,
    )
}

/// The per-scene namespace of scene individuals (entities, states, frames).
pub fn scene_namespace(scene_id: &str) -> String {
    let clean: String = scene_id
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("https://w3id.org/drkl/scene/{clean}#")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variable_names_are_cleaned_and_kept_unique() {
        let iris = variable_iris(["ego", "s#ego@now", "s_ego_now", "1x", ""].into_iter());
        assert_eq!(
            iris,
            vec![
                "urn:swrl:var#ego",
                "urn:swrl:var#s_ego_now",
                "urn:swrl:var#s_ego_now_2",
                "urn:swrl:var#v1x",
                "urn:swrl:var#v",
            ]
        );
    }
}
