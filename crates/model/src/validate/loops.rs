//! The kinematic loops: their closure plan, the `loops` section's independent angles, and the
//! checks that loops can close (constant angles that open a loop, springs on moving loops
//! without an angle, a default state that does not close).

use super::{At, Validator};
use crate::checks::ValueCheck;
use crate::closure::{self, ClosurePlan, LoopSetupError, solve};
use crate::error::{InvalidKind, ModelError};
use crate::model::Model;
use crate::schema::SpringSpec;

impl Validator<'_> {
    /// Builds the closure plan of `model` (whose kinematics is built) and closes its default
    /// state.
    pub(super) fn loops(&mut self, model: &mut Model) -> Result<(), ModelError> {
        let (raw, rigid) = closure::raw_groups(model).map_err(|e| match e {
            LoopSetupError::NotVariable { joint } => {
                let name = &model.joints[joint.0].name;
                self.invalid(
                    InvalidKind::Structure,
                    At::item_key("joints", name, "angle"),
                    format!("the angle of joint `{name}` is an expression, but the joint is on a kinematic loop"),
                    "the loop closure solves for the angles of its joints: give the joint a state variable of its own as its angle",
                )
            }
            LoopSetupError::HeldOnLoop { joint } => {
                let name = &model.joints[joint.0].name;
                self.invalid(
                    InvalidKind::Structure,
                    At::item_key("joints", name, "angle"),
                    format!("joint `{name}` is held at its angle (a fixed joint with an angle), but it is on a kinematic loop"),
                    "a held angle is set by the state, and the loop closure would have to move it: give the joint a freedom on that axis, or hold a joint that is on no loop",
                )
            }
            LoopSetupError::ChordAngles { joint } => {
                let name = &model.joints[joint.0].name;
                self.invalid(
                    InvalidKind::Structure,
                    At::item_key("joints", name, "angles"),
                    format!("joint `{name}` closes a kinematic loop and has several angles"),
                    "a loop-closing joint may carry one angle at most: leave one joint of the loop without angles, so that it closes the loop",
                )
            }
        })?;
        self.rigid_loops_closed(model, &rigid)?;
        let declared = self.declared_loops(model, &raw)?;
        let mut groups = Vec::with_capacity(raw.len());
        for (g, r) in raw.iter().enumerate() {
            let entry = declared.iter().find(|(_, group, _)| *group == g);
            let name = entry.map(|(i, _, _)| self.spec.loops[*i].name.clone());
            let mut group = closure::compile_group(model, r, name, Vec::new(), Vec::new(), true);
            let ind = entry.map(|(_, _, vars)| vars.as_slice());
            match solve::choose(model, &r.variables, &group, ind) {
                Ok((independent, dependent)) => {
                    group.independent = independent;
                    group.dependent = dependent;
                    group.chosen = entry.is_none();
                }
                Err((rank, free)) => {
                    let (i, _, vars) = entry.ok_or_else(|| {
                        ModelError::state("internal: an automatic choice of loop angles failed", "")
                    })?;
                    let loop_name = &self.spec.loops[*i].name;
                    return Err(self.invalid(
                        InvalidKind::Structure,
                        At::item_key("loops", loop_name, "independent"),
                        format!(
                            "loop `{loop_name}` has {} angles ({}) and {free} of them can be independent, but {} {} declared, or they do not determine the others",
                            r.variables.len(),
                            closure::solve::names(model, &r.variables),
                            vars.len(),
                            if vars.len() == 1 { "is" } else { "are" },
                        ),
                        format!(
                            "the closure fixes {rank} of the angles: declare {free} independent angle{} that move the loop",
                            if free == 1 { "" } else { "s" }
                        ),
                    ));
                }
            }
            if group.independent.is_empty() {
                let fixed = closure::solve::names(model, &group.dependent);
                return Err(self.invalid(
                    InvalidKind::Structure,
                    At::item_key("joints", &model.joints[group.chords[0].0].name, "parts"),
                    format!(
                        "the angles {fixed} cannot move: {} is rigid (joints {})",
                        group.label(model),
                        group.joint_names(model)
                    ),
                    "a loop moves only when enough of its joints have angles (a four-bar needs three): give angles to more of its joints, or make these angles parameters",
                ));
            }
            groups.push(group);
        }
        model.closure = ClosurePlan { groups };
        self.springs_follow_loops(model)?;
        self.close_defaults(model)
    }

    /// Loops without a state-dependent angle keep their nominal geometry, which is closed,
    /// unless constant angles open it.
    fn rigid_loops_closed(
        &mut self,
        model: &Model,
        rigid: &[closure::RigidLoop],
    ) -> Result<(), ModelError> {
        for (chord, residuals) in rigid {
            let open = residuals
                .iter()
                .map(|&r| model.constant_value(r).abs())
                .fold(0.0f64, |a, x| if x.is_nan() { f64::NAN } else { a.max(x) });
            if !(open <= closure::CLOSURE_TOLERANCE) {
                let name = &model.joints[chord.0].name;
                return Err(self.invalid(
                    InvalidKind::Structure,
                    At::item("joints", name),
                    format!("the kinematic loop closed by joint `{name}` is open by {open:.3e}: constant joint angles move one side of it"),
                    "give the loop's angles state variables, so that the closure can solve for them, or remove the constant angles",
                ));
            }
            self.checks.push(ValueCheck::RigidLoop(
                residuals.clone(),
                closure::CLOSURE_TOLERANCE,
            ));
        }
        Ok(())
    }

    /// The `loops` entries as (entry index, group index, independent variables).
    fn declared_loops(
        &self,
        model: &Model,
        raw: &[closure::RawGroup],
    ) -> Result<Vec<(usize, usize, Vec<usize>)>, ModelError> {
        let mut out: Vec<(usize, usize, Vec<usize>)> = Vec::new();
        for (i, spec) in self.spec.loops.iter().enumerate() {
            let at = At::item("loops", &spec.name);
            if out
                .iter()
                .any(|(k, _, _)| self.spec.loops[*k].name == spec.name)
            {
                return Err(self.invalid(
                    InvalidKind::DuplicateName,
                    at,
                    format!("two loops are named `{}`", spec.name),
                    "give each loop entry its own name",
                ));
            }
            let mut vars = Vec::new();
            let mut group = None;
            for v in &spec.independent {
                let at_v = At::item_quoted("loops", &spec.name, v);
                let Some(k) = model.state.iter().position(|s| &s.name == v) else {
                    let help = match crate::expr::did_you_mean(
                        v,
                        model.state.iter().map(|s| s.name.as_str()),
                    ) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => "name a state variable that is the angle of a joint on the loop"
                            .to_string(),
                    };
                    return Err(self.invalid(
                        InvalidKind::UnknownName,
                        at_v,
                        format!("loop `{}` names an unknown state variable `{v}`", spec.name),
                        help,
                    ));
                };
                let Some(g) = raw.iter().position(|r| r.variables.contains(&k)) else {
                    return Err(self.invalid(
                        InvalidKind::Structure,
                        at_v,
                        format!(
                            "`{v}` is not the angle of a joint on a kinematic loop, so loop `{}` cannot make it independent",
                            spec.name
                        ),
                        "name the angles of joints on the loop; angles outside loops are always independent",
                    ));
                };
                if group.is_some_and(|h| h != g) {
                    return Err(self.invalid(
                        InvalidKind::Structure,
                        at_v,
                        format!("loop `{}` names angles of two separate loops", spec.name),
                        "give each group of loops that share angles its own entry",
                    ));
                }
                group = Some(g);
                if !vars.contains(&k) {
                    vars.push(k);
                }
            }
            let Some(g) = group else {
                return Err(self.invalid(
                    InvalidKind::BadValue,
                    At::item_key("loops", &spec.name, "independent"),
                    format!("loop `{}` names no independent angle", spec.name),
                    "name at least one angle of a joint on the loop, or remove the entry (then the framework chooses)",
                ));
            };
            if let Some((k, _, _)) = out.iter().find(|(_, h, _)| *h == g) {
                return Err(self.invalid(
                    InvalidKind::DuplicateName,
                    at,
                    format!(
                        "loops `{}` and `{}` name angles of the same group of loops",
                        self.spec.loops[*k].name, spec.name
                    ),
                    "loops that share angles move together: declare their independent angles in one entry",
                ));
            }
            vars.sort();
            out.push((i, g, vars));
        }
        Ok(out)
    }

    /// A torsion spring on a joint of a moving loop must measure the joint's angle, or it
    /// would act with its preload only.
    fn springs_follow_loops(&self, model: &Model) -> Result<(), ModelError> {
        for g in &model.closure.groups {
            for &j in &g.joints {
                let joint = &model.joints[j.0];
                let spec = self.spec.joints.iter().find(|s| s.name == joint.name);
                let torsion = matches!(
                    spec.and_then(|s| s.spring.as_ref()),
                    Some(SpringSpec::Torsion { .. })
                );
                if torsion
                    && !joint
                        .coordinates
                        .iter()
                        .any(|c| Some(c.axis) == joint.spring.as_ref().map(|s| s.axis))
                {
                    let name = &joint.name;
                    return Err(self.invalid(
                        InvalidKind::Structure,
                        At::item_key("joints", name, "spring"),
                        format!(
                            "the torsion spring of joint `{name}` would give its preload only: the joint turns when {} moves, but it has no angle",
                            g.label(model)
                        ),
                        "give the joint an angle (a state variable); the loop closure solves for it",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Closes the default state: the defaults of dependent angles are only starting points.
    fn close_defaults(&self, model: &mut Model) -> Result<(), ModelError> {
        if model.closure.is_empty() {
            return Ok(());
        }
        let mut state = model.default_state();
        model.close(&mut state).map_err(|e| {
            self.invalid(
                InvalidKind::Structure,
                At::Key("state"),
                format!("the default state does not close: {e}"),
                "give the loops' independent angles defaults within the loops' reach",
            )
        })?;
        for (var, value) in model.state.iter_mut().zip(&state.values) {
            var.default = *value;
        }
        Ok(())
    }
}
