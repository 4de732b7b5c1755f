//! The world geometry of an export: part poses, joint origins and axes at a pose, and the
//! pose and ground of a state that is not placed on a terrain.

use super::{Ground, MjcfError, MjcfPose};
use nalgebra::{Matrix3, Vector3};
use quasistatic_model::kinematics::PoseEvaluator;
use quasistatic_model::{Model, State, Tape};

/// The world geometry of one evaluated pose.
pub(super) struct World {
    /// Per part: rotation and translation mapping nominal coordinates to the world.
    pub parts: Vec<(Matrix3<f64>, Vector3<f64>)>,
    /// Per joint: origin (contact point for contacts), world.
    pub origins: Vec<Vector3<f64>>,
    /// Per joint: frame axes (contacts: tangent, axle, normal), world.
    pub axes: Vec<[Vector3<f64>; 3]>,
}

/// The part poses of `model` at `state` in the root frame (rotation, translation).
fn part_poses(model: &Model, state: &State) -> Vec<(Matrix3<f64>, Vector3<f64>)> {
    let kin = &model.kinematics();
    let mut outputs = Vec::with_capacity(12 * model.parts().len());
    for p in 0..model.parts().len() {
        for row in &kin.part_rotation[p] {
            outputs.extend_from_slice(row);
        }
        outputs.extend_from_slice(&kin.part_translation[p]);
    }
    let tape = Tape::compile(model.pool(), &outputs, &model.parameter_values());
    let out = tape.eval(&state.values);
    (0..model.parts().len())
        .map(|p| {
            let b = 12 * p;
            let r = Matrix3::from_row_slice(&out[b..b + 9]);
            (r, Vector3::new(out[b + 9], out[b + 10], out[b + 11]))
        })
        .collect()
}

/// The root's world rotation at `state` with heading 0: the attitude rotations, outermost
/// first.
pub fn attitude(model: &Model, state: &State) -> Matrix3<f64> {
    let mut r = Matrix3::identity();
    for (axis, angle) in model.attitude() {
        let a = Vector3::from(axis.map(|c| model.constant_value(c)));
        let angle = model.value_at(*angle, state);
        if let Some(u) = nalgebra::Unit::try_new(a, 1e-12) {
            r *= nalgebra::Rotation3::from_axis_angle(&u, angle).into_inner();
        }
    }
    r
}

pub(super) fn world(model: &Model, pose: &MjcfPose) -> Result<World, MjcfError> {
    let evaluated = PoseEvaluator::new(model, model.kinematics())
        .pose(model, &pose.state)
        .map_err(MjcfError::Evaluation)?;
    let (r, t) = (pose.rotation, pose.translation);
    let parts = part_poses(model, &pose.state)
        .into_iter()
        .map(|(rp, tp)| (r * rp, r * tp + t))
        .collect();
    let v = |a: [f64; 3]| Vector3::from(a);
    let origins = evaluated
        .joint_origin
        .iter()
        .map(|o| r * v(*o) + t)
        .collect();
    let axes = evaluated
        .joint_axes
        .iter()
        .map(|a| a.map(|x| r * v(x)))
        .collect();
    let w = World {
        parts,
        origins,
        axes,
    };
    let finite = w
        .parts
        .iter()
        .all(|(r, t)| r.iter().all(|x| x.is_finite()) && t.iter().all(|x| x.is_finite()))
        && t.iter().all(|x| x.is_finite());
    if !finite {
        return Err(MjcfError::NotFinite);
    }
    Ok(w)
}

/// The pose of a state with the ground its wheels stand on: the root's attitude from the
/// state, the rover shifted so that its first contact point is at height 0, and the plane
/// through the contact points when they lie on one plane with a common normal, else a small
/// pad tangent to each wheel at its contact point (a state for a step: the pads stand in for
/// the step's faces and edges).
pub fn pose_on_ground(
    model: &Model,
    state: &State,
) -> Result<(MjcfPose, Ground<'static>), MjcfError> {
    let mut pose = MjcfPose {
        state: state.clone(),
        rotation: attitude(model, state),
        translation: Vector3::zeros(),
    };
    let w = world(model, &pose)?;
    let contacts: Vec<usize> = model.contacts().map(|(j, _)| j.0).collect();
    let Some(&first) = contacts.first() else {
        return Err(MjcfError::NoContact);
    };
    let shift = Vector3::new(0.0, 0.0, -w.origins[first].z);
    pose.translation = shift;
    let normal = w.axes[first][2];
    let point = w.origins[first] + shift;
    let planar = contacts.iter().all(|&j| {
        let off_plane = (w.origins[j] + shift - point).dot(&normal).abs();
        (w.axes[j][2] - normal).norm() <= 1e-9 && off_plane <= 1e-9
    });
    if planar {
        return Ok((pose, Ground::Plane { point, normal }));
    }
    // A wheel's contact normal lies in its plane; the pad's normal is the ground's, which is
    // the same for a wheel standing upright.
    let pads = contacts
        .iter()
        .map(|&j| {
            (
                model.joints()[j].name.clone(),
                w.origins[j] + shift,
                w.axes[j][2],
            )
        })
        .collect();
    Ok((pose, Ground::Pads(pads)))
}
