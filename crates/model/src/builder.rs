//! Building models in Rust code: a thin typed layer over the schema, validated like a file.
//!
//! ```
//! use quasistatic_model::{ModelBuilder, Space, schema::{Axis, DofSpec}};
//! let model = ModelBuilder::new("one wheel", Space::Planar)
//!     .parameter("r", 0.1)
//!     .state("delta", 0.0)
//!     .part("body", 1.0, &[0.0.into(), 0.3.into()])
//!     .part("wheel", 0.5, &[0.0.into(), "r".into()])
//!     .joint("axle", "body", "wheel", &[0.0.into(), "r".into()], DofSpec::Revolute(Axis::Y))
//!     .motor("axle", 2.0)
//!     .contact("contact", "wheel", "r", "delta", false)
//!     .build()?;
//! let text = model.spec().to_ron().expect("serialisable");
//! let again = quasistatic_model::load_str(&text, "roundtrip.ron")?;
//! assert_eq!(again.joints().len(), model.joints().len());
//! # Ok::<(), quasistatic_model::ModelError>(())
//! ```

use crate::error::{InvalidKind, ModelError};
use crate::model::Model;
use crate::schema::{
    ContactSpec, DofSpec, ExprSrc, FrameSpec, JointSpec, ModelFile, MotorSpec, PartSpec,
    RotationSpec, Space, SpringSpec, StateVarSpec,
};

/// Builds a [`ModelFile`] step by step; [`ModelBuilder::build`] validates it.
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    spec: ModelFile,
    /// The first misuse (a call naming a joint that does not exist), reported by `build`.
    error: Option<String>,
}

impl ModelBuilder {
    /// A model with no parts yet.
    pub fn new(name: &str, space: Space) -> Self {
        ModelBuilder {
            spec: ModelFile {
                name: name.to_string(),
                description: String::new(),
                space,
                gravity: None,
                parameters: Default::default(),
                state: Default::default(),
                states: Default::default(),
                root: None,
                attitude: Vec::new(),
                parts: Vec::new(),
                joints: Vec::new(),
                contacts: Vec::new(),
                loops: Vec::new(),
            },
            error: None,
        }
    }

    /// Adds a parameter.
    pub fn parameter(mut self, name: &str, value: impl Into<ExprSrc>) -> Self {
        self.spec.parameters.insert(name, value.into());
        self
    }

    /// Adds a state variable (in radians) with its default.
    pub fn state(mut self, name: &str, default: f64) -> Self {
        self.spec.state.insert(
            name,
            StateVarSpec {
                default,
                unit: "rad".into(),
                doc: String::new(),
            },
        );
        self
    }

    /// Adds a rotation of the root part (outermost first).
    pub fn attitude(mut self, axis: [f64; 3], angle: impl Into<ExprSrc>) -> Self {
        self.spec.attitude.push(RotationSpec {
            axis: axis.iter().map(|&a| a.into()).collect(),
            angle: angle.into(),
        });
        self
    }

    /// Sets the gravity vector (planar: `[x, z]`).
    pub fn gravity(mut self, g: &[ExprSrc]) -> Self {
        self.spec.gravity = Some(g.to_vec());
        self
    }

    /// Adds a part with its mass and centre of mass.
    pub fn part(mut self, name: &str, mass: impl Into<ExprSrc>, com: &[ExprSrc]) -> Self {
        self.spec.parts.push(PartSpec {
            name: name.into(),
            mass: mass.into(),
            com: Some(com.to_vec()),
            doc: String::new(),
        });
        self
    }

    /// Adds a joint between two parts (`ground` for the fixed part).
    pub fn joint(
        mut self,
        name: &str,
        first: &str,
        second: &str,
        origin: &[ExprSrc],
        dofs: DofSpec,
    ) -> Self {
        self.spec.joints.push(JointSpec::new(
            name,
            (first.into(), second.into()),
            origin.to_vec(),
            dofs,
        ));
        self
    }

    /// The joint `name`, or none after recording the misuse for [`ModelBuilder::build`].
    fn joint_named(&mut self, name: &str, call: &str) -> Option<&mut JointSpec> {
        let found = self.spec.joints.iter().position(|j| j.name == name);
        if found.is_none() && self.error.is_none() {
            let known: Vec<&str> = self.spec.joints.iter().map(|j| j.name.as_str()).collect();
            self.error = Some(format!(
                "ModelBuilder::{call}(\"{name}\", ..) names no joint; the joints so far are: {}",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ));
        }
        found.map(|i| &mut self.spec.joints[i])
    }

    /// Gives the joint `name` a frame (its x and y axes).
    pub fn frame(mut self, name: &str, x: [f64; 3], y: [f64; 3]) -> Self {
        if let Some(j) = self.joint_named(name, "frame") {
            j.frame = Some(FrameSpec {
                x: x.iter().map(|&v| v.into()).collect(),
                y: y.iter().map(|&v| v.into()).collect(),
            });
        }
        self
    }

    /// Puts a motor with a torque limit on the only free rotation of joint `name`.
    pub fn motor(mut self, name: &str, limit: impl Into<ExprSrc>) -> Self {
        if let Some(j) = self.joint_named(name, "motor") {
            j.motor = Some(MotorSpec {
                axis: None,
                limit: limit.into(),
            });
        }
        self
    }

    /// Puts a spring on joint `name`.
    pub fn spring(mut self, name: &str, spring: SpringSpec) -> Self {
        if let Some(j) = self.joint_named(name, "spring") {
            j.spring = Some(spring);
        }
        self
    }

    /// Gives joint `name` a coordinate that moves the parts beyond it.
    pub fn angle(mut self, name: &str, angle: impl Into<ExprSrc>) -> Self {
        if let Some(j) = self.joint_named(name, "angle") {
            j.angle = Some(angle.into());
        }
        self
    }

    /// Adds a wheel-ground contact.
    pub fn contact(
        mut self,
        name: &str,
        wheel: &str,
        radius: impl Into<ExprSrc>,
        angle: impl Into<ExprSrc>,
        lateral: bool,
    ) -> Self {
        self.spec.contacts.push(ContactSpec {
            name: name.into(),
            wheel: wheel.into(),
            radius: radius.into(),
            angle: angle.into(),
            lateral,
            center: None,
            axis: None,
            rolling: None,
            doc: String::new(),
        });
        self
    }

    /// Declares the independent angles of a group of kinematic loops (the `loops` section).
    pub fn loop_independent(mut self, name: &str, independent: &[&str]) -> Self {
        self.spec.loops.push(crate::schema::LoopSpec {
            name: name.into(),
            independent: independent.iter().map(|s| s.to_string()).collect(),
            doc: String::new(),
        });
        self
    }

    /// Adds a named state.
    pub fn scenario(mut self, name: &str, values: &[(&str, f64)]) -> Self {
        let mut m = crate::schema::NamedMap::default();
        for (k, v) in values {
            m.insert(k, *v);
        }
        self.spec.states.insert(name, m);
        self
    }

    /// The schema built so far.
    pub fn spec(&self) -> &ModelFile {
        &self.spec
    }

    /// Validates the model. A call that named a joint that does not exist (for example
    /// `.motor("axel", 2.0)`) is reported here, before the model itself is checked.
    pub fn build(self) -> Result<Model, ModelError> {
        if let Some(message) = self.error {
            return Err(ModelError::Invalid {
                kind: InvalidKind::Builder,
                location: None,
                message,
                help: Some(
                    "add the joint with `.joint(..)` before naming it, or fix the name".into(),
                ),
                src: None,
                span: None,
            });
        }
        crate::from_spec(&self.spec)
    }
}
