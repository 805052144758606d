//! The names written in an OWL 2 functional-syntax (`.ofn`) text, each with the IRI it
//! stands for, for hover, references, highlights and renames inside ontology files.
//!
//! A name is written either abbreviated, `drkg:HardBraking` (or `:HardBraking` with the empty
//! prefix), expanded with the file's own `Prefix(...)` declarations, or as a full IRI,
//! `<https://w3id.org/drkl/drkg#HardBraking>`. The term a DRKL rule names is the IRI's local
//! name (after `#`, else after the last `/`), as the compiler's ontology loader reads it.
//! Comments (`# ...`) and string literals are skipped, so a name mentioned in an
//! `rdfs:comment` is never taken for a use of the term.
//!
//! The tokens are the compiler's ([`drklc::ofn::lex_tolerant`]): the same rules that
//! load the ontology, in the mode that never fails, since a buffer is often malformed while
//! it is typed (an unterminated IRI yields no token, an unterminated string runs to the end).

use drklc::ofn::{lex_tolerant, Token, TokenKind};
use std::collections::HashMap;

/// One IRI written in the text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mention {
    /// The IRI, expanded.
    pub iri: String,
    /// The whole token as written (`drkg:HardBraking`, `<...#HardBraking>`).
    pub token: (usize, usize),
    /// The bytes of the IRI's local name in the token, when the token spells all of it
    /// (a prefix whose IRI holds part of the local name leaves `None`).
    pub name: Option<(usize, usize)>,
    /// Whether the mention is the subject of a `Declaration(...)` axiom.
    pub declaration: bool,
}

impl Mention {
    /// The IRI's local name.
    pub fn local_name(&self) -> &str {
        local_name(&self.iri)
    }

    /// The IRI's namespace: everything before the local name.
    pub fn namespace(&self) -> &str {
        &self.iri[..self.iri.len() - self.local_name().len()]
    }
}

/// The local name of an IRI, as the compiler's loader takes it: after `#`, else after the
/// last `/`.
pub use drklc::ofn::local_name;

/// A word: a keyword such as `Class`, or a name such as `drkg:Car` or `name:=`.
fn is_word(kind: TokenKind) -> bool {
    matches!(kind, TokenKind::Ident | TokenKind::Other)
}

/// Every IRI written in `text`, in order. Prefix declarations themselves are not mentions.
pub fn mentions(text: &str) -> Vec<Mention> {
    let toks = lex_tolerant(text);
    let word_of = |t: &Token| &text[t.start..t.end];
    let mut prefixes: HashMap<&str, String> = HashMap::new();
    let mut out = Vec::new();
    let mut k = 0;
    while k < toks.len() {
        let Token { kind, start, end } = toks[k];
        let word = word_of(&toks[k]);
        // `Prefix(name:=<iri>)`
        if is_word(kind) && word.ends_with(":=") {
            if let Some(iri) = toks.get(k + 1).filter(|t| t.kind == TokenKind::FullIri) {
                prefixes.insert(
                    &word[..word.len() - 2],
                    text[iri.start + 1..iri.end - 1].to_string(),
                );
                k += 2;
                continue;
            }
        }
        // `Declaration(Class(NAME))`: the name is declared.
        let declaration = k >= 4
            && toks[k - 1].kind == TokenKind::Open
            && is_word(toks[k - 2].kind)
            && toks[k - 3].kind == TokenKind::Open
            && word_of(&toks[k - 4]) == "Declaration";
        let mention = match kind {
            TokenKind::FullIri => {
                let iri = text[start + 1..end - 1].to_string();
                let n = local_name(&iri).len();
                Some(Mention {
                    name: Some((end - 1 - n, end - 1)),
                    iri,
                    token: (start, end),
                    declaration,
                })
            }
            TokenKind::Ident | TokenKind::Other => {
                // `^^xsd:double` after a literal: the datatype.
                let skip = if word.starts_with("^^") { 2 } else { 0 };
                let word = &word[skip..];
                let start = start + skip;
                match word.split_once(':') {
                    Some((prefix, local))
                        if !word.starts_with('@')
                            && !local.contains(':')
                            && prefixes.contains_key(prefix) =>
                    {
                        let iri = format!("{}{local}", prefixes[prefix]);
                        let n = local_name(&iri).len();
                        Some(Mention {
                            name: (n <= local.len()).then_some((end - n, end)),
                            iri,
                            token: (start, end),
                            declaration,
                        })
                    }
                    _ => None,
                }
            }
            TokenKind::Open | TokenKind::Close | TokenKind::Str => None,
        };
        out.extend(mention);
        k += 1;
    }
    out
}

/// The mention whose token holds `offset` (its end included).
pub fn mention_at(text: &str, offset: usize) -> Option<Mention> {
    mentions(text)
        .into_iter()
        .find(|m| m.token.0 <= offset && offset <= m.token.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "Prefix(drkg:=<https://w3id.org/drkl/drkg#>)\n\
        Prefix(:=<https://w3id.org/drkl/drkg#>)\n\
        Prefix(ex:=<https://example.org/ns/Hard>)\n\
        Ontology(<https://w3id.org/drkl/x>\n\
        # HardBraking in a comment\n\
        Declaration(Class(drkg:HardBraking))\n\
        SubClassOf(:HardBraking <https://w3id.org/drkl/drkg#Braking>)\n\
        AnnotationAssertion(rdfs:comment drkg:HardBraking \"HardBraking (drkg:HardBraking)\"@en)\n\
        DataPropertyRange(drkg:speed xsd:double)\n\
        Declaration(Class(ex:Braking))\n\
        )\n";

    fn covered<'t>(m: &Mention) -> Option<&'t str> {
        m.name.map(|(s, e)| &TEXT[s..e])
    }

    #[test]
    fn names_in_prefixed_and_full_iris_but_not_in_comments_or_strings() {
        let ms = mentions(TEXT);
        let hard: Vec<&Mention> = ms
            .iter()
            .filter(|m| m.iri == "https://w3id.org/drkl/drkg#HardBraking")
            .collect();
        assert_eq!(hard.len(), 3, "{ms:#?}");
        assert!(hard.iter().all(|m| covered(m) == Some("HardBraking")));
        assert!(hard[0].declaration && !hard[1].declaration && !hard[2].declaration);
        let braking: Vec<&Mention> = ms.iter().filter(|m| m.local_name() == "Braking").collect();
        assert_eq!(
            braking.len(),
            1,
            "the full IRI; ex:Braking is ex's HardBraking"
        );
        assert_eq!(covered(braking[0]), Some("Braking"));
        assert_eq!(braking[0].namespace(), "https://w3id.org/drkl/drkg#");
        // A prefix whose IRI holds part of the local name: the name is not spelt out.
        let split = ms
            .iter()
            .find(|m| m.iri == "https://example.org/ns/HardBraking")
            .unwrap();
        assert_eq!(split.name, None);
        // rdfs: and xsd: are not declared here: not mentions.
        assert!(ms.iter().all(|m| !m.iri.contains("double")));
    }

    const DRKG: &str = "https://w3id.org/drkl/drkg#";

    #[test]
    fn malformed_text_keeps_the_mentions_around_it() {
        // An IRI without its `>`: that line's tail is lost, the next line's names are not.
        let text = "Prefix(drkg:=<https://w3id.org/drkl/drkg#>)\n\
            Declaration(Class(<https://w3id.org/drkl/drkg#Open drkg:Lost))\n\
            SubClassOf(drkg:Kept drkg:Braking)\n\
            \u{1}>)) é drkg:AfterStray";
        let iris: Vec<String> = mentions(text).into_iter().map(|m| m.iri).collect();
        let local: Vec<&str> = iris.iter().map(|i| local_name(i)).collect();
        assert_eq!(local, ["Kept", "Braking", "AfterStray"], "{iris:?}");
        assert!(iris.iter().all(|i| i.starts_with(DRKG)));

        // A string without its closing quote runs to the end: nothing after it is a name.
        let text = "Prefix(drkg:=<https://w3id.org/drkl/drkg#>)\n\
            AnnotationAssertion(rdfs:comment drkg:A \"open\n\
            SubClassOf(drkg:B drkg:C)";
        let local: Vec<String> = mentions(text)
            .iter()
            .map(|m| m.local_name().to_string())
            .collect();
        assert_eq!(local, ["A"]);
    }

    /// Every cut of a document (a buffer mid-typing), and every offset in it, answers
    /// without a panic, with spans inside the text.
    #[test]
    fn every_cut_of_a_document_answers() {
        for cut in (0..=TEXT.len()).filter(|&i| TEXT.is_char_boundary(i)) {
            let part = &TEXT[..cut];
            for m in mentions(part) {
                assert!(
                    m.token.0 <= m.token.1 && m.token.1 <= part.len(),
                    "{part:?}"
                );
                if let Some((s, e)) = m.name {
                    assert!(
                        m.token.0 <= s && s <= e && e <= m.token.1,
                        "{part:?}: {m:?}"
                    );
                }
            }
            for offset in [0, cut / 2, cut] {
                let _ = mention_at(part, offset);
            }
        }
    }
}
