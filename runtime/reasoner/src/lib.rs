//! The native DRKL reasoner, generated at build time from `rules-src/` and `ontology/`
//! (see `build.rs` and docs/reasoner-api.md).
//!
//! ```no_run
//! use drkl_reasoner::{rule_base, Engine, ProvenanceLevel, Reasoner};
//! let mut r = Reasoner::new();
//! r.insert_named("Car", &[drkl_ir::Value::Ind("car1".into())]).unwrap();
//! let closure = r.run(ProvenanceLevel::RulesPerFact);
//! for f in closure.facts() {
//!     println!("{} {:?}", closure.fact_text(rule_base(), f), closure.rules_for(f));
//! }
//! ```

pub mod rt;
pub mod synthetic;

#[allow(non_snake_case, unused, clippy::all)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/reasoner.rs"));
}

/// The reasoner generated from the differential-test rule set (`fixtures/differential.ir`),
/// for the tests that hold the Rust backend to the reference interpreter.
#[doc(hidden)]
#[allow(non_snake_case, unused, clippy::all)]
pub mod fixture {
    include!(concat!(env!("OUT_DIR"), "/fixture.rs"));
}

/// The same rule set with made-up row estimates, so that the join planner orders its atoms by
/// cost (drkl_ir::statistics): other plans, the same closures and derivations.
#[doc(hidden)]
#[allow(non_snake_case, unused, clippy::all)]
pub mod fixture_costed {
    include!(concat!(env!("OUT_DIR"), "/fixture_costed.rs"));
}

pub use drkl_ir::closure::{
    Closure, Derivation, DerivationTree, Engine, FactError, FactRef, Inconsistency, PremisePreds,
    Premises, ProvenanceLevel, Sym,
};
pub use generated::{
    rule_base, rule_tests, Reasoner, CONSTANTS, PREMISE_PREDS, RULE_BASE_JSON, RULE_TESTS_JSON,
};
