//! Sweeps along a path: placement at every station (sequential, warm-started), then in
//! parallel over the stations the lift-off check, the settling of lifted wheels and the
//! optimiser chains; the report that `quasistatic traverse --json` prints.

use crate::lift::{LiftContext, lift_off};
use crate::path::NamedChain;
use crate::place::{Placement, Station, place};
use crate::report::{
    BehindPose, ClimbReport, ContactPose, JointPose, PartPose, PositionReport, PositionStatus,
    StrategyReport, Summary, TraverseReport, lifted_of,
};
use crate::rover::Rover;
use crate::submodel::LiftCache;
use quasistatic_model::{Model, State};
use quasistatic_optimize::optimize_in;
use quasistatic_statics::ReductionPlan;
use quasistatic_terrain::Terrain;
use std::collections::BTreeMap;

/// What a traversal needs: the model with its plan and placement structure, the terrain and
/// the named chains, with the caches it shares with other traversals of the same model.
///
/// This is the placement crate's own entry point, for the crates above it; a program asks
/// `quasistatic::Pipeline::traverse`, which builds one from what the pipeline owns.
pub struct Traversal<'a> {
    model: &'a Model,
    plan: &'a ReductionPlan,
    rover: &'a Rover,
    terrain: &'a Terrain,
    chains: &'a [NamedChain],
    lifts: &'a LiftCache,
    settings: crate::TraverseSettings,
}

impl<'a> Traversal<'a> {
    /// A traversal of `terrain` by `model` (with its `plan` and `rover` structure) running
    /// `chains` at every position, reusing the sub-models and workspaces of `lifts`, which
    /// must have been made for this model (a cache checks the fingerprint of the model it is
    /// asked for).
    pub fn new(
        model: &'a Model,
        plan: &'a ReductionPlan,
        rover: &'a Rover,
        terrain: &'a Terrain,
        chains: &'a [NamedChain],
        lifts: &'a LiftCache,
        settings: crate::TraverseSettings,
    ) -> Traversal<'a> {
        Traversal {
            model,
            plan,
            rover,
            terrain,
            chains,
            lifts,
            settings,
        }
    }

    /// The model.
    pub fn model(&self) -> &'a Model {
        self.model
    }

    /// The model's reduction plan.
    pub fn plan(&self) -> &'a ReductionPlan {
        self.plan
    }

    /// The model's placement structure.
    pub fn rover(&self) -> &'a Rover {
        self.rover
    }

    /// The terrain.
    pub fn terrain(&self) -> &'a Terrain {
        self.terrain
    }

    /// The chains, by name.
    pub fn chains(&self) -> &'a [NamedChain] {
        self.chains
    }

    /// The caches shared with the model's other traversals.
    pub fn lifts(&self) -> &'a LiftCache {
        self.lifts
    }

    /// Lift-off, events and threads.
    pub fn settings(&self) -> &crate::TraverseSettings {
        &self.settings
    }
}

fn vector(planar: bool, v: &nalgebra::Vector3<f64>) -> Vec<f64> {
    if planar {
        vec![v.x, v.z]
    } else {
        vec![v.x, v.y, v.z]
    }
}

/// The status of a placement that lift-off accepted: `lift_off` where wheels hang.
fn settled_status(p: &Placement) -> PositionStatus {
    if p.wheels.iter().any(|w| w.lifted) {
        PositionStatus::LiftOff
    } else {
        PositionStatus::Placed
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
    /// The normal force a wheel must be able to carry to stay down: the settings', else the
    /// smallest `n_min` of the chains (whatever their order), else 0.01 N.
    pub fn lift_n_min(&self) -> f64 {
        self.settings.lift_n_min.unwrap_or_else(|| {
            let smallest = self
                .chains
                .iter()
                .map(|c| c.chain.settings.n_min)
                .fold(f64::INFINITY, f64::min);
            if smallest.is_finite() { smallest } else { 0.01 }
        })
    }

    /// What lift-off works with.
    fn lift_context(&self) -> LiftContext<'_> {
        LiftContext {
            model: self.model,
            plan: self.plan,
            rover: self.rover,
            terrain: self.terrain,
            lifts: self.lifts,
            n_min: self.lift_n_min(),
        }
    }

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
                if let Some(p) = from.and_then(|f| crate::lift::hang(&self.lift_context(), &f, st))
                {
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
            status: PositionStatus::NoPlacement,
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
        // Every wheel down at one point each: the chains run on the full model first. A chain
        // whose verified torques load every wheel with at least the lift-off `n_min` proves
        // what the lift-off check would find (an equilibrium with every `N_i >= n_min`
        // exists, within tighter limits than its own), so the check is skipped; its
        // reduction and least-violation program were half of a traversal's time. Otherwise
        // the check runs, and where it lifts nothing these results stand.
        let simple = placement
            .wheels
            .iter()
            .all(|w| !w.lifted && w.behind.is_none());
        let mut first = simple.then(|| self.strategies(&placement, None));
        if let Some(strategies) = first.take_if(|s| self.proves_every_wheel_down(s)) {
            report.status = settled_status(&placement);
            self.describe(&mut report, &placement);
            report.strategies = strategies;
            return report;
        }
        let climbing = placement.clone();
        let (placement, sub) = match lift_off(&self.lift_context(), placement, true) {
            Ok(x) => x,
            Err((word, message, placement)) => {
                report.status = word;
                report.message = Some(message);
                self.describe(&mut report, &placement);
                return report;
            }
        };
        report.status = settled_status(&placement);
        self.describe(&mut report, &placement);
        // Without a sub-model nothing was lifted or released: the placement is the one the
        // chains already ran on.
        report.strategies = match (first, &sub) {
            (Some(strategies), None) => strategies,
            _ => self.strategies(&placement, sub.as_deref()),
        };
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

    /// Whether some chain's solved, verified result loads every wheel with at least the
    /// lift-off `n_min` (to the lift-off check's tolerance): then an equilibrium with every
    /// wheel down exists and nothing lifts.
    fn proves_every_wheel_down(&self, strategies: &BTreeMap<String, StrategyReport>) -> bool {
        let n_min = self.lift_n_min();
        strategies.values().any(|s| {
            s.status == crate::StrategyStatus::Solved
                && s.verification.as_ref().is_some_and(|v| v.passed)
                && !s.normals.is_empty()
                && s.normals
                    .values()
                    .all(|n| *n >= n_min - crate::lift::NORMAL_TOLERANCE)
        })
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
        let (placement, sub) = match lift_off(&self.lift_context(), placement, false) {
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
                    status: word,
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
            status: settled_status(&placement),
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
            .map(|NamedChain { name, chain, .. }| {
                let measure = chain.settings.measure.name();
                let run = self
                    .lifts
                    .workspaces()
                    .with(|ws| optimize_in(ws, model, plan, state, chain));
                let strategy = match run {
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
        report.lifted = lifted_of(p);
        report.state = self
            .model
            .state_variables()
            .iter()
            .zip(&p.state.values)
            .map(|(v, x)| (v.name.clone(), *x))
            .collect();
        let (parts, joints) = self.rover.poses(&p.state);
        let t = p.translation();
        for (part, (r, tr)) in self.model.parts().iter().zip(parts) {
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
        for (joint, o) in self.model.joints().iter().zip(joints) {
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

    /// Sweeps `stations`: placements in order, then the positions on the settings' threads
    /// ([`crate::TraverseSettings::parallelism`]). A station where the terrain refuses a wheel
    /// (off the terrain, a rover wider than a height map) is an error naming it, not a
    /// position.
    pub fn run(
        &self,
        stations: &[Station],
        progress: &(dyn Fn() + Sync),
    ) -> Result<TraverseReport, crate::PlaceFailure> {
        self.settings
            .parallelism
            .install(|| self.run_here(stations, progress))
    }

    /// [`Traversal::run`] on the current rayon pool.
    fn run_here(
        &self,
        stations: &[Station],
        progress: &(dyn Fn() + Sync),
    ) -> Result<TraverseReport, crate::PlaceFailure> {
        use rayon::prelude::*;
        let n = stations.len();
        let mut results: Vec<(usize, Result<PositionReport, crate::PlaceFailure>)> =
            Vec::with_capacity(n);
        let finish = |i: usize, p: Result<Placement, crate::PlaceFailure>| match p {
            Err(e @ crate::PlaceFailure::Terrain { .. }) => (i, Err(e.at_station(stations[i].x))),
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
            model: self.model.name().to_string(),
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
            for NamedChain { name, .. } in self.chains {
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
            *statuses.entry(p.status).or_insert(0) += 1;
        }
        Summary {
            required_mu,
            climb_mu,
            statuses,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::lift::lift_off;

    /// A position whose chains prove every wheel down skips the lift-off check; the check
    /// itself, run on every such placement, lifts nothing and releases nothing, so the skip
    /// changes no report (over the Shrimp crossing a step and a one-sided ramp, the rocker-
    /// bogie over stairs).
    #[test]
    fn a_position_the_chains_prove_down_is_what_the_lift_off_check_finds() {
        let cases = [
            ("shrimp", "step:at=0.5,height=0.08"),
            ("shrimp", "ramp:at=0.3,length=0.6,rise=0.1,y_min=0,y_max=1"),
            ("rocker_bogie", "stairs:at=0.5,rise=0.08,run=0.3,count=2"),
        ];
        let mut skipped = 0;
        for (name, terrain) in cases {
            let path = format!("{}/../../models/{name}.ron", env!("CARGO_MANIFEST_DIR"));
            let model = quasistatic_model::load_file(&path).unwrap();
            let plan = quasistatic_statics::ReductionPlan::new(&model);
            let rover = Rover::new(&model).unwrap();
            let terrain =
                quasistatic_terrain::Terrain::parse_arg(terrain, std::path::Path::new("."))
                    .unwrap();
            let chains = [NamedChain::exact(), NamedChain::paper()];
            let lifts = LiftCache::new();
            let t = Traversal::new(
                &model,
                &plan,
                &rover,
                &terrain,
                &chains,
                &lifts,
                Default::default(),
            );
            let stations: Vec<Station> = (0..40)
                .map(|k| Station {
                    x: -0.2 + 0.03 * k as f64,
                    ..Default::default()
                })
                .collect();
            for p in t.place_all(&stations, &|| {}).into_iter().flatten() {
                let simple = p.wheels.iter().all(|w| !w.lifted && w.behind.is_none());
                let strategies = t.strategies(&p, None);
                if !(simple && t.proves_every_wheel_down(&strategies)) {
                    continue;
                }
                skipped += 1;
                let (after, sub) = lift_off(&t.lift_context(), p.clone(), true)
                    .unwrap_or_else(|(w, m, _)| panic!("{name}: lift-off says {w}: {m}"));
                assert!(sub.is_none(), "{name}: lift-off changed the model");
                assert_eq!(
                    after.state.values, p.state.values,
                    "{name}: lift-off moved the rover"
                );
            }
        }
        assert!(skipped > 60, "only {skipped} positions skipped the check");
    }
}
