//! The checked-in files generated from the rule base that a rename makes stale, and the
//! edits that keep them in step, so that `drklc check` stays clean after a rename:
//!
//! - the descriptions folder (`drklc build` writes it; E0903 when it differs from the rules).
//!   Its files are `rules.json` and `rules.md` for the whole rule base, not one file per
//!   rule or module, so a rename never renames a file there: no resource operation is
//!   needed. What changes inside them is not a plain substitution (a name without a label
//!   reads as words, "hard braking"; variables appear inside sentences), so the files are
//!   rendered again from the renamed texts, by the compiler's own description backend, and
//!   the edit is the difference. That is done only when the checked-in files match the rule
//!   base before the rename: otherwise they were stale already, and rewriting them would
//!   slip unrelated changes into the rename (E0903 then stays, as before the rename).
//! - the join planner's statistics (`drkl statistics` writes them; W0901 when a predicate of
//!   the rule base is not measured or one measured is not in it). Its keys are predicate
//!   names, so renaming a class or property renames its key; the measurement stays valid,
//!   since it counted the same predicate. The key keeps its place, so the file may no longer
//!   be in name order until `drkl statistics` writes it again; the compiler does not mind.

use super::Place;
use crate::line_index::Lines;
use crate::world::World;
use drklc::source::{FileKind, SourceFile};
use lsp_types as lsp;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The edits of the generated files after the edits of `places` to `new`; `term` is the old
/// name when a term of the ontology is renamed. A file that cannot be brought in step
/// mechanically is left alone (see the module's comment).
pub fn edits(
    world: &World,
    places: &[Place],
    new: &str,
    term: Option<&str>,
) -> Vec<(lsp::Url, Vec<lsp::TextEdit>)> {
    let Some(project) = world.project() else {
        return Vec::new();
    };
    let mut out = Vec::new();
    if let Some(dir) = &project.descriptions {
        out.extend(description_edits(world, places, new, dir));
    }
    if let (Some(old), Some(path)) = (term, &project.statistics) {
        out.extend(statistics_edit(path, old, new));
    }
    out
}

/// `(path, text)` pairs, as [`drklc::check_sources`] takes them.
type Texts = Vec<(String, String)>;

/// The descriptions of the rule base made of these ontology and rule texts, by file name;
/// `None` when the rule base has errors (its descriptions are not defined, and `drklc check`
/// does not compare them).
fn descriptions(ontology: &Texts, rules: &Texts) -> Option<BTreeMap<&'static str, String>> {
    let out = drklc::check_sources(ontology, rules);
    Some(
        out.descriptions()?
            .files
            .into_iter()
            .map(|f| (f.name, f.text))
            .collect(),
    )
}

/// The world's texts of one kind, and the same with `places` rewritten to `new`.
fn texts(files: &BTreeMap<String, SourceFile>, places: &[Place], new: &str) -> (Texts, Texts) {
    let before: Texts = files
        .iter()
        .map(|(p, f)| (p.clone(), f.text.clone()))
        .collect();
    let after = before
        .iter()
        .map(|(path, text)| {
            let mut text = text.clone();
            // From the end, so that earlier spans keep their offsets; a span met twice (as
            // a read and as a write) is replaced once.
            let mut before = usize::MAX;
            for p in places.iter().rev().filter(|p| &p.path == path) {
                if p.start <= p.end && p.end <= before && text.get(p.start..p.end).is_some() {
                    text.replace_range(p.start..p.end, new);
                    before = p.start;
                }
            }
            (path.clone(), text)
        })
        .collect();
    (before, after)
}

fn description_edits(
    world: &World,
    places: &[Place],
    new: &str,
    dir: &Path,
) -> Vec<(lsp::Url, Vec<lsp::TextEdit>)> {
    let dir = absolute(dir);
    if !dir.is_dir() {
        return Vec::new();
    }
    // Two checks of the whole rule base, with lowering (about as long as `drklc check`):
    // what the files should say before the rename, and after it.
    let (ontology, renamed_ontology) = texts(&world.ontology, places, new);
    let (rules, renamed_rules) = texts(&world.rules, places, new);
    let Some(before) = descriptions(&ontology, &rules) else {
        return Vec::new();
    };
    let Some(after) = descriptions(&renamed_ontology, &renamed_rules) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (name, old_text) in &before {
        let Some(new_text) = after.get(name).filter(|t| *t != old_text) else {
            continue;
        };
        let path = dir.join(name);
        let Some(on_disk) = std::fs::read_to_string(&path)
            .ok()
            .filter(|t| drklc::project::descriptions::same_text(t, old_text))
        else {
            continue;
        };
        let Ok(uri) = lsp::Url::from_file_path(&path) else {
            continue;
        };
        // The edits are made against the file as it is on disk: with CRLF line endings (a
        // Windows checkout) the texts take them too, so positions and new lines agree.
        let edits = if on_disk == *old_text {
            text_edits(&path, old_text, new_text)
        } else {
            let crlf = |t: &str| t.replace('\n', "\r\n");
            text_edits(&path, &crlf(old_text), &crlf(new_text))
        };
        out.push((uri, edits));
    }
    out
}

/// The edits that turn `old` into `new`: one per changed line when the lines correspond one
/// to one (a rename changes words, not line counts, in these files), else one for the
/// changed middle. Each edit covers only the changed part of its line(s).
fn text_edits(path: &Path, old: &str, new: &str) -> Vec<lsp::TextEdit> {
    // Only for its line table: the kind is not read.
    let file = SourceFile::new(
        path.display().to_string(),
        old.to_string(),
        FileKind::Statistics,
    );
    let lines = Lines::new(&file);
    let mut hunks = Vec::new();
    let old_lines: Vec<&str> = old.split_inclusive('\n').collect();
    let new_lines: Vec<&str> = new.split_inclusive('\n').collect();
    if old_lines.len() == new_lines.len() {
        let mut offset = 0;
        for (o, n) in old_lines.iter().zip(&new_lines) {
            if o != n {
                let (s, e, text) = changed(o, n);
                hunks.push((offset + s, offset + e, text));
            }
            offset += o.len();
        }
    } else {
        hunks.push(changed(old, new));
    }
    hunks
        .into_iter()
        .map(|(s, e, text)| lsp::TextEdit::new(lines.range(s, e), text.to_string()))
        .collect()
}

/// The bytes of `old` that differ from `new` (after their common prefix, before their
/// common suffix, on character boundaries) and what replaces them.
fn changed<'n>(old: &str, new: &'n str) -> (usize, usize, &'n str) {
    let prefix: usize = old
        .chars()
        .zip(new.chars())
        .take_while(|(a, b)| a == b)
        .map(|(a, _)| a.len_utf8())
        .sum();
    let suffix: usize = old[prefix..]
        .chars()
        .rev()
        .zip(new[prefix..].chars().rev())
        .take_while(|(a, b)| a == b)
        .map(|(a, _)| a.len_utf8())
        .sum();
    (prefix, old.len() - suffix, &new[prefix..new.len() - suffix])
}

fn statistics_edit(path: &Path, old: &str, new: &str) -> Option<(lsp::Url, Vec<lsp::TextEdit>)> {
    let path = absolute(path);
    let text = std::fs::read_to_string(&path).ok()?;
    // A file that does not parse is E0904's business; a key of the new name (measured for
    // another rule base) would become a duplicate, which the reader would take silently.
    let json: serde_json::Value = serde_json::from_str(&text).ok()?;
    let measured = json.get("predicates")?.as_object()?;
    if !measured.contains_key(old) || measured.contains_key(new) {
        return None;
    }
    let (start, end) = predicate_keys(&text)
        .into_iter()
        .find(|&(s, e)| &text[s..e] == old)?;
    let file = SourceFile::new(path.display().to_string(), text, FileKind::Statistics);
    let range = Lines::new(&file).range(start, end);
    let uri = lsp::Url::from_file_path(&path).ok()?;
    Some((uri, vec![lsp::TextEdit::new(range, new.to_string())]))
}

/// The byte spans (inside the quotes) of the keys of the top-level `predicates` object of a
/// JSON text. Keys with escapes are left out: predicate names have none.
fn predicate_keys(text: &str) -> Vec<(usize, usize)> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    // The key each open object or array was the value of, outermost first.
    let mut open: Vec<Option<(usize, usize)>> = Vec::new();
    let mut last_key = None;
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' | b'[' => open.push(last_key.take()),
            b'}' | b']' => {
                open.pop();
            }
            b'"' => {
                let start = i + 1;
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    i += if bytes[i] == b'\\' { 2 } else { 1 };
                }
                let end = i.min(bytes.len());
                let rest = text.get(end + 1..).unwrap_or("").trim_start();
                if rest.starts_with(':') {
                    let in_predicates = open.len() == 2
                        && open[0].is_none()
                        && open[1].is_some_and(|(s, e)| &text[s..e] == "predicates");
                    let escaped = text[start..end].contains('\\');
                    if in_predicates && !escaped {
                        out.push((start, end));
                    }
                    last_key = Some((start, end));
                }
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// `path` made absolute (file URIs need it), through symlinks where it exists.
fn absolute(path: &Path) -> PathBuf {
    std::fs::canonicalize(path).unwrap_or_else(|_| {
        std::env::current_dir()
            .map(|d| d.join(path))
            .unwrap_or_else(|_| path.to_path_buf())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_keys_of_the_predicates_object_only() {
        let text = r#"{"format": 1, "about": "predicates: \"Car\"", "predicates": {
  "Car": {"rows": 2.0, "distinct": [2.0]},
  "ahead_of" : {"rows": 1.0, "distinct": [1.0, {"Car": 1}]}
}, "Bus": {}}"#;
        let keys: Vec<&str> = predicate_keys(text)
            .into_iter()
            .map(|(s, e)| &text[s..e])
            .collect();
        assert_eq!(keys, ["Car", "ahead_of"]);
    }

    #[test]
    fn a_changed_part_is_the_least_span_on_character_boundaries() {
        assert_eq!(changed("“lead” ahead", "“leader” ahead"), (7, 7, "er"));
        assert_eq!(changed("a−b", "a×b"), (1, 4, "×"));
        assert_eq!(changed("same", "same"), (4, 4, ""));
        // The suffix does not overlap the prefix.
        assert_eq!(changed("aa", "aaa"), (2, 2, "a"));
    }

    #[test]
    fn edits_apply_per_line_with_utf16_columns() {
        let old = "# “x”\n\"id\": \"lead\",\nend\n";
        let new = "# “x”\n\"id\": \"leader\",\nend\n";
        let edits = text_edits(Path::new("/d/rules.json"), old, new);
        assert_eq!(
            edits,
            [lsp::TextEdit::new(
                lsp::Range::new(lsp::Position::new(1, 11), lsp::Position::new(1, 11)),
                "er".into()
            )]
        );
        let edits = text_edits(Path::new("/d/rules.json"), "a\nb\n", "a\nc\nd\n");
        assert_eq!(edits.len(), 1);
        assert_eq!(edits[0].new_text, "c\nd");
    }
}
