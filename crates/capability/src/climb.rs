//! The climbing envelope: the friction coefficient each torque strategy needs to take the
//! rover over an obstacle of a given height, and the largest height it climbs for a given
//! friction coefficient.

use crate::events::sweep_with_events;
use crate::{CapabilityError, Heights};
use quasistatic_placement::{
    LiftCache, NamedChain, PositionStatus, Rover, Station, StrategyStatus, Traversal,
};
use quasistatic_terrain::{Terrain, TerrainKind};
use serde::Serialize;
use std::collections::BTreeMap;

/// The obstacle of a climb, with its face at world x = 0.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Obstacle {
    /// One step of the climb's height.
    Step,
    /// `count` steps of the climb's height every `run` metres.
    Stairs {
        /// Tread length, m.
        run: f64,
        /// Number of steps.
        count: u64,
    },
}

/// What a climb does.
#[derive(Debug, Clone, PartialEq)]
pub struct ClimbSettings {
    /// The obstacle.
    pub obstacle: Obstacle,
    /// The heights (metres, or wheel radii resolved against the rover's largest wheel).
    pub heights: Heights,
    /// The friction coefficients for which `h_max` is searched.
    pub mus: Vec<f64>,
    /// Distance between stations, m (default: a tenth of the largest wheel radius).
    pub spacing: Option<f64>,
    /// Bisection steps of the search for `h_max` between two heights of the grid.
    pub refine: usize,
}

/// One height of a climb.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct HeightRow {
    /// Obstacle height, m.
    pub height: f64,
    /// The height in wheel radii.
    pub h_over_r: f64,
    /// Per strategy: the friction to climb, the largest required friction along the path
    /// (where a wheel is in the obstacle's corner, that of the climbing configuration: the
    /// ground contact's normal force at zero, the lift-off condition of step climbing), null
    /// where the strategy fails somewhere on it.
    pub required_mu: BTreeMap<String, Option<f64>>,
    /// Per strategy: why it fails (a reason other than friction), null where it does not.
    pub failure: BTreeMap<String, Option<String>>,
}

/// What [`climb`] finds.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ClimbReport {
    /// Model name.
    pub model: String,
    /// The obstacle.
    pub obstacle: Obstacle,
    /// The largest wheel radius, m.
    pub radius: f64,
    /// One row per height.
    pub heights: Vec<HeightRow>,
    /// Per friction coefficient (as text, `"0.5"`), per strategy: the largest height climbed,
    /// m (0 when not even the lowest; the top of the range when every height is climbed).
    pub h_max: BTreeMap<String, BTreeMap<String, f64>>,
    /// Per friction coefficient and strategy, as `h_max`: why the envelope ends there, at the
    /// lowest height found not climbed (the friction it needs, or the strategy's failure and
    /// its reason); none where every height of the range is climbed.
    pub limit: BTreeMap<String, BTreeMap<String, Option<ClimbLimit>>>,
}

/// Why a climbing envelope ends where it does: at `height`, the lowest height found not
/// climbed (the first of the grid, or the bisection's upper end).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct ClimbLimit {
    /// The height, m.
    pub height: f64,
    /// The friction the strategy needs there, where it climbs with more friction than given.
    pub required_mu: Option<f64>,
    /// Why the strategy fails there, where friction is not the reason (as
    /// [`HeightRow::failure`]).
    pub failure: Option<String>,
}

impl std::fmt::Display for ClimbLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.failure, self.required_mu) {
            (Some(why), _) => write!(f, "at {:.4} m: {why}", self.height),
            (None, Some(mu)) => write!(
                f,
                "at {:.4} m, where it needs friction {mu:.4}",
                self.height
            ),
            (None, None) => write!(f, "at {:.4} m", self.height),
        }
    }
}

/// A climb in progress: the model, its placement structure, the strategies and the caches it
/// shares with the model's other climbs and traversals. A program asks
/// `quasistatic::Pipeline::climb`, which builds one from what the pipeline owns.
pub struct Climb<'a> {
    model: &'a quasistatic_model::Model,
    plan: &'a quasistatic_statics::ReductionPlan,
    rover: &'a Rover,
    chains: &'a [NamedChain],
    lifts: &'a LiftCache,
}

impl<'a> Climb<'a> {
    /// A climb of `model` (with its `plan` and `rover` structure) judged by `chains`, sharing
    /// the sub-models and workspaces of `lifts` (so that every height and every climb of a
    /// model reuses them).
    pub fn new(
        model: &'a quasistatic_model::Model,
        plan: &'a quasistatic_statics::ReductionPlan,
        rover: &'a Rover,
        chains: &'a [NamedChain],
        lifts: &'a LiftCache,
    ) -> Climb<'a> {
        Climb {
            model,
            plan,
            rover,
            chains,
            lifts,
        }
    }
}

impl Climb<'_> {
    /// The terrain of the obstacle at height `h`.
    fn terrain(&self, obstacle: Obstacle, h: f64) -> Result<Terrain, CapabilityError> {
        let kind = match obstacle {
            Obstacle::Step => TerrainKind::Step {
                at: 0.0,
                height: h,
                y_min: None,
                y_max: None,
            },
            Obstacle::Stairs { run, count } => TerrainKind::Stairs {
                at: 0.0,
                rise: h,
                run,
                count,
                y_min: None,
                y_max: None,
            },
        };
        Ok(Terrain::from_kind(&kind, std::path::Path::new("."))?)
    }

    /// The stations from the rover wholly before the obstacle to wholly past it; an error
    /// when there would be more than [`MAX_STATIONS`](quasistatic_placement::MAX_STATIONS).
    fn stations(&self, obstacle: Obstacle, spacing: f64) -> Result<Vec<Station>, CapabilityError> {
        let state = self.model.default_state();
        let eval = self.rover.evaluate(&state);
        let r = self.rover.max_wheel_radius();
        let front = eval
            .centres
            .iter()
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max)
            + r;
        let rear = eval
            .centres
            .iter()
            .map(|c| c.x)
            .fold(f64::INFINITY, f64::min)
            - r;
        let extent = match obstacle {
            Obstacle::Step => 0.0,
            Obstacle::Stairs { run, count } => run * count.saturating_sub(1) as f64,
        };
        let (from, to) = (-front - r, extent - rear + r);
        // The library's path bounds the count of positions (one bound for every sweep).
        let n = ((to - from) / spacing).ceil().max(1.0);
        let path = quasistatic_placement::Path::new(from, from + n * spacing, spacing)?;
        Ok(path.stations())
    }

    /// One height: per strategy its required friction or its failure.
    fn at_height(
        &self,
        obstacle: Obstacle,
        h: f64,
        spacing: f64,
    ) -> Result<HeightRow, CapabilityError> {
        let terrain = self.terrain(obstacle, h)?;
        let t = Traversal::new(
            self.model,
            self.plan,
            self.rover,
            &terrain,
            self.chains,
            self.lifts,
            Default::default(),
        );
        let stations = self.stations(obstacle, spacing)?;
        let report = sweep_with_events(&t, &stations, &|| {})?;
        let r = self.rover.max_wheel_radius();
        let mut row = HeightRow {
            height: h,
            h_over_r: h / r,
            required_mu: BTreeMap::new(),
            failure: BTreeMap::new(),
        };
        for NamedChain { name, .. } in self.chains {
            let mut worst: f64 = 0.0;
            let mut failure: Option<String> = None;
            for p in &report.positions {
                // Where a wheel is in a corner, the climb is judged on the climbing
                // configuration (the ground contact released), not on holding still.
                let (word, message) = match &p.climb {
                    Some(c) => (c.status, &c.message),
                    None => (p.status, &p.message),
                };
                let strategy = p.strategies.get(name).map(|s| match (&p.climb, &s.climb) {
                    (Some(_), Some(c)) => c.as_ref(),
                    _ => s,
                });
                let reason = if word != PositionStatus::Placed {
                    Some(format!(
                        "{word} at s = {:.4} m{}{}",
                        p.s,
                        if p.climb.is_some() { " (climbing)" } else { "" },
                        message
                            .as_ref()
                            .map(|m| format!(" ({m})"))
                            .unwrap_or_default()
                    ))
                } else {
                    match strategy {
                        Some(s) if s.status == StrategyStatus::Solved => {
                            worst = worst.max(s.required_mu.unwrap_or(f64::INFINITY));
                            None
                        }
                        Some(s) => Some(format!(
                            "{} at s = {:.4} m{}: {}",
                            s.status,
                            p.s,
                            if p.climb.is_some() { " (climbing)" } else { "" },
                            s.why().unwrap_or("no reason given")
                        )),
                        None => Some(format!("no result at s = {:.4} m", p.s)),
                    }
                };
                if failure.is_none() {
                    failure = reason;
                }
            }
            row.required_mu
                .insert(name.clone(), failure.is_none().then_some(worst));
            row.failure.insert(name.clone(), failure);
        }
        Ok(row)
    }
}

/// The climbing envelope of `c` (see [`ClimbReport`]). Each height is a sweep with events;
/// `h_max(mu)` is the last climbed height of the grid before the first one that is not,
/// refined by bisection between the two.
///
/// ```
/// use quasistatic_capability::{Climb, ClimbSettings, Obstacle, climb};
/// use quasistatic_placement::NamedChain;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/three_wheels.ron");
/// // The planar ThreeWheels of the repository's `models/`, wheel radius 0.1 m.
/// let model = quasistatic_model::load_file(path)?;
/// let plan = quasistatic_statics::ReductionPlan::new(&model);
/// let rover = quasistatic_placement::Rover::new(&model)?;
/// // The certified optimum, minimising the friction-cone measure.
/// let chains = [NamedChain::exact()];
/// let lifts = quasistatic_placement::LiftCache::new();
/// let job = Climb::new(&model, &plan, &rover, &chains, &lifts);
/// let settings = ClimbSettings {
///     obstacle: Obstacle::Step,
///     heights: vec![0.005, 0.01].into(), // m
///     mus: vec![0.3],
///     spacing: Some(0.025), // at most half the smallest wheel radius
///     refine: 0,
/// };
/// let report = climb(&job, &settings)?;
/// let needed = report.heights[0].required_mu["exact"].expect("climbed");
/// assert!(needed > 0.0 && needed <= 0.3);
/// // With mu = 0.3 the lower step is climbed and the higher is not.
/// assert_eq!(report.h_max["0.3"]["exact"], 0.005);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn climb(c: &Climb, settings: &ClimbSettings) -> Result<ClimbReport, CapabilityError> {
    let r = c.rover.max_wheel_radius();
    let heights = settings.heights.resolve(r)?;
    if let Some(&m) = settings.mus.iter().find(|m| !m.is_finite() || **m <= 0.0) {
        return Err(CapabilityError::OutOfRange {
            what: "friction coefficient",
            value: m,
            expected: "a positive number",
        });
    }
    let spacing = settings.spacing.unwrap_or(0.1 * r);
    if !(spacing > 0.0) {
        return Err(CapabilityError::OutOfRange {
            what: "station spacing",
            value: spacing,
            expected: "positive",
        });
    }
    // Events are found from the jumps of contact points between neighbouring stations: a
    // spacing past half the smallest wheel radius steps over them (at 0.3 m the Shrimp's
    // envelope came out as 0 everywhere).
    let smallest = c.rover.min_wheel_radius();
    if spacing > 0.5 * smallest {
        return Err(CapabilityError::SpacingTooCoarse {
            spacing,
            radius: smallest,
        });
    }
    // The heights are independent traversals: on the caller's threads (rayon), in order. A
    // traversal alone keeps about one core busy (its placements run in path order).
    let rows = {
        use rayon::prelude::*;
        heights
            .par_iter()
            .map(|&h| c.at_height(settings.obstacle, h, spacing))
            .collect::<Result<Vec<_>, _>>()?
    };
    let mut h_max = BTreeMap::new();
    let mut limit = BTreeMap::new();
    for &mu in &settings.mus {
        let mut per = BTreeMap::new();
        let mut why = BTreeMap::new();
        for NamedChain { name, .. } in c.chains {
            let climbs = |row: &HeightRow| row.required_mu[name].is_some_and(|m| m <= mu);
            let end = |row: &HeightRow| ClimbLimit {
                height: row.height,
                required_mu: row.required_mu[name],
                failure: row.failure[name].clone(),
            };
            let first_fail = rows.iter().position(|row| !climbs(row));
            let (value, ends) = match first_fail {
                None => (heights[heights.len() - 1], None),
                Some(0) => (0.0, Some(end(&rows[0]))),
                Some(k) => {
                    // Bisect between the last climbed height and the first one that is not.
                    let (mut lo, mut hi) = (heights[k - 1], end(&rows[k]));
                    for _ in 0..settings.refine {
                        let mid = 0.5 * (lo + hi.height);
                        let row = c.at_height(settings.obstacle, mid, spacing)?;
                        if climbs(&row) {
                            lo = mid;
                        } else {
                            hi = end(&row);
                        }
                    }
                    (lo, Some(hi))
                }
            };
            per.insert(name.clone(), value);
            why.insert(name.clone(), ends);
        }
        h_max.insert(format!("{mu}"), per);
        limit.insert(format!("{mu}"), why);
    }
    Ok(ClimbReport {
        model: c.model.name().to_string(),
        obstacle: settings.obstacle,
        radius: r,
        heights: rows,
        h_max,
        limit,
    })
}
