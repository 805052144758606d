//! The rule IR: flat, positive, DL-safe Horn clauses over interned predicates.
//!
//! This is the contract between the front end (which lowers typed HIR here), the analysis
//! (strata, join plans), the reference interpreter and every backend (Rust, SWRL, descriptions).
//! Nothing in this crate knows about source syntax; spans are carried only as opaque
//! [`Origin`]s for diagnostics.
//!
//! Semantics (ARCHITECTURE §2): the closure is the least fixpoint of all rules (DSL rules and
//! ontology axioms lowered to rules) over the initial facts. Numbers are f64 (xsd:double).
//! A division by zero does not satisfy its rule.

pub mod analysis;
pub mod bindings;
pub mod builtins;
pub mod closure;
pub mod dot;
pub mod interp;
pub mod ir;
pub mod names;
pub mod near_miss;
pub mod ontology;
pub mod pretty;
pub mod statistics;
pub mod symmetry;
pub mod testing;
pub mod text;
pub mod typing;

pub use ir::*;
