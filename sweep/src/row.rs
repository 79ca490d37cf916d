//! One run of a sweep as a table row: its index, how it ended, the values
//! it was given and the figures it gave.

use serde::{Deserialize, Serialize};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The run reached its stop time (or an instance ended it there, not
    /// as an error).
    Done,
    /// The run started and an FMU stopped it with an error (its reason).
    Failed,
    /// The run could not be set up or run at all (a parameter an FMU
    /// refused, a missing file, a panic in the master).
    Error,
}

impl Status {
    pub const ALL: [Status; 3] = [Status::Done, Status::Failed, Status::Error];

    pub fn name(self) -> &'static str {
        match self {
            Status::Done => "done",
            Status::Failed => "failed",
            Status::Error => "error",
        }
    }

    pub fn parse(text: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == text)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One run. Nothing in it depends on the machine's speed (no wall time),
/// so that a table is the same bit for bit however it was computed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub index: u64,
    pub status: Status,
    /// Why a run did not end as `done` (the master's or the FMU's
    /// message), or which instance ended it early; `None` otherwise.
    pub reason: Option<String>,
    /// The simulated time the run got to [s]; `None` if it never started.
    pub time_reached: Option<f64>,
    /// `(instance.variable, value)` in the spec's order.
    pub parameters: Vec<(String, f64)>,
    /// `(figure, value)` in the spec's order; `None` where the run gave
    /// none (a run that did not end as `done`, a gross error without an
    /// accepted trial).
    pub figures: Vec<(String, Option<f64>)>,
}

impl Row {
    /// The value of figure `name`, if the row has one.
    pub fn figure(&self, name: &str) -> Option<f64> {
        self.figures
            .iter()
            .find(|(n, _)| n == name)
            .and_then(|(_, v)| *v)
    }

    /// The value of parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }

    /// Equal bit for bit (`==` on floats would call 0.0 and -0.0 equal and
    /// a NaN unequal to itself).
    pub fn same_bits(&self, other: &Row) -> bool {
        let bits = |x: &Option<f64>| x.map(f64::to_bits);
        self.index == other.index
            && self.status == other.status
            && self.reason == other.reason
            && bits(&self.time_reached) == bits(&other.time_reached)
            && self.parameters.len() == other.parameters.len()
            && self
                .parameters
                .iter()
                .zip(&other.parameters)
                .all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits())
            && self.figures.len() == other.figures.len()
            && self
                .figures
                .iter()
                .zip(&other.figures)
                .all(|(a, b)| a.0 == b.0 && bits(&a.1) == bits(&b.1))
    }
}
