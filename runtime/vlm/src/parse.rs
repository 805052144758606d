//! The strict parser of the four-level answer. Every rejection names the line, the field, what
//! was expected and what was found, so that the error can go back to the VLM as a correction.

use crate::answer::{
    Decision, FourLevelAnswer, DECISION_HEADER, EVENTS_HEADER, NONE_ITEM, RISKS_HEADER,
    SCENE_HEADER,
};
use crate::vocab::{lat_tokens, lon_tokens, LatAction, LonAction, PLAN_TOKEN};
use std::fmt;

/// Why an answer does not follow the four-level format.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// 1-based line of the answer text (one past the last line when the answer ended early).
    pub line: usize,
    /// The part of the format: `header`, `scene`, `events`, `risks`, `decision.rationale`,
    /// `decision.tokens`, `decision.lon`, `decision.lat` or `decision.plan`.
    pub field: &'static str,
    pub expected: String,
    /// What stood there instead (quoted), or `end of answer`.
    pub found: String,
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "line {}, {}: expected {}, found {}",
            self.line, self.field, self.expected, self.found
        )
    }
}

impl std::error::Error for ParseError {}

/// Parse an answer in the four-level format (see `docs/vlm.md`).
pub fn parse_answer(text: &str) -> Result<FourLevelAnswer, ParseError> {
    let mut lines = Lines::new(text);
    let scene = lines.section_text(SCENE_HEADER, EVENTS_HEADER, "scene")?;
    let events = lines.section_list(EVENTS_HEADER, RISKS_HEADER, "events")?;
    let risks = lines.section_list(RISKS_HEADER, DECISION_HEADER, "risks")?;
    let decision = lines.decision()?;
    Ok(FourLevelAnswer {
        scene,
        events,
        risks,
        decision,
    })
}

const HEADERS: [&str; 4] = [SCENE_HEADER, EVENTS_HEADER, RISKS_HEADER, DECISION_HEADER];

/// The non-blank, trimmed lines of the answer with their 1-based numbers.
struct Lines<'a> {
    lines: Vec<(usize, &'a str)>,
    pos: usize,
    end_line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        let lines: Vec<(usize, &str)> = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim()))
            .filter(|(_, l)| !l.is_empty())
            .collect();
        Lines {
            lines,
            pos: 0,
            end_line: text.lines().count() + 1,
        }
    }

    fn peek(&self) -> Option<(usize, &'a str)> {
        self.lines.get(self.pos).copied()
    }

    fn expect_header(&mut self, header: &'static str) -> Result<(), ParseError> {
        match self.peek() {
            Some((_, l)) if l == header => {
                self.pos += 1;
                Ok(())
            }
            Some((n, l)) => Err(ParseError {
                line: n,
                field: "header",
                expected: header_expectation(header, l),
                found: quote(l),
            }),
            None => Err(self.end("header", format!("the header `{header}` alone on its line"))),
        }
    }

    /// The body lines of a section: everything up to `next` (or the end).
    fn body(&mut self, next: Option<&'static str>) -> Result<Vec<(usize, &'a str)>, ParseError> {
        let mut body = Vec::new();
        while let Some((n, l)) = self.peek() {
            if Some(l) == next {
                break;
            }
            if let Some(h) = near_header(l) {
                return Err(ParseError {
                    line: n,
                    field: "header",
                    expected: match next {
                        Some(next) if next == h => {
                            format!(
                                "the header `{h}` written exactly (alone on its line, no markdown)"
                            )
                        }
                        Some(next) => format!("the header `{next}` next"),
                        None => "no further section header".to_string(),
                    },
                    found: quote(l),
                });
            }
            body.push((n, l));
            self.pos += 1;
        }
        Ok(body)
    }

    fn section_text(
        &mut self,
        header: &'static str,
        next: &'static str,
        field: &'static str,
    ) -> Result<String, ParseError> {
        self.expect_header(header)?;
        let body = self.body(Some(next))?;
        if body.is_empty() {
            return Err(self.here(field, "at least one line of text".to_string()));
        }
        Ok(join(&body))
    }

    fn section_list(
        &mut self,
        header: &'static str,
        next: &'static str,
        field: &'static str,
    ) -> Result<Vec<String>, ParseError> {
        self.expect_header(header)?;
        let body = self.body(Some(next))?;
        if body.is_empty() {
            return Err(self.here(
                field,
                format!("at least one item `- …` (write `- {NONE_ITEM}` for an empty list)"),
            ));
        }
        let mut items = Vec::new();
        for &(n, l) in &body {
            let Some(item) = l.strip_prefix('-').map(str::trim).filter(|s| !s.is_empty()) else {
                return Err(ParseError {
                    line: n,
                    field,
                    expected: "a list item starting with `- `".to_string(),
                    found: quote(l),
                });
            };
            items.push((n, item.to_string()));
        }
        let is_none = |s: &str| s.eq_ignore_ascii_case(NONE_ITEM);
        if items.iter().any(|(_, s)| is_none(s)) {
            if items.len() > 1 {
                let (n, s) = items
                    .iter()
                    .find(|(_, s)| is_none(s))
                    .cloned()
                    .unwrap_or_default();
                return Err(ParseError {
                    line: n,
                    field,
                    expected: format!("`- {NONE_ITEM}` only as the single item of an empty list"),
                    found: quote(&format!("- {s}")),
                });
            }
            return Ok(Vec::new());
        }
        Ok(items.into_iter().map(|(_, s)| s).collect())
    }

    fn decision(&mut self) -> Result<Decision, ParseError> {
        self.expect_header(DECISION_HEADER)?;
        let body = self.body(None)?;
        let Some((&(n, last), rationale)) = body.split_last() else {
            return Err(self.here(
                "decision.rationale",
                "a line of reasoning, then the final line `<lon:ACTION> <lat:ACTION> <plan>`"
                    .to_string(),
            ));
        };
        let (lon, lat) = parse_token_line(n, last)?;
        if rationale.is_empty() {
            return Err(ParseError {
                line: n,
                field: "decision.rationale",
                expected: "at least one line of reasoning before the decision tokens".to_string(),
                found: quote(last),
            });
        }
        Ok(Decision {
            rationale: join(rationale),
            lon,
            lat,
        })
    }

    /// An error at the current position (the next line, or the end of the answer).
    fn here(&self, field: &'static str, expected: String) -> ParseError {
        match self.peek() {
            Some((n, l)) => ParseError {
                line: n,
                field,
                expected,
                found: quote(l),
            },
            None => self.end(field, expected),
        }
    }

    fn end(&self, field: &'static str, expected: String) -> ParseError {
        ParseError {
            line: self.end_line,
            field,
            expected,
            found: "end of answer".to_string(),
        }
    }
}

/// Parse the final decision line into its longitudinal and lateral actions.
fn parse_token_line(n: usize, line: &str) -> Result<(LonAction, LatAction), ParseError> {
    let err = |field: &'static str, expected: String, found: &str| ParseError {
        line: n,
        field,
        expected,
        found: quote(found),
    };
    let shape = "a final line `<lon:ACTION> <lat:ACTION> <plan>`".to_string();
    let tokens = split_tokens(line).ok_or_else(|| err("decision.tokens", shape.clone(), line))?;
    if tokens.len() != 3 {
        return Err(err(
            "decision.tokens",
            format!("exactly three tokens ({shape}), not {}", tokens.len()),
            line,
        ));
    }
    let lon = tokens[0]
        .strip_prefix("<lon:")
        .and_then(|t| t.strip_suffix('>'))
        .and_then(LonAction::from_name)
        .ok_or_else(|| {
            err(
                "decision.lon",
                format!("one of {}", lon_tokens().join(", ")),
                tokens[0],
            )
        })?;
    let lat = tokens[1]
        .strip_prefix("<lat:")
        .and_then(|t| t.strip_suffix('>'))
        .and_then(LatAction::from_name)
        .ok_or_else(|| {
            err(
                "decision.lat",
                format!("one of {}", lat_tokens().join(", ")),
                tokens[1],
            )
        })?;
    if tokens[2] != PLAN_TOKEN {
        return Err(err("decision.plan", format!("`{PLAN_TOKEN}`"), tokens[2]));
    }
    Ok((lon, lat))
}

/// Split a line made only of `<…>` tokens (whitespace between them allowed).
fn split_tokens(line: &str) -> Option<Vec<&str>> {
    let mut tokens = Vec::new();
    let mut rest = line.trim_start();
    while !rest.is_empty() {
        if !rest.starts_with('<') {
            return None;
        }
        let end = rest.find('>')?;
        tokens.push(&rest[..=end]);
        rest = rest[end + 1..].trim_start();
    }
    (!tokens.is_empty()).then_some(tokens)
}

/// A line that is a section header up to case or markdown decoration (`**Risks:**`, `## EVENTS`).
fn near_header(line: &str) -> Option<&'static str> {
    let bare: String = line
        .chars()
        .filter(|c| !matches!(c, '*' | '#' | '_' | '`'))
        .collect::<String>()
        .trim()
        .to_ascii_uppercase();
    let bare = bare.trim_end_matches(':');
    HEADERS
        .into_iter()
        .find(|h| h.trim_end_matches(':') == bare)
}

fn header_expectation(header: &str, found: &str) -> String {
    match near_header(found) {
        Some(h) if h == header => {
            format!("the header `{header}` written exactly (alone on its line, no markdown)")
        }
        _ => format!("the header `{header}` alone on its line"),
    }
}

fn join(lines: &[(usize, &str)]) -> String {
    lines.iter().map(|(_, l)| *l).collect::<Vec<_>>().join("\n")
}

/// A line as it appears in an error: backquoted, cut at 80 characters.
fn quote(line: &str) -> String {
    const MAX: usize = 80;
    if line.chars().count() > MAX {
        let cut: String = line.chars().take(MAX).collect();
        format!("`{cut}…`")
    } else {
        format!("`{line}`")
    }
}
