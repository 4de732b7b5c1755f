//! What a traversal is asked: the path (its range checked and bounded once, for every front
//! end), the chains by the names they are reported under, and the traversal's own settings.

use crate::place::{MAX_STATIONS, Station};
use quasistatic_optimize::{Chain, SlipMeasure};

/// Why a path cannot be swept.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PathError {
    /// A number of the path that is not finite.
    #[error("the path's `{name}` is {value}")]
    NotFinite {
        /// Which number (`from`, `to`, `step`, `y`, `heading`).
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A step that is not positive.
    #[error("the path's step is {step}")]
    StepNotPositive {
        /// The step, m.
        step: f64,
    },
    /// An end before the start.
    #[error("the path ends at {to}, before its start {from}")]
    Reversed {
        /// The start, m.
        from: f64,
        /// The end, m.
        to: f64,
    },
    /// More stations than a traversal runs.
    #[error("the path from {from} to {to} every {step} has {count} positions, more than {max}")]
    TooManyStations {
        /// The start, m.
        from: f64,
        /// The end, m.
        to: f64,
        /// The step, m.
        step: f64,
        /// The stations it would have.
        count: f64,
        /// The bound, [`MAX_STATIONS`].
        max: usize,
    },
}

impl PathError {
    /// How to fix it.
    pub fn help(&self) -> &'static str {
        match self {
            PathError::NotFinite { .. } => {
                "give finite numbers, in metres (radians for the heading)"
            }
            PathError::StepNotPositive { .. } => "give a positive step, in metres",
            PathError::Reversed { .. } => "sweep forwards: give an end at or beyond the start",
            PathError::TooManyStations { .. } => "use a larger step or a shorter path",
        }
    }
}

/// A straight path of stations: the root frame's origin at world x = `from, from + step, ...`
/// up to `to` (both ends included, within rounding), at lateral `y` with `heading`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Path {
    from: f64,
    to: f64,
    step: f64,
    y: f64,
    heading: f64,
}

impl Path {
    /// The path from `from` to `to` every `step` metres, at `y = 0` heading along +x; an error
    /// for a non-finite number, a step that is not positive, `to` before `from`, or more than
    /// [`MAX_STATIONS`] stations.
    ///
    /// ```
    /// use quasistatic_placement::Path;
    /// let path = Path::new(0.0, 1.0, 0.25)?;
    /// assert_eq!(path.stations().len(), 5);
    /// assert!(Path::new(0.0, 1e12, 1e-6).is_err());
    /// # Ok::<(), quasistatic_placement::PathError>(())
    /// ```
    pub fn new(from: f64, to: f64, step: f64) -> Result<Path, PathError> {
        for (name, value) in [("from", from), ("to", to), ("step", step)] {
            if !value.is_finite() {
                return Err(PathError::NotFinite { name, value });
            }
        }
        if !(step > 0.0) {
            return Err(PathError::StepNotPositive { step });
        }
        if to < from {
            return Err(PathError::Reversed { from, to });
        }
        let count = Station::count_along(from, to, step);
        if !(count <= MAX_STATIONS as f64) {
            return Err(PathError::TooManyStations {
                from,
                to,
                step,
                count,
                max: MAX_STATIONS,
            });
        }
        Ok(Path {
            from,
            to,
            step,
            y: 0.0,
            heading: 0.0,
        })
    }

    /// The one station at world x = `x`.
    pub fn at(x: f64) -> Result<Path, PathError> {
        Path::new(x, x, 1.0)
    }

    /// The same path at lateral `y`, m.
    pub fn with_y(self, y: f64) -> Result<Path, PathError> {
        self.with("y", y).map(|p| Path { y, ..p })
    }

    /// The same path with the rover turned by `heading` about the vertical, rad.
    pub fn with_heading(self, heading: f64) -> Result<Path, PathError> {
        self.with("heading", heading).map(|p| Path { heading, ..p })
    }

    fn with(self, name: &'static str, value: f64) -> Result<Path, PathError> {
        if value.is_finite() {
            Ok(self)
        } else {
            Err(PathError::NotFinite { name, value })
        }
    }

    /// The first station's x, m.
    pub fn from(&self) -> f64 {
        self.from
    }

    /// The last station's x (as given), m.
    pub fn to(&self) -> f64 {
        self.to
    }

    /// The distance between stations, m.
    pub fn step(&self) -> f64 {
        self.step
    }

    /// The lateral position, m.
    pub fn y(&self) -> f64 {
        self.y
    }

    /// The heading, rad.
    pub fn heading(&self) -> f64 {
        self.heading
    }

    /// The stations, in order.
    pub fn stations(&self) -> Vec<Station> {
        Station::along(self.from, self.to, self.step, self.y, self.heading)
    }
}

/// A chain with the name its results are reported under, and whether it is the reference:
/// the certified optimum the other chains are judged against.
#[derive(Debug, Clone)]
pub struct NamedChain {
    /// The name (`exact`, `paper`, a file's name...).
    pub name: String,
    /// The chain.
    pub chain: Chain,
    /// Whether this is the reference chain (see [`NamedChain::reference`]); comparisons and
    /// plots follow it.
    pub reference: bool,
}

impl NamedChain {
    /// `chain` under `name`, as given, not the reference.
    pub fn new(name: impl Into<String>, chain: Chain) -> NamedChain {
        NamedChain {
            name: name.into(),
            chain,
            reference: false,
        }
    }

    /// `chain` under `name` as the reference of a comparison: it minimises the friction-cone
    /// measure (so that its required friction is the least friction that holds the rover,
    /// lateral forces included; the paper's measure on planar models) and keeps its certified
    /// reference.
    pub fn reference(name: impl Into<String>, mut chain: Chain) -> NamedChain {
        chain.settings.measure = SlipMeasure::FrictionCone;
        NamedChain {
            name: name.into(),
            chain,
            reference: true,
        }
    }

    /// `chain` under `name` as a strategy compared against the reference: without the
    /// certified reference of its own, which the reference chain gives.
    pub fn compared(name: impl Into<String>, mut chain: Chain) -> NamedChain {
        chain.settings.reference = false;
        NamedChain::new(name, chain)
    }

    /// The certified optimum as the reference (see [`NamedChain::reference`]).
    pub fn exact() -> NamedChain {
        NamedChain::reference("exact", Chain::exact())
    }

    /// The paper's chain, compared against the reference.
    pub fn paper() -> NamedChain {
        NamedChain::compared("paper", Chain::paper())
    }

    /// The equal-torque stage alone, compared against the reference.
    pub fn equal_torques() -> NamedChain {
        NamedChain::compared("equal_torques", Chain::equal_torques())
    }

    /// The built-in chain called `name` (see [`Chain::builtin`]) as a traversal runs it: the
    /// certified `exact` chain as the reference, the others compared against it; `None` for
    /// any other name (a chain file, for the caller to read).
    pub fn builtin(name: &str) -> Option<NamedChain> {
        let chain = Chain::builtin(name)?;
        Some(if name == "exact" {
            NamedChain::reference(name, chain)
        } else {
            NamedChain::compared(name, chain)
        })
    }

    /// The chain a comparison follows among `chains`: the reference, else the last one.
    pub fn followed(chains: &[NamedChain]) -> Option<&NamedChain> {
        chains.iter().find(|c| c.reference).or(chains.last())
    }
}

/// How a traversal treats lift-off and contact events, and the threads it runs on.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct TraverseSettings {
    /// The normal force a wheel must be able to carry to stay down, N: a wheel whose normal
    /// force cannot reach it lifts. `None`: the smallest `n_min` of the chains (whatever their
    /// order).
    pub lift_n_min: Option<f64>,
    /// Add the positions just after every contact event, so that the required friction does
    /// not miss a peak between stations (default: true).
    pub events: bool,
    /// The threads the positions are optimised on (default: rayon's global pool).
    pub parallelism: crate::Parallelism,
}

impl Default for TraverseSettings {
    fn default() -> Self {
        TraverseSettings {
            lift_n_min: None,
            events: true,
            parallelism: crate::Parallelism::default(),
        }
    }
}

impl TraverseSettings {
    /// The settings with lift-off at `n_min` newtons.
    pub fn with_lift_n_min(self, n_min: f64) -> TraverseSettings {
        TraverseSettings {
            lift_n_min: Some(n_min),
            ..self
        }
    }

    /// The settings with the positions optimised on `parallelism`.
    pub fn with_parallelism(self, parallelism: crate::Parallelism) -> TraverseSettings {
        TraverseSettings {
            parallelism,
            ..self
        }
    }

    /// The settings with or without the event positions.
    pub fn with_events(self, events: bool) -> TraverseSettings {
        TraverseSettings { events, ..self }
    }
}
