//! The once-per-model structure of a placement: which state variables are solved for, the
//! compiled wheel, centre-of-mass and part poses with their exact derivatives, and the world
//! pose of the root.
//!
//! A placement solves for `u = (z, attitude angles, independent joint angles)`: the root's
//! height, its attitude and every angle that is not a contact angle and does not follow from a
//! loop. The kinematics is written in the root frame, so a world point is
//! `R(heading, attitude) p + (x, y, z)`; the derivatives of `p` with respect to the joint
//! angles come from the expression graph, those of `R` in closed form.

use crate::PlacementError;
use nalgebra::{Matrix3, Vector3};
use quasistatic_model::expr::{ExprId, Tape};
use quasistatic_model::kinematics::{add3, mat_vec};
use quasistatic_model::{Model, State};

/// A wheel: its contact, radius and where its centre and axle are in the outputs.
#[derive(Debug, Clone)]
pub struct WheelSlot {
    /// The contact's name.
    pub contact: String,
    /// The contact's joint index.
    pub joint: usize,
    /// The state variable of its contact angle.
    pub angle_var: usize,
    /// Wheel radius.
    pub radius: f64,
}

/// The compiled structure of a model's placement.
#[derive(Debug, Clone)]
pub struct Rover {
    /// The attitude angles' state variables, outermost first, with their (unit) axes.
    pub(crate) attitude: Vec<(usize, Vector3<f64>)>,
    /// The joint angles solved for (independent: outside loops, or a loop's independent ones).
    pub(crate) coordinates: Vec<usize>,
    /// Every joint angle that moves parts (the coordinates and the dependent loop angles).
    pub(crate) moving: Vec<usize>,
    /// The wheels, in contact order.
    pub(crate) wheels: Vec<WheelSlot>,
    /// The parts with mass: (part index, mass).
    pub(crate) masses: Vec<(usize, f64)>,
    /// Gravity, world frame.
    pub(crate) gravity: Vector3<f64>,
    /// The angles (state variables) of the springs on moving joints, in the order of the
    /// spring torques of an evaluation ([`Rover::evaluate`]).
    pub(crate) springs: Vec<usize>,
    /// Outputs per evaluation: block A (wheel centres, axles, centres of mass, spring torques),
    /// then its derivatives with respect to each of `moving`.
    tape: Tape,
    block: usize,
    /// Part poses and joint origins, root frame (for reports).
    pose_tape: Tape,
    parts: usize,
    joints: usize,
    /// Planar model (world vectors reported as `[x, z]`).
    pub(crate) planar: bool,
}

/// A part's rotation and translation, mapping its nominal coordinates.
pub type PartPose = (Matrix3<f64>, Vector3<f64>);

/// The numbers of one evaluation in the root frame.
pub struct Evaluation {
    /// Wheel centres.
    pub centres: Vec<Vector3<f64>>,
    /// Unit wheel axles.
    pub axles: Vec<Vector3<f64>>,
    /// Centres of mass of the massive parts.
    pub coms: Vec<Vector3<f64>>,
    /// Spring torques.
    pub spring_torques: Vec<f64>,
    /// Derivatives of the centres (per moving angle, per wheel).
    pub d_centres: Vec<Vec<Vector3<f64>>>,
    /// Derivatives of the centres of mass (per moving angle, per part).
    pub d_coms: Vec<Vec<Vector3<f64>>>,
}

impl Rover {
    /// The attitude angles' state variables, outermost first, with their (unit) axes.
    pub fn attitude(&self) -> &[(usize, Vector3<f64>)] {
        &self.attitude
    }

    /// The joint angles solved for (independent: outside loops, or a loop's independent ones).
    pub fn coordinates(&self) -> &[usize] {
        &self.coordinates
    }

    /// Every joint angle that moves parts (the coordinates and the dependent loop angles).
    pub fn moving(&self) -> &[usize] {
        &self.moving
    }

    /// The wheels, in contact order.
    pub fn wheels(&self) -> &[WheelSlot] {
        &self.wheels
    }

    /// The parts with mass: (part index, mass).
    pub fn masses(&self) -> &[(usize, f64)] {
        &self.masses
    }

    /// Gravity, world frame.
    pub fn gravity(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The angles (state variables) of the springs on moving joints, in the order of the
    /// spring torques of an evaluation ([`Rover::evaluate`]).
    pub fn springs(&self) -> &[usize] {
        &self.springs
    }

    /// True for a planar model (world vectors reported as `[x, z]`).
    pub fn planar(&self) -> bool {
        self.planar
    }

    /// The largest wheel radius, m (0 for a rover without wheels).
    pub fn max_wheel_radius(&self) -> f64 {
        self.wheels.iter().map(|w| w.radius).fold(0.0f64, f64::max)
    }

    /// The smallest wheel radius, m (infinite for a rover without wheels).
    pub fn min_wheel_radius(&self) -> f64 {
        self.wheels
            .iter()
            .map(|w| w.radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// The placement structure of `model`.
    pub fn new(model: &Model) -> Result<Rover, PlacementError> {
        let mut attitude = Vec::new();
        for (axis, angle) in model.attitude() {
            let Some(k) = model.bare_state_variable(*angle) else {
                return Err(PlacementError::AttitudeExpression {
                    model: model.name().to_string(),
                });
            };
            let a = Vector3::from(axis.map(|c| model.constant_value(c)));
            let n = a.norm();
            attitude.push((k, a / n));
        }
        let dependent: Vec<usize> = model.closure().dependent().collect();
        let mut moving = Vec::new();
        // A held angle (a fixed joint's servo) is the state's, not a placement unknown.
        for c in model
            .joints()
            .iter()
            .flat_map(|j| &j.coordinates)
            .filter(|c| !c.held)
        {
            if let Some(k) = model.bare_state_variable(c.value)
                && !moving.contains(&k)
            {
                moving.push(k);
            }
        }
        moving.sort();
        let contact_vars: Vec<usize> = model
            .contacts()
            .filter_map(|(_, c)| model.bare_state_variable(c.angle))
            .collect();
        let coordinates: Vec<usize> = moving
            .iter()
            .copied()
            .filter(|k| !dependent.contains(k) && !contact_vars.contains(k))
            .collect();
        let mut wheels = Vec::new();
        let mut pool = model.pool().clone();
        let kin = &model.kinematics();
        let mut block_a: Vec<ExprId> = Vec::new();
        let mut centres = Vec::new();
        let mut axles = Vec::new();
        for (j, c) in model.contacts() {
            let name = &model.joint(j).name;
            let Some(angle_var) = model.bare_state_variable(c.angle) else {
                return Err(PlacementError::ContactAngleExpression {
                    contact: name.clone(),
                });
            };
            let w = c.wheel.0;
            let centre = {
                let rc = mat_vec(&mut pool, &kin.part_rotation[w], c.center);
                add3(&mut pool, rc, kin.part_translation[w])
            };
            let axle = mat_vec(&mut pool, &kin.part_rotation[w], c.axis);
            centres.push(centre);
            axles.push(axle);
            wheels.push(WheelSlot {
                contact: name.clone(),
                joint: j.0,
                angle_var,
                radius: model.constant_value(c.radius),
            });
        }
        for c in &centres {
            block_a.extend_from_slice(c);
        }
        for a in &axles {
            block_a.extend_from_slice(a);
        }
        let mut masses = Vec::new();
        for (p, part) in model.parts().iter().enumerate() {
            let m = model.constant_value(part.mass);
            if m > 0.0 {
                masses.push((p, m));
                block_a.extend_from_slice(&kin.com[p]);
            }
        }
        let mut springs = Vec::new();
        for j in model.joints() {
            if let Some(s) = &j.spring
                && let Some(c) = j.coordinates.iter().find(|c| c.axis == s.axis)
                && let Some(k) = model.bare_state_variable(c.value)
            {
                springs.push(k);
                block_a.push(s.torque);
            }
        }
        let block = block_a.len();
        let mut outputs = block_a.clone();
        for &k in &moving {
            let d = pool.derivatives(&block_a, k);
            outputs.extend(d);
        }
        let params = model.parameter_values();
        let tape = Tape::compile(&pool, &outputs, &params);
        let mut pose_out = Vec::new();
        for p in 0..model.parts().len() {
            for row in &kin.part_rotation[p] {
                pose_out.extend_from_slice(row);
            }
            pose_out.extend_from_slice(&kin.part_translation[p]);
        }
        for o in &kin.joint_origin {
            pose_out.extend_from_slice(o);
        }
        let pose_tape = Tape::compile(&pool, &pose_out, &params);
        check_square(model, wheels.len(), &attitude, &coordinates)?;
        let g = model.gravity().map(|c| model.constant_value(c));
        Ok(Rover {
            attitude,
            coordinates,
            moving,
            wheels,
            masses,
            gravity: Vector3::from(g),
            springs,
            tape,
            block,
            pose_tape,
            parts: model.parts().len(),
            joints: model.joints().len(),
            planar: model.space() == quasistatic_model::Space::Planar,
        })
    }

    /// Number of placement unknowns: height, attitude angles, independent joint angles.
    pub fn unknowns(&self) -> usize {
        1 + self.attitude.len() + self.coordinates.len()
    }

    /// The names of the unknowns, for messages.
    pub fn unknown_names(&self, model: &Model) -> Vec<String> {
        let mut v = vec!["z".to_string()];
        v.extend(
            self.attitude
                .iter()
                .map(|(k, _)| model.state_variables()[*k].name.clone()),
        );
        v.extend(
            self.coordinates
                .iter()
                .map(|k| model.state_variables()[*k].name.clone()),
        );
        v
    }

    /// Evaluates the root-frame quantities at a (closed) state.
    pub fn evaluate(&self, state: &State) -> Evaluation {
        let out = self.tape.eval(&state.values);
        let v3 = |o: usize| Vector3::new(out[o], out[o + 1], out[o + 2]);
        let nw = self.wheels.len();
        let np = self.masses.len();
        let centres = (0..nw).map(|i| v3(3 * i)).collect();
        let axles = (0..nw)
            .map(|i| {
                let a = v3(3 * (nw + i));
                a / a.norm()
            })
            .collect();
        let com_base = 6 * nw;
        let coms = (0..np).map(|i| v3(com_base + 3 * i)).collect();
        let spring_base = com_base + 3 * np;
        let spring_torques = out[spring_base..spring_base + self.springs.len()].to_vec();
        let mut d_centres = Vec::with_capacity(self.moving.len());
        let mut d_coms = Vec::with_capacity(self.moving.len());
        for m in 0..self.moving.len() {
            let base = self.block * (m + 1);
            d_centres.push((0..nw).map(|i| v3(base + 3 * i)).collect());
            d_coms.push((0..np).map(|i| v3(base + com_base + 3 * i)).collect());
        }
        Evaluation {
            centres,
            axles,
            coms,
            spring_torques,
            d_centres,
            d_coms,
        }
    }

    /// Part rotations and translations (root frame, mapping nominal coordinates) and joint
    /// origins at a state.
    pub fn poses(&self, state: &State) -> (Vec<PartPose>, Vec<Vector3<f64>>) {
        let out = self.pose_tape.eval(&state.values);
        let parts = (0..self.parts)
            .map(|p| {
                let b = 12 * p;
                let r = Matrix3::from_row_slice(&out[b..b + 9]);
                (r, Vector3::new(out[b + 9], out[b + 10], out[b + 11]))
            })
            .collect();
        let base = 12 * self.parts;
        let joints = (0..self.joints)
            .map(|j| {
                let b = base + 3 * j;
                Vector3::new(out[b], out[b + 1], out[b + 2])
            })
            .collect();
        (parts, joints)
    }

    /// The root's world rotation at `state` for heading `heading`, and its derivatives with
    /// respect to each attitude angle.
    pub fn world_rotation(&self, state: &State, heading: f64) -> (Matrix3<f64>, Vec<Matrix3<f64>>) {
        let yaw = rot(&Vector3::z(), heading);
        let factors: Vec<Matrix3<f64>> = self
            .attitude
            .iter()
            .map(|(k, a)| rot(a, state.values[*k]))
            .collect();
        let mut r = yaw;
        for f in &factors {
            r *= f;
        }
        let mut derivatives = Vec::with_capacity(factors.len());
        for k in 0..factors.len() {
            let mut d = yaw;
            for (i, f) in factors.iter().enumerate() {
                if i == k {
                    d = d * skew(&self.attitude[k].1) * f;
                } else {
                    d *= f;
                }
            }
            derivatives.push(d);
        }
        (r, derivatives)
    }
}

/// A placement is a square system: as many wheels as unknowns (height, attitude angles,
/// independent joint angles); otherwise it is over- or under-determined.
fn check_square(
    model: &Model,
    wheels: usize,
    attitude: &[(usize, Vector3<f64>)],
    coordinates: &[usize],
) -> Result<(), PlacementError> {
    let unknowns = 1 + attitude.len() + coordinates.len();
    if wheels != unknowns {
        let mut names = vec!["the height z".to_string()];
        names.extend(
            attitude
                .iter()
                .map(|(k, _)| model.state_variables()[*k].name.clone()),
        );
        names.extend(
            coordinates
                .iter()
                .map(|k| model.state_variables()[*k].name.clone()),
        );
        return Err(PlacementError::Unknowns {
            model: model.name().to_string(),
            wheels,
            unknowns: names,
        });
    }
    Ok(())
}

/// Rotation by `angle` about the unit axis `a`.
fn rot(a: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(*a), angle).into_inner()
}

fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}
