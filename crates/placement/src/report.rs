//! The report of a traversal, as `quasistatic traverse --json` prints it: per position the
//! status, the pose and every chain's result (and, at a corner, the climbing figure), and the
//! summary along the path.

use quasistatic_optimize::{ChainReport, ChainStatus};
use serde::Serialize;
use std::collections::BTreeMap;

/// What a position is: its wheels' contact with the terrain and whether it stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum PositionStatus {
    /// Every wheel on the terrain, and an equilibrium with every `N_i >= n_min` exists.
    Placed,
    /// Some wheels lift (listed in `lifted`); the rest carry the rover, settled.
    LiftOff,
    /// Some wheels would need a pulling normal force, and without them no quasi-static
    /// configuration exists: the rover would tip over or a suspension would swing.
    Tips,
    /// No configuration puts every wheel on the terrain (out of the suspension's reach, off
    /// the terrain, a loop that cannot close): `message` says why.
    NoPlacement,
}

impl PositionStatus {
    /// The status's word, as serialised (`placed`, `lift_off`, `tips`, `no_placement`).
    pub fn as_str(self) -> &'static str {
        match self {
            PositionStatus::Placed => "placed",
            PositionStatus::LiftOff => "lift_off",
            PositionStatus::Tips => "tips",
            PositionStatus::NoPlacement => "no_placement",
        }
    }

    /// True where the rover stands on the terrain with its chains run (`placed`, `lift_off`).
    pub fn stands(self) -> bool {
        matches!(self, PositionStatus::Placed | PositionStatus::LiftOff)
    }
}

impl std::fmt::Display for PositionStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// The outcome of one chain at a position: the chain's own [`ChainStatus`], or `error`
/// where it gave no result (the report's `message` says why).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
#[non_exhaustive]
pub enum StrategyStatus {
    /// Valid, verified torques (see [`ChainStatus::Solved`]).
    Solved,
    /// The rolling-resistance linearisation did not settle (see [`ChainStatus::NotConverged`]).
    NotConverged,
    /// No torques satisfy the limits and `N_i >= n_min` (see [`ChainStatus::Infeasible`]).
    Infeasible,
    /// No stage produced a valid solution (see [`ChainStatus::Failed`]).
    Failed,
    /// The chain gave no result: an error, in `message`.
    Error,
}

impl StrategyStatus {
    /// The status's word, as serialised.
    pub fn as_str(self) -> &'static str {
        match self {
            StrategyStatus::Solved => "solved",
            StrategyStatus::NotConverged => "not_converged",
            StrategyStatus::Infeasible => "infeasible",
            StrategyStatus::Failed => "failed",
            StrategyStatus::Error => "error",
        }
    }
}

impl From<ChainStatus> for StrategyStatus {
    fn from(s: ChainStatus) -> StrategyStatus {
        match s {
            ChainStatus::Solved => StrategyStatus::Solved,
            ChainStatus::NotConverged => StrategyStatus::NotConverged,
            ChainStatus::Infeasible => StrategyStatus::Infeasible,
            _ => StrategyStatus::Failed,
        }
    }
}

impl std::fmt::Display for StrategyStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.as_str())
    }
}

/// A part's world pose: `world = rotation * nominal + translation`.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct PartPose {
    /// 3x3 rotation, rows.
    pub rotation: [[f64; 3]; 3],
    /// Translation (`[x, z]` for planar models).
    pub translation: Vec<f64>,
}

/// A joint's world origin.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct JointPose {
    /// Origin (`[x, z]` for planar models).
    pub origin: Vec<f64>,
}

/// A wheel at a position.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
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
#[non_exhaustive]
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
#[non_exhaustive]
pub struct ClimbReport {
    /// The contacts of the wheels that touch at two points.
    pub corners: Vec<String>,
    /// The climbing configuration's status.
    pub status: PositionStatus,
    /// Why, for `tips` and `no_placement`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// The contacts whose wheels lift in the climbing configuration.
    pub lifted: Vec<String>,
}

/// One chain's result at a position.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct StrategyReport {
    /// The chain's outcome (`error` with `message`).
    pub status: StrategyStatus,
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
    /// Why there is no result: the error, for `error`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// Why the chain found no solution, for `infeasible`, `failed` and `not_converged` (see
    /// `ChainReport::reason`): the constraints that bind, or what each stage found wrong.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The certified bounds on the optimum (`lower`, `upper`, `certified`), where the chain
    /// computed them (the exact chain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certificate: Option<quasistatic_optimize::Certificate>,
    /// The re-check of the solution against the full per-part equilibrium, the limits and
    /// `n_min`, when solved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verification: Option<quasistatic_optimize::Verification>,
    /// Where wheels touch the terrain at two points (a wheel in a step's corner), the chain
    /// in the climbing configuration (see [`ClimbReport`]): its `required_mu` is the friction
    /// to climb, while this report's is the friction to hold still on both points.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub climb: Option<Box<StrategyReport>>,
}

/// One position of a sweep.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
pub struct PositionReport {
    /// The root's world x.
    pub s: f64,
    /// What the position is.
    pub status: PositionStatus,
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

impl PositionReport {
    /// The result of the chain named `name`, if it ran here.
    pub fn strategy(&self, name: &str) -> Option<&StrategyReport> {
        self.strategies.get(name)
    }
}

/// Summary of a sweep.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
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
    pub statuses: BTreeMap<PositionStatus, usize>,
}

/// A whole sweep.
#[derive(Debug, Clone, Serialize)]
#[non_exhaustive]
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

impl StrategyReport {
    /// Why there is no solution, where the report says: the chain's `reason`, else the
    /// error's `message`.
    pub fn why(&self) -> Option<&str> {
        self.reason.as_deref().or(self.message.as_deref())
    }

    /// The report of a chain's result.
    pub(crate) fn of(r: &ChainReport, measure: &'static str) -> StrategyReport {
        let solved = r.status == ChainStatus::Solved;
        let contacts = &r.contacts;
        StrategyReport {
            status: r.status.into(),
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
            reason: r.reason(),
            certificate: r.reference.as_ref().map(|c| {
                // The duals were checked when the bound was made; a report keeps the bounds.
                let mut c = c.clone();
                c.duals.clear();
                c
            }),
            verification: r.verification.clone(),
            climb: None,
        }
    }

    /// The certified bounds on the optimum, where the chain computed them.
    pub fn certificate(&self) -> Option<&quasistatic_optimize::Certificate> {
        self.certificate.as_ref()
    }

    /// The report of a chain that gave no result.
    pub(crate) fn error(measure: &'static str, message: String) -> StrategyReport {
        StrategyReport {
            status: StrategyStatus::Error,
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
            reason: None,
            certificate: None,
            verification: None,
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

pub(crate) fn lifted_of(p: &crate::Placement) -> Vec<String> {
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

/// A friction difference below which the paper measure is not said to understate the cone's:
/// rounding (on flat ground both measures are about 1e-17), not lateral force.
const UNDERSTATED_FLOOR: f64 = 1e-9;

/// A warning where the paper measure of the torques of `r` is more than 1% (and more than
/// [`UNDERSTATED_FLOOR`]) below the friction they need.
fn understated(r: &ChainReport) -> Option<String> {
    let paper = r.contacts.iter().map(paper_ratio).fold(0.0, f64::max);
    let cone = required_friction(r);
    (cone > 1.01 * paper + UNDERSTATED_FLOOR).then(|| {
        format!(
            "the lateral forces matter here: |T|/N of these torques is {paper:.4}, but they need friction {cone:.4} (sqrt(T^2 + L^2)/N)"
        )
    })
}
