//! Designs: a validated model with other parameter values, its structure shared. The checks
//! of values the validation recorded (`checks.rs`) are made again at the new values, then the
//! closure's choice of independent angles and the closure of the default state; where one
//! comes out otherwise, the caller validates the overridden schema in full for its located
//! error.

use crate::closure::solve;
use crate::expr::Node;
use crate::model::Model;
use crate::schema::{ExprSrc, ModelFile};

impl Model {
    /// This model with the parameter values of `spec` (this model's schema with parameters
    /// overridden by numbers), without building it again: `None` when a value check, the
    /// closure's choice of independent angles or the closure of the default state comes out
    /// otherwise than for a model validated from `spec` (`spec` given back), so that the caller
    /// validates `spec` and reports the error where it is.
    pub(crate) fn rebound(&self, spec: ModelFile) -> Result<Model, ModelFile> {
        let Some(values) = self.rebound_values(&spec) else {
            return Err(spec);
        };
        // A design that keeps every parameter the loops' closure reads has this model's
        // closure, choice of angles and closed defaults, bit for bit: the same computation
        // from the same numbers.
        let same_loops = self
            .checks
            .loop_parameters
            .iter()
            .all(|&p| values.parameters[p].to_bits() == self.parameters[p].value.to_bits());
        let mut model = self.design(spec, values, same_loops);
        if same_loops {
            return Ok(model);
        }
        match model.close_design() {
            Some(()) => Ok(model),
            None => Err(model.spec),
        }
    }

    /// This model with the schema `spec` and the numbers of `values` (see
    /// [`Model::rebound`]); the structure shared. With `same_loops` the closure and the closed
    /// defaults are this model's, else the defaults are the file's, not closed yet.
    fn design(&self, spec: ModelFile, values: DesignValues, same_loops: bool) -> Model {
        let mut parameters = self.parameters.clone();
        for (p, v) in parameters.iter_mut().zip(&values.parameters) {
            p.value = *v;
        }
        let mut joints = self.joints.clone();
        for (joint, range) in values.ranges {
            joints[joint].range = Some(range);
        }
        let mut state = self.state.clone();
        let mut closure = self.closure.clone();
        if !same_loops {
            for (var, d) in state.iter_mut().zip(&values.defaults) {
                var.default = *d;
            }
            for g in &mut closure.groups {
                g.tape.bind(&values.parameters);
            }
        }
        Model {
            name: self.name.clone(),
            description: self.description.clone(),
            space: self.space,
            pool: self.pool.clone(),
            parameters,
            state,
            scenarios: self.scenarios.clone(),
            parts: self.parts.clone(),
            joints,
            gravity: self.gravity,
            attitude: self.attitude.clone(),
            root: self.root,
            tree: self.tree.clone(),
            kinematics: self.kinematics.clone(),
            closure,
            fingerprint: super::schema_fingerprint(self.checks.shape, &spec),
            spec,
            source: self.source.clone(),
            state_names: self.state_names.clone(),
            checks: self.checks.clone(),
        }
    }

    /// The closure of a design, as the validation makes it (`loops.rs`): the same choice of
    /// independent angles at the file's defaults, then the default state closed. `None` where
    /// either comes out otherwise.
    fn close_design(&mut self) -> Option<()> {
        for g in &self.closure.groups {
            let declared = (!g.chosen).then_some(g.independent.as_slice());
            match solve::choose(self, &g.variables, g, declared) {
                Ok((independent, dependent))
                    if independent == g.independent && dependent == g.dependent => {}
                _ => return None,
            }
        }
        if !self.closure.is_empty() {
            let mut state = self.default_state();
            self.close(&mut state).ok()?;
            for (var, value) in self.state.iter_mut().zip(&state.values) {
                var.default = *value;
            }
        }
        Some(())
    }

    /// The numbers of a design with the parameter values of `spec`, or `None` where a check
    /// fails (see [`Model::rebound`]).
    fn rebound_values(&self, spec: &ModelFile) -> Option<DesignValues> {
        if spec.parameters.len() != self.parameters.len() || self.checks.structure == 0 {
            return None;
        }
        // The parameters in order, each from the ones before it.
        let mut symbol_values = vec![f64::NAN; self.pool.symbols().len()];
        let mut parameters = Vec::with_capacity(self.parameters.len());
        for (p, (_, src)) in self.parameters.iter().zip(spec.parameters.iter()) {
            let value = match src {
                ExprSrc::Number(v) => *v,
                ExprSrc::Text(_) => self.pool.eval(p.definition, &symbol_values),
            };
            let Node::Symbol(s) = self.pool.node(p.symbol) else {
                return None;
            };
            if !value.is_finite() {
                return None;
            }
            symbol_values[s as usize] = value;
            parameters.push(value);
        }
        // The checks at the file's state defaults, as the validator made them.
        let defaults: Vec<f64> = spec.state.iter().map(|(_, v)| v.default).collect();
        let ranges = self.checks.evaluate(&parameters, &defaults)?;
        Some(DesignValues {
            parameters,
            ranges,
            defaults,
        })
    }
}

/// The numbers a design takes from its parameter values before its closure.
struct DesignValues {
    parameters: Vec<f64>,
    /// (joint index, range) of every joint with a range.
    ranges: Vec<(usize, (f64, f64))>,
    /// The state variables' defaults in the file.
    defaults: Vec<f64>,
}
