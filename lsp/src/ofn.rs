//! The names written in an OWL 2 functional-syntax (`.ofn`) text, each with the IRI it
//! stands for, for hover, references, highlights and renames inside ontology files.
//!
//! A name is written either abbreviated, `drkg:HardBraking` (or `:HardBraking` with the empty
//! prefix), expanded with the file's own `Prefix(...)` declarations, or as a full IRI,
//! `<https://w3id.org/drkl/drkg#HardBraking>`. The term a DRKL rule names is the IRI's local
//! name (after `#`, else after the last `/`), as the compiler's ontology loader reads it.
//! Comments (`# ...`) and string literals are skipped, so a name mentioned in an
//! `rdfs:comment` is never taken for a use of the term.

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
pub fn local_name(iri: &str) -> &str {
    match iri.rfind('#') {
        Some(i) => &iri[i + 1..],
        None => iri.rsplit('/').next().unwrap_or(iri),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tok {
    Open,
    Close,
    Iri,
    Str,
    Word,
}

fn lex(text: &str) -> Vec<(Tok, usize, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        match bytes[i] {
            b' ' | b'\t' | b'\n' | b'\r' => i += 1,
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            b'(' => {
                out.push((Tok::Open, i, i + 1));
                i += 1;
            }
            b')' => {
                out.push((Tok::Close, i, i + 1));
                i += 1;
            }
            b'<' => {
                while i < bytes.len() && bytes[i] != b'>' && bytes[i] != b'\n' {
                    i += 1;
                }
                if bytes.get(i) == Some(&b'>') {
                    i += 1;
                    out.push((Tok::Iri, start, i));
                }
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(bytes.len());
                out.push((Tok::Str, start, i));
            }
            _ => {
                while i < bytes.len()
                    && !matches!(
                        bytes[i],
                        b' ' | b'\t' | b'\n' | b'\r' | b'(' | b')' | b'"' | b'<'
                    )
                {
                    i += 1;
                }
                out.push((Tok::Word, start, i));
            }
        }
    }
    out
}

/// Every IRI written in `text`, in order. Prefix declarations themselves are not mentions.
pub fn mentions(text: &str) -> Vec<Mention> {
    let toks = lex(text);
    let mut prefixes: std::collections::HashMap<&str, String> = std::collections::HashMap::new();
    let mut out = Vec::new();
    let mut k = 0;
    while k < toks.len() {
        let (tok, start, end) = toks[k];
        let word = &text[start..end];
        // `Prefix(name:=<iri>)`
        if tok == Tok::Word && word.ends_with(":=") {
            if let Some(&(Tok::Iri, s, e)) = toks.get(k + 1) {
                prefixes.insert(&word[..word.len() - 2], text[s + 1..e - 1].to_string());
                k += 2;
                continue;
            }
        }
        // `Declaration(Class(NAME))`: the name is declared.
        let declaration = k >= 4
            && toks[k - 1].0 == Tok::Open
            && toks[k - 2].0 == Tok::Word
            && toks[k - 3].0 == Tok::Open
            && &text[toks[k - 4].1..toks[k - 4].2] == "Declaration";
        let mention = match tok {
            Tok::Iri => {
                let iri = text[start + 1..end - 1].to_string();
                let n = local_name(&iri).len();
                Some(Mention {
                    name: Some((end - 1 - n, end - 1)),
                    iri,
                    token: (start, end),
                    declaration,
                })
            }
            Tok::Word => {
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
            _ => None,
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
}
