//! Sweeps along a path: placement at every station (sequential, warm-started), then in
//! parallel over the stations the lift-off check, the settling of lifted wheels and the
//! optimiser chains; the report that `quasistatic traverse --json` prints.

use crate::lift::lift_off;
use crate::place::{Placement, Station, place};
use crate::rover::Rover;
use crate::submodel::LiftCache;
use quasistatic_model::{Model, State};
use quasistatic_optimize::{Chain, ChainReport, ChainStatus, optimize};
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;
use serde::Serialize;
use std::collections::BTreeMap;

/// The status words of a position.
pub mod status {
    /// Every wheel on the terrain, and an equilibrium with every `N_i >= n_min` exists.
    pub const PLACED: &str = "placed";
    /// Some wheels lift (listed in `lifted`); the rest carry the rover, settled.
    pub const LIFT_OFF: &str = "lift_off";
    /// Some wheels would need a pulling normal force, and without them no quasi-static
    /// configuration exists: the rover would tip over or a suspension would swing.
    pub const TIPS: &str = "tips";
    /// No configuration puts every wheel on the terrain (out of the suspension's reach, off
    /// the terrain, a loop that cannot close): `message` says why.
    pub const NO_PLACEMENT: &str = "no_placement";
}

/// A part's world pose: `world = rotation * nominal + translation`.
#[derive(Debug, Clone, Serialize)]
pub struct PartPose {
    /// 3x3 rotation, rows.
    pub rotation: [[f64; 3]; 3],
    /// Translation (`[x, z]` for planar models).
    pub translation: Vec<f64>,
}

/// A joint's world origin.
#[derive(Debug, Clone, Serialize)]
pub struct JointPose {
    /// Origin (`[x, z]` for planar models).
    pub origin: Vec<f64>,
}

/// A wheel at a position.
#[derive(Debug, Clone, Serialize)]
pub struct ContactPose {
    /// Wheel centre.
    pub centre: Vec<f64>,
    /// Contact point (for a lifted wheel: the nearest terrain point).
    pub point: Vec<f64>,
    /// Contact angle, rad.
    pub angle: f64,
    /// True when the wheel is lifted.
    pub lifted: bool,
    /// Where the wheel touches at two points (in a step's corner), the rearmost; `point` and
    /// `angle` are then the foremost.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub behind: Option<BehindPose>,
}

/// The rearmost point of a wheel that touches the terrain at two.
#[derive(Debug, Clone, Serialize)]
pub struct BehindPose {
    /// The point.
    pub point: Vec<f64>,
    /// Its contact angle, rad.
    pub angle: f64,
    /// The name its forces have in the strategies (`<contact>_behind`), when the statics
    /// hold the rover on both points; none when the point carries no force (released).
    pub contact: Option<String>,
}

/// The climbing configuration of a position where wheels touch at two points: each such
/// wheel on its foremost point only (the ground contact's normal force at zero, the lift-off
/// condition of climbing a step), lift-off and settling as usual.
#[derive(Debug, Clone, Serialize)]
pub struct ClimbReport {
    /// The contacts of the wheels that touch at two points.
    pub corners: Vec<String>,
    /// `placed`, `lift_off`, `tips` or `no_placement` (see [`status`]), for the climbing
    /// configuration.
    pub status: String,
    /// Why, for `tips` and `no_placement`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The contacts whose wheels lift in the climbing configuration.
    pub lifted: Vec<String>,
}

/// One chain's result at a position.
#[derive(Debug, Clone, Serialize)]
pub struct StrategyReport {
    /// `solved`, `infeasible`, `failed`, `not_converged`, or `error` (with `message`).
    pub status: String,
    /// The largest slip ratio of the chain's own measure (`measure`), when solved: what the
    /// chain minimised.
    pub max_ratio: Option<f64>,
    /// The friction coefficient these torques need to hold the rover, when solved: the
    /// largest friction-cone ratio `sqrt(T_i^2 + L_i^2)/N_i` over the contacts (`|T_i|/N_i`
    /// where a contact carries no lateral force, as on planar models).
    pub required_mu: Option<f64>,
    /// The measure of `max_ratio`: `paper` (`|T|/N`) or `cone` (`sqrt(T^2 + L^2)/N`).
    pub measure: &'static str,
    /// Motor torques by joint, N m.
    pub torques: BTreeMap<String, f64>,
    /// Normal forces by contact, N.
    pub normals: BTreeMap<String, f64>,
    /// Traction (tangential) forces by contact, N, positive forward in the wheel plane.
    pub tractions: BTreeMap<String, f64>,
    /// Lateral forces by contact, N, along the wheel's axle (contacts that carry one).
    pub laterals: BTreeMap<String, f64>,
    /// Linear rolling-resistance coefficients `rho` by contact, m, for the contacts that have
    /// rolling resistance: the ground's couple on the wheel is `-rho N` about its axle.
    pub rolling: BTreeMap<String, f64>,
    /// Set where the paper measure `|T|/N` of these torques understates the friction they
    /// need (the cone ratio) by more than 1%.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warning: Option<String>,
    /// `N_max / N_min` over the loaded wheels, when solved.
    pub load_spread: Option<f64>,
    /// Why there is no result.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Where wheels touch the terrain at two points (a wheel in a step's corner), the chain
    /// in the climbing configuration (see [`ClimbReport`]): its `required_mu` is the friction
    /// to climb, while this report's is the friction to hold still on both points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb: Option<Box<StrategyReport>>,
}

/// One position of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct PositionReport {
    /// The root's world x.
    pub s: f64,
    /// See [`status`].
    pub status: String,
    /// Why, for `no_placement` and `tips`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The contacts whose wheels lift.
    pub lifted: Vec<String>,
    /// Notable events (a wheel touching at several points).
    pub events: Vec<String>,
    /// The model's state variables.
    pub state: BTreeMap<String, f64>,
    /// The root's world height.
    pub z: Option<f64>,
    /// Part poses.
    pub parts: BTreeMap<String, PartPose>,
    /// Joint origins.
    pub joints: BTreeMap<String, JointPose>,
    /// Wheels.
    pub contacts: BTreeMap<String, ContactPose>,
    /// Chain results, by chain name.
    pub strategies: BTreeMap<String, StrategyReport>,
    /// Largest loop-closure residual.
    pub closure_residual: Option<f64>,
    /// Static stability margin and force-angle measure (null where fewer than two wheels, or
    /// three in space, support the rover).
    pub stability: Option<crate::stability::Stability>,
    /// Where wheels touch the terrain at two points, the climbing configuration, whose
    /// results are each strategy's `climb`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb: Option<ClimbReport>,
}

/// Summary of a sweep.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Per chain: the largest `required_mu` along the path (the friction the chain's torques
    /// need to hold the rover still at each position, lateral forces included), or null where
    /// some position failed.
    pub required_mu: BTreeMap<String, Option<f64>>,
    /// Per chain: the friction to drive the path, the largest of
    /// [`StrategyReport::passing_mu`] (the climbing figure where a wheel touches at two
    /// points, `required_mu` elsewhere), or null where some position failed.
    pub climb_mu: BTreeMap<String, Option<f64>>,
    /// Positions by status.
    pub statuses: BTreeMap<String, usize>,
}

/// A whole sweep.
#[derive(Debug, Clone, Serialize)]
pub struct TraverseReport {
    /// Model name.
    pub model: String,
    /// Terrain description.
    pub terrain: String,
    /// Positions in path order.
    pub positions: Vec<PositionReport>,
    /// Summary.
    pub summary: Summary,
}

impl TraverseReport {
    /// The state variables of the positions, in their order (from the first position that
    /// has any).
    pub fn state_names(&self) -> Vec<String> {
        self.positions
            .iter()
            .find(|p| !p.state.is_empty())
            .map(|p| p.state.keys().cloned().collect())
            .unwrap_or_default()
    }

    /// The chains, by name, in the summary's order.
    pub fn chain_names(&self) -> Vec<String> {
        self.summary.required_mu.keys().cloned().collect()
    }
}

/// What a traversal needs: the model with its plan and placement structure, the terrain and
/// the named chains.
pub struct Traversal<'a> {
    /// The model.
    pub model: &'a Model,
    /// Its reduction plan.
    pub plan: &'a ReductionPlan,
    /// Its placement structure.
    pub rover: &'a Rover,
    /// The terrain.
    pub terrain: &'a Terrain,
    /// The chains, by name.
    pub chains: &'a [(String, Chain)],
    /// Sub-models without lifted wheels, built once per set of lifted wheels.
    pub lifts: &'a LiftCache,
}

fn vector(planar: bool, v: &nalgebra::Vector3<f64>) -> Vec<f64> {
    if planar {
        vec![v.x, v.z]
    } else {
        vec![v.x, v.y, v.z]
    }
}

/// A placement at `station` from a state and height, for a settling to start from.
fn previous_placement(t: &Traversal, state: &State, z: f64, station: Station) -> Option<Placement> {
    let u = crate::place::unknowns_of(t.rover, state, z);
    let snap = crate::place::snapshot(t.model, t.rover, t.terrain, station, state, &u).ok()?;
    Some(crate::place::finish(
        t.model,
        t.rover,
        station,
        snap,
        &u,
        0,
        &[],
    ))
}

impl Traversal<'_> {
    /// Places the rover at every station in order, each placement warm-started from the
    /// previous one.
    pub fn place_all(
        &self,
        stations: &[Station],
        progress: &(dyn Fn() + Sync),
    ) -> Vec<Result<Placement, crate::PlaceFailure>> {
        let mut out = Vec::with_capacity(stations.len());
        self.place_each(stations, progress, &mut |_, p| out.push(p));
        out
    }

    /// Places the rover at every station in order (warm-started from the previous one) and
    /// hands each placement, with its index, to `emit` as soon as it is made.
    fn place_each(
        &self,
        stations: &[Station],
        progress: &(dyn Fn() + Sync),
        emit: &mut dyn FnMut(usize, Result<Placement, crate::PlaceFailure>),
    ) {
        let mut previous: Option<(State, f64)> = None;
        for (i, &st) in stations.iter().enumerate() {
            let warm = previous.as_ref().map(|(s, z)| (s, *z));
            let mut result = place(self.model, self.rover, self.terrain, st, warm);
            if result.is_err() && warm.is_some() {
                result = place(self.model, self.rover, self.terrain, st, None);
            }
            // Out of the suspension's reach: a wheel may hang in the air.
            if let (Err(crate::PlaceFailure::NoConvergence { .. }), Some((s, z))) =
                (&result, &previous)
            {
                let from = previous_placement(self, s, *z, st);
                if let Some(p) = from.and_then(|f| crate::lift::hang(self, &f, st)) {
                    result = Ok(p);
                }
            }
            if let Ok(p) = &result {
                previous = Some((p.state.clone(), p.z));
            }
            emit(i, result);
            progress();
        }
    }

    /// The report of one position from its placement.
    pub fn position(
        &self,
        station: Station,
        placed: Result<Placement, crate::PlaceFailure>,
    ) -> PositionReport {
        let mut report = PositionReport {
            s: station.x,
            status: status::NO_PLACEMENT.into(),
            message: None,
            lifted: Vec::new(),
            events: Vec::new(),
            state: BTreeMap::new(),
            z: None,
            parts: BTreeMap::new(),
            joints: BTreeMap::new(),
            contacts: BTreeMap::new(),
            strategies: BTreeMap::new(),
            closure_residual: None,
            stability: None,
            climb: None,
        };
        let placement = match placed {
            Ok(p) => p,
            Err(e) => {
                report.message = Some(e.to_string());
                return report;
            }
        };
        let climbing = placement.clone();
        let (placement, sub) = match lift_off(self, placement, true) {
            Ok(x) => x,
            Err((word, message, placement)) => {
                report.status = word.into();
                report.message = Some(message);
                self.describe(&mut report, &placement);
                return report;
            }
        };
        report.status = if placement.wheels.iter().any(|w| w.lifted) {
            status::LIFT_OFF.into()
        } else {
            status::PLACED.into()
        };
        self.describe(&mut report, &placement);
        report.strategies = self.strategies(&placement, sub.as_deref());
        // Wheels whose two points both carry the rover: the climbing figure releases the
        // rearmost (the ground contact's normal force at zero).
        let corners: Vec<&crate::SecondContact> = sub
            .as_deref()
            .map(|s| {
                s.second
                    .iter()
                    .filter(|c| !s.removed.contains(&c.of))
                    .collect()
            })
            .unwrap_or_default();
        for c in &corners {
            if let Some(pose) = report.contacts.get_mut(&c.of)
                && let Some(behind) = &mut pose.behind
            {
                behind.contact = Some(c.name.clone());
            }
        }
        if !corners.is_empty() {
            report.climb = Some(self.climb(climbing, &mut report.strategies));
        }
        report
    }

    /// The climbing configuration of a position whose wheels touch at two points: every
    /// wheel on its foremost point only, lift-off and settling as usual; its chains' results
    /// go into each strategy's `climb`.
    fn climb(
        &self,
        placement: Placement,
        strategies: &mut BTreeMap<String, StrategyReport>,
    ) -> ClimbReport {
        let corners: Vec<String> = placement
            .wheels
            .iter()
            .filter(|w| !w.lifted && w.behind.is_some())
            .map(|w| w.contact.clone())
            .collect();
        let (placement, sub) = match lift_off(self, placement, false) {
            Ok(x) => x,
            Err((word, message, placement)) => {
                let lifted = lifted_of(&placement);
                for s in strategies.values_mut() {
                    s.climb = Some(Box::new(StrategyReport::error(
                        s.measure,
                        format!("no climbing configuration: {message}"),
                    )));
                }
                return ClimbReport {
                    corners,
                    status: word.into(),
                    message: Some(message),
                    lifted,
                };
            }
        };
        let mut results = self.strategies(&placement, sub.as_deref());
        for (name, s) in strategies.iter_mut() {
            s.climb = results.remove(name).map(Box::new);
        }
        ClimbReport {
            corners,
            status: if placement.wheels.iter().any(|w| w.lifted) {
                status::LIFT_OFF.into()
            } else {
                status::PLACED.into()
            },
            message: None,
            lifted: lifted_of(&placement),
        }
    }

    /// Every chain at a placement, on `sub` when wheels lift or touch at two points.
    fn strategies(
        &self,
        placement: &Placement,
        sub: Option<&crate::SubModel>,
    ) -> BTreeMap<String, StrategyReport> {
        let sub_state;
        let (model, plan, state) = match sub {
            Some(s) => {
                sub_state = s.state(placement);
                (&s.model, &s.plan, &sub_state)
            }
            None => (self.model, self.plan, &placement.state),
        };
        self.chains
            .iter()
            .map(|(name, chain)| {
                let measure = chain.settings.measure.name();
                let strategy = match optimize(model, plan, state, chain) {
                    Ok(r) => StrategyReport::of(&r, measure),
                    Err(e) => StrategyReport::error(measure, e.to_string()),
                };
                (name.clone(), strategy)
            })
            .collect()
    }

    /// Fills the geometry of a report from a placement.
    fn describe(&self, report: &mut PositionReport, p: &Placement) {
        let planar = self.rover.planar;
        report.z = Some(p.z);
        report.closure_residual = Some(p.closure_residual);
        report.stability = crate::stability::stability(self.rover, p);
        report.events = p.events.clone();
        report.lifted = p
            .wheels
            .iter()
            .filter(|w| w.lifted)
            .map(|w| w.contact.clone())
            .collect();
        report.state = self
            .model
            .state
            .iter()
            .zip(&p.state.values)
            .map(|(v, x)| (v.name.clone(), *x))
            .collect();
        let (parts, joints) = self.rover.poses(&p.state);
        let t = p.translation();
        for (part, (r, tr)) in self.model.parts.iter().zip(parts) {
            let rot = p.rotation * r;
            let trans = p.rotation * tr + t;
            report.parts.insert(
                part.name.clone(),
                PartPose {
                    rotation: [0, 1, 2].map(|i| [rot[(i, 0)], rot[(i, 1)], rot[(i, 2)]]),
                    translation: vector(planar, &trans),
                },
            );
        }
        for (joint, o) in self.model.joints.iter().zip(joints) {
            if joint.contact.is_some() {
                continue;
            }
            report.joints.insert(
                joint.name.clone(),
                JointPose {
                    origin: vector(planar, &(p.rotation * o + t)),
                },
            );
        }
        for w in &p.wheels {
            report.contacts.insert(
                w.contact.clone(),
                ContactPose {
                    centre: vector(planar, &w.centre),
                    point: vector(planar, &w.point),
                    angle: w.angle,
                    lifted: w.lifted,
                    behind: w.behind.map(|b| BehindPose {
                        point: vector(planar, &b.point),
                        angle: b.angle,
                        contact: None,
                    }),
                },
            );
        }
    }

    /// Sweeps `stations`: placements in order, then the positions on all cores. A station
    /// where the terrain refuses a wheel (off the terrain, a rover wider than a height map) is
    /// an error naming it, not a position.
    pub fn run(
        &self,
        stations: &[Station],
        progress: &(dyn Fn() + Sync),
    ) -> Result<TraverseReport, crate::PlaceFailure> {
        use rayon::prelude::*;
        let n = stations.len();
        let mut results: Vec<(usize, Result<PositionReport, crate::PlaceFailure>)> =
            Vec::with_capacity(n);
        let finish = |i: usize, p: Result<Placement, crate::PlaceFailure>| match p {
            Err(crate::PlaceFailure::Terrain(m)) => (
                i,
                Err(crate::PlaceFailure::Terrain(format!(
                    "at s = {}: {m}",
                    stations[i].x
                ))),
            ),
            p => {
                let r = self.position(stations[i], p);
                progress();
                (i, Ok(r))
            }
        };
        if rayon::current_num_threads() <= 1 {
            // One thread: place everything, then the positions, in order.
            let placed = self.place_all(stations, progress);
            results.extend(placed.into_iter().enumerate().map(|(i, p)| finish(i, p)));
        } else {
            // The placements run in order on a thread of their own (each warm-starts the
            // next) while the positions they hand over are optimised on the pool.
            let (tx, rx) = std::sync::mpsc::channel();
            std::thread::scope(|scope| {
                scope.spawn(move || {
                    self.place_each(stations, progress, &mut |i, p| {
                        // The receiver lives until every placement is in.
                        let _ = tx.send((i, p));
                    })
                });
                results = rx
                    .into_iter()
                    .par_bridge()
                    .map(|(i, p)| finish(i, p))
                    .collect();
            });
        }
        results.sort_by_key(|(i, _)| *i);
        let mut positions = Vec::with_capacity(n);
        for (_, r) in results {
            positions.push(r?);
        }
        Ok(TraverseReport {
            model: self.model.name.clone(),
            terrain: self.terrain.to_string(),
            summary: self.summary(&positions),
            positions,
        })
    }

    /// The summary of `positions`: per chain the largest `required_mu` (null where a position
    /// has none), and the positions by status.
    pub fn summary(&self, positions: &[PositionReport]) -> Summary {
        let worst = |figure: &dyn Fn(&StrategyReport) -> Option<f64>| {
            let mut out = BTreeMap::new();
            for (name, _) in self.chains {
                let mut worst: Option<f64> = (!positions.is_empty()).then_some(0.0);
                for p in positions {
                    let ratio = p.strategies.get(name).and_then(figure);
                    worst = match (worst, ratio) {
                        (Some(a), Some(b)) => Some(a.max(b)),
                        _ => None,
                    };
                }
                out.insert(name.clone(), worst);
            }
            out
        };
        let required_mu = worst(&|s| s.required_mu);
        let climb_mu = worst(&StrategyReport::passing_mu);
        let mut statuses = BTreeMap::new();
        for p in positions {
            *statuses.entry(p.status.clone()).or_insert(0) += 1;
        }
        Summary {
            required_mu,
            climb_mu,
            statuses,
        }
    }
}

impl StrategyReport {
    /// The report of a chain's result.
    fn of(r: &ChainReport, measure: &'static str) -> StrategyReport {
        let solved = r.status == ChainStatus::Solved;
        let contacts = &r.contacts;
        StrategyReport {
            status: match r.status {
                ChainStatus::Solved => "solved",
                ChainStatus::Infeasible => "infeasible",
                ChainStatus::NotConverged => "not_converged",
                _ => "failed",
            }
            .into(),
            max_ratio: solved.then_some(r.max_ratio),
            required_mu: solved.then(|| required_friction(r)),
            measure,
            warning: solved.then(|| understated(r)).flatten(),
            torques: r.torques.iter().cloned().collect(),
            normals: contacts
                .iter()
                .map(|c| (c.contact.clone(), c.normal))
                .collect(),
            tractions: contacts
                .iter()
                .map(|c| (c.contact.clone(), c.tangential))
                .collect(),
            laterals: contacts
                .iter()
                .filter_map(|c| Some((c.contact.clone(), c.lateral?)))
                .collect(),
            rolling: contacts
                .iter()
                .filter_map(|c| Some((c.contact.clone(), c.rolling_coefficient?)))
                .collect(),
            load_spread: solved.then(|| {
                let n = contacts.iter().map(|c| c.normal);
                let max = n.clone().fold(f64::NEG_INFINITY, f64::max);
                let min = n.fold(f64::INFINITY, f64::min);
                max / min
            }),
            message: None,
            climb: None,
        }
    }

    /// The report of a chain that gave no result.
    fn error(measure: &'static str, message: String) -> StrategyReport {
        StrategyReport {
            status: "error".into(),
            max_ratio: None,
            required_mu: None,
            measure,
            warning: None,
            torques: BTreeMap::new(),
            normals: BTreeMap::new(),
            tractions: BTreeMap::new(),
            laterals: BTreeMap::new(),
            rolling: BTreeMap::new(),
            load_spread: None,
            message: Some(message),
            climb: None,
        }
    }

    /// The friction coefficient needed to drive through the position: the climbing figure
    /// (`climb.required_mu`) where a wheel touches at two points, else `required_mu`.
    pub fn passing_mu(&self) -> Option<f64> {
        match &self.climb {
            Some(c) => c.required_mu,
            None => self.required_mu,
        }
    }
}

fn lifted_of(p: &Placement) -> Vec<String> {
    p.wheels
        .iter()
        .filter(|w| w.lifted)
        .map(|w| w.contact.clone())
        .collect()
}

/// The friction coefficient the torques of `r` need: the largest friction-cone ratio
/// `sqrt(T^2 + L^2)/N` over the contacts (`|T|/N` where a contact carries no lateral force).
pub fn required_friction(r: &ChainReport) -> f64 {
    r.contacts
        .iter()
        .map(|c| c.cone_ratio.unwrap_or_else(|| paper_ratio(c)))
        .fold(0.0, f64::max)
}

fn paper_ratio(c: &quasistatic_optimize::ContactReport) -> f64 {
    if c.normal > 0.0 {
        c.tangential.abs() / c.normal
    } else {
        f64::INFINITY
    }
}

/// A warning where the paper measure of the torques of `r` is more than 1% below the friction
/// they need.
fn understated(r: &ChainReport) -> Option<String> {
    let paper = r.contacts.iter().map(paper_ratio).fold(0.0, f64::max);
    let cone = required_friction(r);
    (cone > 1.01 * paper).then(|| {
        format!(
            "the lateral forces matter here: |T|/N of these torques is {paper:.4}, but they need friction {cone:.4} (sqrt(T^2 + L^2)/N)"
        )
    })
}
