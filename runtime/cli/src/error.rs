//! The one error type of the command line: a message for people, exit status 1.

#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Scene(#[from] drkl_scene::SceneError),
    /// Bad input or a failed step, already phrased for people (file, place, problem).
    #[error("{0}")]
    Message(String),
    #[error("{path}: cannot write: {source}")]
    Write {
        path: String,
        #[source]
        source: std::io::Error,
    },
}

impl CliError {
    pub fn msg(m: impl Into<String>) -> Self {
        CliError::Message(m.into())
    }
}

pub type CliResult<T = ()> = Result<T, CliError>;
