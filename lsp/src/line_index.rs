//! Byte offsets ↔ LSP positions (line, UTF-16 column), as the protocol counts by default.

use lsp_types::Position;

pub fn offset_to_position(text: &str, offset: usize) -> Position {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[..line_start].matches('\n').count();
    let col: usize = text[line_start..offset].chars().map(char::len_utf16).sum();
    Position::new(line as u32, col as u32)
}

/// The byte offset of a position; positions past a line's end clamp to it, past the text's
/// end to the text's end (clients send such positions while typing).
pub fn position_to_offset(text: &str, pos: Position) -> usize {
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

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

pub fn range(text: &str, start: usize, end: usize) -> lsp_types::Range {
    lsp_types::Range::new(
        offset_to_position(text, start),
        offset_to_position(text, end),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_with_multibyte_characters() {
        let text = "ab\nΔv → x\n";
        let pos = offset_to_position(text, text.find('x').unwrap());
        // Δ and → are one UTF-16 unit each.
        assert_eq!(pos, Position::new(1, 5));
        assert_eq!(position_to_offset(text, pos), text.find('x').unwrap());
        assert_eq!(position_to_offset(text, Position::new(9, 0)), text.len());
        assert_eq!(position_to_offset(text, Position::new(0, 99)), 2);
    }
}
