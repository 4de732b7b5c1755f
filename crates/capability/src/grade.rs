//! Gradeability: the steepest uphill, downhill and cross slopes a rover holds with a given
//! friction coefficient and its motor limits, and the slopes at which it would tip over.
//!
//! On a plane the suspension keeps its nominal shape, so a slope is a state: for an uphill
//! slope of angle `a` the pitch and every contact angle are `a` (downhill `-a`); for a cross
//! slope the roll is `a` and the contact angles stay 0. A slope is held when the chain solves
//! there with `max_i sqrt(T_i^2 + L_i^2)/N_i <= mu` (the friction cone, so that a cross slope's
//! lateral forces count; its torques within the motor limits and every wheel loaded). Only the
//! contacts that carry a lateral force in the model take the cross slope's lateral load, so on
//! the Shrimp (two of six) the cross slopes are conservative. The tip-over angle in a direction is `atan(d / h)`, with `d` the horizontal distance
//! from the centre of mass to the support polygon's edge on that side and `h` its height above
//! the contact plane, at the nominal pose on flat ground.

use crate::CapabilityError;
use quasistatic_model::{Model, PoseEvaluator, State};
use quasistatic_optimize::{Chain, ChainStatus, optimize};
use quasistatic_statics::ReductionPlan;
use serde::Serialize;
use std::collections::BTreeMap;

/// The steepest slope held in one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct SlopeLimit {
    /// The angle, degrees (within 0.01 degree).
    pub degrees: f64,
    /// What stops the rover just beyond it: `friction`, `motor torque limit` (a motor at its
    /// limit makes the others need more friction than the slope's), `motor limits or
    /// lift-off` (no torques within the limits keep every wheel loaded), or `not reached`
    /// (held up to 89 degrees).
    pub limited_by: String,
}

/// What [`gradeability`] finds for one friction coefficient.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct Gradeability {
    /// The friction coefficient.
    pub mu: f64,
    /// Per direction (`uphill`, `downhill`, `cross_left_down`, `cross_right_down`): the
    /// steepest slope held. The cross slopes need a roll angle in the model.
    pub slopes: BTreeMap<String, SlopeLimit>,
}

/// The tip-over angles and the gradeability per friction coefficient.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[non_exhaustive]
pub struct GradeReport {
    /// Model name.
    pub model: String,
    /// Per direction: the slope, degrees, at which the centre of mass passes over the support
    /// polygon's edge.
    pub tip_over: BTreeMap<String, f64>,
    /// Per friction coefficient.
    pub gradeability: Vec<Gradeability>,
}

/// How a slope direction is set in a state.
#[derive(Clone, Copy)]
enum Direction {
    Uphill,
    Downhill,
    CrossLeftDown,
    CrossRightDown,
}

impl Direction {
    fn name(self) -> &'static str {
        match self {
            Direction::Uphill => "uphill",
            Direction::Downhill => "downhill",
            Direction::CrossLeftDown => "cross_left_down",
            Direction::CrossRightDown => "cross_right_down",
        }
    }
}

/// A state variable and the sign that turns it the named way.
type Signed = (usize, f64);

/// The attitude angles of `model` that pitch (about y) and roll (about x), with the sign
/// that raises the front and that lowers the right side.
fn attitude_axes(model: &Model) -> (Option<Signed>, Option<Signed>) {
    let mut pitch = None;
    let mut roll = None;
    for (axis, angle) in model.attitude() {
        let a = axis.map(|c| model.constant_value(c));
        let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        let Some(var) = model
            .state_variables()
            .iter()
            .position(|v| v.symbol == *angle)
        else {
            continue;
        };
        if (a[1].abs() - n).abs() < 1e-9 * n {
            // A rotation about -y raises the front.
            pitch = Some((var, -a[1].signum()));
        } else if (a[0].abs() - n).abs() < 1e-9 * n {
            // A rotation about +x lowers the right side (y < 0).
            roll = Some((var, a[0].signum()));
        }
    }
    (pitch, roll)
}

/// The state of a slope of `angle` radians in `direction`, closed; `None` when the model has
/// no attitude angle for that direction.
fn slope_state(model: &Model, direction: Direction, angle: f64) -> Option<State> {
    let (pitch, roll) = attitude_axes(model);
    let mut state = model.default_state();
    match direction {
        Direction::Uphill | Direction::Downhill => {
            let (var, sign) = pitch?;
            let a = if matches!(direction, Direction::Uphill) {
                angle
            } else {
                -angle
            };
            state.values[var] = sign * a;
            for (_, c) in model.contacts() {
                if let Some(k) = model
                    .state_variables()
                    .iter()
                    .position(|v| v.symbol == c.angle)
                {
                    state.values[k] = a;
                }
            }
        }
        Direction::CrossLeftDown | Direction::CrossRightDown => {
            let (var, sign) = roll?;
            let a = if matches!(direction, Direction::CrossRightDown) {
                angle
            } else {
                -angle
            };
            state.values[var] = sign * a;
        }
    }
    model.close(&mut state).ok()?;
    Some(state)
}

/// Whether the slope is held: `None` when it is, else what stops the rover.
fn stopped_by(
    model: &Model,
    plan: &ReductionPlan,
    chain: &Chain,
    state: &State,
    mu: f64,
) -> Option<&'static str> {
    match optimize(model, plan, state, chain) {
        Ok(r) if r.status == ChainStatus::Solved && r.max_ratio <= mu => None,
        // With a motor at its limit the others must make up its share, and the friction
        // needed rises above the slope's own: the limit binds, not the friction.
        Ok(r)
            if r.status == ChainStatus::Solved
                && r.verification
                    .as_ref()
                    .is_some_and(|v| v.max_torque_fraction >= 1.0 - 1e-6) =>
        {
            Some("motor torque limit")
        }
        Ok(r) if r.status == ChainStatus::Solved => Some("friction"),
        _ => Some("motor limits or lift-off"),
    }
}

/// The steepest slope held in `direction` (scan by degrees, then bisection).
fn steepest(
    model: &Model,
    plan: &ReductionPlan,
    chain: &Chain,
    direction: Direction,
    mu: f64,
) -> Option<SlopeLimit> {
    slope_state(model, direction, 0.0)?;
    let held = |deg: f64| -> Result<(), &'static str> {
        let state = slope_state(model, direction, deg.to_radians()).ok_or("geometry")?;
        match stopped_by(model, plan, chain, &state, mu) {
            None => Ok(()),
            Some(why) => Err(why),
        }
    };
    if let Err(why) = held(0.0) {
        return Some(SlopeLimit {
            degrees: 0.0,
            limited_by: why.to_string(),
        });
    }
    let mut lo = 0.0;
    let mut why = "not reached";
    for deg in 1..=89 {
        match held(deg as f64) {
            Ok(()) => lo = deg as f64,
            Err(w) => {
                why = w;
                break;
            }
        }
    }
    if why == "not reached" {
        return Some(SlopeLimit {
            degrees: lo,
            limited_by: why.to_string(),
        });
    }
    let mut hi = lo + 1.0;
    while hi - lo > 0.005 {
        let mid = 0.5 * (lo + hi);
        match held(mid) {
            Ok(()) => lo = mid,
            Err(w) => {
                why = w;
                hi = mid;
            }
        }
    }
    Some(SlopeLimit {
        degrees: lo,
        limited_by: why.to_string(),
    })
}

/// The tip-over angles at the default state on flat ground (see the module documentation).
fn tip_over(model: &Model) -> Result<BTreeMap<String, f64>, CapabilityError> {
    let state = model.default_state();
    let pose = PoseEvaluator::new(model, model.kinematics()).pose(model, &state)?;
    let mut mass = 0.0;
    let mut com = [0.0; 3];
    for (p, part) in model.parts().iter().enumerate() {
        let m = model.constant_value(part.mass);
        mass += m;
        for k in 0..3 {
            com[k] += m * pose.com[p][k];
        }
    }
    if !(mass > 0.0) {
        return Err(CapabilityError::NoMass);
    }
    let com = com.map(|c| c / mass);
    let points: Vec<[f64; 3]> = model
        .contacts()
        .map(|(j, _)| pose.joint_origin[j.0])
        .collect();
    let ground = points.iter().map(|p| p[2]).sum::<f64>() / points.len().max(1) as f64;
    let h = com[2] - ground;
    let angle = |d: f64| d.atan2(h).to_degrees();
    let fold =
        |k: usize, f: fn(f64, f64) -> f64, init: f64| points.iter().map(|p| p[k]).fold(init, f);
    let mut out = BTreeMap::new();
    out.insert(
        "uphill".into(),
        angle(com[0] - fold(0, f64::min, f64::INFINITY)),
    );
    out.insert(
        "downhill".into(),
        angle(fold(0, f64::max, f64::NEG_INFINITY) - com[0]),
    );
    if model.space() == quasistatic_model::Space::Spatial {
        out.insert(
            "cross_right_down".into(),
            angle(com[1] - fold(1, f64::min, f64::INFINITY)),
        );
        out.insert(
            "cross_left_down".into(),
            angle(fold(1, f64::max, f64::NEG_INFINITY) - com[1]),
        );
    }
    Ok(out)
}

/// The tip-over angles of `model` and, for each of `mus`, the steepest slopes held with
/// `chain` (its motor limits and `n_min` apply). The friction a slope needs is measured with
/// the friction cone, `sqrt(T^2 + L^2)/N`, whatever the chain's measure: on a cross slope the
/// lateral forces are most of it.
///
/// ```
/// use quasistatic_capability::gradeability;
/// use quasistatic_optimize::Chain;
/// # let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/three_wheels.ron");
/// // The planar ThreeWheels of the repository's `models/`: every wheel is driven.
/// let model = quasistatic_model::load_file(path)?;
/// let plan = quasistatic_statics::ReductionPlan::new(&model);
/// let report = gradeability(&model, &plan, &Chain::exact(), &[0.2])?;
/// // Friction binds first: the slope held is atan(0.2) = 11.31 degrees, within 0.01.
/// let uphill = &report.gradeability[0].slopes["uphill"];
/// assert_eq!(uphill.limited_by, "friction");
/// assert!((uphill.degrees - 0.2f64.atan().to_degrees()).abs() < 0.01);
/// assert!(report.tip_over["uphill"] > uphill.degrees);
/// // A planar model has no cross slopes.
/// assert!(!report.tip_over.contains_key("cross_left_down"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn gradeability(
    model: &Model,
    plan: &ReductionPlan,
    chain: &Chain,
    mus: &[f64],
) -> Result<GradeReport, CapabilityError> {
    let mut chain = chain.clone();
    chain.settings.measure = quasistatic_optimize::SlipMeasure::FrictionCone;
    let chain = &chain;
    if let Some(&m) = mus.iter().find(|m| !m.is_finite() || **m <= 0.0) {
        return Err(CapabilityError::OutOfRange {
            what: "friction coefficient",
            value: m,
            expected: "a positive number",
        });
    }
    let tip = tip_over(model)?;
    let directions = [
        Direction::Uphill,
        Direction::Downhill,
        Direction::CrossLeftDown,
        Direction::CrossRightDown,
    ];
    let gradeability = mus
        .iter()
        .map(|&mu| Gradeability {
            mu,
            slopes: directions
                .iter()
                .filter_map(|&d| {
                    steepest(model, plan, chain, d, mu).map(|s| (d.name().to_string(), s))
                })
                .collect(),
        })
        .collect();
    Ok(GradeReport {
        model: model.name().to_string(),
        tip_over: tip,
        gradeability,
    })
}
