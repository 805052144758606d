//! drklc — the DRKL compiler front end.
//!
//! Stages, one module each: [`syntax`] (pest grammar → AST with spans), [`hir`] (resolve +
//! type/unit check → typed HIR), [`lower`] (HIR → [`drkl_ir::RuleBase`]), [`fmt`] (the
//! formatter), [`diagnostics`] (plain-data diagnostics, rendered once), [`project`] (drkl.toml
//! and the driver), [`cli`] (the `drklc` command).
//!
//! # API for other crates
//!
//! ```no_run
//! // A project: a drkl.toml, a folder holding one, or a rule folder/file inside a project.
//! let project = drklc::Project::load("drkl.toml").expect("project");
//! let out = drklc::check(&project).expect("readable files"); // Err = I/O or drkl.toml problem
//! if let Some(rule_base) = &out.rule_base {
//!     // Clean: DSL rules (source order), then the ontology's axiom rules; tests as TestCases.
//!     println!("{} rules", rule_base.rules.len());
//! }
//! eprint!("{}", out.render_text()); // or out.render_json(): one JSON object per line
//! ```
//!
//! - [`check_sources`]`(ontology: &[(path, text)], rules: &[(path, text)]) -> CheckOutput`:
//!   the in-memory variant (language server, tests).
//! - [`check_with_vocabulary`]`(vocab, rules)`: against an already loaded vocabulary.
//! - [`check_rules_cached`]`(vocab, rules, cache)`: the editor's check (no lowering to IR).
//! - [`CheckOutput`] `{ vocabulary, rule_base: Option<RuleBase>, diagnostics, sources, files, hir }`.
//! - [`Diagnostic`] `{ code, severity, message, primary: Option<Label>, secondary, help, notes }`
//!   with `Label { file: FileId, span, message }`; `sources.get(file)` gives path, text, line_col.
//! - `drklc::fmt::format_source(text) -> Result<String, Vec<Diagnostic>>`.
//!
//! Subcommands live in `cli/`, one module per subcommand, registered in `cli/mod.rs`.

pub mod cli;
pub mod diagnostics;
pub mod fmt;
pub mod hir;
pub mod lower;
pub mod project;
pub mod source;
pub mod syntax;

pub use diagnostics::{Code, Diagnostic, Label, Severity};
/// The language's built-in functions (`abs`, `min`, ...), for tools that document them.
pub use hir::typeck::BUILTIN_FNS;
pub use project::driver::{
    check, check_descriptions, check_inputs, check_rules_cached, check_sources,
    check_with_vocabulary, check_with_vocabulary_cached, CheckOutput, ParseCache,
};
pub use project::{Inputs, Project, ProjectError};
pub use source::{FileId, SourceMap};
