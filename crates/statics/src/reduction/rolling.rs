//! Rolling-resistance re-linearisations without a new reduction. The rolling torque about a
//! wheel's axis is a pure couple on the wheel, `-(rho N + c) a`, so it reaches every subtree
//! that holds the wheel unchanged by the moment shifts, and its image in the reduced rows (the
//! wheel's *rolling image*: the rows of a unit couple `a` in the normal force's column) depends
//! on the geometry only. The reduction computes the images once per state (the loop groups'
//! reflected along with their rows); a change of the coefficients then moves `M`'s normal-force
//! columns, `R`, the loop blocks and the recovery's accumulators along them, in a few
//! operations per row instead of a numeric reduction (measured: 46,000 instructions per
//! re-linearisation on the rocker-bogie before, about 1,000 after).

use super::{
    PartPlan, ReducedSystem, ReductionPlan, ReductionWorkspace, RowSpec, StaticsError, check_len,
};
use crate::equations::{Equations, UnknownKind};
use nalgebra::Vector3;
use quasistatic_model::{Model, State};

/// Where one rolling coefficient's torque enters the reduction (built with the plan).
#[derive(Debug, Clone)]
pub(super) struct RollingSite {
    /// Output index of the moment (`Mx`, `My`, `Mz`) coefficients of the wheel's normal force,
    /// into which the torque's slope enters as `-rho a`.
    entry: usize,
    /// Output index of the wheel's moment constants, into which its constant enters.
    known: usize,
    /// Output index of the contact's wheel axis `a`.
    axis: usize,
    /// The normal force's column.
    col: usize,
    /// The (part position, slot) of every subtree that accumulates the normal force: the
    /// wheel's and its ancestors'.
    path: Vec<(usize, usize)>,
    /// The rows (before the loops' elimination) in which the normal force appears.
    rows: Vec<usize>,
}

/// Per rolling coefficient (in [`Equations::rolling_symbols`] order), where its torque enters;
/// `None` for a contact whose normal force has no entry on its wheel (it then has no torque to
/// move).
pub(super) fn rolling_sites(
    model: &Model,
    equations: &Equations,
    block_ranges: &[(usize, usize)],
    joint_out: usize,
    parts: &[PartPlan],
    rows: &[RowSpec],
) -> Vec<Option<RollingSite>> {
    equations
        .rolling_symbols
        .iter()
        .map(|&(j, _)| {
            let wheel = model.joints()[j.0].contact.as_ref()?.wheel;
            let col = equations
                .unknowns
                .iter()
                .position(|u| u.joint_id == j.0 && u.kind == UnknownKind::Normal)?;
            let k = equations.blocks[wheel.0]
                .entries
                .iter()
                .position(|(c, _)| *c == col)?;
            let (start, end) = block_ranges[wheel.0];
            let slot = |pos: usize| parts[pos].columns.binary_search(&col).ok();
            let path = (0..parts.len())
                .filter_map(|pos| slot(pos).map(|s| (pos, s)))
                .collect();
            let rows = rows
                .iter()
                .enumerate()
                .filter(|(_, spec)| match **spec {
                    RowSpec::Global { pos, .. } => slot(pos).is_some(),
                    RowSpec::Joint { pos, .. } => {
                        slot(pos).is_some_and(|s| !parts[pos].skip.contains(&s))
                    }
                })
                .map(|(ri, _)| ri)
                .collect();
            Some(RollingSite {
                entry: start + 6 * k + 3,
                known: end - 3,
                axis: joint_out + 12 * j.0 + 6,
                col,
                path,
                rows,
            })
        })
        .collect()
}

impl ReductionPlan {
    /// Whether the plan has a rolling coefficient with a torque to move.
    pub(super) fn has_rolling_sites(&self) -> bool {
        self.rolling_sites.iter().any(Option::is_some)
    }

    /// The rolling images of the rows before the loops' elimination, from the tape's outputs
    /// `v`: `n_rolling` values per row, row by row, into `out`.
    pub(super) fn pre_images(&self, v: &[f64], out: &mut Vec<f64>) {
        let nr = self.n_rolling;
        out.clear();
        out.resize(self.rows.len() * nr, 0.0);
        for (r, site) in self.rolling_sites.iter().enumerate() {
            let Some(site) = site else { continue };
            let a = Vector3::new(v[site.axis], v[site.axis + 1], v[site.axis + 2]);
            for &ri in &site.rows {
                // A couple does work on a rotation's twist only, and is its own moment about
                // every point.
                out[ri * nr + r] = match self.rows[ri] {
                    RowSpec::Global { k, .. } => {
                        if k >= 3 {
                            a[k - 3]
                        } else {
                            0.0
                        }
                    }
                    RowSpec::Joint { joint, dof, .. } => {
                        if dof.is_rotation() {
                            self.joint_frame(v, joint).1[dof.axis()].dot(&a)
                        } else {
                            0.0
                        }
                    }
                };
            }
        }
    }

    /// [`ReductionPlan::reduce_in`] once more at the state `workspace` last reduced, with the
    /// rolling torque about each wheel's axis affine in its normal force, `rho_i N_i + c_i`
    /// (`offsets` the `c_i`, or empty for none): a rolling-resistance re-linearisation, secant
    /// (`c = 0`, as [`ReductionPlan::reduce_with`]) or tangent. The torques enter the equations
    /// linearly, as `-rho_i a_i` in the moment of wheel `i`'s normal force and `-c_i a_i` in its
    /// known moment (`a_i` its axis), so the system moves along the wheels' rolling images (see
    /// this module's doc): no closure check, no tape, no numeric reduction. Anything else
    /// (another state or plan, a reduction that ended in an error, a value that is not finite)
    /// takes the full [`ReductionPlan::reduce_in`] first.
    ///
    /// ```
    /// use quasistatic_model::examples::TWO_WHEELS;
    /// use quasistatic_statics::{ReductionPlan, ReductionWorkspace};
    /// let text = TWO_WHEELS.replace(
    ///     "radius: \"r\",",
    ///     "radius: \"r\", rolling: (contact_length: 0.02, wheel_modulus: 2e9, ground_modulus: 5e7),",
    /// );
    /// let model = quasistatic_model::load_str(&text, "two_wheels.ron")?;
    /// let plan = ReductionPlan::new(&model);
    /// let state = model.state(Some("slope"))?;
    /// let mut workspace = ReductionWorkspace::default();
    /// plan.reduce_in(&model, &state, &[0.0, 0.0], &mut workspace)?;
    /// let again = plan.relinearise_in(&model, &state, &[0.01, 0.02], &[], &mut workspace)?.m();
    /// let fresh = plan.reduce_with(&model, &state, &[0.01, 0.02])?.m();
    /// assert_ne!(fresh, plan.reduce(&model, &state)?.m());
    /// assert!(again.iter().zip(&fresh).all(|(a, b)| (a - b).abs() < 1e-14));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn relinearise_in<'w>(
        &self,
        model: &Model,
        state: &State,
        rolling: &[f64],
        offsets: &[f64],
        workspace: &'w mut ReductionWorkspace,
    ) -> Result<&'w ReducedSystem, StaticsError> {
        if !offsets.is_empty() {
            check_len("the rolling offsets", offsets.len(), self.n_rolling)?;
        }
        let offset = |r: usize| offsets.get(r).copied().unwrap_or(0.0);
        let ws = &*workspace;
        let n = self.n_state;
        let same = ws.complete
            && ws.fingerprint == Some(self.fingerprint)
            && model.fingerprint() == self.fingerprint
            && state.values.len() == n
            && rolling.len() == self.n_rolling
            && ws.input.len() == n + self.n_rolling
            && ws.offsets.len() == self.n_rolling
            && rolling.iter().chain(offsets).all(|r| r.is_finite())
            && ws.input[..n]
                .iter()
                .zip(&state.values)
                .all(|(a, b)| a.to_bits() == b.to_bits());
        if !same {
            self.reduce_in(model, state, rolling, workspace)?;
        }
        let ws = workspace;
        let Some(reduced) = ws.reduced.as_mut() else {
            return Err(StaticsError::Decomposition { rows: 0, cols: 0 });
        };
        ws.complete = false;
        // The images move the reduced system only where every row they reach holds the
        // normal force's column (always, by the plan's construction; checked, and otherwise
        // the numeric reduction runs again).
        let along_images = self.image_slots(reduced, &mut ws.numeric.slots);
        for (r, (site, &rho)) in self.rolling_sites.iter().zip(rolling).enumerate() {
            let slope = rho - ws.input[n + r];
            let constant = offset(r) - ws.offsets[r];
            ws.input[n + r] = rho;
            ws.offsets[r] = offset(r);
            let Some(site) = site else {
                continue;
            };
            let v = &mut reduced.coefficients;
            let a = Vector3::new(v[site.axis], v[site.axis + 1], v[site.axis + 2]);
            for k in 0..3 {
                v[site.entry + k] -= slope * a[k];
                v[site.known + k] -= constant * a[k];
            }
            let moved =
                (0..3).all(|k| v[site.entry + k].is_finite() && v[site.known + k].is_finite());
            if !moved {
                return Err(self.degenerate(model, site.entry).into());
            }
            if along_images {
                self.move_along_image(reduced, r, site, a, (slope, constant), &ws.numeric.slots);
            }
        }
        if !along_images {
            self.reduce_numeric(reduced, &mut ws.numeric);
        }
        ws.complete = true;
        Ok(reduced)
    }

    /// Per reduced row and rolling coefficient, the index in `reduced`'s entries of the
    /// coefficient's normal-force column where its image is not zero (`usize::MAX` where it
    /// is), into `slots`; false where the reduction has no images or an image reaches a row
    /// without the column.
    fn image_slots(&self, reduced: &ReducedSystem, slots: &mut Vec<usize>) -> bool {
        let nr = self.n_rolling;
        if reduced.images.len() != reduced.rows * nr {
            return false;
        }
        slots.clear();
        slots.resize(reduced.rows * nr, usize::MAX);
        for i in 0..reduced.rows {
            let (start, end) = (reduced.row_start[i], reduced.row_start[i + 1]);
            for (r, site) in self.rolling_sites.iter().enumerate() {
                if reduced.images[i * nr + r] == 0.0 {
                    continue;
                }
                let Some(site) = site else { return false };
                let row = &reduced.entries[start..end];
                // Rows are in column order (a search); any order is correct (a scan).
                let found = row
                    .binary_search_by_key(&site.col, |&(c, _)| c)
                    .ok()
                    .or_else(|| row.iter().position(|&(c, _)| c == site.col));
                match found {
                    Some(e) => slots[i * nr + r] = start + e,
                    None => return false,
                }
            }
        }
        // A loop group's image reaches its rows through its block's column of the force.
        reduced.group_blocks.iter().all(|block| {
            self.rolling_sites.iter().enumerate().all(|(r, site)| {
                let image = &block.images[r * block.rows..(r + 1) * block.rows];
                image.iter().all(|x| *x == 0.0)
                    || site
                        .as_ref()
                        .is_some_and(|s| block.ucols.binary_search(&s.col).is_ok())
            })
        })
    }

    /// Moves `reduced` along coefficient `r`'s rolling image: the couple `-(slope N + constant)
    /// a` added on the wheel (see [`ReductionPlan::relinearise_in`]).
    fn move_along_image(
        &self,
        reduced: &mut ReducedSystem,
        r: usize,
        site: &RollingSite,
        a: Vector3<f64>,
        (slope, constant): (f64, f64),
        slots: &[usize],
    ) {
        let nr = self.n_rolling;
        // The recovery's accumulators: the couple in every subtree that holds the wheel.
        for &(pos, slot) in &site.path {
            let w = &mut reduced.acc[self.acc_offset[pos] + slot];
            let c = &mut reduced.acc_const[pos];
            for k in 0..3 {
                w[k + 3] -= slope * a[k];
                c[k + 3] -= constant * a[k];
            }
        }
        // `M` and `R` (`R` is minus the rows' constants).
        for i in 0..reduced.rows {
            let e = slots[i * nr + r];
            if e == usize::MAX {
                continue;
            }
            let g = reduced.images[i * nr + r];
            reduced.entries[e].1 -= slope * g;
            reduced.r[i] += constant * g;
        }
        // The loop blocks, for the recovery of the chord forces.
        for block in &mut reduced.group_blocks {
            let Ok(k) = block.ucols.binary_search(&site.col) else {
                continue;
            };
            let (m, nc) = (block.rows, block.chords);
            let width = nc + block.ucols.len() + 1;
            for i in 0..m {
                let g = block.images[r * m + i];
                block.data[(nc + k) * m + i] -= slope * g;
                block.data[(width - 1) * m + i] -= constant * g;
            }
        }
    }
}
