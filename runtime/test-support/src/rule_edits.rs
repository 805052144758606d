//! Rule-level edits of DSL text that a safety engineer might make: a threshold set to an
//! extreme, a comparison turned round, a condition deleted or repeated. Unlike byte-level
//! damage, most edited rule bases still check clean, so they reach the interpreter and the
//! backends. Shared by `drkl`'s `fuzz_rules` (the interpreter and the `--rules` commands) and
//! `drkl-tests`' `fuzz_backends` (SWRL, descriptions and the generated Rust).
//!
//! Text only: nothing here knows DRKL's types, so the crate still depends on nothing of DRKL.

use proptest::prelude::*;

/// A rule-level edit, at the `at`-th place of its kind in the file (modulo their number).
#[derive(Debug, Clone)]
pub enum RuleEdit {
    Number { at: usize, value: usize },
    Comparison { at: usize, op: usize },
    DeleteCondition { at: usize },
    RepeatCondition { at: usize },
}

/// Values a threshold may be set to: zero, tiny, huge, negative.
pub const NUMBERS: &[&str] = &["0.0", "1e-9", "1e9", "1e300", "0.5", "100.0", "3"];
pub const COMPARISONS: &[&str] = &[">=", "<=", "<", ">", "==", "!="];

/// Byte ranges of the numeric literals of `text` (digits, an optional fraction, outside
/// identifiers).
pub fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if !starts {
            i += 1;
            continue;
        }
        let s = i;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        out.push((s, i));
    }
    out
}

/// Byte ranges of the comparison operators (spaced, as the formatter writes them).
pub fn comparisons(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for op in [" >= ", " <= ", " < ", " > ", " == ", " != "] {
        out.extend(
            text.match_indices(op)
                .map(|(i, m)| (i + 1, i + m.len() - 1)),
        );
    }
    out.sort();
    out
}

/// Byte ranges of the lines that are one condition of a rule body: an atom or comparison
/// on a line of its own.
pub fn conditions(text: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim();
        let is_condition = t.contains('(')
            && !t.starts_with("//")
            && !t.starts_with("expect")
            && !t.contains("=>")
            && !t.contains('{')
            && !t.contains('}')
            && !t.contains('"');
        if is_condition {
            out.push((start, start + line.len()));
        }
        start += line.len();
    }
    out
}

/// `text` with `edit` made (unchanged when the file has no place of the edit's kind).
pub fn apply(text: &str, edit: &RuleEdit) -> String {
    let pick = |places: Vec<(usize, usize)>, at: usize| {
        (!places.is_empty()).then(|| places[at % places.len()])
    };
    let mut s = text.to_string();
    match edit {
        RuleEdit::Number { at, value } => {
            if let Some((a, b)) = pick(numbers(text), *at) {
                s.replace_range(a..b, NUMBERS[value % NUMBERS.len()]);
            }
        }
        RuleEdit::Comparison { at, op } => {
            if let Some((a, b)) = pick(comparisons(text), *at) {
                s.replace_range(a..b, COMPARISONS[op % COMPARISONS.len()]);
            }
        }
        RuleEdit::DeleteCondition { at } => {
            if let Some((a, b)) = pick(conditions(text), *at) {
                s.replace_range(a..b, "");
            }
        }
        RuleEdit::RepeatCondition { at } => {
            if let Some((a, b)) = pick(conditions(text), *at) {
                let line = text[a..b].to_string();
                s.insert_str(b, &line);
            }
        }
    }
    s
}

/// `text` with every edit made in turn.
pub fn apply_all(text: &str, edits: &[RuleEdit]) -> String {
    edits.iter().fold(text.to_string(), |t, e| apply(&t, e))
}

/// Any one rule-level edit.
pub fn rule_edit() -> impl Strategy<Value = RuleEdit> {
    prop_oneof![
        (any::<usize>(), any::<usize>()).prop_map(|(at, value)| RuleEdit::Number { at, value }),
        (any::<usize>(), any::<usize>()).prop_map(|(at, op)| RuleEdit::Comparison { at, op }),
        any::<usize>().prop_map(|at| RuleEdit::DeleteCondition { at }),
        any::<usize>().prop_map(|at| RuleEdit::RepeatCondition { at }),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    const RULE: &str = "rule r {\n    x: Car\n    speed(x) > 3.5\n    f(x, 10)\n} => Fast(x)\n";

    #[test]
    fn edits_land_on_their_kind_of_place() {
        let n = apply(RULE, &RuleEdit::Number { at: 0, value: 3 });
        assert_eq!(n, RULE.replace("3.5", "1e300"));
        let c = apply(RULE, &RuleEdit::Comparison { at: 0, op: 5 });
        assert_eq!(c, RULE.replace(" > ", " != "));
        let d = apply(RULE, &RuleEdit::DeleteCondition { at: 1 });
        assert_eq!(d, RULE.replace("    f(x, 10)\n", ""));
        let r = apply(RULE, &RuleEdit::RepeatCondition { at: 0 });
        assert_eq!(
            r,
            RULE.replace("speed(x) > 3.5\n", "speed(x) > 3.5\n    speed(x) > 3.5\n")
        );
    }

    #[test]
    fn a_file_without_the_place_is_unchanged() {
        let text = "// no rules here\n";
        assert_eq!(apply(text, &RuleEdit::Number { at: 4, value: 0 }), text);
        assert_eq!(apply(text, &RuleEdit::DeleteCondition { at: 4 }), text);
    }
}
