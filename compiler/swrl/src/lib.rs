//! drkl-swrl: the OWL/SWRL backend, the description backend, rule-base statistics and
//! scene facts as OWL.
//!
//! - [`emit`](mod@emit): the ontology plus one DL-safe SWRL rule per DSL rule, as `drkg.ofn`,
//!   `drkg.owl` (RDF/XML) and `drkg.nt` (rendered by horned-owl through drkl-owl).
//! - [`lower`]: IR rules → SWRL atoms (swrlb built-ins, the guard before every division).
//! - [`describe`]: every rule in plain words (`descriptions/rules.json`, `rules.md`) and the
//!   stale check behind E0903.
//! - [`facts`]: scene facts → N-Triples, closures → JSON lines (for the Pellet harness).
//! - [`conformance`]: the Pellet harness's input: the ontology with `heads.json`, and cases.
//! - [`stats`]: the paper's Table IV for the rules as written, counted on their SWRL form.
//! - [`names`]: the IRIs everything is written in.

pub mod conformance;
pub mod describe;
pub mod emit;
pub mod facts;
pub mod lower;
pub mod names;
pub mod stats;

pub use emit::{compile, emit, render_all, write_dir, BackendError, Compiled, Emitted};
pub use lower::{lower_rules, LowerError, SwrlRule};
