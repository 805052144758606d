//! drkl-evidence: scene-grounded risk evidence Z_s extracted from a closure (ARCHITECTURE §6)
//! and the prompt template T that carries it to the VLM.
//!
//! - [`evidence`]: Z_s (events; every (risk relation, rule) pair with type, category, the
//!   rendered description and the chain of rules) as serde types, and its compact text.
//! - [`naming`]: display names and state → (entity, frame), from the adapter's facts.
//! - [`prompt`]: the versioned template files ([`prompt::PromptVersion`]: `prompt-v1`, and
//!   `prompt-v2`, whose visual-input sentence is filled from what is sent), the checked [`prompt::Template`] (its
//!   placeholders, the required ones and the errors that name where a template is wrong), and
//!   the evidence modes.

pub mod evidence;
pub mod naming;
pub mod prompt;

pub use evidence::{extract, extract_with, Event, EventVocabulary, Evidence, ExtractOptions, Risk};
pub use naming::Naming;
pub use prompt::{Context, Mode, PromptVersion, TEMPLATE_V1, TEMPLATE_V2, TEMPLATE_VERSION};

/// Z_s as compact text (the `drkl reason --format text` output): events, then each risk with
/// its type, category, rendered description and chain.
pub fn to_text(z: &Evidence) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(s, "scene {}", z.scene);
    let _ = writeln!(s, "events ({}):", z.events.len());
    for e in &z.events {
        let frame = e
            .frame
            .as_deref()
            .map(|f| format!(" @ {f}"))
            .unwrap_or_default();
        let _ = writeln!(
            s,
            "  {}{frame}: {} [{}]",
            e.entity_name,
            e.label,
            e.rules.join(", ")
        );
    }
    let _ = writeln!(s, "risks ({}):", z.risks.len());
    for r in &z.risks {
        let _ = writeln!(
            s,
            "  {} -> {}: {} / {} by {}\n    {}\n    chain: {}",
            r.source_name,
            r.target_name,
            r.risk_type,
            r.category,
            r.rule,
            r.description,
            r.chain.join(" -> ")
        );
    }
    s
}
