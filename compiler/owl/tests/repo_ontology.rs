//! The repository's own ontology loads cleanly.

use std::path::Path;

#[test]
fn the_repository_ontology_loads_without_errors() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../ontology");
    let mut files: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("ontology/ exists in the repository")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "ofn"))
        .map(|p| {
            (
                p.display().to_string(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    assert!(!files.is_empty());
    let (v, errors) = drkl_owl::load_ontology_files(&files);
    assert!(errors.is_empty(), "{errors:#?}");
    assert!(v.unsupported.is_empty(), "{:#?}", v.unsupported);
    assert_eq!(v.modules.len(), files.len());
    assert!(v.classes.contains_key("EgoVehicle"));
    assert!(v.object_properties.contains_key("poses_risk_to"));
    // Every data property carries its unit annotation or is dimensionless by design.
    let speed = &v.data_properties["speed"];
    assert_eq!(speed.unit.as_deref(), Some("m/s"));
}
