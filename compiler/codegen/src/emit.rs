//! A tiny indenting writer for generated source.

pub struct Writer {
    out: String,
    depth: usize,
}

impl Writer {
    pub fn new() -> Self {
        Writer {
            out: String::new(),
            depth: 0,
        }
    }

    /// One line at the current depth.
    pub fn line(&mut self, s: impl AsRef<str>) {
        let s = s.as_ref();
        if !s.is_empty() {
            for _ in 0..self.depth {
                self.out.push_str("    ");
            }
            self.out.push_str(s);
        }
        self.out.push('\n');
    }

    /// A line ending in `{`, then one level deeper.
    pub fn open(&mut self, s: impl AsRef<str>) {
        let s = s.as_ref();
        self.line(if s.is_empty() {
            "{".to_string()
        } else {
            format!("{s} {{")
        });
        self.depth += 1;
    }

    pub fn close(&mut self) {
        self.close_with("}");
    }

    pub fn close_with(&mut self, s: &str) {
        self.depth -= 1;
        self.line(s);
    }

    pub fn finish(self) -> String {
        self.out
    }
}
