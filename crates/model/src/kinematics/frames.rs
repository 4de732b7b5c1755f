//! The data of a model's symbolic kinematics, built once with the model: every part's pose,
//! joint frame and contact frame as expressions, in the root part's frame.

use crate::expr::ExprId;
use crate::parts::{JointId, Vec3};

/// A 3x3 matrix of expressions, row-major.
pub type Mat3 = [[ExprId; 3]; 3];

/// Symbolic poses of every part, joint frame and contact frame, in the root part's frame.
#[derive(Debug, Clone, Default)]
pub struct Kinematics {
    /// Rotation of each part relative to its nominal pose.
    pub part_rotation: Vec<Mat3>,
    /// Translation of each part relative to its nominal pose.
    pub part_translation: Vec<Vec3>,
    /// Centre of mass of each part.
    pub com: Vec<Vec3>,
    /// Origin of each joint; for contacts the contact point.
    pub joint_origin: Vec<Vec3>,
    /// Frame axes (x, y, z) of each joint; for contacts (tangent, lateral, normal).
    pub joint_axes: Vec<[Vec3; 3]>,
    /// The root's attitude: its rotation into the world (the model's attitude rotations
    /// composed, outermost first).
    pub attitude: Mat3,
    /// Per joint, for contacts the wheel centre (zeros for other joints).
    pub wheel_centre: Vec<Vec3>,
    /// Gravity acceleration.
    pub gravity: Vec3,
    /// Unit downward vertical.
    pub down: Vec3,
    /// Quantities that must stay clear of zero for the geometry to be defined: for each contact
    /// whose wheel axis may tilt, the length of the vertical projected into the wheel plane.
    pub conditions: Vec<(JointId, ExprId)>,
}

/// Smallest admissible value of a [`Kinematics::conditions`] entry.
pub const DEGENERACY_LIMIT: f64 = 1e-6;
