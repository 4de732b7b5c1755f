//! quasistatic: quasi-static force models and optimal wheel torques for passively suspended
//! wheeled robots, after Lamon et al., "Wheel torque control for a rough terrain rover".
//!
//! A robot is a RON model file of parts and joints ([`model`]). From it this crate computes the
//! mobility analysis ([`mobility`]), the per-part equilibrium equations and their reduction to
//! `M U = R` ([`statics`]) and optimal wheel torques ([`optimize`]). [`Pipeline`] ties the
//! stages together: structure once per model, numbers per state.
//!
//! ```
//! use quasistatic::model::examples::TWO_WHEELS;
//! let pipeline = quasistatic::Pipeline::from_str(TWO_WHEELS, "two_wheels.ron")?;
//! let state = pipeline.state(Some("slope"), &[("pitch", 0.12)])?;
//! let mobility = pipeline.mobility(&state)?;
//! assert_eq!(mobility.grubler.formula, "MO = 3*3 - 2*4 = 1");
//! let reduced = pipeline.reduce(&state)?;
//! assert_eq!((reduced.rows(), reduced.cols()), (5, 6));
//! # Ok::<(), quasistatic::Error>(())
//! ```

pub mod compile;
#[cfg(feature = "families")]
pub mod families;
mod on_terrain;
mod sweeps;

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
pub struct ReadmeDoctests;

pub use quasistatic_capability as capability;
pub use quasistatic_import as import;
pub use quasistatic_mobility as mobility;
pub use quasistatic_model as model;
pub use quasistatic_onboard as onboard;
pub use quasistatic_optimize as optimize;
pub use quasistatic_placement as placement;
pub use quasistatic_statics as statics;
pub use quasistatic_terrain as terrain;

pub use quasistatic_placement::{NamedChain, Parallelism, Path, Station, TraverseSettings};
pub use quasistatic_terrain::Terrain;
pub use sweeps::{Answer, CompareReport, Compared, DesignReport, SweepReport};

/// What most programs use, in one import: `use quasistatic::prelude::*;`.
pub mod prelude {
    pub use crate::{
        Error, NamedChain, Parallelism, Path, Pipeline, Station, Terrain, TraverseSettings,
    };
    pub use quasistatic_optimize::{Chain, ChainStatus};
}

use quasistatic_mobility::{MobilityReport, MobilitySettings};
use quasistatic_model::{Model, ModelError, State};
use quasistatic_statics::{ReducedSystem, ReductionPlan};

/// Any error of the pipeline.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum Error {
    /// Model file or state.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Model(#[from] ModelError),
    /// Mobility analysis.
    #[error(transparent)]
    Mobility(#[from] quasistatic_mobility::MobilityError),
    /// Equations and reduction.
    #[error(transparent)]
    Statics(#[from] quasistatic_statics::StaticsError),
    /// Optimisation.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Optimize(#[from] quasistatic_optimize::OptimizeError),
    /// A terrain file or shorthand.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Terrain(#[from] quasistatic_terrain::TerrainError),
    /// Placement on a terrain: a model that cannot be placed.
    #[error(transparent)]
    Placement(#[from] quasistatic_placement::PlacementError),
    /// A path that cannot be swept (its range).
    #[error(transparent)]
    #[diagnostic(help("{}", .0.help()))]
    Path(#[from] quasistatic_placement::PathError),
    /// A station the terrain refuses (off its extent, a rover wider than a height map).
    #[error(transparent)]
    #[diagnostic(help("{}", .0.help()))]
    Position(#[from] quasistatic_placement::PlaceFailure),
    /// A capability analysis ([`Pipeline::climb`], [`Pipeline::grade`]): its settings, or a
    /// model or terrain it cannot place.
    #[error(transparent)]
    Capability(#[from] quasistatic_capability::CapabilityError),
    /// An MJCF export ([`Pipeline::to_mjcf`]).
    #[error(transparent)]
    Mjcf(#[from] quasistatic_placement::mjcf::MjcfError),
    /// One rover of a comparison ([`Pipeline::compare`]) could not be analysed.
    #[error("{model}: {source}")]
    Compared {
        /// The model's name.
        model: String,
        /// Why.
        #[source]
        source: Box<Error>,
    },
    /// [`Pipeline::bench`] was asked for no timed run.
    #[error("the number of timed runs is 0")]
    #[diagnostic(help("give at least 1"))]
    NoRuns,
}

/// A loaded model with its once-per-model structure (the reduction plan): the entry point of
/// the library. Build it once per model; every call then takes a [`State`] and only feeds
/// numbers through the plan.
///
/// ```
/// use quasistatic::Pipeline;
/// use quasistatic::optimize::{Chain, ChainStatus};
///
/// // A model is text (or a file, with `Pipeline::load`); this one ships with the library.
/// let text = quasistatic::model::examples::TWO_WHEELS;
/// let pipeline = Pipeline::from_str(text, "two_wheels.ron")?;
/// let state = pipeline.state(Some("slope"), &[("pitch", 0.1)])?;
/// let report = pipeline.optimize(&state, &Chain::exact())?;
/// assert_eq!(report.status, ChainStatus::Solved);
/// // On a slope of angle a with every wheel driven, the optimum is tan(a).
/// assert!((report.max_ratio - 0.1f64.tan()).abs() < 1e-6);
/// let forces = pipeline.internal_forces(&state, &report)?;
/// assert!(forces.max_relative_residual < 1e-9);
/// assert!(forces.get("Fx_axle_front").is_some());
/// # Ok::<(), quasistatic::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    model: Model,
    plan: ReductionPlan,
    /// The placement structure, built on first use ([`Pipeline::rover`]).
    rover: std::sync::OnceLock<quasistatic_placement::Rover>,
    /// The sub-models of lift-off and corners, shared by every traversal of this pipeline
    /// (and its clones; keyed by the model's fingerprint).
    lifts: std::sync::Arc<quasistatic_placement::LiftCache>,
}

/// One recovered unknown: a contact force, a motor torque or an internal joint reaction.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Force {
    /// Its name, such as `Fx_fork_pivot` or `N_contact_front`.
    pub name: String,
    /// What it is.
    pub kind: quasistatic_statics::UnknownKind,
    /// The joint it belongs to.
    pub joint: String,
    /// The part it acts on.
    pub part: String,
    /// Its value (N or N m).
    pub value: f64,
}

/// Every unknown of a solution, internal joint forces included, with the full equilibrium
/// check.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InternalForces {
    /// All unknowns in the equations' order: ground forces and torques, then internal ones.
    pub forces: Vec<Force>,
    /// Number of unknowns of interest at the start of `forces` (ground forces and torques).
    pub interest: usize,
    /// The largest per-part residual relative to its equation's largest term (and to 1).
    pub max_relative_residual: f64,
}

impl InternalForces {
    /// The unknown named `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.forces.iter().find(|f| f.name == name).map(|f| f.value)
    }

    /// The internal joint reactions only.
    pub fn internal(&self) -> &[Force] {
        &self.forces[self.interest..]
    }
}

/// What [`Pipeline::bench`] measured.
#[derive(Debug, Clone)]
pub struct Bench {
    /// Median microseconds of one reduction to `M U = R`.
    pub reduce_us: f64,
    /// Median microseconds of one run of the chain (its reduction, solution space and
    /// verification included).
    pub optimize_us: f64,
    /// Timed runs of each.
    pub repeat: usize,
    /// The chain's report at the state (from the untimed run).
    pub report: quasistatic_optimize::ChainReport,
}

/// What [`Pipeline::to_mjcf`] exports: the rover placed on a terrain at a station, or a state
/// on the plane its wheels stand on, with the torques of a chain.
#[derive(Debug, Clone, Copy)]
pub struct MjcfExport<'a> {
    /// The state (without a terrain: the exported pose; with one: unused, the placement
    /// solves the pose).
    pub state: &'a State,
    /// The terrain and the root's station on it.
    pub terrain: Option<(
        &'a quasistatic_terrain::Terrain,
        quasistatic_placement::Station,
    )>,
    /// The chain whose torques become the controls, with its name for the file's comment (the
    /// reference chain minimises the friction cone, as `place` runs it, so that the exported
    /// torques are the reported ones).
    pub chain: &'a quasistatic_placement::NamedChain,
    /// The wheels' friction coefficient.
    pub mu: f64,
    /// Where a wheel is in a step's corner, export the climbing configuration's torques (the
    /// ground contact released, see `StrategyReport::climb`) instead of those that hold the
    /// rover still on both points; an error where no wheel is in a corner.
    pub climbing: bool,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

impl Pipeline {
    /// Loads a model file and builds its plan.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Pipeline, Error> {
        Ok(Pipeline::new(quasistatic_model::load_file(path)?))
    }

    /// Loads a model file with parameters overridden (a design variant) and builds its plan.
    pub fn load_with(
        path: impl AsRef<std::path::Path>,
        parameters: &[(String, f64)],
    ) -> Result<Pipeline, Error> {
        Ok(Pipeline::new(quasistatic_model::load_file_with(
            path, parameters,
        )?))
    }

    /// Parses a model given as text (`file` names it in errors) and builds its plan.
    #[allow(clippy::should_implement_trait)]
    pub fn from_str(text: &str, file: &str) -> Result<Pipeline, Error> {
        Ok(Pipeline::new(quasistatic_model::load_str(text, file)?))
    }

    /// Builds the plan of a model.
    pub fn new(model: Model) -> Pipeline {
        let plan = ReductionPlan::new(&model);
        Pipeline::with_plan(model, plan)
    }

    /// A pipeline over `model` with its plan.
    fn with_plan(model: Model, plan: ReductionPlan) -> Pipeline {
        Pipeline {
            model,
            plan,
            rover: std::sync::OnceLock::new(),
            lifts: Default::default(),
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The reduction plan (the once-per-model structure).
    pub fn plan(&self) -> &ReductionPlan {
        &self.plan
    }

    /// A state: the named scenario (or the defaults), then each `(variable, value)` of
    /// `values` set (checked: the variable exists and the value is finite), with its
    /// kinematic loops closed (the dependent angles solved for, see [`Model::close`]).
    ///
    /// ```
    /// let p = quasistatic::Pipeline::from_str(quasistatic::model::examples::TWO_WHEELS, "m.ron")?;
    /// let state = p.state(Some("slope"), &[("pitch", 0.12)])?;
    /// assert_eq!(state.get("pitch"), Some(0.12));
    /// assert!(p.state(None, &[("pitchh", 0.1)]).is_err(), "no such variable");
    /// assert!(p.state(None, &[("pitch", f64::NAN)]).is_err(), "not a number");
    /// # Ok::<(), quasistatic::Error>(())
    /// ```
    pub fn state(&self, scenario: Option<&str>, values: &[(&str, f64)]) -> Result<State, Error> {
        let mut state = self.model.state(scenario)?;
        for (name, value) in values {
            self.model.set(&mut state, name, *value)?;
        }
        self.model.close(&mut state)?;
        Ok(state)
    }

    /// Sets one state variable by name (checked: the name exists and the value is finite),
    /// then closes the kinematic loops. A dependent angle's value is only the starting point
    /// of the closure (it picks the loop's assembly branch); a loop that cannot close is an
    /// error, and `state` then keeps the new value unclosed.
    pub fn set(&self, state: &mut State, name: &str, value: f64) -> Result<(), Error> {
        self.model.set(state, name, value)?;
        self.model.close(state)?;
        Ok(())
    }

    /// Mobility analysis at a state.
    pub fn mobility(&self, state: &State) -> Result<MobilityReport, Error> {
        Ok(quasistatic_mobility::analyse(
            &self.model,
            state,
            &MobilitySettings::default(),
        )?)
    }

    /// The reduced system at a state.
    pub fn reduce(&self, state: &State) -> Result<ReducedSystem, Error> {
        Ok(self.plan.reduce(&self.model, state)?)
    }

    /// Runs an optimiser chain at a state.
    pub fn optimize(
        &self,
        state: &State,
        chain: &quasistatic_optimize::Chain,
    ) -> Result<quasistatic_optimize::ChainReport, Error> {
        // The workspaces are the pipeline's, shared with its traversals.
        let run = |ws: &mut quasistatic_optimize::Workspace| {
            quasistatic_optimize::optimize_in(ws, &self.model, &self.plan, state, chain)
        };
        Ok(self.lifts.workspaces().with(run)?)
    }

    /// Every unknown (internal joint forces included) of an optimisation result, with the
    /// largest relative per-part residual: the full equilibrium check of the solution.
    pub fn internal_forces(
        &self,
        state: &State,
        report: &quasistatic_optimize::ChainReport,
    ) -> Result<InternalForces, Error> {
        let reduced = self
            .plan
            .reduce_with(&self.model, state, &report.rolling_coefficients)?;
        let x = self.plan.recover(&reduced, &report.unknowns)?;
        let max_relative_residual = self.plan.max_relative_residual(&reduced, &x)?;
        let forces = self
            .plan
            .equations()
            .unknowns()
            .iter()
            .zip(x)
            .map(|(u, value)| Force {
                name: u.name.clone(),
                kind: u.kind,
                joint: u.joint.clone(),
                part: u.part.clone(),
                value,
            })
            .collect();
        Ok(InternalForces {
            forces,
            interest: self.plan.interest(),
            max_relative_residual,
        })
    }

    /// Times the reduction and a chain at `state` on the calling thread, `repeat` times each
    /// (alternating), after one untimed run of each that fills the caches and the per-thread
    /// buffers: the median microseconds per state, to size the controller of a rover (what
    /// `quasistatic bench` prints). The chain is timed as given: switch its certified
    /// reference off (`chain.settings.reference = false`) to time the chain alone.
    ///
    /// Errors when `repeat` is zero, or as [`Pipeline::reduce`] and [`Pipeline::optimize`].
    pub fn bench(
        &self,
        state: &State,
        chain: &quasistatic_optimize::Chain,
        repeat: usize,
    ) -> Result<Bench, Error> {
        if repeat == 0 {
            return Err(Error::NoRuns);
        }
        let report = self.optimize(state, chain)?;
        self.reduce(state)?;
        let mut reduce = Vec::with_capacity(repeat);
        let mut optimize = Vec::with_capacity(repeat);
        for _ in 0..repeat {
            let t = std::time::Instant::now();
            std::hint::black_box(self.reduce(std::hint::black_box(state))?);
            reduce.push(t.elapsed().as_secs_f64() * 1e6);
            let t = std::time::Instant::now();
            std::hint::black_box(self.optimize(std::hint::black_box(state), chain)?);
            optimize.push(t.elapsed().as_secs_f64() * 1e6);
        }
        Ok(Bench {
            reduce_us: median(reduce),
            optimize_us: median(optimize),
            repeat,
            report,
        })
    }

    /// The MJCF text (a MuJoCo model) of the rover in its pose, with the chain's torques as
    /// the controls of the keyframe `qs_pose`: placed on the terrain at the station (as
    /// `quasistatic place`, lift-off included) or, without a terrain, the state on the plane
    /// through its contact points. See [`quasistatic_placement::mjcf`].
    ///
    /// Errors when the model cannot be placed or exported, when the station has no placement,
    /// and when the chain finds no solved torques.
    pub fn to_mjcf(&self, export: &MjcfExport) -> Result<String, Error> {
        use quasistatic_placement::mjcf::{self, Ground, MjcfError, MjcfPose, MjcfRequest};
        let model = &self.model;
        let name = export.chain.name.clone();
        let (pose, ground, torques, rolling): (_, _, _, std::collections::BTreeMap<String, f64>) =
            match export.terrain {
                Some((terrain, station)) => {
                    let rover = self.rover()?;
                    let chains = std::slice::from_ref(export.chain);
                    let position = self.place(terrain, station, chains, &Default::default())?;
                    let (Some(z), true) = (position.z, position.status.stands()) else {
                        return Err(MjcfError::NoPlacement {
                            station: station.x,
                            status: position.status,
                            reason: position.message,
                        }
                        .into());
                    };
                    let mut state = model.default_state();
                    for (var, value) in &position.state {
                        state.set(var, *value)?;
                    }
                    let strategy = position.strategies.get(&name);
                    let strategy = match (export.climbing, strategy) {
                        (false, s) => s,
                        (true, Some(s)) => match (&position.climb, &s.climb) {
                            (Some(c), Some(climb)) if c.lifted.is_empty() => Some(climb.as_ref()),
                            (Some(c), Some(_)) => {
                                return Err(MjcfError::ClimbLifts {
                                    station: station.x,
                                    lifted: c.lifted.clone(),
                                }
                                .into());
                            }
                            _ => {
                                return Err(MjcfError::NoCorner { station: station.x }.into());
                            }
                        },
                        (true, None) => None,
                    };
                    let (torques, rolling) = match strategy {
                        Some(s) if s.status == quasistatic_placement::StrategyStatus::Solved => {
                            // A wheel's couple sums over its points (a second point's contact
                            // is named `<contact>_behind`).
                            let wheel_of = |c: &String| {
                                position
                                    .contacts
                                    .iter()
                                    .find(|(_, pose)| {
                                        pose.behind
                                            .as_ref()
                                            .is_some_and(|b| b.contact.as_ref() == Some(c))
                                    })
                                    .map_or_else(|| c.clone(), |(of, _)| of.clone())
                            };
                            let mut rolling = std::collections::BTreeMap::new();
                            for (c, rho) in &s.rolling {
                                *rolling.entry(wheel_of(c)).or_insert(0.0) +=
                                    -rho * s.normals.get(c).copied().unwrap_or(0.0);
                            }
                            (s.torques.clone(), rolling)
                        }
                        s => {
                            return Err(MjcfError::NoTorquesAt {
                                chain: name,
                                station: station.x,
                                status: s.map(|s| s.status),
                            }
                            .into());
                        }
                    };
                    let rotation = rover.world_rotation(&state, station.heading).0;
                    let pose = MjcfPose {
                        state,
                        rotation,
                        translation: quasistatic_placement::Vector3::new(station.x, station.y, z),
                    };
                    (pose, Ground::Terrain(terrain), torques, rolling)
                }
                None => {
                    let (pose, ground) = mjcf::pose_on_ground(model, export.state)?;
                    let report = self.optimize(export.state, &export.chain.chain)?;
                    if report.status != quasistatic_optimize::ChainStatus::Solved {
                        return Err(MjcfError::NoTorques {
                            chain: name,
                            status: report.status,
                        }
                        .into());
                    }
                    let rolling = report
                        .contacts
                        .iter()
                        .filter_map(|c| {
                            Some((c.contact.clone(), -c.rolling_coefficient? * c.normal))
                        })
                        .collect();
                    (
                        pose,
                        ground,
                        report.torques.iter().cloned().collect(),
                        rolling,
                    )
                }
            };
        Ok(mjcf::to_mjcf(&MjcfRequest {
            model,
            pose: &pose,
            ground,
            torques: &torques,
            rolling: &rolling,
            chain: &name,
            mu: export.mu,
        })?)
    }

    /// Runs a chain over many states on the threads of `parallelism`
    /// ([`Parallelism::Global`]: rayon's pool, a thread per core); results keep the input
    /// order. Each thread works in a workspace of the pipeline's, so that a batch allocates
    /// nothing per state in the reduction after its first states.
    pub fn optimize_batch<S: std::borrow::Borrow<State> + Sync>(
        &self,
        states: &[S],
        chain: &quasistatic_optimize::Chain,
        parallelism: &Parallelism,
    ) -> Vec<Result<quasistatic_optimize::ChainReport, Error>> {
        use rayon::prelude::*;
        parallelism.install(|| {
            states
                .par_iter()
                .map(|s| self.optimize(s.borrow(), chain))
                .collect()
        })
    }
}
