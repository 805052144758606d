//! The join planner's statistics file (`statistics = "…"` in drkl.toml, written by
//! `drkl statistics`): read into the rule base's row estimates after lowering, with E0904
//! when it cannot be read and W0901 when it was measured for another rule base.

use super::driver::CheckOutput;
use crate::diagnostics::{self, Code, Diagnostic};
use crate::source::FileKind;
use crate::syntax::ast::Span;

/// Reads the join planner's statistics into the rule base's row estimates (E0904 when the
/// file cannot be read, W0901 when it does not fit the rule base). Only a clean rule base
/// gets them; they change plans, never what is derived.
pub fn apply(out: &mut CheckOutput, path: &str, text: &str) {
    let file = out
        .sources
        .add(path.to_string(), text.to_string(), FileKind::Statistics);
    let Some(rb) = out.rule_base.as_mut() else {
        return;
    };
    let at_line = |line: usize, column: usize| {
        let start = out.sources.get(file).offset(line, column);
        Span::new(start, start)
    };
    let stats: drkl_ir::statistics::Statistics = match serde_json::from_str(text) {
        Ok(s) => s,
        Err(e) => {
            let span = at_line(e.line(), e.column());
            out.diagnostics.push(
                Diagnostic::new(Code::E0904, format!("`{path}` is not a statistics file: {e}"))
                    .at(file, span, "here")
                    .with_help("regenerate it with `drkl statistics SCENES… -o FILE`, or remove the `statistics` key of drkl.toml"),
            );
            out.rule_base = None;
            return;
        }
    };
    if stats.format != drkl_ir::statistics::STATISTICS_FORMAT {
        out.diagnostics.push(
            Diagnostic::new(
                Code::E0904,
                format!(
                    "`{path}` has statistics format {}; this compiler reads format {}",
                    stats.format,
                    drkl_ir::statistics::STATISTICS_FORMAT
                ),
            )
            .at(file, at_line(1, 1), "here")
            .with_help("regenerate it with `drkl statistics SCENES… -o FILE`"),
        );
        out.rule_base = None;
        return;
    }
    let (estimates, unmatched) = stats.estimates(rb);
    rb.row_estimates = estimates;
    let mut problems = Vec::new();
    let list = |names: &[String]| {
        let shown: Vec<&str> = names.iter().take(8).map(String::as_str).collect();
        let more = names.len().saturating_sub(shown.len());
        let tail = if more > 0 {
            format!(" and {more} more")
        } else {
            String::new()
        };
        format!("{}{tail}", shown.join(", "))
    };
    if !unmatched.unknown.is_empty() {
        problems.push(format!(
            "{} predicate(s) the rule base does not declare: {}",
            unmatched.unknown.len(),
            list(&unmatched.unknown)
        ));
    }
    if !unmatched.missing.is_empty() {
        problems.push(format!(
            "no measurement of {} predicate(s): {}",
            unmatched.missing.len(),
            list(&unmatched.missing)
        ));
    }
    if !unmatched.misshapen.is_empty() {
        problems.push(format!(
            "the wrong number of columns, or a number that is not finite, for {}",
            list(&unmatched.misshapen)
        ));
    }
    if !problems.is_empty() {
        let mut d = Diagnostic::new(
            Code::W0901,
            format!("the statistics in `{path}` do not match the rule base"),
        )
        .at(file, at_line(1, 1), "measured for another rule base")
        .with_help("regenerate them with `drkl statistics SCENES… -o FILE`, over scenes like those you run");
        for p in problems {
            d = d.with_note(p);
        }
        out.diagnostics.push(d);
    }
    diagnostics::sort(&mut out.diagnostics);
}
