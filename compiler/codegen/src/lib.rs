//! The Rust backend: turns a [`RuleBase`] and its [`Analysis`](drkl_ir::analysis::Analysis)
//! into the source of a reasoner module — typed insert methods, one relation per predicate
//! with exactly the indexes the join plans use, one `#[inline(never)]` function per stratum
//! (semi-naive only where the stratum is recursive), built-ins inlined, provenance at the
//! three levels.
//!
//! The output is byte-stable: it depends only on the rule base, never on hash order or time.
//! It expects a support module (`Options::support`) that provides `Rel`, `Prov` and `derive`
//! (drkl-reasoner's `rt`), and the crates `drkl_ir` and `serde_json`.

mod ascent;
mod emit;
mod reasoner;

pub use ascent::generate_ascent;

use drkl_ir::analysis::{analyse, AnalysisError};
use drkl_ir::RuleBase;

/// What to generate.
#[derive(Debug, Clone)]
pub struct Options {
    /// Path of the support module in the crate that includes the code (`crate::rt`).
    pub support: String,
    /// First line of the module's doc, saying where the rules came from.
    pub title: String,
    /// Which joins read a pair index (`rt::PairIndex`) instead of a bucket walk and the
    /// membership test after it.
    pub pair_walks: PairWalks,
}

/// Where the generated code fuses a bucket walk with the membership test that follows it
/// into one walk of a pair index (`rt::PairIndex`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PairWalks {
    /// Where the rule base's row estimates make the walk long ([`LONG_WALK`] rows or more):
    /// a pair index costs a hash lookup per use and a pass over the walked relation per
    /// closure, which a short walk does not repay. Without estimates, nowhere.
    WhereLong,
    /// Wherever the plan allows: for tests, so that every fusable join meets them.
    Everywhere,
}

/// The estimated rows per key from which a walk is fused ([`PairWalks::WhereLong`]): a
/// frame's states (tens) are, the states a state is ahead of (a handful) are not.
pub const LONG_WALK: f64 = 16.0;

impl Default for Options {
    fn default() -> Self {
        Options {
            support: "crate::rt".into(),
            title: "The DRKL reasoner".into(),
            pair_walks: PairWalks::WhereLong,
        }
    }
}

/// The Rust source of a reasoner for `rb`; errors when a rule cannot be evaluated.
pub fn generate(rb: &RuleBase, options: &Options) -> Result<String, Vec<AnalysisError>> {
    let an = analyse(rb)?;
    Ok(reasoner::generate(rb, &an, options))
}

/// A name usable as a Rust identifier for a predicate's typed insert method: the predicate's
/// own name, or `pred_<name>` when that is a keyword or a method of the engine.
pub fn method_name(pred: &str) -> String {
    const TAKEN: &[&str] = &[
        "new",
        "default",
        "empty",
        "template",
        "symbols_template",
        "with_symbols",
        "intern",
        "run",
        "run_boxed",
        "close_in_place",
        "boxed",
        "refill",
        "split",
        "rule_base",
        "insert_row",
        "insert_fact",
        "insert_named",
        "pred_by_name",
        "recycle",
        "as",
        "break",
        "const",
        "continue",
        "crate",
        "else",
        "enum",
        "extern",
        "false",
        "fn",
        "for",
        "if",
        "impl",
        "in",
        "let",
        "loop",
        "match",
        "mod",
        "move",
        "mut",
        "pub",
        "ref",
        "return",
        "self",
        "Self",
        "static",
        "struct",
        "super",
        "trait",
        "true",
        "type",
        "unsafe",
        "use",
        "where",
        "while",
        "async",
        "await",
        "dyn",
        "abstract",
        "become",
        "box",
        "do",
        "final",
        "macro",
        "override",
        "priv",
        "typeof",
        "unsized",
        "virtual",
        "yield",
        "try",
        "gen",
    ];
    let ok = pred
        .chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
        && pred.chars().all(|c| c.is_alphanumeric() || c == '_');
    if !ok {
        let clean: String = pred
            .chars()
            .map(|c| if c.is_alphanumeric() { c } else { '_' })
            .collect();
        return format!("pred_{clean}");
    }
    if TAKEN.contains(&pred) || is_generated_fn(pred) {
        format!("pred_{pred}")
    } else {
        pred.to_string()
    }
}

/// Whether `name` has the shape of a function the generator writes into the reasoner's
/// `impl`: `stratum_N` or a join plan's `sN_rN_N`.
fn is_generated_fn(name: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if let Some(n) = name.strip_prefix("stratum_") {
        return digits(n);
    }
    let parts: Vec<&str> = name.split('_').collect();
    parts.len() == 3
        && parts[0].strip_prefix('s').is_some_and(digits)
        && parts[1].strip_prefix('r').is_some_and(digits)
        && digits(parts[2])
}
