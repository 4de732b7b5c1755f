//! Poses and inertias as the formats write them: `xyz`/`rpy` (URDF), `x y z roll pitch yaw`
//! (SDF), `pos`/`quat`/`euler`/`axisangle`/`xyaxes`/`zaxis` (MJCF), and inertia tensors to
//! principal moments.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The pose of translation `xyz` and fixed-axis roll-pitch-yaw `rpy` (URDF and SDF order:
/// `R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// The rotation whose frame has axes `x` and `y` (made orthogonal), if they are independent.
pub fn from_xy(x: Vector3<f64>, y: Vector3<f64>) -> Option<UnitQuaternion<f64>> {
    let x = x.try_normalize(1e-12)?;
    let y = (y - x * x.dot(&y)).try_normalize(1e-12)?;
    let z = x.cross(&y);
    let m = Matrix3::from_columns(&[x, y, z]);
    Some(UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(m),
    ))
}

/// The smallest rotation taking the z axis to `z`.
pub fn from_z(z: Vector3<f64>) -> Option<UnitQuaternion<f64>> {
    let z = z.try_normalize(1e-12)?;
    Some(
        UnitQuaternion::rotation_between(&Vector3::z(), &z).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        }),
    )
}

/// The principal moments of an `<inertia>` whose entries `ixx` ... `iyz` are read by `entry`
/// (an attribute in URDF, a child element in SDF; a missing entry is 0).
pub fn inertia_moments<E>(entry: impl Fn(&str) -> Result<f64, E>) -> Result<[f64; 3], E> {
    Ok(principal_moments(
        entry("ixx")?,
        entry("iyy")?,
        entry("izz")?,
        entry("ixy")?,
        entry("ixz")?,
        entry("iyz")?,
    ))
}

/// The principal moments of the inertia tensor with these entries, ascending.
pub fn principal_moments(ixx: f64, iyy: f64, izz: f64, ixy: f64, ixz: f64, iyz: f64) -> [f64; 3] {
    let m = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let e = m.symmetric_eigenvalues();
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(f64::total_cmp);
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_is_fixed_axis_roll_pitch_yaw() {
        let p = xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let x = p.rotation * Vector3::x();
        assert!((x - Vector3::y()).norm() < 1e-12);
        assert!((p.translation.vector - Vector3::x()).norm() < 1e-12);
    }

    #[test]
    fn principal_moments_of_a_rotated_tensor() {
        let m = principal_moments(2.0, 2.0, 1.0, 1.0, 0.0, 0.0);
        assert!((m[0] - 1.0).abs() < 1e-12 && (m[2] - 3.0).abs() < 1e-12);
    }
}
