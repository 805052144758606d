//! drkl-owl: the one crate that talks to horned-owl.
//!
//! horned-owl's generic code is slow to compile, so it stays behind this crate: the rest of
//! the compiler sees only [`drkl_vocab::Vocabulary`] (read side) and this crate's plain
//! OWL document model (write side).

pub mod load;
pub mod scan;

pub use load::{load_ontology_files, local_name, LoadError, UNIT_IRI};
