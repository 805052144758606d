//! Rule-base statistics: the paper's Table IV for the rules as written, counted on their SWRL
//! form by what the lowering marks each atom as ([`AtomOrigin`]).
//!
//! Per risk category: the number of risk types and risk rules, and the mean (min–max) of
//! - **vars**: the distinct variables of a risk rule (body and head, state and value variables
//!   included), less those of the `min`/`max` encodings ([`SwrlRule::encoding_vars`]), and
//! - **atoms**: its *semantic* antecedent atoms: the body atoms the rule writes
//!   ([`AtomOrigin::is_written`]: a `min`/`max` is one atom, not the ten of its encoding, and
//!   the `notEqual(?d, 0)` guard the compiler puts before a division, which the IR marks, is
//!   none), except those that only place an entity in time — `has_state(x, s)`,
//!   `at_frame(s, f)` (the lowering of `x @ f`) and class atoms on a frame (`Frame(f)`,
//!   `CurrentFrame(f)`, any subclass of `Frame`).
//!
//! [`AtomOrigin`]: crate::lower::AtomOrigin
//! [`AtomOrigin::is_written`]: crate::lower::AtomOrigin::is_written

use std::collections::BTreeSet;

use drkl_ir::RuleKind;
use drkl_owl::doc::{DArg, IArg, SwrlAtom};
use drkl_owl::local_name;
use drkl_vocab::Vocabulary;
use serde::{Deserialize, Serialize};

use crate::lower::SwrlRule;

/// Object properties whose atoms only carry temporal membership.
pub const TEMPORAL_PROPERTIES: [&str; 2] = ["has_state", "at_frame"];
/// Class atoms on this class or its subclasses only carry temporal membership.
pub const FRAME_CLASS: &str = "Frame";

/// Mean, min and max of a count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Spread {
    pub mean: f64,
    pub min: usize,
    pub max: usize,
}

impl Spread {
    fn of(values: &[usize]) -> Spread {
        if values.is_empty() {
            return Spread {
                mean: 0.0,
                min: 0,
                max: 0,
            };
        }
        let mean = values.iter().sum::<usize>() as f64 / values.len() as f64;
        Spread {
            mean: (mean * 100.0).round() / 100.0,
            min: *values.iter().min().expect("non-empty"),
            max: *values.iter().max().expect("non-empty"),
        }
    }
}

/// One row of Table IV.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryStats {
    /// The category individual's local name.
    pub name: String,
    pub types: usize,
    pub rules: usize,
    pub vars: Spread,
    pub atoms: Spread,
}

/// The whole table; serialises to the JSON of `drklc stats --format json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleBaseStats {
    pub total_rules: usize,
    pub risk_rules: usize,
    pub risk_types: usize,
    pub categories: Vec<CategoryStats>,
}

/// The distinct variables of a rule as written: its SWRL variables less the `min`/`max`
/// encodings' own.
pub fn rule_variables(rule: &SwrlRule) -> BTreeSet<String> {
    let mut vars = BTreeSet::new();
    let mut i = |a: &IArg| {
        if let IArg::Var(v) = a {
            vars.insert(v.clone());
        }
    };
    let mut ds = Vec::new();
    for atom in rule.body.iter().map(|b| &b.atom).chain(&rule.head) {
        match atom {
            SwrlAtom::Class(_, x) => i(x),
            SwrlAtom::Object(_, x, y) | SwrlAtom::Different(x, y) | SwrlAtom::Same(x, y) => {
                i(x);
                i(y)
            }
            SwrlAtom::Data(_, x, d) => {
                i(x);
                ds.push(d.clone())
            }
            SwrlAtom::Builtin(_, args) => ds.extend(args.iter().cloned()),
        }
    }
    for d in ds {
        if let DArg::Var(v) = d {
            vars.insert(v);
        }
    }
    &vars - &rule.encoding_vars
}

/// Whether a body atom counts as a semantic antecedent atom (see the module docs).
pub fn is_semantic(vocab: &Vocabulary, atom: &SwrlAtom) -> bool {
    match atom {
        SwrlAtom::Object(p, ..) => !TEMPORAL_PROPERTIES.contains(&local_name(p)),
        SwrlAtom::Class(c, _) => !vocab.is_subclass(local_name(c), FRAME_CLASS),
        _ => true,
    }
}

/// The number of semantic antecedent atoms of a rule as written.
pub fn semantic_atoms(vocab: &Vocabulary, rule: &SwrlRule) -> usize {
    rule.body
        .iter()
        .filter(|b| b.origin.is_written() && is_semantic(vocab, &b.atom))
        .count()
}

/// Table IV for the compiled rules, as written.
pub fn rule_base_stats(vocab: &Vocabulary, rules: &[SwrlRule]) -> RuleBaseStats {
    let risk: Vec<&SwrlRule> = rules.iter().filter(|r| r.kind == RuleKind::Risk).collect();
    let mut order: Vec<String> = Vec::new();
    for r in &risk {
        let c = r.category.clone().unwrap_or_default();
        if !order.contains(&c) {
            order.push(c);
        }
    }
    let categories = order
        .into_iter()
        .map(|name| {
            let in_cat: Vec<&&SwrlRule> = risk
                .iter()
                .filter(|r| r.category.clone().unwrap_or_default() == name)
                .collect();
            let types: BTreeSet<&str> = in_cat
                .iter()
                .filter_map(|r| r.risk_type.as_deref())
                .collect();
            let vars: Vec<usize> = in_cat.iter().map(|r| rule_variables(r).len()).collect();
            let atoms: Vec<usize> = in_cat.iter().map(|r| semantic_atoms(vocab, r)).collect();
            CategoryStats {
                name,
                types: types.len(),
                rules: in_cat.len(),
                vars: Spread::of(&vars),
                atoms: Spread::of(&atoms),
            }
        })
        .collect();
    let types: BTreeSet<&str> = risk.iter().filter_map(|r| r.risk_type.as_deref()).collect();
    RuleBaseStats {
        total_rules: rules.len(),
        risk_rules: risk.len(),
        risk_types: types.len(),
        categories,
    }
}

/// The table as text, with category labels and a total row (as in the paper), and the lines
/// that say what it counts and leaves out.
pub fn render_table(vocab: &Vocabulary, rules: &[SwrlRule], stats: &RuleBaseStats) -> String {
    let risk: Vec<&SwrlRule> = rules.iter().filter(|r| r.kind == RuleKind::Risk).collect();
    let all_vars: Vec<usize> = risk.iter().map(|r| rule_variables(r).len()).collect();
    let all_atoms: Vec<usize> = risk.iter().map(|r| semantic_atoms(vocab, r)).collect();
    let spread = |s: &Spread| format!("{:.2} ({}–{})", s.mean, s.min, s.max);
    let mut rows: Vec<[String; 5]> = vec![[
        "Risk category".into(),
        "Types".into(),
        "Rules".into(),
        "Vars.".into(),
        "Atoms".into(),
    ]];
    for c in &stats.categories {
        let label = vocab
            .individuals
            .get(&c.name)
            .and_then(|i| i.info.label.clone())
            .unwrap_or_else(|| c.name.clone());
        rows.push([
            label,
            c.types.to_string(),
            c.rules.to_string(),
            spread(&c.vars),
            spread(&c.atoms),
        ]);
    }
    rows.push([
        "Total".into(),
        stats.risk_types.to_string(),
        stats.risk_rules.to_string(),
        spread(&Spread::of(&all_vars)),
        spread(&Spread::of(&all_atoms)),
    ]);
    let widths: Vec<usize> = (0..5)
        .map(|i| rows.iter().map(|r| r[i].chars().count()).max().unwrap_or(0))
        .collect();
    let mut out = String::new();
    for (n, r) in rows.iter().enumerate() {
        if n == 1 || n == rows.len() - 1 {
            out.push_str(&"-".repeat(widths.iter().sum::<usize>() + 8));
            out.push('\n');
        }
        let mut line = format!("{:<w$}", r[0], w = widths[0]);
        for i in 1..5 {
            line.push_str(&format!("  {:>w$}", r[i], w = widths[i]));
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out.push_str(&format!(
        "{} SWRL rules, {} of them risk rules. Atoms exclude has_state, at_frame, frame-class atoms \
         and division guards.\n",
        stats.total_rules, stats.risk_rules
    ));
    out.push_str(
        "Counted as written: a min or max is one atom and adds no variable (its SWRL encoding: \
         ten atoms, nine variables more).\n",
    );
    out
}
