//! One decision step: ask the VLM, parse the four-level answer (asking again, with the parse
//! error as a correction, a bounded number of times), and form d_s.

use crate::answer::FourLevelAnswer;
use crate::backend::{HiddenOutcome, Vlm, VlmError};
use crate::parse::{parse_answer, ParseError};
use crate::repr::{decision_tokens, DecisionRepr, ReprError, TokenEmbedding};
use crate::request::VlmRequest;

/// The result of one decision step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decided {
    pub answer: FourLevelAnswer,
    pub repr: DecisionRepr,
    /// How many answers it took (1 when the first was well-formed).
    pub attempts: u32,
    /// The accepted answer's raw text.
    pub text: String,
}

#[derive(Debug, thiserror::Error)]
pub enum DecideError {
    #[error(transparent)]
    Vlm(#[from] VlmError),
    #[error("{backend}: the answer did not follow the four-level format after {attempts} attempts; last error: {error}")]
    Malformed {
        backend: String,
        attempts: u32,
        error: ParseError,
        /// The last answer, for the log.
        text: String,
    },
    #[error("{backend}: the decision tokens' hidden states do not match the parsed answer after {attempts} attempts: {detail}")]
    Unaligned {
        backend: String,
        attempts: u32,
        detail: String,
    },
    #[error("{backend}: {error}")]
    Repr { backend: String, error: ReprError },
}

/// Drives a backend to a parsed answer and d_s.
pub struct Decider<'a> {
    vlm: &'a dyn Vlm,
    fallback: &'a TokenEmbedding,
    /// Answers asked for in all (at least 1): the first, then retries on malformed output.
    max_attempts: u32,
}

impl<'a> Decider<'a> {
    pub fn new(vlm: &'a dyn Vlm, fallback: &'a TokenEmbedding, max_attempts: u32) -> Self {
        Decider {
            vlm,
            fallback,
            max_attempts: max_attempts.max(1),
        }
    }

    pub fn decide(&self, request: &VlmRequest) -> Result<Decided, DecideError> {
        let backend = self.vlm.describe();
        let mut current = request.clone();
        let mut attempt = 0;
        loop {
            attempt += 1;
            let reply = self.vlm.generate(&current)?;
            let problem = match parse_answer(&reply.text) {
                Err(error) => Problem::Format(error),
                Ok(answer) => match self.repr(&answer, reply.hidden, &backend) {
                    Ok(repr) => {
                        return Ok(Decided {
                            answer,
                            repr,
                            attempts: attempt,
                            text: reply.text,
                        })
                    }
                    Err(p) => p,
                },
            };
            if attempt >= self.max_attempts {
                return Err(match problem {
                    Problem::Format(error) => DecideError::Malformed {
                        backend,
                        attempts: attempt,
                        error,
                        text: reply.text,
                    },
                    Problem::Unaligned(detail) => DecideError::Unaligned {
                        backend,
                        attempts: attempt,
                        detail,
                    },
                    Problem::Repr(error) => DecideError::Repr { backend, error },
                });
            }
            if let Problem::Repr(error) = problem {
                // A backend returning inconsistent widths will do so again.
                return Err(DecideError::Repr { backend, error });
            }
            current.prompt = correction_prompt(&request.prompt, &problem.describe());
        }
    }

    fn repr(
        &self,
        answer: &FourLevelAnswer,
        hidden: HiddenOutcome,
        backend: &str,
    ) -> Result<DecisionRepr, Problem> {
        match hidden {
            HiddenOutcome::NotProvided => Ok(self.fallback.embed(&answer.decision)),
            HiddenOutcome::Unaligned(why) => Err(Problem::Unaligned(why)),
            HiddenOutcome::Found(states) => {
                let parsed = decision_tokens(&answer.decision);
                if states.tokens != parsed {
                    return Err(Problem::Unaligned(format!(
                        "states were taken at {} but the answer ends with {}",
                        states.tokens.join(" "),
                        parsed.join(" ")
                    )));
                }
                DecisionRepr::from_hidden(states, backend).map_err(Problem::Repr)
            }
        }
    }
}

enum Problem {
    Format(ParseError),
    Unaligned(String),
    Repr(ReprError),
}

impl Problem {
    fn describe(&self) -> String {
        match self {
            Problem::Format(e) => e.to_string(),
            Problem::Unaligned(d) => d.clone(),
            Problem::Repr(e) => e.to_string(),
        }
    }
}

/// The prompt for a retry: the original prompt and what was wrong with the previous answer.
pub fn correction_prompt(prompt: &str, problem: &str) -> String {
    format!(
        "{prompt}\n\nYour previous answer did not follow the required format ({problem}). \
         Answer again from the start, following the format exactly."
    )
}
