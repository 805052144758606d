//! The rule descriptions of a checked rule base (the description backend, `drkl_swrl::describe`),
//! rendered once here for every tool: `drklc build` writes them into the project's descriptions
//! folder, `drklc check` compares that folder with them (E0903), and the language server keeps
//! the folder in step with a rename.

use super::driver::CheckOutput;
use drkl_swrl::describe::{describe_rules, render_descriptions};
pub use drkl_swrl::describe::{same_text, DescriptionFile};

/// A rule base's descriptions, as the files of its descriptions folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptions {
    /// How many rules are described.
    pub rules: usize,
    /// `rules.json` and `rules.md`, in that order.
    pub files: Vec<DescriptionFile>,
}

impl CheckOutput {
    /// The descriptions of the lowered rule base; `None` when there is none (the rule base has
    /// errors, and its descriptions are not defined).
    pub fn descriptions(&self) -> Option<Descriptions> {
        let rb = self.rule_base.as_ref()?;
        let described = describe_rules(&self.vocabulary, rb);
        Some(Descriptions {
            rules: described.len(),
            files: render_descriptions(&described),
        })
    }
}
