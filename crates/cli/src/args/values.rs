//! Typed values of the command line: the words `--measure`, `--obstacle` and `--metric`
//! accept, converted into the library's types here.

use clap::ValueEnum;
use miette::{Result, miette};
use quasistatic::capability::Obstacle;

/// The slip measure `optimize` minimises.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The paper's `|T|/N` at every wheel.
    Paper,
    /// The friction cone `sqrt(T^2 + L^2)/N` where a contact carries a lateral force `L`.
    Cone,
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

#[cfg(test)]
mod tests {
    use super::*;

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
