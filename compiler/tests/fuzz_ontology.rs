//! Property test: the ontology loader and the checker never panic on a damaged ontology
//! (random text, or mutations of the repository's modules and the starter's), and every
//! place a diagnostic names lies inside its file. `fuzz.rs` does the same for DSL sources.
//!
//! CI runs a short pass. A longer run:
//! `DRKL_FUZZ_CASES=20000 cargo test -p drklc --release --test fuzz_ontology`.

mod mutate;

use proptest::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The ontologies whose mutations are tried, each with the rules checked against it.
struct Seed {
    ontology: Vec<(String, String)>,
    rules: Vec<(String, String)>,
}

fn read_dir(dir: &Path, ext: &str) -> Vec<(String, String)> {
    let mut files: Vec<_> = walk(dir)
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| {
            (
                p.display().to_string(),
                std::fs::read_to_string(p).expect("readable"),
            )
        })
        .collect()
}

fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).expect("readable folder").flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

fn seeds() -> &'static [Seed] {
    static S: OnceLock<Vec<Seed>> = OnceLock::new();
    S.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let starter = root.join("examples/starter");
        vec![
            Seed {
                ontology: read_dir(&starter.join("ontology"), "ofn"),
                rules: read_dir(&starter.join("rules"), "drkl"),
            },
            Seed {
                ontology: read_dir(&root.join("ontology"), "ofn"),
                rules: read_dir(&root.join("rules-src"), "drkl"),
            },
        ]
    })
}

/// Pieces of OWL 2 functional syntax (and of its damage) that edits insert.
const TOKENS: &[&str] = &[
    "(",
    ")",
    "<",
    ">",
    ":",
    "\"",
    "^^",
    "@en",
    "#",
    "\n",
    " ",
    "=",
    "_:b0",
    "drkg:",
    "drkg:Car",
    "drkg:Vehicle",
    "drkg:speed",
    "drkg:ahead_of",
    "drkg:unit",
    "owl:Thing",
    "xsd:double",
    "xsd:integer",
    "\"1.5\"^^xsd:double",
    "\"m/s\"",
    "Prefix(",
    "Ontology(",
    "Declaration(",
    "Class(",
    "ObjectProperty(",
    "DataProperty(",
    "NamedIndividual(",
    "SubClassOf(",
    "EquivalentClasses(",
    "DisjointClasses(",
    "SubObjectPropertyOf(",
    "ObjectPropertyChain(",
    "InverseObjectProperties(",
    "SymmetricObjectProperty(",
    "TransitiveObjectProperty(",
    "FunctionalDataProperty(",
    "ObjectPropertyDomain(",
    "ObjectPropertyRange(",
    "DataPropertyRange(",
    "ObjectIntersectionOf(",
    "ObjectSomeValuesFrom(",
    "ClassAssertion(",
    "AnnotationAssertion(",
    "DLSafeRule(",
    "Body(",
    "Head(",
    "Variable(",
    "é",
    "\u{1F697}",
];

fn check(ontology: &[(String, String)], rules: &[(String, String)]) {
    let out = drklc::check_sources(ontology, rules);
    mutate::assert_diagnostics_render(&out);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: mutate::cases(60), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_ontology_text_never_panics(text in "\\PC{0,400}") {
        let seed = &seeds()[0];
        check(&[("fuzz.ofn".to_string(), text)], &seed.rules);
    }

    #[test]
    fn ontology_token_soup_never_panics(tokens in prop::collection::vec(any::<usize>(), 0..150)) {
        let text: String = tokens.iter().map(|t| TOKENS[t % TOKENS.len()]).collect::<Vec<_>>().join(" ");
        check(&[("fuzz.ofn".to_string(), text)], &seeds()[0].rules);
    }

    #[test]
    fn mutated_ontology_modules_never_panic(
        which in 0usize..2,
        module in any::<usize>(),
        edits in prop::collection::vec(mutate::edit(60, 120), 1..8),
    ) {
        let seed = &seeds()[which];
        let mut ontology = seed.ontology.clone();
        let m = module % ontology.len();
        ontology[m].1 = mutate::apply(&ontology[m].1, &edits, TOKENS);
        check(&ontology, &seed.rules);
    }
}
