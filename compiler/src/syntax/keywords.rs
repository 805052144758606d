//! The reserved words of DRKL and what an identifier is, for the tools that work on the text
//! beside the parser (the language server's completion, highlighting and rename).
//!
//! `grammar.pest` is the source: its `keyword` rule lists the reserved words and its `ident`
//! rule excludes them. The tests below fail when this module and the grammar disagree.

/// Every reserved word of the grammar, in the order of its `keyword` rule. None of them is an
/// identifier, nor a unit.
pub const KEYWORDS: &[&str] = &[
    "module", "const", "source", "event", "relation", "risk", "rule", "type", "category",
    "describe", "let", "test", "facts", "expect", "not", "by", "true", "false",
];

/// Whether `s` is an identifier of the grammar (`ident`): ASCII letters, digits and `_`, not
/// starting with a digit, and not a keyword.
pub fn is_identifier(s: &str) -> bool {
    s.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !KEYWORDS.contains(&s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::FileId;
    use crate::syntax::parse;
    use std::collections::BTreeSet;

    const GRAMMAR: &str = include_str!("grammar.pest");

    /// The grammar without its comment lines (they quote DRKL text such as `source "..."`).
    fn grammar_code() -> String {
        GRAMMAR
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The string literals of a piece of grammar (escapes left as written), with whether each
    /// is case-insensitive (`^"e"`).
    fn literals(code: &str) -> Vec<(String, bool)> {
        let mut out = Vec::new();
        let mut chars = code.chars();
        let mut prev = ' ';
        while let Some(c) = chars.next() {
            if c == '"' {
                let mut literal = String::new();
                while let Some(c) = chars.next() {
                    match c {
                        '"' => break,
                        '\\' => {
                            literal.push(c);
                            literal.extend(chars.next());
                        }
                        _ => literal.push(c),
                    }
                }
                out.push((literal, prev == '^'));
            }
            prev = c;
        }
        out
    }

    fn is_word(literal: &str) -> bool {
        !literal.is_empty() && literal.chars().all(|c| c.is_ascii_alphabetic())
    }

    /// Whether a `const` item naming its constant `name` parses without a diagnostic.
    fn names_a_constant(name: &str) -> bool {
        parse(FileId(0), &format!("const {name} = 1\n"))
            .diagnostics
            .is_empty()
    }

    #[test]
    fn the_list_is_the_grammars_keyword_rule() {
        let code = grammar_code();
        let start = code
            .find("keyword = @{")
            .expect("grammar has a `keyword` rule");
        let end = start + code[start..].find('}').expect("the rule is closed");
        let words: Vec<String> = literals(&code[start..end])
            .into_iter()
            .map(|(w, _)| w)
            .filter(|w| is_word(w))
            .collect();
        assert_eq!(words, KEYWORDS);
    }

    /// A word the grammar spells out is reserved: otherwise `ident` would also match it, and
    /// a name could read as that syntax. The exponent marker `^"e"` is part of a number.
    #[test]
    fn every_word_the_grammar_spells_out_is_a_keyword() {
        let words: BTreeSet<String> = literals(&grammar_code())
            .into_iter()
            .filter(|(w, insensitive)| !insensitive && is_word(w))
            .map(|(w, _)| w)
            .collect();
        let keywords: BTreeSet<String> = KEYWORDS.iter().map(|k| k.to_string()).collect();
        assert_eq!(words, keywords);
    }

    #[test]
    fn no_keyword_parses_as_a_name_but_a_longer_word_does() {
        for k in KEYWORDS {
            assert!(!names_a_constant(k), "`{k}` was taken as a name");
            assert!(!is_identifier(k), "{k}");
            for longer in [format!("{k}_x"), format!("{k}2"), format!("x{k}")] {
                assert!(names_a_constant(&longer), "`{longer}` was refused");
                assert!(is_identifier(&longer), "{longer}");
            }
        }
    }

    #[test]
    fn is_identifier_agrees_with_the_grammar() {
        let samples = [
            "x",
            "_",
            "_x",
            "x1",
            "ttc_min",
            "HardBraking",
            "Module",
            "TRUE",
            "1x",
            "",
            "x-y",
            "x.y",
            "é",
            "xé",
            "x y",
            "9",
        ];
        for s in samples {
            assert_eq!(is_identifier(s), names_a_constant(s), "`{s}`");
        }
    }
}
