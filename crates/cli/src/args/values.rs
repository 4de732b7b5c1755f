//! Typed values of the command line: the words `--measure` accepts.

use clap::ValueEnum;

/// The slip measure `optimize` minimises.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The paper's `|T|/N` at every wheel.
    Paper,
    /// The friction cone `sqrt(T^2 + L^2)/N` where a contact carries a lateral force `L`.
    Cone,
}
