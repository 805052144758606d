//! A light lexical scan of a whole file, done before parsing: it finds the comments (the
//! grammar skips them, the formatter needs them) and the top-level item boundaries, so that
//! the parser can parse items one at a time and recover from a syntax error at the next item.

use super::ast::Span;

#[derive(Debug, Clone, PartialEq)]
pub struct Comment {
    /// From `//` to the end of the line (newline excluded).
    pub span: Span,
    /// `///` doc comment (part of the next item) rather than a plain comment.
    pub doc: bool,
}

#[derive(Debug, Clone, Default)]
pub struct Scan {
    pub comments: Vec<Comment>,
    /// Byte ranges of the top-level items, in order, covering every token of the file.
    pub items: Vec<Span>,
}

const ITEM_KEYWORDS: &[&str] = &["module", "const", "event", "relation", "risk", "test"];

fn is_ident_start(b: u8) -> bool {
    b.is_ascii_alphabetic() || b == b'_'
}

fn is_ident_char(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

/// The next identifier at or after `i`, skipping spaces and tabs only.
fn next_word(bytes: &[u8], mut i: usize) -> &[u8] {
    while i < bytes.len() && (bytes[i] == b' ' || bytes[i] == b'\t') {
        i += 1;
    }
    let start = i;
    while i < bytes.len() && is_ident_char(bytes[i]) {
        i += 1;
    }
    &bytes[start..i]
}

pub fn scan(text: &str) -> Scan {
    let bytes = text.as_bytes();
    let mut out = Scan::default();
    let mut starts: Vec<usize> = Vec::new();
    let mut depth: usize = 0;
    // Start of a run of doc comments at depth 0 that may open the next item.
    let mut pending_doc: Option<usize> = None;
    let mut line_start = 0usize;
    // Any token before the first item start also forms an item (it will not parse).
    let mut first_token: Option<usize> = None;
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'\n' => {
                i += 1;
                line_start = i;
            }
            b' ' | b'\t' | b'\r' => i += 1,
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let start = i;
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                let doc = text[start..].starts_with("///") && !text[start..].starts_with("////");
                out.comments.push(Comment {
                    span: Span::new(start, i),
                    doc,
                });
                // An item's doc comment is the run of `///` lines just above it: a plain
                // comment ends a run, so the lines above it are plain comments too.
                if !doc {
                    pending_doc = None;
                } else if depth == 0 && pending_doc.is_none() {
                    pending_doc = Some(start);
                }
            }
            b'"' => {
                first_token.get_or_insert(i);
                pending_doc = None;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' && bytes[i] != b'\n' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(bytes.len());
            }
            _ if is_ident_start(b) => {
                let start = i;
                while i < bytes.len() && is_ident_char(bytes[i]) {
                    i += 1;
                }
                let word = &text[start..i];
                let at_column_0 = start == line_start;
                let is_item_kw = ITEM_KEYWORDS.contains(&word)
                    && (!matches!(word, "event" | "relation" | "risk")
                        || next_word(bytes, i) == b"rule");
                // A keyword at depth 0 opens an item; at column 0 it does so even inside an
                // unclosed brace, which is how a missing `}` is contained to its own item.
                if is_item_kw && (depth == 0 || at_column_0) {
                    depth = 0;
                    starts.push(pending_doc.unwrap_or(start));
                } else {
                    first_token.get_or_insert(start);
                }
                pending_doc = None;
            }
            _ => {
                first_token.get_or_insert(i);
                pending_doc = None;
                if b == b'{' {
                    depth += 1;
                } else if b == b'}' {
                    depth = depth.saturating_sub(1);
                }
                // Step over one whole UTF-8 character.
                i += 1;
                while i < bytes.len() && (bytes[i] & 0xC0) == 0x80 {
                    i += 1;
                }
            }
        }
    }
    if let Some(ft) = first_token {
        if starts.first().is_none_or(|&s| ft < s) {
            starts.insert(0, ft);
        }
    }
    if starts.is_empty() {
        if let Some(d) = pending_doc {
            starts.push(d);
        }
    }
    for (k, &s) in starts.iter().enumerate() {
        let end = starts.get(k + 1).copied().unwrap_or(text.len());
        out.items.push(Span::new(s, end));
    }
    out
}
