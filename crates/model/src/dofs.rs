//! Joint degrees of freedom as a small bit set over `Tx Ty Tz Rx Ry Rz`.

use serde::{Deserialize, Serialize};

/// One axis of motion in a joint frame: a translation or a rotation along/about x, y or z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Dof {
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Translation along z.
    Tz,
    /// Rotation about x.
    Rx,
    /// Rotation about y.
    Ry,
    /// Rotation about z.
    Rz,
}

impl Dof {
    /// All six, in bit order.
    pub const ALL: [Dof; 6] = [Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Ry, Dof::Rz];

    /// The three that exist in a planar model (motion in the x-z plane).
    pub const PLANAR: [Dof; 3] = [Dof::Tx, Dof::Tz, Dof::Ry];

    /// Bit index 0..6.
    pub fn index(self) -> usize {
        self as usize
    }

    /// True for the rotations.
    pub fn is_rotation(self) -> bool {
        self.index() >= 3
    }

    /// The joint-frame axis (0 = x, 1 = y, 2 = z).
    pub fn axis(self) -> usize {
        self.index() % 3
    }

    /// The name as written in model files.
    pub fn name(self) -> &'static str {
        ["Tx", "Ty", "Tz", "Rx", "Ry", "Rz"][self.index()]
    }
}

/// A set of [`Dof`]s, stored as six bits (rapier's `JointAxesMask` does the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct JointDofs(u8);

impl JointDofs {
    /// No freedom: a rigid connection.
    pub const FIXED: JointDofs = JointDofs(0);
    /// All six freedoms.
    pub const FREE: JointDofs = JointDofs(0b11_1111);
    /// The three rotations.
    pub const SPHERICAL: JointDofs = JointDofs(0b11_1000);

    /// The set of the given freedoms.
    pub fn from_dofs(dofs: &[Dof]) -> Self {
        JointDofs(dofs.iter().fold(0, |acc, d| acc | (1 << d.index())))
    }

    /// True when `dof` is free.
    pub fn contains(self, dof: Dof) -> bool {
        self.0 & (1 << dof.index()) != 0
    }

    /// Adds a freedom.
    pub fn with(self, dof: Dof) -> Self {
        JointDofs(self.0 | (1 << dof.index()))
    }

    /// The free axes, in bit order.
    pub fn free(self) -> impl Iterator<Item = Dof> {
        Dof::ALL.into_iter().filter(move |d| self.contains(*d))
    }

    /// The constrained axes among `space` (all six, or the planar three), in bit order.
    pub fn constrained(self, space: &[Dof]) -> Vec<Dof> {
        space
            .iter()
            .copied()
            .filter(|d| !self.contains(*d))
            .collect()
    }

    /// Number of free axes.
    pub fn count(self) -> usize {
        self.0.count_ones() as usize
    }

    /// The single free rotation, if there is exactly one free axis or exactly one free rotation.
    pub fn unique_coordinate(self) -> Option<Dof> {
        let free: Vec<Dof> = self.free().collect();
        if free.len() == 1 {
            return Some(free[0]);
        }
        let rot: Vec<Dof> = free.iter().copied().filter(|d| d.is_rotation()).collect();
        (rot.len() == 1).then(|| rot[0])
    }
}

impl std::fmt::Display for JointDofs {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = self.free().map(Dof::name).collect();
        if names.is_empty() {
            write!(f, "fixed")
        } else {
            write!(f, "{}", names.join(" "))
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn sets_and_complements() {
        let rev = JointDofs::from_dofs(&[Dof::Ry]);
        assert_eq!(rev.count(), 1);
        assert_eq!(
            rev.constrained(&Dof::ALL),
            vec![Dof::Tx, Dof::Ty, Dof::Tz, Dof::Rx, Dof::Rz]
        );
        assert_eq!(rev.constrained(&Dof::PLANAR), vec![Dof::Tx, Dof::Tz]);
        assert_eq!(JointDofs::SPHERICAL.with(Dof::Ty).count(), 4);
        assert_eq!(JointDofs::SPHERICAL.unique_coordinate(), None);
        assert_eq!(rev.unique_coordinate(), Some(Dof::Ry));
        assert_eq!(rev.to_string(), "Ry");
    }
}
