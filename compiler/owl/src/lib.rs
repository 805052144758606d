//! drkl-owl: the one crate that talks to horned-owl.
//!
//! horned-owl's generic code is slow to compile, so it stays behind this crate: the rest of
//! the compiler sees only [`drkl_vocab::Vocabulary`] (read side, [`load`]) and the plain
//! document model of [`doc`] (write side, [`write`](mod@write)).

pub mod doc;
pub mod load;
pub mod scan;
pub mod write;

pub use load::{load_ontology_files, local_name, LoadError, UNIT_IRI};
pub use write::{double_lexical, read_components, render, Format, WriteError, XSD_DOUBLE};
