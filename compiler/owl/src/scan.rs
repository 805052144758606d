//! A small scanner for OWL 2 functional syntax that finds where each top-level item sits.
//!
//! horned-owl parses a whole document into a set of components without spans. The compiler
//! needs byte locations (go-to-definition, diagnostics) and declaration order, so this
//! scanner splits a document into its prefix declarations, the ontology header and the
//! byte range of every item inside `Ontology( ... )`. Each item is then parsed by horned-owl
//! on its own, which ties every component to its text.
//!
//! The same token rules serve editors through [`lex_tolerant`], which never fails: the
//! language server finds the names in an `.ofn` buffer while it is being typed.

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

/// What a token of functional syntax is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TokenKind {
    /// A keyword-like word: ASCII letters, digits and `_`, starting with a letter
    /// (`Ontology`, `SubClassOf`).
    Ident,
    Open,
    Close,
    /// `<...>`
    FullIri,
    /// `"..."` (with an optional `^^type` or `@lang` lexed as further tokens)
    Str,
    /// Anything else without spaces: prefixed names, `^^xsd:double`, `@en`, `name:=`, numbers.
    Other,
}

/// One token and its bytes in the text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Token {
    pub kind: TokenKind,
    pub start: usize,
    pub end: usize,
}

/// The tokens of a text and what was malformed in it, in text order.
struct Lexed {
    tokens: Vec<Token>,
    problems: Vec<ScanError>,
}

/// The one set of token rules. Malformed text is recorded as a problem and lexing goes on:
/// an IRI without its `>` on the same line yields no token and lexing resumes at the line
/// break; a string without its closing `"` runs to the end of the text.
fn lex(text: &str) -> Lexed {
    let bytes = text.as_bytes();
    let mut tokens = Vec::new();
    let mut problems = Vec::new();
    let mut push = |kind, start, end| tokens.push(Token { kind, start, end });
    // A byte-order mark (Windows editors save UTF-8 with one) is not text: the document
    // starts after it, and offsets stay those of the text as given.
    let mut i = if text.starts_with('\u{FEFF}') { 3 } else { 0 };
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
                i += 1;
                push(TokenKind::Open, start, i);
            }
            b')' => {
                i += 1;
                push(TokenKind::Close, start, i);
            }
            b'<' => {
                while i < bytes.len() && bytes[i] != b'>' && bytes[i] != b'\n' {
                    i += 1;
                }
                if i < bytes.len() && bytes[i] == b'>' {
                    i += 1;
                    push(TokenKind::FullIri, start, i);
                } else {
                    let message = if i < bytes.len() {
                        "unterminated IRI: `<` without a closing `>` on the same line"
                    } else {
                        "unterminated IRI: `<` without a closing `>`"
                    };
                    problems.push(ScanError {
                        start,
                        end: i,
                        message: message.into(),
                    });
                }
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                if i < bytes.len() {
                    i += 1;
                } else {
                    // An escape just before the end may have stepped past it.
                    i = bytes.len();
                    problems.push(ScanError {
                        start,
                        end: i,
                        message: "unterminated string literal: add the closing `\"`".into(),
                    });
                }
                push(TokenKind::Str, start, i);
            }
            _ => {
                while i < bytes.len() && !b" \t\n\r()<\"#".contains(&bytes[i]) {
                    i += 1;
                }
                let word = &text[start..i];
                let is_ident = word.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
                    && word.bytes().next().is_some_and(|b| b.is_ascii_alphabetic());
                let kind = if is_ident {
                    TokenKind::Ident
                } else {
                    TokenKind::Other
                };
                push(kind, start, i);
            }
        }
    }
    Lexed { tokens, problems }
}

/// The tokens of a text that may be malformed (an editor's unsaved buffer): never fails.
/// The rules are [`scan`]'s; where [`scan`] would report an unterminated IRI, no token is
/// made and lexing resumes at the line break, and an unterminated string runs to the end.
/// Comments yield no tokens. Every other byte belongs to some token (a stray byte is part
/// of an [`TokenKind::Other`] word), so nothing is skipped silently.
pub fn lex_tolerant(text: &str) -> Vec<Token> {
    lex(text).tokens
}

/// The tokens of a well-formed text, or its first malformed token.
fn lex_strict(text: &str) -> Result<Vec<Token>, ScanError> {
    let Lexed { tokens, problems } = lex(text);
    match problems.into_iter().next() {
        Some(problem) => Err(problem),
        None => Ok(tokens),
    }
}

/// Scan a document into its outline.
pub fn scan(text: &str) -> Result<Outline, ScanError> {
    let toks = lex_strict(text)?;
    let mut outline = Outline::default();
    let mut k = 0;
    let word = |k: usize| -> &str { &text[toks[k].start..toks[k].end] };

    // Prefix declarations.
    while k < toks.len() && toks[k].kind == TokenKind::Ident && word(k) == "Prefix" {
        let start = toks[k].start;
        if toks.get(k + 1).map(|t| t.kind) != Some(TokenKind::Open) {
            return Err(ScanError {
                start,
                end: toks[k].end,
                message: "expected `(` after `Prefix`".into(),
            });
        }
        let close = matching_close(&toks, k + 1, text)?;
        let inner = &text[toks[k + 1].end..toks[close].start];
        let (name, iri) = parse_prefix(inner).ok_or_else(|| ScanError {
            start,
            end: toks[close].end,
            message: "malformed prefix declaration: write `Prefix(name:=<http://...#>)`".into(),
        })?;
        outline.prefixes.push(PrefixDecl {
            name,
            iri,
            start,
            end: toks[close].end,
        });
        k = close + 1;
    }

    if k >= toks.len() || toks[k].kind != TokenKind::Ident || word(k) != "Ontology" {
        let (start, end) = toks
            .get(k)
            .map(|t| (t.start, t.end))
            .unwrap_or((text.len(), text.len()));
        return Err(ScanError {
            start,
            end,
            message: "expected `Ontology(` after the prefix declarations".into(),
        });
    }
    let ont_start = toks[k].start;
    if toks.get(k + 1).map(|t| t.kind) != Some(TokenKind::Open) {
        return Err(ScanError {
            start: toks[k].start,
            end: toks[k].end,
            message: "expected `(` after `Ontology`".into(),
        });
    }
    let ont_close = matching_close(&toks, k + 1, text)?;
    let mut j = k + 2;
    // Ontology IRI and version IRI: the tokens before the first item.
    let mut header_iris = 0;
    while j < ont_close && matches!(toks[j].kind, TokenKind::FullIri | TokenKind::Other) {
        if header_iris == 0 {
            outline.ontology_iri = Some(word(j).to_string());
        }
        header_iris += 1;
        j += 1;
    }
    while j < ont_close {
        if toks[j].kind != TokenKind::Ident
            || toks.get(j + 1).map(|t| t.kind) != Some(TokenKind::Open)
        {
            return Err(ScanError {
                start: toks[j].start,
                end: toks[j].end,
                message: format!(
                    "expected an axiom such as `SubClassOf(...)`, found `{}`",
                    word(j)
                ),
            });
        }
        let close = matching_close(&toks, j + 1, text)?;
        outline.items.push((toks[j].start, toks[close].end));
        j = close + 1;
    }
    outline.ontology_span = (ont_start, toks[ont_close].end);
    if let Some(t) = toks.get(ont_close + 1) {
        return Err(ScanError {
            start: t.start,
            end: t.end,
            message: "unexpected text after the ontology's closing `)`".into(),
        });
    }
    Ok(outline)
}

/// Index of the `)` matching the `(` at `open` (callers check that one is there).
fn matching_close(toks: &[Token], open: usize, text: &str) -> Result<usize, ScanError> {
    let mut depth = 0usize;
    for (i, t) in toks.iter().enumerate().skip(open) {
        match t.kind {
            TokenKind::Open => depth += 1,
            TokenKind::Close => {
                depth = depth.saturating_sub(1);
                if depth == 0 {
                    return Ok(i);
                }
            }
            _ => {}
        }
    }
    let start = toks.get(open).map(|t| t.start).unwrap_or(text.len());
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

    fn words(text: &str) -> Vec<(TokenKind, &str)> {
        lex_tolerant(text)
            .into_iter()
            .map(|t| (t.kind, &text[t.start..t.end]))
            .collect()
    }

    #[test]
    fn both_modes_lex_well_formed_text_alike() {
        use TokenKind::*;
        let text = "Prefix(:=<http://x#>) # c\nOntology(<http://x>\n  AnnotationAssertion(rdfs:label :A \"a \\\" (b)\"@en)\n  DataPropertyRange(:p xsd:double))";
        assert_eq!(lex_strict(text).unwrap(), lex_tolerant(text));
        assert_eq!(
            words(text)[..6],
            [
                (Ident, "Prefix"),
                (Open, "("),
                (Other, ":="),
                (FullIri, "<http://x#>"),
                (Close, ")"),
                (Ident, "Ontology"),
            ]
        );
        assert!(words(text).contains(&(Str, "\"a \\\" (b)\"")));
        assert!(words(text).contains(&(Other, "@en")));
        assert!(words(text).contains(&(Other, "xsd:double")));
    }

    #[test]
    fn an_unterminated_iri_is_dropped_up_to_its_line_break() {
        use TokenKind::*;
        let text = "Declaration(Class(<http://x#A)\nDeclaration(Class(:B))";
        let e = scan(text).unwrap_err();
        assert!(e.message.contains("on the same line"), "{e:?}");
        assert_eq!(&text[e.start..e.end], "<http://x#A)");
        let toks = words(text);
        assert!(!toks.iter().any(|&(k, _)| k == FullIri), "{toks:?}");
        assert_eq!(
            toks[4..],
            [
                (Ident, "Declaration"),
                (Open, "("),
                (Ident, "Class"),
                (Open, "("),
                (Other, ":B"),
                (Close, ")"),
                (Close, ")")
            ]
        );
        // At the end of the text.
        assert_eq!(words("(:A <http://x"), [(Open, "("), (Other, ":A")]);
    }

    #[test]
    fn an_unterminated_string_runs_to_the_end() {
        let text = "Ontology(:A \"open (\n:B)";
        let e = scan(text).unwrap_err();
        assert!(e.message.contains("unterminated string"), "{e:?}");
        assert_eq!(words(text).last(), Some(&(TokenKind::Str, "\"open (\n:B)")));
        // An escape as the very last byte does not step past the text.
        let toks = lex_tolerant("\"a\\");
        assert_eq!((toks[0].start, toks[0].end), (0, 3));
    }

    #[test]
    fn stray_bytes_are_words_and_malformed_outlines_are_errors() {
        use TokenKind::*;
        assert_eq!(
            words("> \u{1} é:x ))"),
            [
                (Other, ">"),
                (Other, "\u{1}"),
                (Other, "é:x"),
                (Close, ")"),
                (Close, ")")
            ]
        );
        for text in [
            "Prefix)",
            "Prefix",
            "Ontology)",
            "Ontology(:A))",
            ")",
            "Prefix(:=)Ontology()",
        ] {
            assert!(scan(text).is_err(), "{text:?}");
        }
    }

    /// Every cut of a real document (an editor's buffer mid-typing) lexes, with tokens in
    /// order, inside the text and on character boundaries.
    #[test]
    fn tolerant_lexing_never_fails_on_a_cut_document() {
        let text = "Prefix(drkg:=<https://w3id.org/drkl/drkg#>)\nOntology(<https://w3id.org/drkl/x>\n# é comment\nAnnotationAssertion(rdfs:comment drkg:A \"é \\\" ü\"@en)\nDataPropertyAssertion(drkg:p drkg:a \"1.5\"^^xsd:double)\n)\n";
        for cut in (0..=text.len()).filter(|&i| text.is_char_boundary(i)) {
            let part = &text[..cut];
            let toks = lex_tolerant(part);
            let mut last = 0;
            for t in &toks {
                assert!(
                    last <= t.start && t.start < t.end && t.end <= part.len(),
                    "{part:?}: {t:?}"
                );
                assert!(part.is_char_boundary(t.start) && part.is_char_boundary(t.end));
                last = t.end;
            }
            let _ = scan(part);
        }
    }
}
