//! Errors of the participant SDK (ports, handshake, step loop, outputs) and of the header
//! check of a step message.

use std::path::PathBuf;
use std::time::Duration;

/// A step message of another version, layout, run or step (see `protocol::Header::check`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what}: expected {expected}, received {found}")]
pub struct Mismatch {
    pub what: String,
    pub expected: String,
    pub found: String,
}

/// Errors of a participant.
#[derive(Debug, thiserror::Error)]
pub enum SdkError {
    #[error("environment variable {var}: {problem}")]
    Env { var: &'static str, problem: String },
    /// An iceoryx2 call failed; `source` is iceoryx2's own error.
    #[error("iceoryx2: {context}")]
    Ipc {
        context: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync + 'static>,
    },
    #[error(transparent)]
    Mismatch(#[from] Mismatch),
    /// The run's step board (shared memory, `participant::board`) could not be made or used.
    #[error("step board {name}: {problem}")]
    Board { name: String, problem: String },
    #[error("the launcher stopped the run")]
    Stopped,
    #[error("timed out after {0:?} waiting for {1}")]
    Timeout(Duration, String),
    /// The model behind the participant failed; `source` is the model's error.
    #[error("model")]
    Model(#[source] Box<dyn std::error::Error + Send + Sync + 'static>),
    /// The vehicle model found no static equilibrium in the settle phase.
    #[error("static equilibrium")]
    Settle(#[source] Box<dyn std::error::Error + Send + Sync + 'static>),
    #[error("writing output {path}")]
    Io { path: PathBuf, source: std::io::Error },
    #[error("output: {0}")]
    Output(String),
    #[error("reading scenario {path}")]
    ReadScenario { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Scenario(#[from] crate::ScenarioError),
}

impl SdkError {
    /// A model's error, its causes kept.
    pub fn model(e: impl Into<Box<dyn std::error::Error + Send + Sync + 'static>>) -> Self {
        SdkError::Model(e.into())
    }
}
