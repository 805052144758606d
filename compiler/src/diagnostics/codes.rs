//! The diagnostic codes of docs/language.md. Long forms live in `explain.rs`.

use super::Severity;
use serde::Serialize;

macro_rules! codes {
    ($($variant:ident = $text:literal, $title:literal;)*) => {
        #[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub enum Code { $($variant,)* }

        impl Code {
            pub const ALL: &'static [Code] = &[$(Code::$variant,)*];

            pub fn as_str(self) -> &'static str {
                match self { $(Code::$variant => $text,)* }
            }

            /// One line: what the code means (the table in docs/language.md).
            pub fn title(self) -> &'static str {
                match self { $(Code::$variant => $title,)* }
            }
        }
    };
}

codes! {
    E0001 = "E0001", "syntax error";
    E0002 = "E0002", "expression nested too deeply";
    E0101 = "E0101", "unknown name";
    E0102 = "E0102", "wrong kind of term";
    E0103 = "E0103", "wrong number of arguments";
    E0104 = "E0104", "unknown unit";
    E0201 = "E0201", "unknown variable";
    E0202 = "E0202", "variable declared twice or never declared with a class";
    E0203 = "E0203", "domain violation";
    E0204 = "E0204", "range violation";
    E0205 = "E0205", "state term and entity mixed up";
    E0301 = "E0301", "unit mismatch";
    E0302 = "E0302", "comparison or arithmetic on a non-number";
    E0401 = "E0401", "head variable not bound in the body";
    E0402 = "E0402", "built-in input not bound";
    E0501 = "E0501", "description placeholder names no rule variable";
    E0601 = "E0601", "risk rule without `poses_risk_to` in its head";
    E0602 = "E0602", "risk rule without a valid `type`";
    E0603 = "E0603", "risk rule without a valid `category`";
    E0604 = "E0604", "risk rule without `describe`";
    E0605 = "E0605", "rule head does not fit the rule's kind";
    E0701 = "E0701", "duplicate name";
    E0702 = "E0702", "a test gives one subject more than one value of a functional data property";
    E0801 = "E0801", "built-in that Pellet cannot evaluate";
    E0901 = "E0901", "ontology axiom outside the supported OWL 2 RL fragment";
    E0902 = "E0902", "ontology file cannot be read or parsed";
    E0903 = "E0903", "stale descriptions";
    E0904 = "E0904", "statistics file cannot be read";
    W0101 = "W0101", "unit-carrying literal in a risk rule body";
    W0102 = "W0102", "unused variable";
    W0103 = "W0103", "risk rule without a doc comment";
    W0104 = "W0104", "rule whose comparisons cannot hold together";
    W0901 = "W0901", "statistics do not match the rule base";
}

impl Code {
    pub fn severity(self) -> Severity {
        if self.as_str().starts_with('W') {
            Severity::Warning
        } else {
            Severity::Error
        }
    }

    /// Parses `E0301` (case-insensitive; `e301` and `301` are accepted too).
    pub fn parse(text: &str) -> Option<Code> {
        let t = text.trim().to_ascii_uppercase();
        if let Some(c) = Code::ALL.iter().find(|c| c.as_str() == t) {
            return Some(*c);
        }
        let digits: String = t.chars().filter(|c| c.is_ascii_digit()).collect();
        let letter = if t.starts_with('W') { 'W' } else { 'E' };
        let padded = format!("{letter}{digits:0>4}");
        Code::ALL.iter().find(|c| c.as_str() == padded).copied()
    }
}

impl Serialize for Code {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
