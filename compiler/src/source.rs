//! The texts the compiler reads, addressed by [`FileId`].

use crate::syntax::ast::Span;
use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct FileId(pub u32);

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum FileKind {
    /// A `.drkl` rule file.
    Rules,
    /// An `.ofn` ontology file.
    Ontology,
    /// The join planner's statistics (JSON).
    Statistics,
}

#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The path as shown to the user (relative to the working directory where possible).
    pub path: String,
    pub text: String,
    pub kind: FileKind,
    line_starts: Vec<usize>,
}

impl SourceFile {
    pub fn new(path: String, text: String, kind: FileKind) -> Self {
        let line_starts = std::iter::once(0)
            .chain(text.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        SourceFile {
            path,
            text,
            kind,
            line_starts,
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map(|s| s.chars().count())
            .unwrap_or(offset - start);
        (line + 1, col + 1)
    }

    /// The byte offset of a 1-based line and column (in characters): the inverse of
    /// [`SourceFile::line_col`], clamped to the text (for positions other tools report, such
    /// as a JSON parser's).
    pub fn offset(&self, line: usize, column: usize) -> usize {
        let Some(&start) = self.line_starts.get(line.saturating_sub(1)) else {
            return self.text.len();
        };
        self.text[start..]
            .char_indices()
            .nth(column.saturating_sub(1))
            .map_or(self.text.len(), |(i, _)| start + i)
    }

    pub fn slice(&self, span: Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }
}

/// Every file of one compilation, rule files and ontology files alike.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn add(
        &mut self,
        path: impl Into<String>,
        text: impl Into<String>,
        kind: FileKind,
    ) -> FileId {
        self.files
            .push(SourceFile::new(path.into(), text.into(), kind));
        FileId(self.files.len() as u32 - 1)
    }

    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    pub fn by_path(&self, path: &str) -> Option<FileId> {
        self.files
            .iter()
            .position(|f| f.path == path)
            .map(|i| FileId(i as u32))
    }

    pub fn iter(&self) -> impl Iterator<Item = (FileId, &SourceFile)> {
        self.files
            .iter()
            .enumerate()
            .map(|(i, f)| (FileId(i as u32), f))
    }

    pub fn len(&self) -> usize {
        self.files.len()
    }

    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_inverts_line_col() {
        let f = SourceFile::new("f".into(), "ab\nçd\n\nxyz".into(), FileKind::Rules);
        for offset in [0, 1, 2, 3, 5, 6, 7, 8, 9, 10] {
            let (line, col) = f.line_col(offset);
            assert_eq!(
                f.offset(line, col),
                offset,
                "offset {offset} at {line}:{col}"
            );
        }
        // Past the end of a line, of the text, or a line that is not there: clamped.
        assert_eq!(f.offset(4, 9), f.text.len());
        assert_eq!(f.offset(9, 1), f.text.len());
    }
}
