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
//! - [`CheckOutput::descriptions`]`() -> Option<`[`Descriptions`]`>`: the files of the
//!   descriptions folder for the lowered rule base, as `drklc build` writes them and
//!   `drklc check` compares them.
//! - [`ofn`]: the ontology's functional syntax as the compiler reads it (the lexer that never
//!   fails, an IRI's local name), for tools that look into `.ofn` buffers.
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

/// OWL 2 functional syntax (`ontology/*.ofn`) as the compiler's ontology loader reads it, for
/// tools that work on the ontology's text (the language server): the same tokens, and an IRI's
/// local name as the loader takes it (the name a rule writes).
pub mod ofn {
    /// The local name of an IRI: after `#`, else after the last `/`.
    pub use drkl_owl::local_name;
    /// The loader's lexer; [`lex_tolerant`] is its mode that never fails (an unterminated IRI
    /// yields no token, an unterminated string runs to the end), for buffers being typed.
    pub use drkl_owl::scan::{lex_tolerant, Token, TokenKind};
}

pub use diagnostics::{Code, Diagnostic, Label, Severity};
/// The language's built-in functions (`abs`, `min`, ...), for tools that document them.
pub use hir::typeck::BUILTIN_FNS;
pub use project::descriptions::{DescriptionFile, Descriptions};
pub use project::driver::{
    check, check_descriptions, check_inputs, check_rules_cached, check_sources,
    check_with_vocabulary, check_with_vocabulary_cached, CheckOutput, ParseCache,
};
pub use project::{Inputs, Project, ProjectError};
pub use source::{FileId, SourceMap};
