//! Quick fixes (`textDocument/codeAction`) for the diagnostics whose fix is mechanical, each
//! derived from the compiler's diagnostic itself (its code, span and help), never guessed:
//!
//! - a help `did you mean `X`?` (E0101 unknown class, property, individual, function or
//!   rule; E0201 unknown variable or constant; E0202/E0401 a misspelt variable; E0104 an
//!   unknown unit; E0501 a placeholder; E0001 `=<`): the name the diagnostic points at
//!   becomes `X`;
//! - E0301 a bare number where a quantity is needed (help `write `2.0 s``): the unit is added;
//! - E0001 a space between a name and its `(`: the space goes;
//! - E0205 a state term where an entity is needed (help `write `x` instead of `x @ ...``):
//!   the `@ f` goes;
//! - W0103 a risk rule without a doc comment: a `///` line is inserted above the rule, for
//!   the engineer to write (the warning stays, as "an empty doc comment", until they do).
//!
//! Other diagnostics get no action: their help describes a choice (which unit, which
//! variable, which kind of rule) that only the engineer can make.

use crate::features;
use crate::world::World;
use drklc::syntax::ast::{Item, Span};
use drklc::syntax::is_identifier;
use lsp_types as lsp;
use std::collections::HashMap;

/// One fix: a title and the edits of this document.
struct Fix {
    title: String,
    edits: Vec<(Span, String)>,
    preferred: bool,
}

/// The quick fixes for the diagnostics of `path` that touch `range`.
pub fn code_actions(
    world: &World,
    path: &str,
    range: lsp::Range,
    only: Option<&[lsp::CodeActionKind]>,
) -> Vec<lsp::CodeActionOrCommand> {
    let wants_quickfix = only.is_none_or(|kinds| {
        kinds.iter().any(|k| {
            lsp::CodeActionKind::QUICKFIX
                .as_str()
                .starts_with(k.as_str())
        })
    });
    let (Some(analysis), Some(text), Some(uri)) =
        (&world.analysis, world.text(path), world.uri(path))
    else {
        return Vec::new();
    };
    if !wants_quickfix {
        return Vec::new();
    }
    let mut out = Vec::new();
    for d in &analysis.diagnostics {
        let Some(primary) = &d.primary else { continue };
        if analysis.sources.get(primary.file).path != path {
            continue;
        }
        let lsp_diag = features::to_lsp_diagnostic(world, d, path);
        let r = lsp_diag.range;
        if r.start > range.end || range.start > r.end {
            continue;
        }
        let Some(fix) = fix(world, path, text, d, primary.span) else {
            continue;
        };
        let edits = fix
            .edits
            .into_iter()
            .map(|(s, t)| lsp::TextEdit::new(world.range(path, s.start, s.end), t))
            .collect();
        out.push(lsp::CodeActionOrCommand::CodeAction(lsp::CodeAction {
            title: fix.title,
            kind: Some(lsp::CodeActionKind::QUICKFIX),
            diagnostics: Some(vec![lsp_diag]),
            edit: Some(lsp::WorkspaceEdit {
                changes: Some(HashMap::from([(uri.clone(), edits)])),
                ..Default::default()
            }),
            is_preferred: Some(fix.preferred),
            ..Default::default()
        }));
    }
    out
}

/// The text between the first pair of backticks after `prefix` at the start of `help`, when
/// the help is exactly `prefix`, that quoted text and `suffix`.
fn quoted<'h>(help: &'h str, prefix: &str, suffix: &str) -> Option<&'h str> {
    let inner = help.strip_prefix(prefix)?.strip_prefix('`')?;
    let (quote, rest) = inner.split_once('`')?;
    rest.starts_with(suffix).then_some(quote)
}

fn fix(world: &World, path: &str, text: &str, d: &drklc::Diagnostic, span: Span) -> Option<Fix> {
    let code = d.code.as_str();
    let here = text.get(span.start..span.end)?;
    if code == "W0103" && d.message.ends_with("has no doc comment") {
        return doc_comment(world, path, text, span);
    }
    let help = d.help.as_deref()?;
    if let Some(want) = quoted(help, "did you mean ", "?").filter(|q| !q.is_empty()) {
        return did_you_mean(code, &d.message, here, span, want);
    }
    if code == "E0301" {
        // `write `2.0 s``: the number as written, and the unit that fits.
        let want = quoted(help, "write ", "")?;
        let (number, unit) = want.split_once(' ')?;
        if help.len() != "write ``".len() + want.len() || here.trim() != number {
            return None;
        }
        return Some(Fix {
            title: format!("Write `{number} {unit}`"),
            edits: vec![(span, format!("{number} {unit}"))],
            preferred: true,
        });
    }
    if code == "E0205" {
        // `write `x` instead of `x @ ...``
        let entity = quoted(help, "write ", " instead of")?;
        let (name, frame) = here.split_once('@')?;
        if name.trim() != entity || !is_identifier(frame.trim()) {
            return None;
        }
        return Some(Fix {
            title: format!("Write `{entity}`"),
            edits: vec![(span, entity.to_string())],
            preferred: true,
        });
    }
    if code == "E0001" {
        // `write `speed(`...`: a space between a name and its `(`.
        let applied = quoted(help, "write ", "")?;
        let name = applied.strip_suffix('(').filter(|n| is_identifier(n))?;
        let title = format!("Remove the space between `{name}` and `(`");
        // The span runs from the name to the `(`...
        if let Some(gap) = here.strip_prefix(name).and_then(|r| r.strip_suffix('(')) {
            if !gap.is_empty() && gap.chars().all(|c| c == ' ' || c == '\t') {
                return Some(Fix {
                    title,
                    edits: vec![(
                        Span::new(span.start + name.len(), span.end - 1),
                        String::new(),
                    )],
                    preferred: true,
                });
            }
        }
        // ... or is the `(` after the spaced name.
        if here.starts_with('(') {
            let before = &text[..span.start];
            let trimmed = before.trim_end_matches([' ', '\t']);
            if trimmed.len() < before.len() && trimmed.ends_with(name) {
                let word_start = trimmed.len() - name.len();
                let clean = trimmed[..word_start]
                    .chars()
                    .next_back()
                    .is_none_or(|c| !(c.is_ascii_alphanumeric() || c == '_'));
                if clean {
                    return Some(Fix {
                        title,
                        edits: vec![(Span::new(trimmed.len(), span.start), String::new())],
                        preferred: true,
                    });
                }
            }
        }
    }
    None
}

/// `did you mean `X`?`: the name the diagnostic points at becomes `X`.
fn did_you_mean(code: &str, message: &str, here: &str, span: Span, want: &str) -> Option<Fix> {
    let fix = |edit_span: Span, old: &str| Fix {
        title: format!("Change `{old}` to `{want}`"),
        edits: vec![(edit_span, want.to_string())],
        preferred: true,
    };
    if code == "E0104" {
        // The span is the whole unit; the message names the factor that is unknown, which is
        // changed where it is written once.
        let factor = quoted(message, "unknown unit ", "")?;
        let mut runs = Vec::new();
        let bytes = here.as_bytes();
        let mut i = 0;
        while i < bytes.len() {
            if bytes[i].is_ascii_alphabetic() {
                let start = i;
                while i < bytes.len() && bytes[i].is_ascii_alphabetic() {
                    i += 1;
                }
                runs.push((start, i));
            } else {
                i += 1;
            }
        }
        let hits: Vec<_> = runs
            .into_iter()
            .filter(|&(s, e)| &here[s..e] == factor)
            .collect();
        let [(s, e)] = hits[..] else { return None };
        return Some(fix(Span::new(span.start + s, span.start + e), factor));
    }
    if code == "E0501" {
        // `{leed}` → `{lead}`: the span is the whole placeholder.
        let ok = here.starts_with('{') && here.ends_with('}') && want.starts_with('{');
        return ok.then(|| fix(span, here));
    }
    let one_token = |s: &str| !s.is_empty() && !s.contains(char::is_whitespace);
    (one_token(here)
        && one_token(want)
        && here != want
        && (is_identifier(here) == is_identifier(want)))
    .then(|| fix(span, here))
}

/// W0103: a `///` line above the risk rule whose name is at `name`.
fn doc_comment(world: &World, path: &str, text: &str, name: Span) -> Option<Fix> {
    let analysis = world.analysis.as_ref()?;
    let file = analysis.sources.by_path(path)?;
    let parsed = analysis.files.iter().find(|f| f.file == file)?;
    let rule = parsed.parsed.ast.items.iter().find_map(|i| match i {
        Item::Rule(r) if r.name.span == name => Some(r),
        _ => None,
    })?;
    if rule.doc.is_some() {
        return None;
    }
    let line_start = text[..rule.span.start].rfind('\n').map_or(0, |i| i + 1);
    let indent = &text[line_start..rule.span.start];
    if !indent.chars().all(|c| c == ' ' || c == '\t') {
        return None;
    }
    let eol = if text.contains("\r\n") { "\r\n" } else { "\n" };
    Some(Fix {
        title: format!(
            "Add a `///` doc comment above risk rule `{}`",
            rule.name.name
        ),
        edits: vec![(
            Span::new(line_start, line_start),
            format!("{indent}/// {eol}"),
        )],
        preferred: true,
    })
}
