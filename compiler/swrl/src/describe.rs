//! The description backend: every DSL rule in plain words, as `descriptions/rules.json` (the
//! runtime renders risk evidence from it) and `descriptions/rules.md` (for people).
//!
//! The antecedent is read off the IR with the ontology's labels: `x @ f` states read as their
//! entity (with "at f" unless `f` is the current frame), data values as "x's speed", `let`
//! values by name with their definition, comparisons as "is under", "is at least"...
//! The `has_state`/`at_frame` atoms behind `@` and the frame-class atoms are not repeated.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use drkl_ir::{
    ArithOp, Atom, BodyAtom, Builtin, CmpOp, PredKind, Rule, RuleBase, RuleKind, Term, Value, VarId,
};
use drkl_vocab::Vocabulary;
use serde::{Deserialize, Serialize};

use crate::lower::{kind_name, template_text};

/// The folder `drklc build` refreshes and `drklc check` compares.
pub const DEFAULT_DIR: &str = "descriptions";

/// One rule's description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RuleDescription {
    pub id: String,
    pub kind: String,
    pub module: Option<String>,
    pub doc: Option<String>,
    pub risk_type: Option<String>,
    pub risk_type_label: Option<String>,
    pub category: Option<String>,
    pub category_label: Option<String>,
    /// The description template, placeholders written `{variable}`.
    pub template: Option<String>,
    /// The antecedent in plain words.
    pub antecedent: String,
    /// The conclusion in plain words.
    pub conclusion: String,
}

/// A generated file of the descriptions folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DescriptionFile {
    pub name: &'static str,
    pub text: String,
}

/// How a checked-in file differs from what the rules generate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Staleness {
    Missing,
    Differs,
}

/// A stale file: `drklc check` reports it as E0903 (run `drklc build`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StaleFile {
    pub path: PathBuf,
    pub problem: Staleness,
}

/// Every DSL rule's description, in rule-base order.
pub fn describe_rules(vocab: &Vocabulary, rb: &RuleBase) -> Vec<RuleDescription> {
    rb.rules
        .iter()
        .filter(|r| r.kind != RuleKind::Axiom)
        .map(|r| describe_rule(vocab, rb, r))
        .collect()
}

fn individual_label(vocab: &Vocabulary, name: &Option<String>) -> Option<String> {
    name.as_ref()
        .and_then(|n| vocab.individuals.get(n))
        .and_then(|i| i.info.label.clone())
}

pub fn describe_rule(vocab: &Vocabulary, rb: &RuleBase, rule: &Rule) -> RuleDescription {
    let words = Words::new(vocab, rb, rule);
    RuleDescription {
        id: rule.name.clone(),
        kind: kind_name(rule.kind).into(),
        module: rule.meta.module.clone(),
        doc: rule.meta.doc.clone(),
        risk_type: rule.meta.risk_type.clone(),
        risk_type_label: individual_label(vocab, &rule.meta.risk_type),
        category: rule.meta.category.clone(),
        category_label: individual_label(vocab, &rule.meta.category),
        template: rule.meta.describe.as_ref().map(|p| template_text(rule, p)),
        antecedent: words.antecedent(),
        conclusion: join(
            &rule
                .head
                .iter()
                .filter_map(|a| words.atom(a))
                .collect::<Vec<_>>(),
        ),
    }
}

fn join(clauses: &[String]) -> String {
    match clauses.len() {
        0 => "always".into(),
        _ => clauses.join(" and "),
    }
}

use drkl_ir::names::words_of;

/// A number with at most two decimals and its unit.
fn number(x: f64, unit: Option<&str>) -> String {
    let mut s = format!("{x:.2}");
    if s.contains('.') {
        s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    }
    if s == "-0" {
        s = "0".into();
    }
    match unit {
        Some(u) if !u.is_empty() => format!("{s} {u}"),
        _ => s,
    }
}

struct Words<'a> {
    vocab: &'a Vocabulary,
    rb: &'a RuleBase,
    rule: &'a Rule,
    /// State variable → (entity, frame).
    states: HashMap<VarId, (VarId, VarId)>,
    /// Data value variable → (subject term, property label).
    values: HashMap<VarId, (Term, String)>,
    /// Arithmetic result → its expression in words.
    exprs: HashMap<VarId, String>,
    /// Frame variables of class CurrentFrame: states at them read as the entity alone.
    current: Vec<VarId>,
    /// Variables some comparison, arithmetic or head reads (data atoms binding others are
    /// stated on their own).
    used: Vec<VarId>,
}

fn var_of(t: &Term) -> Option<VarId> {
    match t {
        Term::Var(v) => Some(*v),
        Term::Const(_) => None,
    }
}

impl<'a> Words<'a> {
    fn new(vocab: &'a Vocabulary, rb: &'a RuleBase, rule: &'a Rule) -> Self {
        let mut w = Words {
            vocab,
            rb,
            rule,
            states: HashMap::new(),
            values: HashMap::new(),
            exprs: HashMap::new(),
            current: vec![],
            used: vec![],
        };
        let mut has_state = HashMap::new();
        let mut at_frame = HashMap::new();
        for b in &rule.body {
            match b {
                BodyAtom::Atom(a) => {
                    let name = rb.pred(a.pred).name.as_str();
                    let v = |i: usize| a.args.get(i).and_then(var_of);
                    match (name, v(0), v(1)) {
                        ("has_state", Some(x), Some(s)) => {
                            has_state.insert(s, x);
                        }
                        ("at_frame", Some(s), Some(f)) => {
                            at_frame.insert(s, f);
                        }
                        ("CurrentFrame", Some(f), _) => w.current.push(f),
                        _ => {}
                    }
                }
                BodyAtom::Builtin(bi) => w.used.extend(builtin_inputs(bi)),
            }
        }
        for a in &rule.head {
            w.used.extend(a.args.iter().filter_map(var_of));
        }
        for (s, x) in has_state {
            if let Some(f) = at_frame.get(&s) {
                w.states.insert(s, (x, *f));
            }
        }
        for b in &rule.body {
            if let BodyAtom::Atom(a) = b {
                let p = rb.pred(a.pred);
                if p.kind == PredKind::DataProperty {
                    if let Some(v) = a.args.get(1).and_then(var_of) {
                        if rule.vars[v.0 as usize].synthetic && w.used.contains(&v) {
                            w.values.insert(v, (a.args[0].clone(), w.pred_label(a)));
                        }
                    }
                }
            }
        }
        // Arithmetic in body order, so an expression can use an earlier one.
        for b in &rule.body {
            if let BodyAtom::Builtin(Builtin::Arith { op, out, args }) = b {
                let e = w.arith(*op, args);
                w.exprs.insert(*out, e);
            }
        }
        w
    }

    fn pred_label(&self, a: &Atom) -> String {
        let p = self.rb.pred(a.pred);
        p.label.clone().unwrap_or_else(|| words_of(&p.name))
    }

    fn var_name(&self, v: VarId) -> String {
        let var = &self.rule.vars[v.0 as usize];
        if let Some((x, f)) = self.states.get(&v) {
            let entity = self.var_name(*x);
            return if self.current.contains(f) {
                entity
            } else {
                format!("{entity} at {}", self.var_name(*f))
            };
        }
        if var.synthetic {
            if let Some((subject, label)) = self.values.get(&v) {
                return format!("{}'s {label}", self.term(subject, None));
            }
            if let Some(e) = self.exprs.get(&v) {
                return e.clone();
            }
        }
        var.name.clone()
    }

    fn unit_of(&self, t: &Term) -> Option<&str> {
        var_of(t).and_then(|v| self.rule.vars[v.0 as usize].unit.as_deref())
    }

    fn term(&self, t: &Term, unit: Option<&str>) -> String {
        match t {
            Term::Var(v) => self.var_name(*v),
            Term::Const(Value::Num(x)) => number(*x, unit),
            Term::Const(Value::Ind(n)) => self
                .vocab
                .individuals
                .get(n)
                .and_then(|i| i.info.label.clone())
                .unwrap_or_else(|| words_of(n)),
        }
    }

    /// An operand of arithmetic: compound expressions get parentheses.
    fn operand(&self, t: &Term) -> String {
        let s = self.term(t, None);
        let compound = var_of(t)
            .is_some_and(|v| self.rule.vars[v.0 as usize].synthetic && self.exprs.contains_key(&v));
        if compound {
            format!("({s})")
        } else {
            s
        }
    }

    fn arith(&self, op: ArithOp, args: &[Term]) -> String {
        let a = |i: usize| args.get(i).map(|t| self.operand(t)).unwrap_or_default();
        match op {
            ArithOp::Add => format!("{} + {}", a(0), a(1)),
            ArithOp::Sub => format!("{} − {}", a(0), a(1)),
            ArithOp::Mul => format!("{} × {}", a(0), a(1)),
            ArithOp::Div => format!("{} / {}", a(0), a(1)),
            ArithOp::Abs => format!(
                "|{}|",
                args.first().map(|t| self.term(t, None)).unwrap_or_default()
            ),
            ArithOp::Neg => format!("−{}", a(0)),
            ArithOp::Pow => format!("{}^{}", a(0), a(1)),
            ArithOp::Round => format!("{} rounded", a(0)),
            ArithOp::Floor => format!("{} rounded down", a(0)),
            ArithOp::Ceil => format!("{} rounded up", a(0)),
            ArithOp::Min | ArithOp::Max => {
                let t = |i: usize| args.get(i).map(|t| self.term(t, None)).unwrap_or_default();
                let which = if op == ArithOp::Max {
                    "larger"
                } else {
                    "smaller"
                };
                format!("the {which} of {} and {}", t(0), t(1))
            }
        }
    }

    fn is_frame_class(&self, class: &str) -> bool {
        self.vocab.is_subclass(class, "Frame")
    }

    /// One atom in words, or `None` for atoms that only carry scene or temporal membership.
    fn atom(&self, a: &Atom) -> Option<String> {
        let p = self.rb.pred(a.pred);
        let label = self.pred_label(a);
        let arg = |i: usize| {
            a.args
                .get(i)
                .map(|t| self.term(t, None))
                .unwrap_or_default()
        };
        match p.kind {
            PredKind::Class => {
                if self.is_frame_class(&p.name) {
                    return None;
                }
                let on_state = a
                    .args
                    .first()
                    .and_then(var_of)
                    .is_some_and(|v| self.states.contains_key(&v));
                if on_state {
                    Some(format!("{} {}", arg(0), state_phrase(&label)))
                } else {
                    Some(format!("{} is {}", arg(0), with_article(&label)))
                }
            }
            PredKind::ObjectProperty => {
                if p.name == "has_state" || p.name == "at_frame" {
                    return None;
                }
                Some(format!("{} {} {}", arg(0), verb_phrase(&label), arg(1)))
            }
            PredKind::DataProperty => {
                let v = a.args.get(1).and_then(var_of);
                if v.is_some_and(|v| self.values.contains_key(&v)) {
                    return None;
                }
                match &a.args[1] {
                    Term::Const(Value::Num(x)) => Some(format!(
                        "{}'s {label} is {}",
                        arg(0),
                        number(*x, p.unit.as_deref())
                    )),
                    _ => Some(format!("{}'s {label} is {}", arg(0), arg(1))),
                }
            }
        }
    }

    fn builtin(&self, b: &Builtin) -> Option<String> {
        match b {
            Builtin::Compare { op, lhs, rhs, .. } => {
                let unit = self.unit_of(lhs).or(self.unit_of(rhs));
                let word = match op {
                    CmpOp::Lt => "is under",
                    CmpOp::Le => "is at most",
                    CmpOp::Gt => "is over",
                    CmpOp::Ge => "is at least",
                    CmpOp::Eq => "equals",
                    CmpOp::Ne => "is not",
                };
                Some(format!(
                    "{} {word} {}",
                    self.term(lhs, unit),
                    self.term(rhs, unit)
                ))
            }
            Builtin::Arith { out, .. } => {
                let var = &self.rule.vars[out.0 as usize];
                if var.synthetic {
                    None
                } else {
                    Some(format!(
                        "{} = {}",
                        var.name,
                        self.exprs.get(out).cloned().unwrap_or_default()
                    ))
                }
            }
            Builtin::Different(x, y) => Some(format!(
                "{} and {} are different",
                self.term(x, None),
                self.term(y, None)
            )),
            Builtin::Same(x, y) => {
                Some(format!("{} is {}", self.term(x, None), self.term(y, None)))
            }
        }
    }

    fn antecedent(&self) -> String {
        let clauses: Vec<String> = self
            .rule
            .body
            .iter()
            .filter_map(|b| match b {
                BodyAtom::Atom(a) => self.atom(a),
                BodyAtom::Builtin(bi) => self.builtin(bi),
            })
            .collect();
        join(&clauses)
    }
}

fn builtin_inputs(b: &Builtin) -> Vec<VarId> {
    match b {
        Builtin::Compare { lhs, rhs, .. } => [lhs, rhs].into_iter().filter_map(var_of).collect(),
        Builtin::Arith { args, .. } => args.iter().filter_map(var_of).collect(),
        Builtin::Different(x, y) | Builtin::Same(x, y) => {
            [x, y].into_iter().filter_map(var_of).collect()
        }
    }
}

fn with_article(label: &str) -> String {
    let article = if label.starts_with(['a', 'e', 'i', 'o', 'u', 'A', 'E', 'I', 'O', 'U']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {label}")
}

/// Event labels are participles ("stopped", "hard braking") or nouns ("cut-in").
fn state_phrase(label: &str) -> String {
    if label
        .split(' ')
        .any(|w| w.ends_with("ing") || w.ends_with("ed"))
    {
        format!("is {label}")
    } else {
        format!("shows {}", with_article(label))
    }
}

/// Property labels are verb phrases ("poses risk to", "precedes") or relational nouns
/// ("lead of", "ahead in lane of"), which read with "is".
fn verb_phrase(label: &str) -> String {
    let first = label.split(' ').next().unwrap_or(label);
    if first == "is" || first == "has" || (first.ends_with('s') && !first.ends_with("ss")) {
        label.to_string()
    } else {
        format!("is {label}")
    }
}

/// The generated files of the descriptions folder.
pub fn render_descriptions(descriptions: &[RuleDescription]) -> Vec<DescriptionFile> {
    let json =
        serde_json::to_string_pretty(descriptions).expect("descriptions are plain data") + "\n";
    vec![
        DescriptionFile {
            name: "rules.json",
            text: json,
        },
        DescriptionFile {
            name: "rules.md",
            text: markdown(descriptions),
        },
    ]
}

fn markdown(descriptions: &[RuleDescription]) -> String {
    let mut out = String::from(
        "# DRKG rule descriptions\n\nGenerated from `rules-src/` by `drklc build`; do not edit \
         (`drklc check` reports this file when it is stale).\n",
    );
    let mut module: Option<&Option<String>> = None;
    for d in descriptions {
        if module != Some(&d.module) {
            module = Some(&d.module);
            out.push_str(&format!(
                "\n## Module `{}`\n",
                d.module.as_deref().unwrap_or("(none)")
            ));
        }
        out.push_str(&format!("\n### `{}` ({} rule)\n\n", d.id, d.kind));
        if let Some(doc) = &d.doc {
            out.push_str(&format!("{doc}\n\n"));
        }
        if let Some(t) = &d.risk_type {
            out.push_str(&format!(
                "- **Risk type:** {} (`{t}`)\n",
                d.risk_type_label.as_deref().unwrap_or(t)
            ));
        }
        if let Some(c) = &d.category {
            out.push_str(&format!(
                "- **Category:** {} (`{c}`)\n",
                d.category_label.as_deref().unwrap_or(c)
            ));
        }
        if let Some(t) = &d.template {
            out.push_str(&format!("- **Description:** “{t}”\n"));
        }
        out.push_str(&format!(
            "- **If** {}\n- **then** {}\n",
            d.antecedent, d.conclusion
        ));
    }
    out
}

/// The files of `dir` that are missing or differ from `files` (`drklc check` reports each as
/// an E0903, "run `drklc build`").
pub fn stale_descriptions(dir: &Path, files: &[DescriptionFile]) -> Vec<StaleFile> {
    files
        .iter()
        .filter_map(|f| {
            let path = dir.join(f.name);
            match std::fs::read_to_string(&path) {
                Ok(text) if same_text(&text, &f.text) => None,
                Ok(_) => Some(StaleFile {
                    path,
                    problem: Staleness::Differs,
                }),
                Err(_) => Some(StaleFile {
                    path,
                    problem: Staleness::Missing,
                }),
            }
        })
        .collect()
}

/// Whether a checked-in description file says what the rules generate. Its line endings do
/// not count: a checkout with CRLF line endings (git's `autocrlf` on Windows) holds the same
/// descriptions, which `drklc build` writes with `\n`.
pub fn same_text(checked_in: &str, generated: &str) -> bool {
    checked_in == generated || checked_in.replace("\r\n", "\n") == generated
}

/// Write the files into `dir` (created if missing).
pub fn write_descriptions(dir: &Path, files: &[DescriptionFile]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for f in files {
        std::fs::write(dir.join(f.name), &f.text)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checked_in_files_compare_without_their_line_endings() {
        let generated = "# Rules\n\n- a\n";
        assert!(same_text(generated, generated));
        assert!(same_text("# Rules\r\n\r\n- a\r\n", generated));
        assert!(!same_text("# Rules\r\n\r\n- b\r\n", generated));
        assert!(!same_text("# Rules\n\n- a", generated));
    }

    #[test]
    fn numbers_keep_at_most_two_decimals() {
        assert_eq!(number(2.0, Some("s")), "2 s");
        assert_eq!(number(13.888_888, Some("m/s")), "13.89 m/s");
        assert_eq!(number(-4.5, None), "-4.5");
        assert_eq!(number(-0.001, None), "0");
    }

    #[test]
    fn names_without_labels_read_as_words() {
        assert_eq!(words_of("HardBraking"), "hard braking");
        assert_eq!(words_of("gap_to_lead"), "gap to lead");
    }

    #[test]
    fn phrases_follow_the_label() {
        assert_eq!(state_phrase("hard braking"), "is hard braking");
        assert_eq!(state_phrase("stopped"), "is stopped");
        assert_eq!(state_phrase("cut-in"), "shows a cut-in");
        assert_eq!(verb_phrase("poses risk to"), "poses risk to");
        assert_eq!(verb_phrase("lead of"), "is lead of");
        assert_eq!(verb_phrase("has visible cause"), "has visible cause");
        assert_eq!(verb_phrase("crossing path of"), "is crossing path of");
    }
}
