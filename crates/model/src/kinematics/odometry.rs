//! What wheel odometry needs of the kinematics: for each contact's wheel, its centre, its axle
//! and a spoke fixed to the part that carries it, with the body's attitude, so that a
//! contact-angle estimator can follow each wheel centre's motion from the sensed joint angles,
//! attitude and wheel encoders (`quasistatic-onboard`'s `odometry`).
//!
//! Rolling without slip on any profile moves a wheel's centre at `r` times the wheel's own
//! rate in the world, along the terrain's tangent at the contact; so the direction of a
//! centre's displacement is the contact angle, and its length is the wheel's radius times its
//! rotation (the encoder's increment plus the rotation of the part that carries the wheel).

use crate::expr::{ExprId, Tape};
use crate::kinematics::mat_vec;
use crate::model::{Body, JointId, Model};
use nalgebra::Vector3;

/// Values per wheel among a tape's outputs after the attitude's nine: centre (3), unit axle
/// (3), spoke (3), radius.
pub const WHEEL_OUTPUTS: usize = 10;

/// The odometry's compiled kinematics of a model.
#[derive(Debug, Clone)]
pub struct OdometryKinematics {
    /// Outputs: the attitude (the root's rotation into the world, row-major, 9 values), then
    /// per wheel [`WHEEL_OUTPUTS`] values in the root's frame: the wheel centre, its unit axle,
    /// a spoke (a unit vector normal to the axle, turning with the part that carries the
    /// wheel, not with the wheel's spin), its radius. The contact angles are inputs it does not
    /// read.
    pub tape: Tape,
    /// The wheels, in the order asked for.
    pub wheels: Vec<OdometryWheel>,
}

/// One wheel of [`OdometryKinematics`].
#[derive(Debug, Clone, PartialEq)]
pub struct OdometryWheel {
    /// Its contact.
    pub contact: JointId,
    /// The state variable of its contact angle, if the angle is one (an expression of other
    /// variables cannot be estimated).
    pub angle: Option<usize>,
    /// The joint whose angle is the wheel's encoder (the motor joint between the wheel and the
    /// part carrying it) and the sign that turns its angle into a rotation about the
    /// contact's axle; `None` when the wheel has no such joint.
    pub encoder: Option<(JointId, f64)>,
}

impl OdometryKinematics {
    /// The odometry kinematics of `model` for the contacts `contacts`, in that order.
    pub fn new(model: &Model, contacts: &[JointId]) -> OdometryKinematics {
        let kin = model.kinematics();
        // The pool gains the spokes' nodes only; the attitude, the centres and the axles are
        // the kinematics' own.
        let mut pool = model.pool().clone();
        let mut outputs: Vec<ExprId> = kin.attitude.iter().flatten().copied().collect();
        let mut wheels = Vec::with_capacity(contacts.len());
        for &j in contacts {
            let Some(contact) = &model.joints()[j.0].contact else {
                continue;
            };
            let r = &kin.part_rotation[contact.wheel.0];
            // A spoke: the nominal axle crossed with the nominal direction least parallel to
            // it, normalised, then turned with the part.
            let nominal = Vector3::from(contact.axis.map(|x| model.constant_value(x)));
            let pick = if nominal.x.abs() <= nominal.z.abs() {
                Vector3::x()
            } else {
                Vector3::z()
            };
            let s = nominal
                .cross(&pick)
                .try_normalize(0.0)
                .unwrap_or(Vector3::repeat(f64::NAN));
            let s0 = [s.x, s.y, s.z].map(|x| pool.constant(x));
            let spoke = mat_vec(&mut pool, r, s0);
            outputs.extend(kin.wheel_centre[j.0]);
            outputs.extend(kin.joint_axes[j.0][1]);
            outputs.extend(spoke);
            outputs.push(contact.radius);
            wheels.push(OdometryWheel {
                contact: j,
                angle: model.bare_state_variable(contact.angle),
                encoder: encoder(model, contact.wheel, nominal),
            });
        }
        let tape = Tape::compile(&pool, &outputs, &model.parameter_values());
        OdometryKinematics { tape, wheels }
    }
}

/// The motor joint that turns `wheel` about an axis parallel to its axle `axle` (nominal),
/// with the sign of its angle about the axle: positive when the joint's axis points along the
/// axle and the wheel is the joint's second body.
fn encoder(
    model: &Model,
    wheel: crate::model::PartId,
    axle: Vector3<f64>,
) -> Option<(JointId, f64)> {
    model.joints().iter().enumerate().find_map(|(i, joint)| {
        let motor = joint.motor.as_ref()?;
        // A wheel angle that is a coordinate of the state already turns the spoke.
        if joint.contact.is_some() || !motor.axis.is_rotation() || !joint.coordinates.is_empty() {
            return None;
        }
        let side = if joint.child == Body::Part(wheel) {
            1.0
        } else if joint.parent == Body::Part(wheel) {
            -1.0
        } else {
            return None;
        };
        let u = Vector3::from(joint.frame[motor.axis.axis()].map(|x| model.constant_value(x)));
        let dot = u.dot(&axle);
        let (nu, nl) = (u.norm(), axle.norm());
        // Only an axis parallel to the axle turns the wheel about it.
        (nu > 0.0 && nl > 0.0 && (dot.abs() - nu * nl).abs() <= 1e-9 * nu * nl)
            .then(|| (JointId(i), side * dot.signum()))
    })
}
