//! The models a placement's statics run on: the rover's model without the contacts of lifted
//! wheels, and with a second contact for every wheel that touches the terrain at two points (a
//! wheel in a step's corner, against the ground and the face), each built once per set and
//! shared by the threads of a sweep.

use crate::place::Placement;
use quasistatic_model::schema::{ExprSrc, ModelFile};
use quasistatic_model::{Model, State};
use quasistatic_statics::ReductionPlan;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// A contact a sub-model adds: the rearmost point of a wheel that touches the terrain at
/// two, with its own contact angle.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondContact {
    /// The wheel's contact in the rover's model (its foremost point).
    pub of: String,
    /// The added contact's name: `<of>_behind` (with a number appended if the model has the
    /// name already).
    pub name: String,
    /// The index of the added contact angle in the sub-model's state (after the model's own
    /// state variables).
    pub angle: usize,
}

/// A model without some contacts and with some second contacts, with its plan.
pub struct SubModel {
    /// The model.
    pub model: Model,
    /// Its plan.
    pub plan: ReductionPlan,
    /// The rover model's contacts it removes, sorted.
    pub removed: Vec<String>,
    /// The contacts it adds, sorted by the contact they double.
    pub second: Vec<SecondContact>,
}

impl SubModel {
    /// The sub-model's state at a placement of the rover's model: the placement's values
    /// (every state variable of the rover's model keeps its index), then each second
    /// contact's angle from the wheel's rearmost point (0 where the placement has none).
    pub fn state(&self, placement: &Placement) -> State {
        let mut state = self.model.default_state();
        let own = placement.state.values.len().min(state.values.len());
        state.values[..own].copy_from_slice(&placement.state.values[..own]);
        for c in &self.second {
            let angle = placement
                .wheels
                .iter()
                .find(|w| w.contact == c.of)
                .and_then(|w| w.behind)
                .map_or(0.0, |b| b.angle);
            state.values[c.angle] = angle;
        }
        state
    }

    /// The second contact named `name`, if it is one of this sub-model's.
    pub fn second_named(&self, name: &str) -> Option<&SecondContact> {
        self.second.iter().find(|c| c.name == name)
    }
}

/// The sub-models by model, removed contacts and doubled contacts, built on first use and
/// shared by the threads of a sweep. A model is known by its fingerprint (a hash of its whole
/// schema, every parameter value included), so that one cache shared by the variants of a
/// design never hands one variant another's sub-model.
///
/// It also keeps the workspaces the chains run in ([`LiftCache::workspaces`]), so that the
/// positions of a sweep reuse their solvers' buffers instead of keeping them per thread.
#[derive(Default)]
pub struct LiftCache {
    map: Mutex<HashMap<SubModelKey, Arc<SubModel>>>,
    workspaces: quasistatic_optimize::WorkspacePool,
}

impl std::fmt::Debug for LiftCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let size = self.map.lock().map_or(0, |m| m.len());
        f.debug_struct("LiftCache")
            .field("sub_models", &size)
            .finish()
    }
}

/// A model's fingerprint, the contacts removed and the contacts doubled, each sorted.
type SubModelKey = (u64, Vec<String>, Vec<String>);

impl LiftCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The workspaces the chains of a traversal run in.
    pub fn workspaces(&self) -> &quasistatic_optimize::WorkspacePool {
        &self.workspaces
    }

    /// The sub-model of `model` without the contacts `removed` and with a second contact for
    /// each contact in `doubled` (a copy of it with its own angle, `<name>_behind`); an error
    /// names a contact the model does not have, or one whose angle is not a state variable.
    pub fn get(
        &self,
        model: &Model,
        removed: &[String],
        doubled: &[String],
    ) -> Result<Arc<SubModel>, String> {
        let sorted = |names: &[String]| {
            let mut v = names.to_vec();
            v.sort();
            v.dedup();
            v
        };
        let key = (model.fingerprint(), sorted(removed), sorted(doubled));
        if let Ok(map) = self.map.lock()
            && let Some(s) = map.get(&key)
        {
            return Ok(s.clone());
        }
        let mut spec = model.spec().clone();
        let mut added = Vec::with_capacity(key.2.len());
        for of in &key.2 {
            added.push(add_second_contact(&mut spec, of)?);
        }
        for name in &key.1 {
            if !spec.contacts.iter().any(|c| &c.name == name) {
                return Err(format!("the model has no contact `{name}` to remove"));
            }
        }
        spec.contacts.retain(|c| !key.1.contains(&c.name));
        let sub = quasistatic_model::from_spec(&spec).map_err(|e| e.to_string())?;
        let second = added
            .into_iter()
            .map(|(of, name, angle_name)| {
                let angle = sub
                    .state_variables()
                    .iter()
                    .position(|v| v.name == angle_name)
                    .ok_or_else(|| format!("the sub-model lost the angle `{angle_name}`"))?;
                Ok(SecondContact { of, name, angle })
            })
            .collect::<Result<Vec<_>, String>>()?;
        let plan = ReductionPlan::new(&sub);
        let s = Arc::new(SubModel {
            model: sub,
            plan,
            removed: key.1.clone(),
            second,
        });
        if let Ok(mut map) = self.map.lock() {
            map.insert(key, s.clone());
        }
        Ok(s)
    }
}

/// Adds to `spec` a copy of contact `of` with a contact angle of its own (a new state
/// variable after the others); returns `(of, the copy's name, its angle's name)`.
fn add_second_contact(spec: &mut ModelFile, of: &str) -> Result<(String, String, String), String> {
    let Some(original) = spec.contacts.iter().find(|c| c.name == of).cloned() else {
        return Err(format!("the model has no contact `{of}` to double"));
    };
    let variable = match &original.angle {
        ExprSrc::Text(t) if spec.state.get(t.trim()).is_some() => t.trim().to_string(),
        _ => {
            return Err(format!(
                "the angle of contact `{of}` is not a state variable, so a second point cannot be given one"
            ));
        }
    };
    let taken = |spec: &ModelFile, n: &str| {
        spec.contacts.iter().any(|c| c.name == n)
            || spec.joints.iter().any(|j| j.name == n)
            || spec.state.get(n).is_some()
            || spec.parameters.get(n).is_some()
    };
    let unique = |spec: &ModelFile, base: String| {
        let mut name = base.clone();
        let mut k = 2;
        while taken(spec, &name) {
            name = format!("{base}{k}");
            k += 1;
        }
        name
    };
    let name = unique(spec, format!("{of}_behind"));
    let angle = unique(spec, format!("{variable}_behind"));
    let Some(mut variable_spec) = spec.state.get(&variable).cloned() else {
        return Err(format!("the model has no state variable `{variable}`"));
    };
    variable_spec.doc = format!("contact angle of the second point of contact `{of}`");
    spec.state.insert(&angle, variable_spec);
    let mut copy = original;
    copy.name = name.clone();
    copy.angle = ExprSrc::Text(angle.clone());
    copy.doc = format!("the second point where the wheel of `{of}` touches the terrain, behind it");
    spec.contacts.push(copy);
    Ok((of.to_string(), name, angle))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn three_wheels(parameters: &[(String, f64)]) -> Model {
        let path = format!(
            "{}/../../models/three_wheels.ron",
            env!("CARGO_MANIFEST_DIR")
        );
        quasistatic_model::load_file_with(path, parameters).unwrap()
    }

    /// A cache shared by a model and its design variant keeps their sub-models apart (keyed by
    /// contact names alone it gave the variant with `m_body = 30` the nominal model's normal
    /// forces).
    #[test]
    fn a_lift_cache_shared_by_design_variants_keeps_their_sub_models_apart() {
        let nominal = three_wheels(&[]);
        let heavy = three_wheels(&[("m_body".into(), 30.0)]);
        let cache = LiftCache::new();
        let lifted = ["contact_front".to_string()];
        let a = cache.get(&nominal, &lifted, &[]).unwrap();
        let b = cache.get(&heavy, &lifted, &[]).unwrap();
        let m_body = |m: &Model| {
            m.parameters()
                .iter()
                .find(|p| p.name == "m_body")
                .unwrap()
                .value
        };
        assert_eq!(m_body(&a.model), 10.0);
        assert_eq!(m_body(&b.model), 30.0);
        // And the same model finds its own again.
        assert!(Arc::ptr_eq(&a, &cache.get(&nominal, &lifted, &[]).unwrap()));
    }

    /// A doubled contact is a copy with an angle of its own, after the model's state, and the
    /// sub-model has one contact more; an unknown contact is an error naming it.
    #[test]
    fn a_second_contact_copies_the_wheel_with_an_angle_of_its_own() {
        let model = three_wheels(&[]);
        let cache = LiftCache::new();
        let sub = cache
            .get(&model, &[], &["contact_front".to_string()])
            .unwrap();
        assert_eq!(sub.model.contacts().count(), model.contacts().count() + 1);
        assert_eq!(sub.second.len(), 1);
        let second = &sub.second[0];
        assert_eq!(second.name, "contact_front_behind");
        assert_eq!(
            second.angle,
            model.state_variables().len(),
            "appended after the state"
        );
        let error = cache
            .get(&model, &[], &["contact_nowhere".to_string()])
            .err()
            .unwrap();
        assert!(error.contains("contact_nowhere"), "{error}");
    }
}
