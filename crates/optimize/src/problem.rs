//! The torque problem at one state, in the coordinates of the solution space.
//!
//! With `U = p + Z z` (see `SolutionSpace`), every contact force and motor torque is an affine
//! function of `z`, the constraints `N_i >= N_min` and `|m_k| <= limit_k` are half-spaces, and
//! the slip measure `f(z) = max_i |T_i| / N_i` is a maximum of linear-fractional functions: it
//! is quasi-convex, so its sublevel sets are polytopes (or second-order cones, for the friction
//! cone measure) and its global minimum can be certified with linear feasibility problems.

use quasistatic_statics::{SolutionSpace, Unknown, UnknownKind};
use serde::{Deserialize, Serialize};

/// How far inside its true bound every constraint row is kept (relative to the force scale for
/// normal forces, to the limit for torques): ten times the tolerance of
/// [`Problem::is_valid`], so that a valid point meets `N_i >= n_min` and `|m| <= limit`
/// exactly, not only to a tolerance.
///
/// It is kept at the level of rounding on purpose: the feasible set the optimiser sees is the
/// true one shrunk by this much, and near lift-off the slip ratio amplifies a change of a
/// torque bound by three orders of magnitude (a margin of 1e-6 moved a certified optimum of
/// ThreeWheels by 0.16%).
pub const MARGIN: f64 = 1e-11;

/// The tolerance of [`Problem::is_valid`], relative to each constraint's scale.
pub const VALID_TOLERANCE: f64 = 0.1 * MARGIN;

/// A number for a constraint name: 6 significant digits.
fn short(v: f64) -> String {
    format!("{}", format!("{v:.5e}").parse::<f64>().unwrap_or(v))
}

/// `c0 + g · z`.
#[derive(Debug, Clone, PartialEq)]
pub struct Affine {
    /// Constant.
    pub c0: f64,
    /// Gradient.
    pub g: Vec<f64>,
}

impl Affine {
    /// Value at `z`.
    pub fn at(&self, z: &[f64]) -> f64 {
        self.c0 + self.g.iter().zip(z).map(|(a, b)| a * b).sum::<f64>()
    }
}

/// Which slip measure to minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum SlipMeasure {
    /// The paper's `|T_i| / N_i`.
    #[default]
    Traction,
    /// `sqrt(T_i^2 + L_i^2) / N_i` on contacts that carry a lateral force, `|T_i| / N_i` elsewhere.
    FrictionCone,
}

impl SlipMeasure {
    /// The measure's name in reports: `paper` (`|T|/N`) or `cone` (`sqrt(T^2 + L^2)/N`).
    pub fn name(self) -> &'static str {
        match self {
            SlipMeasure::Traction => "paper",
            SlipMeasure::FrictionCone => "cone",
        }
    }
}

/// A wheel: its contact forces as affine functions.
#[derive(Debug, Clone)]
pub struct Wheel {
    /// Wheel part name.
    pub part: String,
    /// Contact name.
    pub contact: String,
    /// Normal force.
    pub normal: Affine,
    /// Traction.
    pub tangential: Affine,
    /// Lateral force, where the contact carries one.
    pub lateral: Option<Affine>,
    /// Column of the normal force in `U`.
    pub normal_col: usize,
    /// Column of the traction in `U`.
    pub tangential_col: usize,
    /// Column of the lateral force in `U`, where the contact carries one.
    pub lateral_col: Option<usize>,
    /// False where the lateral force is zero whatever the torques (to rounding, relative to
    /// the normal force's terms: a symmetric pose on symmetric ground): the friction cone is
    /// then the paper's measure, and the LPs stay linear.
    pub carries_lateral: bool,
}

/// A motor: its torque as an affine function and its limit.
#[derive(Debug, Clone)]
pub struct MotorVar {
    /// Joint name.
    pub joint: String,
    /// Torque.
    pub torque: Affine,
    /// Limit.
    pub limit: f64,
    /// Column of the torque in `U`.
    pub col: usize,
}

/// A linear constraint `a · z <= b`, named for reports.
#[derive(Debug, Clone)]
pub struct Constraint {
    /// What it is, such as `N_contact_front >= 0.01` or `|m_axle_rear| <= 2`.
    pub name: String,
    /// Normal.
    pub a: Vec<f64>,
    /// Bound.
    pub b: f64,
    /// Scale for relative violation (the limit or force scale).
    pub scale: f64,
    /// The constraint in the original unknowns: `sign * U[column] <= bound`, with the true
    /// bound (`a`, `b` keep [`MARGIN`] inside it). The certificates are checked on this form.
    pub column: usize,
    /// `1` or `-1`; see [`Constraint::column`].
    pub sign: f64,
    /// The true bound; see [`Constraint::column`].
    pub bound: f64,
}

impl Constraint {
    /// `a z - b`: positive where `z` violates the constraint.
    pub fn excess(&self, z: &[f64]) -> f64 {
        self.a.iter().zip(z).map(|(a, b)| a * b).sum::<f64>() - self.b
    }
}

/// The problem at one state, in the coordinates `z` of the solution space: read-only, as a
/// stage receives it.
#[derive(Debug, Clone)]
pub struct Problem {
    /// Dimension of `z`.
    pub(crate) dim: usize,
    /// Wheels.
    pub(crate) wheels: Vec<Wheel>,
    /// Motors.
    pub(crate) motors: Vec<MotorVar>,
    /// Smallest admissible normal force.
    pub(crate) n_min: f64,
    /// Measure.
    pub(crate) measure: SlipMeasure,
    /// The solution space behind `z`.
    pub(crate) space: SolutionSpace,
    /// All constraints `a z <= b`.
    pub(crate) constraints: Vec<Constraint>,
    /// True when every coordinate of `z` is a motor torque with a finite limit, so that the
    /// constraints bound `z` (no artificial box is needed in the LPs).
    pub(crate) coordinates_bounded: bool,
}

impl Problem {
    /// Dimension of `z`.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The wheels: each one's normal and traction forces as affine functions of `z`.
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels
    }

    /// The motors: each one's torque as an affine function of `z`, with its limit.
    pub fn motors(&self) -> &[MotorVar] {
        &self.motors
    }

    /// Smallest admissible normal force.
    pub fn n_min(&self) -> f64 {
        self.n_min
    }

    /// The slip measure minimised.
    pub fn measure(&self) -> SlipMeasure {
        self.measure
    }

    /// The solution space behind `z`.
    pub fn space(&self) -> &SolutionSpace {
        &self.space
    }

    /// All constraints `a z <= b`.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    /// True when every coordinate of `z` is a motor torque with a finite limit, so that the
    /// constraints bound `z` (no artificial box is needed in the LPs).
    pub fn coordinates_bounded(&self) -> bool {
        self.coordinates_bounded
    }

    /// Builds the problem from a solution space; `limits[k]` is the limit of the k-th motor
    /// column among `unknowns`.
    pub fn new(
        space: SolutionSpace,
        unknowns: &[Unknown],
        limits: &[f64],
        n_min: f64,
        measure: SlipMeasure,
    ) -> Problem {
        let mut problem = Problem {
            dim: space.dimension,
            wheels: Vec::new(),
            motors: Vec::new(),
            n_min,
            measure,
            space,
            constraints: Vec::new(),
            coordinates_bounded: false,
        };
        problem.refill(unknowns, limits, n_min, measure, true);
        problem
    }

    /// Rebuilds the wheels, motors and constraints from `self.space` in place, reusing their
    /// storage; the names are written only with `names` (they depend on the model, `n_min` and
    /// the limits alone, so a workspace keeps them from state to state).
    pub(crate) fn refill(
        &mut self,
        unknowns: &[Unknown],
        limits: &[f64],
        n_min: f64,
        measure: SlipMeasure,
        names: bool,
    ) {
        let space = &self.space;
        let dim = space.dimension;
        self.dim = dim;
        self.n_min = n_min;
        self.measure = measure;
        let fill = |a: &mut Affine, col: usize| {
            a.c0 = space.particular[col];
            a.g.clear();
            a.g.extend(space.basis.iter().map(|b| b[col]));
        };
        let (mut nw, mut nm) = (0, 0);
        let mut limit_iter = limits.iter();
        for (col, u) in unknowns.iter().enumerate().filter(|(_, u)| u.of_interest) {
            match u.kind {
                UnknownKind::Normal => {
                    let find = |kind: UnknownKind| {
                        unknowns
                            .iter()
                            .position(|v| v.joint == u.joint && v.kind == kind)
                    };
                    let Some(t) = find(UnknownKind::Tangential) else {
                        continue;
                    };
                    if nw == self.wheels.len() {
                        self.wheels.push(Wheel {
                            part: u.part.clone(),
                            contact: u.joint.clone(),
                            normal: Affine {
                                c0: 0.0,
                                g: Vec::new(),
                            },
                            tangential: Affine {
                                c0: 0.0,
                                g: Vec::new(),
                            },
                            lateral: None,
                            normal_col: col,
                            tangential_col: t,
                            lateral_col: None,
                            carries_lateral: false,
                        });
                    }
                    let w = &mut self.wheels[nw];
                    nw += 1;
                    if names {
                        w.part.clone_from(&u.part);
                        w.contact.clone_from(&u.joint);
                    }
                    w.normal_col = col;
                    w.tangential_col = t;
                    w.lateral_col = find(UnknownKind::Lateral);
                    fill(&mut w.normal, col);
                    fill(&mut w.tangential, t);
                    match w.lateral_col {
                        Some(l) => fill(
                            w.lateral.get_or_insert_with(|| Affine {
                                c0: 0.0,
                                g: Vec::new(),
                            }),
                            l,
                        ),
                        None => w.lateral = None,
                    }
                    let size = |a: &Affine| a.c0.abs() + a.g.iter().map(|g| g.abs()).sum::<f64>();
                    w.carries_lateral = w
                        .lateral
                        .as_ref()
                        .is_some_and(|l| size(l) > 1e-12 * size(&w.normal));
                }
                UnknownKind::Torque => {
                    let limit = limit_iter.next().copied().unwrap_or(f64::INFINITY);
                    if nm == self.motors.len() {
                        self.motors.push(MotorVar {
                            joint: u.joint.clone(),
                            torque: Affine {
                                c0: 0.0,
                                g: Vec::new(),
                            },
                            limit,
                            col,
                        });
                    }
                    let m = &mut self.motors[nm];
                    nm += 1;
                    if names {
                        m.joint.clone_from(&u.joint);
                    }
                    m.limit = limit;
                    m.col = col;
                    fill(&mut m.torque, col);
                }
                _ => {}
            }
        }
        self.wheels.truncate(nw);
        self.motors.truncate(nm);
        self.refill_constraints(n_min, names);
    }

    /// Rebuilds the constraint rows from the wheels and motors, in place (`N_i >= n_min`, then
    /// `|m_k| <= limit_k` for the finite limits), each [`MARGIN`] inside its true bound, and
    /// whether they bound every coordinate.
    fn refill_constraints(&mut self, n_min: f64, names: bool) {
        let dim = self.dim;
        let force_scale = self
            .wheels
            .iter()
            .map(|w| w.normal.c0.abs())
            .fold(1e-9, f64::max);
        let mut nc = 0;
        let constraints = &mut self.constraints;
        let mut push = |a: &mut dyn FnMut(&mut Vec<f64>),
                        b: f64,
                        scale: f64,
                        (column, sign, bound): (usize, f64, f64),
                        name: &dyn Fn() -> String| {
            if nc == constraints.len() {
                constraints.push(Constraint {
                    name: name(),
                    a: Vec::new(),
                    b,
                    scale,
                    column,
                    sign,
                    bound,
                });
            } else if names {
                constraints[nc].name = name();
            }
            let c = &mut constraints[nc];
            c.a.clear();
            a(&mut c.a);
            c.b = b;
            c.scale = scale;
            (c.column, c.sign, c.bound) = (column, sign, bound);
            nc += 1;
        };
        for w in &self.wheels {
            // -N(z) <= -n_min, kept MARGIN inside so that every accepted point meets the true
            // bound although solvers and validity checks work to a tolerance.
            push(
                &mut |a| a.extend(w.normal.g.iter().map(|x| -x)),
                w.normal.c0 - n_min - MARGIN * force_scale,
                force_scale,
                (w.normal_col, -1.0, -n_min),
                &|| format!("N_{} >= {}", w.contact, short(n_min)),
            );
        }
        for m in &self.motors {
            if m.limit.is_finite() {
                push(
                    &mut |a| a.extend_from_slice(&m.torque.g),
                    m.limit * (1.0 - MARGIN) - m.torque.c0,
                    m.limit,
                    (m.col, 1.0, m.limit),
                    &|| format!("m_{} <= {}", m.joint, short(m.limit)),
                );
                push(
                    &mut |a| a.extend(m.torque.g.iter().map(|x| -x)),
                    m.limit * (1.0 - MARGIN) + m.torque.c0,
                    m.limit,
                    (m.col, -1.0, m.limit),
                    &|| format!("m_{} >= -{}", m.joint, short(m.limit)),
                );
            }
        }
        self.constraints.truncate(nc);
        let motors = &self.motors;
        self.coordinates_bounded = (0..dim).all(|k| {
            motors.iter().any(|m| {
                m.limit.is_finite()
                    && m.torque
                        .g
                        .iter()
                        .enumerate()
                        .all(|(j, &g)| if j == k { g == 1.0 } else { g == 0.0 })
            })
        });
    }

    /// True when wheel `i` uses the friction-cone measure.
    pub fn uses_cone(&self, i: usize) -> bool {
        self.measure == SlipMeasure::FrictionCone && self.wheels[i].carries_lateral
    }

    /// The slip ratio of wheel `i` at `z` (infinite when the normal force is not positive).
    pub fn ratio(&self, i: usize, z: &[f64]) -> f64 {
        let w = &self.wheels[i];
        let n = w.normal.at(z);
        let t = w.tangential.at(z);
        let num = if self.uses_cone(i) {
            t.hypot(w.lateral.as_ref().map(|l| l.at(z)).unwrap_or(0.0))
        } else {
            t.abs()
        };
        if n > 0.0 { num / n } else { f64::INFINITY }
    }

    /// `f(z) = max_i ratio_i(z)`.
    pub fn objective(&self, z: &[f64]) -> f64 {
        (0..self.wheels.len())
            .map(|i| self.ratio(i, z))
            .fold(0.0, f64::max)
    }

    /// Largest relative constraint violation at `z` (0 when feasible) and the violated names.
    pub fn violation(&self, z: &[f64]) -> (f64, Vec<String>) {
        let mut worst = 0.0f64;
        let mut names = Vec::new();
        for c in &self.constraints {
            let v = c.excess(z) / c.scale.max(1e-12);
            if v > 1e-9 {
                names.push(c.name.clone());
            }
            worst = worst.max(v);
        }
        (worst, names)
    }

    /// True when `z` satisfies every constraint to [`VALID_TOLERANCE`] (relative): the test of
    /// [`Problem::violation`]`(z).0 <= VALID_TOLERANCE`, without its divisions and names.
    pub fn is_valid(&self, z: &[f64]) -> bool {
        z.iter().all(|x| x.is_finite())
            && self
                .constraints
                .iter()
                .all(|c| c.excess(z) <= VALID_TOLERANCE * c.scale.max(1e-12))
    }

    /// The unknowns of interest at `z`.
    pub fn unknowns(&self, z: &[f64]) -> Vec<f64> {
        self.space.point(z)
    }

    /// Gradient of `ratio_i` at `z` (where it is differentiable).
    pub fn ratio_gradient(&self, i: usize, z: &[f64]) -> Vec<f64> {
        let mut g = Vec::with_capacity(self.dim);
        self.ratio_gradient_into(i, z, &mut g);
        g
    }

    /// [`Problem::ratio_gradient`], appended to `out` (`dim` entries).
    pub fn ratio_gradient_into(&self, i: usize, z: &[f64], out: &mut Vec<f64>) {
        let w = &self.wheels[i];
        let n = w.normal.at(z);
        let t = w.tangential.at(z);
        if self.uses_cone(i) {
            let l = w.lateral.as_ref().map(|l| l.at(z)).unwrap_or(0.0);
            let h = t.hypot(l).max(1e-300);
            out.extend((0..self.dim).map(|k| {
                let lg = w.lateral.as_ref().map_or(0.0, |l| l.g[k]);
                (t * w.tangential.g[k] + l * lg) / (h * n) - h * w.normal.g[k] / (n * n)
            }));
        } else {
            let s = if t >= 0.0 { 1.0 } else { -1.0 };
            out.extend(
                (0..self.dim).map(|k| s * (w.tangential.g[k] * n - t * w.normal.g[k]) / (n * n)),
            );
        }
    }
}
