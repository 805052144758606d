//! Byte offsets ↔ LSP positions (line, UTF-16 column), as the protocol counts by default,
//! over the compiler's own line table.
//!
//! A [`drklc::source::SourceFile`] holds the byte offset of every line start, built once per
//! text, but counts columns in characters (1-based) for the compiler's messages, and the
//! protocol counts UTF-16 units. [`Lines`] finds the line with the compiler's table (a binary
//! search) and counts UTF-16 units within that one line, so that whole-document features
//! (semantic tokens, symbols, references) stay linear; no second line table is kept.

use drklc::source::SourceFile;
use lsp_types::Position;

/// The positions of one text: the world's [`SourceFile`] for a document.
#[derive(Debug, Clone, Copy)]
pub struct Lines<'a> {
    file: &'a SourceFile,
}

impl<'a> Lines<'a> {
    pub fn new(file: &'a SourceFile) -> Self {
        Lines { file }
    }

    /// The byte offset where 0-based `line` starts; the text's end for a line past it.
    fn line_start(&self, line: usize) -> usize {
        self.file.offset(line + 1, 1)
    }

    /// The position of a byte offset. Offsets past the end clamp to it; offsets inside a
    /// character to its start.
    pub fn position(&self, offset: usize) -> Position {
        let text = self.file.text.as_str();
        let offset = floor_char_boundary(text, offset.min(text.len()));
        let line = self.file.line_col(offset).0 - 1;
        let start = self.line_start(line);
        let col: usize = text[start..offset].chars().map(char::len_utf16).sum();
        Position::new(line as u32, col as u32)
    }

    /// The byte offset of a position; positions past a line's end clamp to it, past the
    /// text's end to the text's end (clients send such positions while typing). A column
    /// inside a surrogate pair moves to the end of that character.
    pub fn offset(&self, pos: Position) -> usize {
        let text = self.file.text.as_str();
        let line_start = self.line_start(pos.line as usize);
        let line_end = text[line_start..]
            .find('\n')
            .map_or(text.len(), |i| line_start + i);
        let mut col16 = 0u32;
        for (i, c) in text[line_start..line_end].char_indices() {
            if col16 >= pos.character {
                return line_start + i;
            }
            col16 += c.len_utf16() as u32;
        }
        line_end
    }

    pub fn range(&self, start: usize, end: usize) -> lsp_types::Range {
        lsp_types::Range::new(self.position(start), self.position(end))
    }
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    fn source(text: &str) -> SourceFile {
        SourceFile::new("t.drkl".into(), text.into(), drklc::source::FileKind::Rules)
    }

    #[test]
    fn round_trips_with_multibyte_characters() {
        let text = "ab\nΔv → x\n";
        let file = source(text);
        let index = Lines::new(&file);
        let pos = index.position(text.find('x').unwrap());
        // Δ and → are one UTF-16 unit each.
        assert_eq!(pos, Position::new(1, 5));
        assert_eq!(index.offset(pos), text.find('x').unwrap());
        assert_eq!(index.offset(Position::new(9, 0)), text.len());
        assert_eq!(index.offset(Position::new(0, 99)), 2);
    }

    /// The first implementation, which rescanned the text on every call: the reference.
    fn old_offset_to_position(text: &str, offset: usize) -> Position {
        let offset = floor_char_boundary(text, offset.min(text.len()));
        let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
        let line = text[..line_start].matches('\n').count();
        let col: usize = text[line_start..offset].chars().map(char::len_utf16).sum();
        Position::new(line as u32, col as u32)
    }

    fn old_position_to_offset(text: &str, pos: Position) -> usize {
        let mut line_start = 0;
        for _ in 0..pos.line {
            match text[line_start..].find('\n') {
                Some(i) => line_start += i + 1,
                None => return text.len(),
            }
        }
        let line_end = text[line_start..]
            .find('\n')
            .map_or(text.len(), |i| line_start + i);
        let mut col16 = 0u32;
        for (i, c) in text[line_start..line_end].char_indices() {
            if col16 >= pos.character {
                return line_start + i;
            }
            col16 += c.len_utf16() as u32;
        }
        line_end
    }

    #[test]
    fn the_index_agrees_with_the_rescanning_conversion() {
        let texts = [
            "",
            "\n",
            "a",
            "ab\nΔv → x\n",
            "é→😀x\n\n😀😀\r\nzé\n→",
            "no newline at all: 😀 é →",
            "\n\n😀\n",
        ];
        for text in texts {
            let file = source(text);
            let index = Lines::new(&file);
            // Every byte offset, char boundaries or not, and some past the end.
            for offset in 0..text.len() + 4 {
                assert_eq!(
                    index.position(offset),
                    old_offset_to_position(text, offset),
                    "offset {offset} in {text:?}"
                );
            }
            // Every position up to past the last line and past each line's end, columns
            // inside surrogate pairs included.
            let lines = text.matches('\n').count() as u32 + 3;
            for line in 0..lines {
                for character in 0..12 {
                    let pos = Position::new(line, character);
                    assert_eq!(
                        index.offset(pos),
                        old_position_to_offset(text, pos),
                        "{pos:?} in {text:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn surrogate_pairs_and_the_end_of_the_text() {
        let text = "é→😀x\nz";
        let file = source(text);
        let index = Lines::new(&file);
        let x = text.find('x').unwrap();
        // é and → count one unit each, 😀 two.
        assert_eq!(index.position(x), Position::new(0, 4));
        // A column inside 😀's surrogate pair moves past it.
        assert_eq!(index.offset(Position::new(0, 3)), x);
        // An offset inside 😀's bytes counts from its start.
        assert_eq!(index.position(x - 1), Position::new(0, 2));
        assert_eq!(index.position(999), Position::new(1, 1));
        assert_eq!(index.offset(Position::new(1, 9)), text.len());
        assert_eq!(index.offset(Position::new(5, 0)), text.len());
    }
}
