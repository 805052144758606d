//! Rendering an OwlDoc with horned-owl and reading every format back.

use drkl_owl::doc::{AnnValue, Annotation, DArg, EntityKind, IArg, Item, OwlDoc, SwrlAtom};
use drkl_owl::write::doc_components;
use drkl_owl::{read_components, render, Format};

const NS: &str = "https://w3id.org/drkl/drkg#";
const RDFS: &str = "http://www.w3.org/2000/01/rdf-schema#";
const SWRLB: &str = "http://www.w3.org/2003/11/swrlb#";

fn t(local: &str) -> String {
    format!("{NS}{local}")
}
fn var(v: &str) -> String {
    format!("urn:swrl:var#{v}")
}

fn doc() -> OwlDoc {
    OwlDoc {
        ontology_iri: "https://w3id.org/drkl/drkg".into(),
        prefixes: vec![("drkg".into(), NS.into()), ("rdfs".into(), RDFS.into())],
        items: vec![
            Item::Declare(EntityKind::Class, t("Vehicle")),
            Item::Declare(EntityKind::Class, t("Car")),
            Item::Declare(EntityKind::DataProperty, t("speed")),
            Item::Declare(EntityKind::ObjectProperty, t("poses_risk_to")),
            Item::Declare(EntityKind::AnnotationProperty, t("risk_type")),
            Item::Declare(EntityKind::NamedIndividual, t("fast_risk")),
            Item::SubClassOf {
                sub: t("Car"),
                sup: t("Vehicle"),
            },
            Item::DisjointClasses(vec![t("Car"), t("Vehicle"), t("RiskType")]),
            Item::DataPropertyRange {
                property: t("speed"),
                datatype: "http://www.w3.org/2001/XMLSchema#double".into(),
            },
            Item::AnnotationAssertion {
                subject: t("Car"),
                annotation: Annotation {
                    property: format!("{RDFS}label"),
                    value: AnnValue::Text("car".into()),
                },
            },
            Item::Rule {
                annotations: vec![
                    Annotation {
                        property: format!("{RDFS}label"),
                        value: AnnValue::Text("fast_car".into()),
                    },
                    Annotation {
                        property: t("risk_type"),
                        value: AnnValue::Iri(t("fast_risk")),
                    },
                ],
                body: vec![
                    SwrlAtom::Class(t("Car"), IArg::Var(var("c"))),
                    SwrlAtom::Data(t("speed"), IArg::Var(var("c")), DArg::Var(var("v"))),
                    SwrlAtom::Builtin(
                        format!("{SWRLB}multiply"),
                        vec![DArg::Var(var("w")), DArg::Var(var("v")), DArg::Double(0.5)],
                    ),
                    SwrlAtom::Builtin(
                        format!("{SWRLB}greaterThan"),
                        vec![DArg::Var(var("w")), DArg::Double(50.0 / 3.6)],
                    ),
                    SwrlAtom::Different(IArg::Var(var("c")), IArg::Var(var("d"))),
                    SwrlAtom::Class(t("Vehicle"), IArg::Var(var("d"))),
                ],
                head: vec![SwrlAtom::Object(
                    t("poses_risk_to"),
                    IArg::Var(var("c")),
                    IArg::Var(var("d")),
                )],
            },
        ],
    }
}

#[test]
fn every_format_reads_back_to_the_same_components() {
    let d = doc();
    let expected = doc_components(&d);
    // The three-way disjointness is stated as its three pairs.
    assert_eq!(expected.len(), d.items.len() + 2);
    for format in [Format::Functional, Format::RdfXml, Format::NTriples] {
        let text = render(&d, format).unwrap();
        let back =
            read_components(&text, format).unwrap_or_else(|e| panic!("{format:?}: {e}\n{text}"));
        assert_eq!(back, expected, "{format:?}:\n{text}");
    }
}

#[test]
fn functional_rendering_uses_the_named_prefixes() {
    let text = render(&doc(), Format::Functional).unwrap();
    assert!(
        text.contains("Prefix(drkg:=<https://w3id.org/drkl/drkg#>)"),
        "{text}"
    );
    assert!(text.contains("SubClassOf(drkg:Car drkg:Vehicle)"), "{text}");
    assert!(text.contains("\"13.88888888888889\"^^"), "{text}");
    assert!(
        text.contains(
            "\n        Body(\n            ClassAtom(drkg:Car Variable(<urn:swrl:var#c>))\n"
        ),
        "{text}"
    );
}

#[test]
fn an_empty_prefix_is_refused_before_horned_owl_writes_broken_xml() {
    let mut d = doc();
    d.prefixes.push((String::new(), NS.into()));
    let e = render(&d, Format::RdfXml).unwrap_err();
    assert!(e.0.contains("empty prefix"), "{e}");
}
