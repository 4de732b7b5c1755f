//! The numeric half of validation, kept as data for designs: every check the validator made
//! of a value at the parameters (finite scalars, positive masses, bounded coordinates, non-zero
//! directions, perpendicular frames, ordered ranges, closed rigid loops), recorded with the
//! expressions it looked at and compiled into one tape, so that a model takes other parameter
//! values without being built again ([`crate::Model::with_parameters`]; the rebinding itself is
//! in `validate/values.rs`).

use crate::expr::{ExprId, ExprPool, Tape};
use crate::parts::{MAX_COORDINATE, MAX_FRAME_COSINE, MAX_MAGNITUDE, MIN_DIRECTION, Vec3};
use std::sync::atomic::{AtomicU64, Ordering};

/// What a constant scalar must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Rule {
    /// A positive number, at most [`MAX_MAGNITUDE`] (radius, motor limit).
    Positive,
    /// Zero or more, at most [`MAX_MAGNITUDE`] (mass).
    NonNegative,
    /// A positive number of any size: material data, whose moduli are in Pa. A value that
    /// depends on the state is reported with its value, like a non-positive one.
    Material,
    /// Any finite number (the ends of a joint's range).
    Finite,
}

impl Rule {
    /// True when a value of a scalar that does not depend on the state passes.
    pub(crate) fn admits(self, v: f64) -> bool {
        match self {
            Rule::Positive => v > 0.0 && v <= MAX_MAGNITUDE,
            Rule::NonNegative => (0.0..=MAX_MAGNITUDE).contains(&v),
            Rule::Material => v > 0.0,
            Rule::Finite => v.is_finite(),
        }
    }

    /// How to fix a value that does not pass.
    pub(crate) fn help(self) -> String {
        match self {
            Rule::Positive => {
                format!("give a positive number (SI units), at most {MAX_MAGNITUDE:e}")
            }
            Rule::NonNegative => format!("give zero or more (SI units), at most {MAX_MAGNITUDE:e}"),
            Rule::Material => {
                "give a positive number (SI units) made of numbers and parameters".to_string()
            }
            Rule::Finite => "give a finite number made of numbers and parameters".to_string(),
        }
    }
}

fn norm3(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// One check of a value, over the expressions it reads.
#[derive(Debug, Clone)]
pub(crate) enum ValueCheck {
    /// A scalar finite at the parameters and the state defaults.
    Finite(ExprId),
    /// A property of the robot passing its rule (a positive radius, a non-negative mass).
    Rule(ExprId, Rule),
    /// A point's coordinates within [`MAX_COORDINATE`].
    Coordinates(Vec3),
    /// A direction's length between [`MIN_DIRECTION`] and [`MAX_COORDINATE`].
    Direction(Vec3),
    /// A joint frame: x and y perpendicular, the orthonormal frame made of them finite and, in
    /// a planar model, its y the plane's normal.
    Frame {
        x: Vec3,
        y: Vec3,
        frame: [Vec3; 3],
        planar: bool,
    },
    /// A planar model's attitude axis: the plane's normal.
    PlanarAxis(ExprId),
    /// A value at most the bound (a wheel radius).
    AtMost(ExprId, f64),
    /// The range of joint `joint` (its index): its lower end below its upper end. A design
    /// takes the new ends as the joint's range.
    Range {
        joint: usize,
        lo: ExprId,
        hi: ExprId,
    },
    /// A loop without moving angles closed by its nominal geometry: every residual within the
    /// tolerance.
    RigidLoop(Vec<ExprId>, f64),
}

impl ValueCheck {
    /// The expressions the check reads, appended to `out` in the order [`ValueCheck::holds`]
    /// takes their values.
    fn expressions(&self, out: &mut Vec<ExprId>) {
        match self {
            ValueCheck::Finite(e)
            | ValueCheck::Rule(e, _)
            | ValueCheck::PlanarAxis(e)
            | ValueCheck::AtMost(e, _) => out.push(*e),
            ValueCheck::Coordinates(v) | ValueCheck::Direction(v) => out.extend_from_slice(v),
            ValueCheck::Frame { x, y, frame, .. } => {
                out.extend_from_slice(x);
                out.extend_from_slice(y);
                out.extend(frame.iter().flatten());
            }
            ValueCheck::Range { lo, hi, .. } => out.extend([*lo, *hi]),
            ValueCheck::RigidLoop(residuals, _) => out.extend_from_slice(residuals),
        }
    }

    /// True when the values `v` (of [`ValueCheck::expressions`], in order) pass, with the same
    /// comparisons as the validator's, so that a value it refuses is refused here.
    fn holds(&self, v: &[f64]) -> bool {
        let three = |k: usize| [v[k], v[k + 1], v[k + 2]];
        match self {
            ValueCheck::Finite(_) => v[0].is_finite(),
            ValueCheck::Rule(_, rule) => v[0].is_finite() && rule.admits(v[0]),
            ValueCheck::Coordinates(_) => v.iter().all(|x| !(x.abs() > MAX_COORDINATE)),
            ValueCheck::Direction(_) => (MIN_DIRECTION..=MAX_COORDINATE).contains(&norm3(three(0))),
            ValueCheck::Frame { planar, .. } => {
                let (x, y) = (three(0), three(3));
                let cosine = (x[0] * y[0] + x[1] * y[1] + x[2] * y[2]) / (norm3(x) * norm3(y));
                cosine.abs() <= MAX_FRAME_COSINE
                    && v[6..15].iter().all(|x| x.is_finite())
                    && (!planar || (v[6 + 4].abs() - 1.0).abs() <= 1e-9)
            }
            ValueCheck::PlanarAxis(_) => (v[0].abs() - 1.0).abs() <= 1e-9,
            ValueCheck::AtMost(_, bound) => !(v[0] > *bound),
            ValueCheck::Range { .. } => v[0] < v[1],
            ValueCheck::RigidLoop(_, tolerance) => {
                let open =
                    v.iter().fold(
                        0.0f64,
                        |a, x| {
                            if x.is_nan() { f64::NAN } else { a.max(x.abs()) }
                        },
                    );
                open <= *tolerance
            }
        }
    }
}

/// The value checks of a validated model, compiled into one tape over the parameters and the
/// state defaults, and the identity of the structure they belong to.
#[derive(Debug)]
pub(crate) struct ValueChecks {
    checks: Vec<ValueCheck>,
    tape: Tape,
    /// Where each check's values start among the tape's outputs (`checks.len() + 1` entries).
    offsets: Vec<usize>,
    /// Shared by a model and its designs, distinct for every validation (see
    /// [`crate::Model::structure`]); 0 for a model without checks.
    pub(crate) structure: u64,
    /// The hash of the schema but for its parameters, the same for every design.
    pub(crate) shape: u64,
    /// The parameters the loops' closure reads: a design that changes none of them keeps the
    /// closure and closed defaults of its model.
    pub(crate) loop_parameters: Vec<usize>,
}

/// The source of structure identities: one per validation in this process.
static NEXT_STRUCTURE: AtomicU64 = AtomicU64::new(1);

impl ValueChecks {
    /// Compiles the checks recorded while validating a model whose expressions are `pool`, at
    /// its parameter values `parameters`; `shape` is the hash of its schema but for its
    /// parameters.
    pub(crate) fn new(
        pool: &ExprPool,
        parameters: &[f64],
        checks: Vec<ValueCheck>,
        shape: u64,
        loop_parameters: Vec<usize>,
    ) -> ValueChecks {
        let mut outputs = Vec::new();
        let mut offsets = vec![0];
        for c in &checks {
            c.expressions(&mut outputs);
            offsets.push(outputs.len());
        }
        ValueChecks {
            tape: Tape::compile(pool, &outputs, parameters),
            checks,
            offsets,
            structure: NEXT_STRUCTURE.fetch_add(1, Ordering::Relaxed),
            shape,
            loop_parameters,
        }
    }

    /// No checks (a model being built).
    pub(crate) fn empty() -> ValueChecks {
        ValueChecks {
            checks: Vec::new(),
            tape: Tape::compile(&ExprPool::new(), &[], &[]),
            offsets: vec![0],
            structure: 0,
            shape: 0,
            loop_parameters: Vec::new(),
        }
    }

    /// The identity of the structure.
    pub(crate) fn structure(&self) -> u64 {
        self.structure
    }

    /// Every check at the parameter values `parameters` and the state defaults `defaults`:
    /// `None` when one fails, else the new range of every joint with a range, as (joint
    /// index, range).
    pub(crate) fn evaluate(
        &self,
        parameters: &[f64],
        defaults: &[f64],
    ) -> Option<Vec<(usize, (f64, f64))>> {
        let mut tape = self.tape.clone();
        tape.bind(parameters);
        let out = tape.eval(defaults);
        let mut ranges = Vec::new();
        for (c, w) in self.checks.iter().zip(self.offsets.windows(2)) {
            let v = &out[w[0]..w[1]];
            if !c.holds(v) {
                return None;
            }
            if let ValueCheck::Range { joint, .. } = c {
                ranges.push((*joint, (v[0], v[1])));
            }
        }
        Some(ranges)
    }
}
