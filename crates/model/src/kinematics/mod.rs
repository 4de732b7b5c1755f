//! Symbolic forward kinematics over the spanning tree, written in the root part's frame.
//!
//! Everything is expressed in the frame of the root part (the body): a part's pose follows from
//! the joint coordinates on its tree path, and the body's attitude enters only through the
//! directions of gravity and of the downward vertical. So for a rover whose only state is its
//! attitude and its contact angles, the whole linkage geometry folds to constants at compile
//! time and only gravity and the contact frames are evaluated per state.

use crate::error::ModelError;
use crate::expr::{ExprId, ExprPool, Func, Tape, short_labels};
use crate::model::{Body, JointId, Model, PartId, State, Vec3};

pub mod frames;
pub mod odometry;

pub use frames::{DEGENERACY_LIMIT, Kinematics, Mat3};

/// `m v` symbolically.
pub fn mat_vec(pool: &mut ExprPool, m: &Mat3, v: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| {
        let a = pool.mul(m[i][0], v[0]);
        let b = pool.mul(m[i][1], v[1]);
        let c = pool.mul(m[i][2], v[2]);
        let ab = pool.add(a, b);
        pool.add(ab, c)
    })
}

pub(crate) fn mat_t_vec(pool: &mut ExprPool, m: &Mat3, v: Vec3) -> Vec3 {
    let t = [0, 1, 2].map(|i| [m[0][i], m[1][i], m[2][i]]);
    mat_vec(pool, &t, v)
}

/// `a b` symbolically.
pub fn mat_mul(pool: &mut ExprPool, a: &Mat3, b: &Mat3) -> Mat3 {
    let mut out = [[a[0][0]; 3]; 3];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            let x = pool.mul(a[i][0], b[0][j]);
            let y = pool.mul(a[i][1], b[1][j]);
            let z = pool.mul(a[i][2], b[2][j]);
            let xy = pool.add(x, y);
            *cell = pool.add(xy, z);
        }
    }
    out
}

pub(crate) fn identity(pool: &mut ExprPool) -> Mat3 {
    let (z, o) = (pool.zero(), pool.one());
    [[o, z, z], [z, o, z], [z, z, o]]
}

/// Rodrigues' rotation by `angle` about the unit axis `u`.
pub(crate) fn rotation(pool: &mut ExprPool, u: Vec3, angle: ExprId) -> Mat3 {
    let c = pool.call(Func::Cos, angle);
    let s = pool.call(Func::Sin, angle);
    let one = pool.one();
    let omc = pool.sub(one, c);
    let mut m = identity(pool);
    let skew = |pool: &mut ExprPool, i: usize, j: usize| -> ExprId {
        // [u]x entries: (0,1) = -u2, (0,2) = u1, (1,0) = u2, (1,2) = -u0, (2,0) = -u1, (2,1) = u0.
        match (i, j) {
            (0, 1) => pool.neg(u[2]),
            (0, 2) => u[1],
            (1, 0) => u[2],
            (1, 2) => pool.neg(u[0]),
            (2, 0) => pool.neg(u[1]),
            (2, 1) => u[0],
            _ => pool.zero(),
        }
    };
    for (i, row) in m.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            let diag = if i == j { c } else { pool.zero() };
            let k = skew(pool, i, j);
            let sk = pool.mul(s, k);
            let uu = pool.mul(u[i], u[j]);
            let outer = pool.mul(omc, uu);
            let a = pool.add(diag, sk);
            *cell = pool.add(a, outer);
        }
    }
    m
}

/// `a + b` symbolically.
pub fn add3(pool: &mut ExprPool, a: Vec3, b: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| pool.add(a[i], b[i]))
}

pub(crate) fn sub3(pool: &mut ExprPool, a: Vec3, b: Vec3) -> Vec3 {
    [0, 1, 2].map(|i| pool.sub(a[i], b[i]))
}

pub(crate) fn scale3(pool: &mut ExprPool, s: ExprId, a: Vec3) -> Vec3 {
    a.map(|x| pool.mul(s, x))
}

/// `|v|` symbolically.
pub fn norm(pool: &mut ExprPool, v: Vec3) -> ExprId {
    let d = dot(pool, v, v);
    pool.call(Func::Sqrt, d)
}

/// `a · b` symbolically.
pub fn dot(pool: &mut ExprPool, a: Vec3, b: Vec3) -> ExprId {
    let x = pool.mul(a[0], b[0]);
    let y = pool.mul(a[1], b[1]);
    let z = pool.mul(a[2], b[2]);
    let xy = pool.add(x, y);
    pool.add(xy, z)
}

/// `a × b` symbolically.
pub fn cross(pool: &mut ExprPool, a: Vec3, b: Vec3) -> Vec3 {
    let c = |pool: &mut ExprPool, i: usize, j: usize| {
        let p = pool.mul(a[i], b[j]);
        let q = pool.mul(a[j], b[i]);
        pool.sub(p, q)
    };
    [c(pool, 1, 2), c(pool, 2, 0), c(pool, 0, 1)]
}

/// An orthonormal right-handed frame whose x is along `x` and whose y is `y` made orthogonal.
///
/// The two lengths it divides by are [assumed non-zero](ExprPool::assume_nonzero), so that the
/// zero components of the axes fold: check that the frame is finite. When `x` is zero or
/// parallel to `y`, some component is still NaN.
pub fn orthonormal_frame(pool: &mut ExprPool, x: Vec3, y: Vec3) -> [Vec3; 3] {
    let nx = norm(pool, x);
    pool.assume_nonzero(nx);
    let ex = x.map(|c| pool.div(c, nx));
    let d = dot(pool, y, ex);
    let yo: Vec3 = [0, 1, 2].map(|i| {
        let p = pool.mul(d, ex[i]);
        pool.sub(y[i], p)
    });
    let ny = norm(pool, yo);
    pool.assume_nonzero(ny);
    let ey = yo.map(|c| pool.div(c, ny));
    let ez = cross(pool, ex, ey);
    [ex, ey, ez]
}

/// Two unit vectors `[u, w]` spanning the plane of a wheel whose axis is the number vector
/// `axis` in its own frame, rotated by `r` into the root frame: `w` is the wheel's own
/// downward direction in that plane and `u = axis × w` (not rotated when `r` keeps the axis). `None` when the axis is not made of
/// numbers (a parametric axis keeps the projected vertical) or is zero.
fn wheel_plane(pool: &mut ExprPool, r: &Mat3, axis: Vec3) -> Option<[Vec3; 2]> {
    let a = axis.map(|x| pool.as_const(x));
    let [Some(x), Some(y), Some(z)] = a else {
        return None;
    };
    let a = nalgebra::Vector3::new(x, y, z).try_normalize(1e-12)?;
    let down = nalgebra::Vector3::new(0.0, 0.0, -1.0);
    let forward = nalgebra::Vector3::new(1.0, 0.0, 0.0);
    let w = (down - a * a.dot(&down))
        .try_normalize(1e-9)
        .or_else(|| (forward - a * a.dot(&forward)).try_normalize(1e-9))?;
    let u = a.cross(&w);
    let constant = |pool: &mut ExprPool, v: nalgebra::Vector3<f64>| -> Vec3 {
        [v.x, v.y, v.z].map(|c| pool.constant(c))
    };
    let (u, w) = (constant(pool, u), constant(pool, w));
    // When the part's rotations leave the axis where it is (a wheel turning about its own
    // axis, or a bogie about a parallel one), the plane is fixed and so is its basis, and the
    // angle is measured from the root frame's downward direction.
    let axis_turned = mat_vec(pool, r, axis);
    if axis_turned == axis {
        return Some([u, w]);
    }
    Some([mat_vec(pool, r, u), mat_vec(pool, r, w)])
}

/// The root-frame axis normal to a wheel plane spanned by two number vectors (`y` for the
/// x-z plane), if it is one: the angles in a fixed plane are shared by every wheel in it.
fn plane_name(pool: &ExprPool, [u, w]: &[Vec3; 2]) -> Option<&'static str> {
    let value = |v: &Vec3| v.map(|x| pool.as_const(x));
    let (u, w) = (value(u), value(w));
    let zero = |v: [Option<f64>; 3], i: usize| v[i] == Some(0.0);
    (0..3)
        .find(|&i| zero(u, i) && zero(w, i))
        .map(|i| ["x", "y", "z"][i])
}

impl Kinematics {
    /// Builds the symbolic kinematics of `model` into its pool.
    pub fn build(model: &mut Model) -> Kinematics {
        let pool = std::sync::Arc::make_mut(&mut model.pool);
        let n = model.parts.len();
        let id = identity(pool);
        let zero = pool.zero();
        let mut rot = vec![id; n];
        let mut trans = vec![[zero; 3]; n];
        // Attitude: body-frame gravity and vertical.
        let mut att = identity(pool);
        for &(axis, angle) in &model.attitude {
            let r = rotation(pool, axis, angle);
            att = mat_mul(pool, &att, &r);
        }
        let gravity = mat_t_vec(pool, &att, model.gravity);
        let one = pool.one();
        let minus_one = pool.neg(one);
        let down = mat_t_vec(pool, &att, [zero, zero, minus_one]);

        for &p in model.tree.order.iter().skip(1) {
            let (Some(j), Some(parent)) = (model.tree.parent_joint[p.0], model.tree.parent[p.0])
            else {
                continue;
            };
            let joint = &model.joints[j.0];
            let (rp, tp) = (rot[parent.0], trans[parent.0]);
            // The second part moves by the joint's coordinates in order relative to the first
            // (each a rotation about, or a translation along, its nominal axis through the
            // nominal origin); when the tree runs from the second part to the first, the
            // inverse motion applies: the coordinates in reverse order, negated.
            let forward = joint.child == Body::Part(p);
            let (mut r, mut t) = (rp, tp);
            let order: Vec<&crate::model::Coordinate> = if forward {
                joint.coordinates.iter().collect()
            } else {
                joint.coordinates.iter().rev().collect()
            };
            for c in order {
                let u = joint.frame[c.axis.axis()];
                let q = if forward { c.value } else { pool.neg(c.value) };
                if c.axis.is_rotation() {
                    let rq = rotation(pool, u, q);
                    let rq_o = mat_vec(pool, &rq, joint.origin);
                    let o_minus = sub3(pool, joint.origin, rq_o);
                    let shift = mat_vec(pool, &r, o_minus);
                    t = add3(pool, t, shift);
                    r = mat_mul(pool, &r, &rq);
                } else {
                    let d = scale3(pool, q, u);
                    let shift = mat_vec(pool, &r, d);
                    t = add3(pool, t, shift);
                }
            }
            rot[p.0] = r;
            trans[p.0] = t;
        }
        let transform = |pool: &mut ExprPool, p: PartId, x: Vec3| -> Vec3 {
            let rx = mat_vec(pool, &rot[p.0], x);
            add3(pool, rx, trans[p.0])
        };
        let com: Vec<Vec3> = (0..n)
            .map(|i| transform(pool, PartId(i), model.parts[i].com))
            .collect();
        let mut conditions = Vec::new();
        let names: Vec<&str> = model.joints.iter().map(|j| j.name.as_str()).collect();
        let labels = short_labels(&names);
        let mut joint_origin = Vec::with_capacity(model.joints.len());
        let mut wheel_centre = vec![[zero; 3]; model.joints.len()];
        let mut joint_axes = Vec::with_capacity(model.joints.len());
        for (joint_index, joint) in model.joints.iter().enumerate() {
            let carrier = joint.carrier().unwrap_or(model.root);
            if let Some(contact) = &joint.contact {
                let c = transform(pool, contact.wheel, contact.center);
                wheel_centre[joint_index] = c;
                let a_raw = mat_vec(pool, &rot[contact.wheel.0], contact.axis);
                let na = norm(pool, a_raw);
                // The rotations keep the length of the model's wheel axis, which is not zero
                // for a valid axis; a zero axis still normalises to NaN in some component,
                // which the pose check reports, so the structural zeros may fold.
                pool.assume_nonzero(na);
                let a = a_raw.map(|x| pool.div(x, na));
                // The vertical projected into the wheel plane; when the axis is orthogonal to
                // the vertical by construction the projection is the vertical itself.
                let da = dot(pool, down, a);
                let dp_n = if pool.as_const(da) == Some(0.0) {
                    down
                } else {
                    let proj = scale3(pool, da, a);
                    let dp = sub3(pool, down, proj);
                    let ndp = norm(pool, dp);
                    conditions.push((JointId(joint_index), ndp));
                    // A geometric condition: checked against DEGENERACY_LIMIT at every state.
                    pool.assume_nonzero(ndp);
                    match wheel_plane(pool, &rot[contact.wheel.0], contact.axis) {
                        // The vertical in the wheel plane as an angle `beta` from a direction
                        // fixed to the wheel: `cos(beta)*w + sin(beta)*u` is `dp/|dp|`, and
                        // the contact frame is then a rotation by `delta + beta`, which the
                        // printed equations show as such.
                        Some([u, w]) => {
                            let du = dot(pool, down, u);
                            let dw = dot(pool, down, w);
                            let beta = pool.atan2(du, dw);
                            let name = match plane_name(pool, &[u, w]) {
                                Some(axis) => format!("beta_{axis}"),
                                None => format!("beta_{}", labels[joint_index]),
                            };
                            pool.set_alias(beta, &name);
                            let cb = pool.call(Func::Cos, beta);
                            let sb = pool.call(Func::Sin, beta);
                            let cw = scale3(pool, cb, w);
                            let su = scale3(pool, sb, u);
                            add3(pool, cw, su)
                        }
                        None => dp.map(|x| pool.div(x, ndp)),
                    }
                };
                let fwd = cross(pool, dp_n, a);
                let s = pool.call(Func::Sin, contact.angle);
                let co = pool.call(Func::Cos, contact.angle);
                let sf = scale3(pool, s, fwd);
                let cd = scale3(pool, co, dp_n);
                let radial = add3(pool, sf, cd);
                let rr = scale3(pool, contact.radius, radial);
                let point = add3(pool, c, rr);
                let cf = scale3(pool, co, fwd);
                let sd = scale3(pool, s, dp_n);
                let tangent = sub3(pool, cf, sd);
                let normal = radial.map(|x| pool.neg(x));
                joint_origin.push(point);
                joint_axes.push([tangent, a, normal]);
            } else {
                joint_origin.push(transform(pool, carrier, joint.origin));
                let r = rot[carrier.0];
                joint_axes.push(joint.frame.map(|axis| mat_vec(pool, &r, axis)));
            }
        }
        Kinematics {
            part_rotation: rot,
            part_translation: trans,
            com,
            joint_origin,
            joint_axes,
            attitude: att,
            wheel_centre,
            gravity,
            down,
            conditions,
        }
    }
}

/// Numeric poses at one state, in the root part's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Centre of mass of each part.
    pub com: Vec<[f64; 3]>,
    /// Origin of each joint (contact point for contacts).
    pub joint_origin: Vec<[f64; 3]>,
    /// Frame axes of each joint.
    pub joint_axes: Vec<[[f64; 3]; 3]>,
    /// Gravity acceleration.
    pub gravity: [f64; 3],
}

/// The compiled kinematics: evaluates [`Pose`]s per state.
#[derive(Debug, Clone)]
pub struct PoseEvaluator {
    tape: Tape,
    parts: usize,
    joints: usize,
}

impl PoseEvaluator {
    /// Compiles the kinematics of `model`.
    pub fn new(model: &Model, kin: &Kinematics) -> Self {
        let mut outputs = Vec::new();
        for c in &kin.com {
            outputs.extend_from_slice(c);
        }
        for o in &kin.joint_origin {
            outputs.extend_from_slice(o);
        }
        for a in &kin.joint_axes {
            for v in a {
                outputs.extend_from_slice(v);
            }
        }
        outputs.extend_from_slice(&kin.gravity);
        outputs.extend(kin.conditions.iter().map(|(_, e)| *e));
        let tape = Tape::compile(&model.pool, &outputs, &model.parameter_values());
        PoseEvaluator {
            tape,
            parts: kin.com.len(),
            joints: kin.joint_origin.len(),
        }
    }

    /// The pose at `state`; a degenerate geometry (a non-finite coordinate) is an error that
    /// names the part or joint.
    pub fn pose(&self, model: &Model, state: &State) -> Result<Pose, ModelError> {
        model.check_state(state)?;
        let v = self.tape.eval(&state.values);
        let v3 = |i: usize| [v[3 * i], v[3 * i + 1], v[3 * i + 2]];
        let com: Vec<[f64; 3]> = (0..self.parts).map(v3).collect();
        let joint_origin: Vec<[f64; 3]> = (0..self.joints).map(|j| v3(self.parts + j)).collect();
        let base = self.parts + self.joints;
        let joint_axes: Vec<[[f64; 3]; 3]> = (0..self.joints)
            .map(|j| [v3(base + 3 * j), v3(base + 3 * j + 1), v3(base + 3 * j + 2)])
            .collect();
        let gravity = v3(base + 3 * self.joints);
        if let Some(p) = com.iter().position(|c| c.iter().any(|x| !x.is_finite())) {
            return Err(ModelError::state(
                format!(
                    "the centre of mass of part `{}` is not finite in this state",
                    model.parts[p].name
                ),
                "check the expressions of the part and the joint angles on its path",
            ));
        }
        for j in 0..self.joints {
            if joint_origin[j]
                .iter()
                .chain(joint_axes[j].iter().flatten())
                .any(|x| !x.is_finite())
            {
                return Err(degenerate(model, JointId(j)));
            }
        }
        check_conditions(model, &v[3 * (base + 3 * self.joints) + 3..])?;
        Ok(Pose {
            com,
            joint_origin,
            joint_axes,
            gravity,
        })
    }
}

/// Checks the evaluated [`Kinematics::conditions`] of `model` (in their order, at the start of
/// `values`): each must be at least [`DEGENERACY_LIMIT`], else the geometry is degenerate.
pub fn check_conditions(model: &Model, values: &[f64]) -> Result<(), ModelError> {
    for ((j, _), value) in model.kinematics.conditions.iter().zip(values) {
        if !(*value >= DEGENERACY_LIMIT) {
            return Err(degenerate(model, *j));
        }
    }
    Ok(())
}

/// The error for a joint whose frame is not defined in a state.
pub fn degenerate(model: &Model, j: JointId) -> ModelError {
    let joint = &model.joints[j.0];
    if joint.contact.is_some() {
        ModelError::state(
            format!(
                "the geometry of contact `{}` is degenerate in this state: its wheel axis is vertical",
                joint.name
            ),
            "the contact frame needs a wheel axis that is not vertical: check the attitude (pitch, roll)",
        )
    } else {
        ModelError::state(
            format!(
                "the frame of joint `{}` is degenerate in this state",
                joint.name
            ),
            "check the joint's frame and the expressions it uses",
        )
    }
}
