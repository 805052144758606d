//! A light lexical scan of a whole file, done before parsing: it finds the comments (the
//! grammar skips them, the formatter needs them) and the top-level item boundaries, so that
//! the parser can parse items one at a time and recover from a syntax error at the next item.
//! It also measures each item's parentheses, which the grammar nests on pest's stack.

use super::ast::Span;
use super::parser::MAX_NESTING;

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
    /// The top-level items, in order, covering every token of the file.
    pub items: Vec<ItemText>,
}

/// One top-level item's text, and how deeply its parentheses nest.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ItemText {
    pub span: Span,
    /// The deepest nesting of `(` in the item (comments and strings skipped).
    pub paren_depth: usize,
    /// The groups `( ... )` that open one level past [`MAX_NESTING`], from the `(` to its `)`,
    /// or to the item's end when it is never closed (`closed` false).
    pub too_deep: Vec<DeepGroup>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeepGroup {
    pub span: Span,
    pub closed: bool,
}

/// Parenthesis depth of the item being scanned.
#[derive(Default)]
struct Parens {
    depth: usize,
    max: usize,
    groups: Vec<DeepGroup>,
}

impl Parens {
    fn open(&mut self, at: usize) {
        self.depth += 1;
        self.max = self.max.max(self.depth);
        if self.depth == MAX_NESTING + 1 {
            self.groups.push(DeepGroup {
                span: Span::new(at, at),
                closed: false,
            });
        }
    }

    fn close(&mut self, at: usize) {
        if self.depth == MAX_NESTING + 1 {
            if let Some(g) = self.groups.last_mut() {
                g.span.end = at + 1;
                g.closed = true;
            }
        }
        self.depth = self.depth.saturating_sub(1);
    }

    /// The measurements of an item ending at `end`; the next item starts from zero.
    fn finish(&mut self, end: usize) -> (usize, Vec<DeepGroup>) {
        let mut groups = std::mem::take(&mut self.groups);
        for g in groups.iter_mut().filter(|g| !g.closed) {
            g.span.end = end;
        }
        let max = std::mem::take(&mut self.max);
        self.depth = 0;
        (max, groups)
    }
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
    // The parentheses of the text before each start (the first entry: before the first one).
    let mut parens = Parens::default();
    let mut measured: Vec<(usize, Vec<DeepGroup>)> = Vec::new();
    let mut depth: usize = 0;
    // Start of a run of doc comments at depth 0 that may open the next item.
    let mut pending_doc: Option<usize> = None;
    // Any token before the first item start also forms an item (it will not parse).
    let mut first_token: Option<usize> = None;
    // A byte-order mark (Windows editors save UTF-8 with one) is not text: the file starts
    // after it. Spans stay offsets into the text as given, so an editor's positions hold.
    let mut i = if text.starts_with('\u{FEFF}') { 3 } else { 0 };
    let mut line_start = i;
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
                // A bare `rule` at column 0 is a rule without its kind: an item of its own,
                // so that its error says so instead of running on from the item before.
                let is_item_kw = (ITEM_KEYWORDS.contains(&word)
                    && (!matches!(word, "event" | "relation" | "risk")
                        || next_word(bytes, i) == b"rule"))
                    || (word == "rule" && at_column_0);
                // A keyword at depth 0 opens an item; at column 0 it does so even inside an
                // unclosed brace, which is how a missing `}` is contained to its own item.
                if is_item_kw && (depth == 0 || at_column_0) {
                    depth = 0;
                    let at = pending_doc.unwrap_or(start);
                    measured.push(parens.finish(at));
                    starts.push(at);
                } else {
                    first_token.get_or_insert(start);
                }
                pending_doc = None;
            }
            _ => {
                first_token.get_or_insert(i);
                pending_doc = None;
                match b {
                    b'{' => depth += 1,
                    b'}' => depth = depth.saturating_sub(1),
                    b'(' => parens.open(i),
                    b')' => parens.close(i),
                    _ => {}
                }
                // Step over one whole UTF-8 character.
                i += 1;
                while i < bytes.len() && (bytes[i] & 0xC0) == 0x80 {
                    i += 1;
                }
            }
        }
    }
    measured.push(parens.finish(text.len()));
    // `measured[k]` is the text before `starts[k]` (for k = 0, before the first item), and the
    // last entry the text after the last start. The text before the first start is an item
    // only when it holds a token; otherwise it holds no parentheses either.
    let leading = first_token.filter(|&ft| starts.first().is_none_or(|&s| ft < s));
    match leading {
        Some(ft) => starts.insert(0, ft),
        None => {
            measured.remove(0);
        }
    }
    if starts.is_empty() {
        if let Some(d) = pending_doc {
            starts.push(d);
        }
    }
    let mut measured = measured.into_iter();
    for (k, &s) in starts.iter().enumerate() {
        let end = starts.get(k + 1).copied().unwrap_or(text.len());
        let (paren_depth, too_deep) = measured.next().unwrap_or_default();
        out.items.push(ItemText {
            span: Span::new(s, end),
            paren_depth,
            too_deep,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parens(n: usize) -> String {
        format!("{}x{}", "(".repeat(n), ")".repeat(n))
    }

    /// Each item's parentheses are measured on their own, comments and strings skipped; the
    /// groups past the limit run from their `(` to its `)`.
    #[test]
    fn parentheses_are_measured_per_item() {
        let deep = parens(MAX_NESTING + 2);
        let text = format!(
            "module m\nconst c = 1 source \"((((\"\n// ((((((\nevent rule r {{\n    {deep} < 1\n}} => A(x)\n\
             event rule s {{\n    {} < 1\n}} => A(x)\n",
            parens(MAX_NESTING)
        );
        let s = scan(&text);
        let depths: Vec<usize> = s.items.iter().map(|i| i.paren_depth).collect();
        assert_eq!(depths, [0, 0, MAX_NESTING + 2, MAX_NESTING]);
        let groups: Vec<&str> = s.items[2]
            .too_deep
            .iter()
            .map(|g| &text[g.span.start..g.span.end])
            .collect();
        assert_eq!(groups, ["((x))"]);
        assert!(s.items[2].too_deep[0].closed);
        assert!(s.items[3].too_deep.is_empty());
    }

    /// A group never closed runs to the end of its item, and does not spill into the next.
    #[test]
    fn an_unclosed_group_ends_with_its_item() {
        let text = format!(
            "event rule r {{\n    x < {}\n}} => A(x)\nevent rule s {{\n}} => A(x)\n",
            "(".repeat(MAX_NESTING + 1)
        );
        let s = scan(&text);
        let g = s.items[0].too_deep[0];
        assert!(!g.closed);
        assert_eq!(g.span.end, s.items[0].span.end);
        assert_eq!(s.items[1].paren_depth, 1);
    }
}
