//! Gravity and the root part's attitude: how the robot sits in the world.

use super::{At, Validator};
use crate::checks::ValueCheck;
use crate::error::{InvalidKind, ModelError};
use crate::expr::ExprId;
use crate::kinematics::norm;
use crate::model::Vec3;
use crate::schema::Space;

impl Validator<'_> {
    /// The gravity vector, `[0, 0, -9.81]` unless given.
    pub(super) fn gravity(&mut self) -> Result<Vec3, ModelError> {
        match &self.spec.gravity {
            Some(g) => self.vector(g, At::Key("gravity"), "gravity"),
            None => {
                let zero = self.pool.zero();
                let g = self.pool.constant(-9.81);
                Ok([zero, zero, g])
            }
        }
    }

    /// The root's attitude rotations, outermost first, with unit axes.
    pub(super) fn attitude(&mut self) -> Result<Vec<(Vec3, ExprId)>, ModelError> {
        let spec = self.spec;
        let at = At::Key("attitude");
        let mut attitude = Vec::new();
        for r in &spec.attitude {
            let axis = self.direction(&r.axis, at, "an attitude axis")?;
            let angle = self.scalar(&r.angle, at, "an attitude angle")?;
            // `direction` has checked its length; it must not move with the state.
            if axis.iter().any(|&a| self.pool.depends_on_state(a)) {
                return Err(self.invalid(
                    InvalidKind::StateDependent,
                    at,
                    "an attitude axis depends on the state",
                    "give the axis with numbers and parameters; the angle carries the state",
                ));
            }
            let n = norm(&mut self.pool, axis);
            // `direction` has checked that the length is finite and not zero.
            self.pool.assume_nonzero(n);
            let axis = axis.map(|a| self.pool.div(a, n));
            if spec.space == Space::Planar && (self.value(axis[1]).abs() - 1.0).abs() > 1e-9 {
                return Err(self.invalid(
                    InvalidKind::Dofs,
                    at,
                    "a planar model can only rotate about the y axis",
                    "use `axis: [0, 1, 0]` or `axis: [0, -1, 0]`",
                ));
            }
            if spec.space == Space::Planar {
                self.checks.push(ValueCheck::PlanarAxis(axis[1]));
            }
            attitude.push((axis, angle));
        }
        Ok(attitude)
    }
}
