//! What a MuJoCo joint carries beside its axis: the model's spring, linearised at the
//! exported pose, and the joint's range as MuJoCo's limits.

use super::{Writer, name, num};
use quasistatic_model::Dof;

impl Writer<'_> {
    /// The stiffness and spring reference of a spring on axis `d` of joint `j`: the model's
    /// torque `T(q)` linearised at the pose, `T = -k (q - q_ref)` with `q` the MuJoCo angle
    /// (0 at the pose). A torque that does not fall with the angle is applied by a fixed
    /// actuator (named `spring:JOINT`) instead, with a note.
    pub(super) fn spring(&mut self, j: usize, d: Dof) -> String {
        let model = self.request.model;
        let joint = &model.joints()[j];
        let Some(spring) = joint.spring.as_ref().filter(|s| s.axis == d) else {
            return String::new();
        };
        let state = &self.request.pose.state;
        let t0 = model.value_at(spring.torque, state);
        let var = joint
            .coordinates
            .iter()
            .find(|c| c.axis == d)
            .and_then(|c| model.bare_state_variable(c.value));
        let slope = var.map_or(0.0, |k| {
            let h = 1e-6;
            let mut plus = state.clone();
            let mut minus = state.clone();
            plus.values[k] += h;
            minus.values[k] -= h;
            (model.value_at(spring.torque, &plus) - model.value_at(spring.torque, &minus))
                / (2.0 * h)
        });
        if slope < 0.0 {
            let k = -slope;
            format!(r#" stiffness="{}" springref="{}""#, num(k), num(t0 / k))
        } else {
            self.notes.push(format!(
                "spring on {}: torque {t0} N m does not fall with the angle (slope {slope}); applied as the constant actuator spring:{}",
                joint.name, joint.name
            ));
            let label = if joint.dofs.count() == 1 {
                name(&joint.name)
            } else {
                format!("{}:{}", name(&joint.name), d.name())
            };
            self.actuators.push((
                format!("spring:{}", name(&joint.name)),
                format!(r#"joint="{label}" gear="1""#),
                t0,
            ));
            String::new()
        }
    }

    /// The `range` of joint `j`'s angle about `d`, as MuJoCo's joint limits: the joint's
    /// zero is the exported pose, so the range is shifted by the pose's angle (and turned with
    /// the joint's direction in the tree); nothing where the model gives no range.
    pub(super) fn range(&self, j: usize, d: Dof, sign: f64) -> String {
        let model = self.request.model;
        let joint = &model.joints()[j];
        let (Some((lo, hi)), [c]) = (joint.range, joint.coordinates.as_slice()) else {
            return String::new();
        };
        if c.axis != d {
            return String::new();
        }
        let q = model.value_at(c.value, &self.request.pose.state);
        let (a, b) = (sign * (lo - q), sign * (hi - q));
        format!(
            r#" limited="true" range="{} {}""#,
            num(a.min(b)),
            num(a.max(b))
        )
    }
}
