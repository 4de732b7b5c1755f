//! The option groups several commands share, each documented once and flattened into the
//! commands' `Args` (`#[command(flatten)]`), and the helpers with which a command adjusts one
//! through `#[command(mut_arg(ID, ...))]`: another default, or its own words for what an
//! output file holds.

use super::values::number;
use clap::{Arg, Args};
use std::path::PathBuf;

/// The model file and its state, with the format of the output: the options of every command
/// that studies one model.
#[derive(Args, Debug, Clone)]
pub struct Common {
    /// The model file (RON).
    pub model: PathBuf,
    /// A named state of the model file (default: every state variable at its default).
    #[arg(long)]
    pub state: Option<String>,
    /// Sets a state variable, VAR=VALUE (repeatable).
    #[arg(long = "set", value_name = "VAR=VALUE")]
    pub set: Vec<String>,
    /// Overrides a model parameter, NAME=VALUE (repeatable): a design variant without editing
    /// the file.
    #[arg(long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
    /// `--json`.
    #[command(flatten)]
    pub format: Format,
}

/// The terrain and the path's lateral offset, heading and chains.
#[derive(Args, Debug, Clone)]
pub struct Ground {
    /// The terrain: `flat`, `step:at=X,height=H`, `ramp:at=X,length=L,rise=H`,
    /// `sine:at=X,length=L,amplitude=A`, `stairs:at=X,rise=H,run=D,count=N`,
    /// `profile:FILE.csv`, `heightmap:FILE.csv,...` or a terrain file (RON).
    #[arg(long)]
    pub terrain: String,
    /// `--y`, `--heading`.
    #[command(flatten)]
    pub offset: Offset,
    /// `--chains`.
    #[command(flatten)]
    pub chains: Chains,
}

/// `--json`: the format of the output.
#[derive(Args, Debug, Clone, Copy)]
pub struct Format {
    /// Machine-readable JSON output.
    #[arg(long)]
    pub json: bool,
}

/// `--force`: whether existing output files are replaced.
#[derive(Args, Debug, Clone, Copy)]
pub struct Overwrite {
    /// Replace existing output files (a symbolic link is never written through).
    #[arg(long)]
    pub force: bool,
}

/// `--csv FILE`: a tidy table of the results. A command says what its rows are with [`rows`].
#[derive(Args, Debug, Clone)]
pub struct Table {
    /// Also write a tidy table of the results to this CSV file.
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// `--plot PREFIX`: a picture of the results, as SVG and PNG. A command says what it draws
/// with [`drawing`].
#[derive(Args, Debug, Clone)]
pub struct Plot {
    /// Also draw the results: PREFIX.svg, PREFIX.png.
    #[arg(long, value_name = "PREFIX")]
    pub plot: Option<PathBuf>,
}

/// `--from`, `--to`, `--step`: the stations of a path, required unless a command gives them
/// defaults ([`default_to`]).
#[derive(Args, Debug, Clone, Copy)]
pub struct Stations {
    /// First station (world x of the root frame's origin), m.
    #[arg(long, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub from: f64,
    /// Last station, m.
    #[arg(long, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub to: f64,
    /// Distance between stations, m.
    #[arg(long, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub step: f64,
}

impl Stations {
    /// `(from, to, step)`.
    pub fn range(self) -> (f64, f64, f64) {
        (self.from, self.to, self.step)
    }
}

/// `--y`, `--heading`: where the rover stands across the path and which way it faces.
#[derive(Args, Debug, Clone, Copy)]
pub struct Offset {
    /// World y of the root frame's origin, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub y: f64,
    /// Heading about the world vertical, rad.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true, value_parser = number::<f64>)]
    pub heading: f64,
}

/// `--chains LIST`: the strategies compared.
#[derive(Args, Debug, Clone)]
pub struct Chains {
    /// Comma list of `equal_torques`, `paper`, `exact` or chain files.
    #[arg(long, default_value = "equal_torques,paper,exact")]
    pub chains: String,
}

/// `--chain NAME`: the one strategy run.
#[derive(Args, Debug, Clone)]
pub struct Chain {
    /// `paper`, `exact`, `equal_torques` or a chain file (RON).
    #[arg(long, default_value = "exact")]
    pub chain: String,
}

/// For `mut_arg`: the argument optional, with the default `value` (which `--help` shows).
pub fn default_to(value: &'static str) -> impl FnOnce(Arg) -> Arg {
    move |a| a.required(false).default_value(value)
}

/// For `mut_arg("csv", ...)`: the help of [`Table`]'s `--csv` for a table of one row per
/// `what`.
pub fn rows(what: &str) -> impl FnOnce(Arg) -> Arg {
    let help = format!("Also write a tidy table, one row per {what}, to this CSV file");
    move |a| a.help(help)
}

/// For `mut_arg("plot", ...)`: the help of [`Plot`]'s `--plot` for a picture of `what`.
pub fn drawing(what: &str) -> impl FnOnce(Arg) -> Arg {
    let help = format!("Also draw {what}: PREFIX.svg, PREFIX.png");
    move |a| a.help(help)
}
