//! Typed values of the command line: the words `--measure`, `--obstacle` and `--metric`
//! accept, converted into the library's types here, and the parsers of number options, which
//! take negative numbers after a space (`--step -0.01`).

use clap::ValueEnum;
use miette::{Result, miette};
use quasistatic::capability::Obstacle;
use std::fmt::Display;
use std::str::FromStr;

/// The slip measure `optimize` minimises.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The paper's `|T|/N` at every wheel.
    Paper,
    /// The friction cone `sqrt(T^2 + L^2)/N` where a contact carries a lateral force `L`.
    Cone,
}

impl From<Measure> for quasistatic::optimize::SlipMeasure {
    fn from(m: Measure) -> Self {
        match m {
            Measure::Paper => quasistatic::optimize::SlipMeasure::Traction,
            Measure::Cone => quasistatic::optimize::SlipMeasure::FrictionCone,
        }
    }
}

/// The obstacle `climb` climbs, of each height of `--heights`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClimbObstacle {
    /// One step.
    Step,
    /// Stairs of `--count` steps every `--run` metres.
    Stairs,
}

impl ClimbObstacle {
    /// The library's obstacle; stairs with the tread length `run` (m) and `count` steps,
    /// both positive.
    pub fn with(self, run: f64, count: u64) -> Result<Obstacle> {
        match self {
            ClimbObstacle::Step => Ok(Obstacle::Step),
            ClimbObstacle::Stairs if run.is_finite() && run > 0.0 && count > 0 => {
                Ok(Obstacle::Stairs { run, count })
            }
            ClimbObstacle::Stairs => Err(miette!(
                help = "for example --run 0.3 --count 3",
                "stairs need a positive --run and --count"
            )),
        }
    }
}

/// The obstacle `compare` climbs: a step (`climb` also climbs stairs).
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum CompareObstacle {
    /// One step.
    Step,
}

impl From<CompareObstacle> for Obstacle {
    fn from(o: CompareObstacle) -> Obstacle {
        match o {
            CompareObstacle::Step => Obstacle::Step,
        }
    }
}

/// What `sweep` computes for each design; the library's metric
/// (`quasistatic::capability::sweep::Metric`) is built from it and the other options.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum SweepMetric {
    /// The largest step climbed per chain and friction coefficient (`--heights`, `--mu`).
    Climb,
    /// The steepest slopes held per friction coefficient and the tip-over angles (`--mu`).
    Gradeability,
    /// The friction required along a path (`--terrain`, `--from`, `--to`, `--step`).
    Traverse,
}

impl SweepMetric {
    /// The word on the command line, as the JSON output names the metric.
    pub fn name(self) -> &'static str {
        match self {
            SweepMetric::Climb => "climb",
            SweepMetric::Gradeability => "gradeability",
            SweepMetric::Traverse => "traverse",
        }
    }
}

/// Whether `text`, the value of an option that accepts values beginning with `-`, is rather
/// the next option (`--step --csv out.csv`, the step forgotten).
fn is_option(text: &str) -> bool {
    text.starts_with("--")
        || text
            .strip_prefix('-')
            .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_alphabetic()))
}

/// The message for an option found where a value should be.
fn missing(text: &str) -> String {
    format!("the value is missing (`{text}` is an option)")
}

/// The value parser of a number option. Such options accept values that begin with `-`
/// (`allow_hyphen_values`), since clap takes only some negative numbers for values otherwise
/// (not `-1e-3`); an option given where the number should be is reported as such.
pub fn number<T>(text: &str) -> std::result::Result<T, String>
where
    T: FromStr,
    T::Err: Display,
{
    text.parse().map_err(|e: T::Err| {
        if is_option(text) {
            missing(text)
        } else {
            e.to_string()
        }
    })
}

/// The value parser of an option holding a list of numbers (`--mu 0.5,1`, `--view -0.2,0.4`),
/// read by its command: as [`number`], it accepts a value beginning with `-` unless that is an
/// option.
pub fn numbers(text: &str) -> std::result::Result<String, String> {
    // `-inf,1` begins with a number, which its command may refuse.
    let first = text.split([',', ':']).next().unwrap_or_default();
    if is_option(text) && first.parse::<f64>().is_err() {
        Err(missing(text))
    } else {
        Ok(text.to_string())
    }
}

/// Ends the program on a usage error. clap's own message, but where the unexpected argument
/// is a negative number (`--set pitch -0.1`, where `pitch=-0.1` was meant), clap's tip to
/// write `-- -0` is wrong for this program: the message says where a negative number goes.
pub fn usage_error(e: clap::Error, args: impl Iterator<Item = String>) -> std::process::ExitCode {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() == ErrorKind::UnknownArgument
        && let Some(ContextValue::String(found)) = e.get(ContextKind::InvalidArg)
    {
        // clap names only the short-flag part of `-0.1` (`-0`): find the whole token.
        // (`found` starts with `-`, so a token that parses is a negative number.)
        let number = args
            .filter(|a| a.starts_with(found.as_str()))
            .find(|a| a.parse::<f64>().is_ok());
        if let Some(number) = number {
            crate::out::error_line(format_args!(
                "error: unexpected value '{number}': a negative number is the value of the option before it\n\n  tip: give it to its option, as `--step {number}` or `--step={number}`; `--set` and `--param` take NAME=VALUE, as `--set pitch={number}`\n\nFor more information, try '--help'."
            ));
            return std::process::ExitCode::from(2);
        }
    }
    e.exit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_numbers_are_numbers_and_options_are_not() {
        assert_eq!(number::<f64>("-0.01"), Ok(-0.01));
        assert_eq!(number::<f64>("-1e-3"), Ok(-1e-3));
        assert_eq!(number::<f64>("-.5"), Ok(-0.5));
        assert!(number::<f64>("--csv").is_err_and(|e| e.contains("`--csv` is an option")));
        assert!(number::<f64>("-x").is_err_and(|e| e.contains("is an option")));
        assert!(number::<f64>("abc").is_err_and(|e| !e.contains("option")));
        assert!(number::<usize>("-1").is_err_and(|e| !e.contains("option")));
        assert_eq!(numbers("-0.2,0.4").as_deref(), Ok("-0.2,0.4"));
        assert!(numbers("--json").is_err());
        assert!(numbers("-x").is_err());
        assert_eq!(numbers("-inf,1").as_deref(), Ok("-inf,1"));
        assert_eq!(numbers("-1r:2r:1r").as_deref(), Ok("-1r:2r:1r"));
    }

    #[test]
    fn stairs_need_a_positive_run_and_count() {
        assert_eq!(ClimbObstacle::Step.with(0.0, 0).ok(), Some(Obstacle::Step));
        assert_eq!(
            ClimbObstacle::Stairs.with(0.3, 2).ok(),
            Some(Obstacle::Stairs { run: 0.3, count: 2 })
        );
        assert!(ClimbObstacle::Stairs.with(0.3, 0).is_err());
        assert!(ClimbObstacle::Stairs.with(f64::NAN, 3).is_err());
    }

    #[test]
    fn every_metric_is_named_by_its_word() {
        for m in SweepMetric::value_variants() {
            let word = m.to_possible_value().map(|v| v.get_name().to_string());
            assert_eq!(word.as_deref(), Some(m.name()));
        }
    }
}
