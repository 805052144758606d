//! The one place where diagnostics become text: codespan-reporting for people, JSON lines
//! for tools.

use super::{Diagnostic, Severity};
use crate::source::SourceMap;
use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term::{self, termcolor::WriteColor};
use serde::Serialize;

fn to_codespan(d: &Diagnostic) -> cs::Diagnostic<usize> {
    let severity = match d.severity {
        Severity::Error => cs::Severity::Error,
        Severity::Warning => cs::Severity::Warning,
    };
    let mut labels = Vec::new();
    if let Some(p) = &d.primary {
        labels.push(
            cs::Label::primary(p.file.0 as usize, p.span.start..p.span.end)
                .with_message(&p.message),
        );
    }
    for s in &d.secondary {
        labels.push(
            cs::Label::secondary(s.file.0 as usize, s.span.start..s.span.end)
                .with_message(&s.message),
        );
    }
    let mut notes: Vec<String> = d.notes.clone();
    if let Some(h) = &d.help {
        notes.insert(0, format!("help: {h}"));
    }
    cs::Diagnostic::new(severity)
        .with_code(d.code.as_str())
        .with_message(&d.message)
        .with_labels(labels)
        .with_notes(notes)
}

fn files(sources: &SourceMap) -> SimpleFiles<&str, &str> {
    let mut files = SimpleFiles::new();
    for (_, f) in sources.iter() {
        files.add(f.path.as_str(), f.text.as_str());
    }
    files
}

/// Writes every diagnostic in rustc style to `out` (coloured if `out` supports it).
pub fn emit_text(
    out: &mut dyn WriteColor,
    sources: &SourceMap,
    diags: &[Diagnostic],
) -> std::io::Result<()> {
    let files = files(sources);
    let config = term::Config::default();
    for d in diags {
        term::emit(out, &config, &files, &to_codespan(d)).map_err(std::io::Error::other)?;
    }
    Ok(())
}

/// Renders diagnostics as plain text (no colour), e.g. for snapshots.
pub fn to_text(sources: &SourceMap, diags: &[Diagnostic]) -> String {
    let mut buf = term::termcolor::NoColor::new(Vec::new());
    // Writing to a Vec cannot fail; a rendering failure would be a bad span, shown as such.
    if let Err(e) = emit_text(&mut buf, sources, diags) {
        return format!("<rendering failed: {e}>");
    }
    String::from_utf8_lossy(&buf.into_inner()).into_owned()
}

/// The `--message-format json` record: one per diagnostic, one per line.
#[derive(Debug, Serialize)]
pub struct JsonDiagnostic<'a> {
    pub code: &'a str,
    pub severity: Severity,
    pub message: &'a str,
    pub file: Option<&'a str>,
    pub line: Option<usize>,
    pub column: Option<usize>,
    pub start: Option<usize>,
    pub end: Option<usize>,
    pub label: Option<&'a str>,
    pub help: Option<&'a str>,
    pub notes: &'a [String],
    pub secondary: Vec<JsonLabel<'a>>,
}

#[derive(Debug, Serialize)]
pub struct JsonLabel<'a> {
    pub file: &'a str,
    pub line: usize,
    pub column: usize,
    pub start: usize,
    pub end: usize,
    pub message: &'a str,
}

pub fn to_json<'a>(sources: &'a SourceMap, d: &'a Diagnostic) -> JsonDiagnostic<'a> {
    let (file, line, column, start, end, label) = match &d.primary {
        Some(p) => {
            let f = sources.get(p.file);
            let (line, col) = f.line_col(p.span.start);
            (
                Some(f.path.as_str()),
                Some(line),
                Some(col),
                Some(p.span.start),
                Some(p.span.end),
                Some(p.message.as_str()),
            )
        }
        None => (None, None, None, None, None, None),
    };
    JsonDiagnostic {
        code: d.code.as_str(),
        severity: d.severity,
        message: &d.message,
        file,
        line,
        column,
        start,
        end,
        label,
        help: d.help.as_deref(),
        notes: &d.notes,
        secondary: d
            .secondary
            .iter()
            .map(|l| {
                let f = sources.get(l.file);
                let (line, column) = f.line_col(l.span.start);
                JsonLabel {
                    file: &f.path,
                    line,
                    column,
                    start: l.span.start,
                    end: l.span.end,
                    message: &l.message,
                }
            })
            .collect(),
    }
}

/// One JSON object per line.
pub fn to_json_lines(sources: &SourceMap, diags: &[Diagnostic]) -> String {
    let mut out = String::new();
    for d in diags {
        // Serialising plain strings and numbers cannot fail.
        out.push_str(&serde_json::to_string(&to_json(sources, d)).unwrap_or_default());
        out.push('\n');
    }
    out
}

/// `file:line:column: error[E0301]: message` — one line per diagnostic, for summaries.
pub fn short_line(sources: &SourceMap, d: &Diagnostic) -> String {
    let sev = match d.severity {
        Severity::Error => "error",
        Severity::Warning => "warning",
    };
    match &d.primary {
        Some(p) => {
            let f = sources.get(p.file);
            let (l, c) = f.line_col(p.span.start);
            format!("{}:{l}:{c}: {sev}[{}]: {}", f.path, d.code, d.message)
        }
        None => format!("{sev}[{}]: {}", d.code, d.message),
    }
}
