//! Errors of reading, validating and importing scenes. Every error names the file, the
//! place in it (a JSON field path such as `agents[2].states[0].velocity[1]`, or an XML
//! element) and the problem.

use std::fmt;

/// One problem found in a scene: where and what.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Issue {
    /// Field path from the document root (`frames[3].t`), or `<root>`.
    pub path: String,
    pub problem: String,
}

impl fmt::Display for Issue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.path, self.problem)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The text is not JSON, or does not have the scene's shape.
    #[error("{file}: line {line}, column {column}{}: {message}", at_path(path))]
    Json {
        file: String,
        path: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// The document parsed but breaks the format's rules.
    #[error("{file}: invalid scene ({} problem{}):\n{}", issues.len(), if issues.len() == 1 { "" } else { "s" }, render_issues(issues))]
    Invalid { file: String, issues: Vec<Issue> },
    /// A source format (CommonRoad XML, a highway-env log, a nuReasoning export) could not be
    /// mapped onto the scene format.
    #[error("{file}: {place}: {problem}")]
    Import {
        file: String,
        place: String,
        problem: String,
    },
    /// The adapter computed a number that is not finite from a valid scene: a bug, reported
    /// rather than the fact dropped.
    #[error(
        "{file}: the scene adapter computed {value} for `{pred}`, which is not a finite number; \
         the scene passed validation, so this is a bug in drkl: please report it with the scene"
    )]
    NotFinite {
        file: String,
        pred: String,
        value: f64,
    },
}

fn at_path(path: &str) -> String {
    if path.is_empty() {
        String::new()
    } else {
        format!(", at {path}")
    }
}

fn render_issues(issues: &[Issue]) -> String {
    issues
        .iter()
        .map(|i| format!("  {i}"))
        .collect::<Vec<_>>()
        .join("\n")
}

impl SceneError {
    pub fn import(file: &str, place: impl Into<String>, problem: impl Into<String>) -> Self {
        SceneError::Import {
            file: file.to_string(),
            place: place.into(),
            problem: problem.into(),
        }
    }

    /// The file the error is about.
    pub fn file(&self) -> &str {
        match self {
            SceneError::Io { file, .. }
            | SceneError::Json { file, .. }
            | SceneError::Invalid { file, .. }
            | SceneError::Import { file, .. }
            | SceneError::NotFinite { file, .. } => file,
        }
    }
}
