//! Parameters, state variables and named states.

use super::{At, Validator};
use crate::error::{InvalidKind, ModelError};
use crate::expr::{self, SymbolKind, did_you_mean};
use crate::model::{Parameter, Scenario, StateVariable};

impl Validator<'_> {
    /// The parameters, in order: each may use the ones before it.
    pub(super) fn parameters(&mut self) -> Result<Vec<Parameter>, ModelError> {
        let mut parameters: Vec<Parameter> = Vec::new();
        for (i, (name, src)) in self.spec.parameters.iter().enumerate() {
            let at = At::MapKey {
                section: "parameters",
                name,
            };
            self.check_name(name, at, "parameter")?;
            if name == "pi" || expr::Func::ALL.iter().any(|(n, _)| n == name) {
                return Err(self.invalid(
                    InvalidKind::BadName,
                    at,
                    format!("parameter `{name}` has the name of a built-in"),
                    "rename it",
                ));
            }
            let definition = self.scalar(src, at, &format!("parameter `{name}`"))?;
            let value = self.value(definition);
            let symbol = self.pool.symbol(name, SymbolKind::Parameter(i));
            self.symbol_values.push(value);
            self.names.insert(name.clone(), symbol);
            parameters.push(Parameter {
                name: name.clone(),
                symbol,
                definition,
                value,
            });
        }
        Ok(parameters)
    }

    /// The state variables, in order.
    pub(super) fn state_variables(&mut self) -> Result<Vec<StateVariable>, ModelError> {
        let mut state = Vec::new();
        for (k, (name, var)) in self.spec.state.iter().enumerate() {
            let at = At::MapKey {
                section: "state",
                name,
            };
            self.check_name(name, at, "state variable")?;
            if self.names.contains_key(name) {
                return Err(self.invalid(
                    InvalidKind::DuplicateName,
                    at,
                    format!("`{name}` is both a parameter and a state variable"),
                    "rename one of them",
                ));
            }
            if !var.default.is_finite() {
                return Err(self.invalid(
                    InvalidKind::BadValue,
                    at,
                    format!("state variable `{name}` has default {}", var.default),
                    "give a finite number",
                ));
            }
            let symbol = self.pool.symbol(name, SymbolKind::State(k));
            self.symbol_values.push(var.default);
            self.names.insert(name.clone(), symbol);
            state.push(StateVariable {
                name: name.clone(),
                symbol,
                default: var.default,
                unit: var.unit.clone(),
                doc: var.doc.clone(),
            });
        }
        Ok(state)
    }

    /// The named states, over the state variables `state`.
    pub(super) fn named_states(
        &self,
        state: &[StateVariable],
    ) -> Result<Vec<Scenario>, ModelError> {
        let mut scenarios = Vec::new();
        for (name, values) in self.spec.states.iter() {
            let mut out = Vec::new();
            for (var, value) in values.iter() {
                let at = At::item_quoted("states", name, var);
                let Some(k) = state.iter().position(|s| s.name == *var) else {
                    let help = match did_you_mean(var, state.iter().map(|s| s.name.as_str())) {
                        Some(s) => format!("did you mean `{s}`?"),
                        None => "declare it under `state`".to_string(),
                    };
                    return Err(self.invalid(
                        InvalidKind::UnknownName,
                        at,
                        format!("state `{name}` sets unknown state variable `{var}`"),
                        help,
                    ));
                };
                if !value.is_finite() {
                    return Err(self.invalid(
                        InvalidKind::BadValue,
                        at,
                        format!("state `{name}` sets `{var}` to {value}"),
                        "give a finite number",
                    ));
                }
                out.push((k, *value));
            }
            scenarios.push(Scenario {
                name: name.clone(),
                values: out,
            });
        }
        Ok(scenarios)
    }
}
