//! The generated reasoner embeds the rule base as JSON (`RULE_BASE_JSON`), and `drkl
//! conformance` refuses to run when that rule base differs from the one lowered from the
//! sources now. So the JSON must carry everything the IR holds: read back, it equals the
//! lowered rule base, marks such as the division guard included.

use drkl_ir::ir::{BodyAtom, RuleBase};
use drklc::Project;
use std::path::Path;

#[test]
fn the_rule_base_reads_back_from_its_json_unchanged() {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let project = Project::load(root).expect("the repository's project");
    let rb = drklc::check(&project)
        .expect("readable")
        .rule_base
        .expect("the rule base checks");
    let guards = rb
        .rules
        .iter()
        .flat_map(|r| &r.body)
        .filter(|b| matches!(b, BodyAtom::Builtin(bi) if bi.is_division_guard()))
        .count();
    assert!(guards > 0, "the rule base divides somewhere");
    let json = serde_json::to_string(&rb).expect("serializes");
    let back: RuleBase = serde_json::from_str(&json).expect("reads back");
    assert!(back == rb, "the rule base differs after a JSON round trip");
}
