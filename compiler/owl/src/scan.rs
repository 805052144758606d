//! A small scanner for OWL 2 functional syntax that finds where each top-level item sits.
//!
//! horned-owl parses a whole document into a set of components without spans. The compiler
//! needs byte locations (go-to-definition, diagnostics) and declaration order, so this
//! scanner splits a document into its prefix declarations, the ontology header and the
//! byte range of every item inside `Ontology( ... )`. Each item is then parsed by horned-owl
//! on its own, which ties every component to its text.

/// A `Prefix(name:=<iri>)` declaration.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PrefixDecl {
    pub name: String,
    pub iri: String,
    pub start: usize,
    pub end: usize,
}

/// The scanned outline of one functional-syntax document.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Outline {
    pub prefixes: Vec<PrefixDecl>,
    /// The ontology IRI as written (`<...>` or a prefixed name), if any.
    pub ontology_iri: Option<String>,
    /// Byte range of the `Ontology(` keyword through its closing parenthesis.
    pub ontology_span: (usize, usize),
    /// Byte ranges of the items inside the ontology (imports, annotations, axioms).
    pub items: Vec<(usize, usize)>,
}

/// A scanning error: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanError {
    pub start: usize,
    pub end: usize,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Tok {
    Ident,
    Open,
    Close,
    /// `<...>`
    FullIri,
    /// `"..."` (with an optional `^^type` or `@lang` lexed as further tokens)
    Str,
    /// Anything else without spaces: prefixed names, `^^`, `@en`, `:=`, numbers.
    Other,
}

fn lex(text: &str) -> Result<Vec<(Tok, usize, usize)>, ScanError> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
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
                let start = i;
                while i < bytes.len() && bytes[i] != b'>' {
                    if bytes[i] == b'\n' {
                        return Err(ScanError {
                            start,
                            end: i,
                            message: "unterminated IRI: `<` without a closing `>` on the same line"
                                .into(),
                        });
                    }
                    i += 1;
                }
                if i == bytes.len() {
                    return Err(ScanError {
                        start,
                        end: i,
                        message: "unterminated IRI: `<` without a closing `>`".into(),
                    });
                }
                i += 1;
                out.push((Tok::FullIri, start, i));
            }
            b'"' => {
                let start = i;
                i += 1;
                loop {
                    if i >= bytes.len() {
                        return Err(ScanError {
                            start,
                            end: bytes.len(),
                            message: "unterminated string literal: add the closing `\"`".into(),
                        });
                    }
                    match bytes[i] {
                        b'\\' => i += 2,
                        b'"' => {
                            i += 1;
                            break;
                        }
                        _ => i += 1,
                    }
                }
                out.push((Tok::Str, start, i.min(bytes.len())));
            }
            _ => {
                let start = i;
                while i < bytes.len() && !b" \t\n\r()<\"#".contains(&bytes[i]) {
                    i += 1;
                }
                // `^^<iri>` and `^^xsd:double` follow literals; keep the word itself.
                let word = &text[start..i];
                let is_ident = word.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
                    && word.bytes().next().is_some_and(|b| b.is_ascii_alphabetic());
                out.push((if is_ident { Tok::Ident } else { Tok::Other }, start, i));
            }
        }
    }
    Ok(out)
}

/// Scan a document into its outline.
pub fn scan(text: &str) -> Result<Outline, ScanError> {
    let toks = lex(text)?;
    let mut outline = Outline::default();
    let mut k = 0;
    let word = |k: usize| -> &str { &text[toks[k].1..toks[k].2] };

    // Prefix declarations.
    while k < toks.len() && toks[k].0 == Tok::Ident && word(k) == "Prefix" {
        let start = toks[k].1;
        let close = matching_close(&toks, k + 1, text)?;
        let inner = &text[toks[k + 1].2..toks[close].1];
        let (name, iri) = parse_prefix(inner).ok_or_else(|| ScanError {
            start,
            end: toks[close].2,
            message: "malformed prefix declaration: write `Prefix(name:=<http://...#>)`".into(),
        })?;
        outline.prefixes.push(PrefixDecl {
            name,
            iri,
            start,
            end: toks[close].2,
        });
        k = close + 1;
    }

    if k >= toks.len() || toks[k].0 != Tok::Ident || word(k) != "Ontology" {
        let (start, end) = toks
            .get(k)
            .map(|t| (t.1, t.2))
            .unwrap_or((text.len(), text.len()));
        return Err(ScanError {
            start,
            end,
            message: "expected `Ontology(` after the prefix declarations".into(),
        });
    }
    let ont_start = toks[k].1;
    if toks.get(k + 1).map(|t| &t.0) != Some(&Tok::Open) {
        return Err(ScanError {
            start: toks[k].1,
            end: toks[k].2,
            message: "expected `(` after `Ontology`".into(),
        });
    }
    let ont_close = matching_close(&toks, k + 1, text)?;
    let mut j = k + 2;
    // Ontology IRI and version IRI: the tokens before the first item.
    let mut header_iris = 0;
    while j < ont_close && matches!(toks[j].0, Tok::FullIri | Tok::Other) {
        if header_iris == 0 {
            outline.ontology_iri = Some(word(j).to_string());
        }
        header_iris += 1;
        j += 1;
    }
    while j < ont_close {
        if toks[j].0 != Tok::Ident || toks.get(j + 1).map(|t| &t.0) != Some(&Tok::Open) {
            return Err(ScanError {
                start: toks[j].1,
                end: toks[j].2,
                message: format!(
                    "expected an axiom such as `SubClassOf(...)`, found `{}`",
                    word(j)
                ),
            });
        }
        let close = matching_close(&toks, j + 1, text)?;
        outline.items.push((toks[j].1, toks[close].2));
        j = close + 1;
    }
    outline.ontology_span = (ont_start, toks[ont_close].2);
    if let Some(t) = toks.get(ont_close + 1) {
        return Err(ScanError {
            start: t.1,
            end: t.2,
            message: "unexpected text after the ontology's closing `)`".into(),
        });
    }
    Ok(outline)
}

/// Index of the `)` matching the `(` at `open`.
fn matching_close(
    toks: &[(Tok, usize, usize)],
    open: usize,
    text: &str,
) -> Result<usize, ScanError> {
    let mut depth = 0usize;
    for (i, t) in toks.iter().enumerate().skip(open) {
        match t.0 {
            Tok::Open => depth += 1,
            Tok::Close => {
                depth -= 1;
                if depth == 0 {
                    return Ok(i);
                }
            }
            _ => {}
        }
    }
    let start = toks.get(open).map(|t| t.1).unwrap_or(text.len());
    Err(ScanError {
        start,
        end: start + 1,
        message: "unbalanced parentheses: this `(` is never closed".into(),
    })
}

fn parse_prefix(inner: &str) -> Option<(String, String)> {
    let (name, rest) = inner.split_once(":=")?;
    let iri = rest.trim().strip_prefix('<')?.strip_suffix('>')?;
    Some((name.trim().to_string(), iri.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outlines_items_with_exact_spans() {
        let text = "Prefix(:=<http://x#>)\n# c (\nOntology(<http://x>\n  Declaration(Class(:A))\n  SubClassOf(:A \"(\")\n)\n";
        let o = scan(text).unwrap();
        assert_eq!(o.prefixes[0].name, "");
        assert_eq!(o.prefixes[0].iri, "http://x#");
        assert_eq!(o.ontology_iri.as_deref(), Some("<http://x>"));
        let items: Vec<&str> = o.items.iter().map(|&(s, e)| &text[s..e]).collect();
        assert_eq!(
            items,
            vec!["Declaration(Class(:A))", "SubClassOf(:A \"(\")"]
        );
    }

    #[test]
    fn reports_an_unclosed_parenthesis() {
        let text = "Ontology(<http://x>\n  Declaration(Class(:A)\n";
        let e = scan(text).unwrap_err();
        assert!(e.message.contains("never closed"), "{e:?}");
        assert_eq!(&text[e.start..e.end], "(");
    }
}
