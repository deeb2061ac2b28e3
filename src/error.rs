//! The one error type of the library. Every message names what went wrong in terms a user
//! can act on; the CLI prints it without a backtrace and exits non-zero.

use thiserror::Error;

#[derive(Debug, Error)]
pub enum Error {
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: {}{message}", if field.is_empty() { String::new() } else { format!("field `{field}`: ") })]
    Json {
        file: String,
        field: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("field `{field}`: {reason}")]
    Invalid { field: String, reason: String },
    #[error("the scene is too large: {particles} particles and a neighbour grid of {cells} cells over the domain would need about {needed_gib:.1} GiB of memory, and {available_gib:.1} GiB is available; use a larger dx, or a domain no larger than the water needs")]
    TooLarge {
        particles: u64,
        cells: u64,
        needed_gib: f64,
        available_gib: f64,
    },
    #[error("the scene seeds no fluid particle: check water regions, fill levels and dx")]
    Empty,
    #[error("output directory {dir} holds a different earlier run ({reason}); choose another --out or pass --force")]
    OutputExists { dir: String, reason: String },
    #[error("the run became unstable at t = {time:.6} s (step {step}): {reason}. Outputs written before this point are kept")]
    Unstable {
        time: f64,
        step: u64,
        reason: String,
    },
    #[error("the run was stopped at t = {time:.6} s; its outputs and its last checkpoint are kept, and resuming goes on from that checkpoint")]
    Stopped { time: f64 },
    #[error("cannot resume the run in {dir}: {reason}")]
    Resume { dir: String, reason: String },
    #[error("GPU: {0}")]
    Gpu(String),
}

pub type Result<T> = std::result::Result<T, Error>;
