//! Optimiser chains: stages with a branch rule, as data (RON) or built in code.

use crate::problem::SlipMeasure;
use crate::stages::{
    EqualTorques, EqualTorquesSettings, Exact, ExactSettings, FixedPoint, FixedPointSettings,
    Gradient, GradientSettings, MinTorque, MinTorqueSettings, SettingError, Simplex,
    SimplexSettings, SlipMargin, SlipMarginSettings, Stage, StageError, StageSettings,
};
use quasistatic_statics::StaticsError;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Errors of the optimisation stage (bad chains and settings, unusable states); infeasibility is
/// a result, not an error.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[non_exhaustive]
pub enum OptimizeError {
    /// A chain file could not be parsed, or names a setting that is not valid: located by the
    /// RON parser's span (or the offending stage's or setting's), with an excerpt of the file
    /// (as model errors are).
    #[error("{file}:{line}:{column}: {message}")]
    ChainFile {
        /// File.
        file: String,
        /// Line.
        line: usize,
        /// Column.
        column: usize,
        /// What is wrong.
        message: String,
        /// The excerpt of the file around the error.
        #[source_code]
        src: Option<miette::NamedSource<String>>,
        /// Where in the excerpt.
        #[label("here")]
        span: Option<miette::SourceSpan>,
    },
    /// A chain file could not be read (missing, not a regular file, too large, not UTF-8).
    #[error("cannot read chain file {file}: {source}")]
    ChainRead {
        /// File.
        file: String,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// Invalid settings: of a stage (named), or of the chain.
    #[error("invalid optimiser settings: {}{source}", stage.map(|s| format!("stage {s}: ")).unwrap_or_default())]
    Settings {
        /// The stage whose settings are wrong, or none for the chain's own.
        stage: Option<&'static str>,
        /// What is wrong.
        #[source]
        source: SettingError,
    },
    /// A stage refused its settings.
    #[error(transparent)]
    Stage(#[from] StageError),
    /// The state or the reduction failed.
    #[error(transparent)]
    Statics(#[from] StaticsError),
    /// The model has no motor to optimise.
    #[error("model `{0}` has no motors: there are no torques to optimise")]
    NoMotors(String),
}

/// Largest chain file read, in bytes (1 MiB: a chain is a few lines).
pub const MAX_CHAIN_FILE_BYTES: u64 = 1 << 20;

/// When a step runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum Condition {
    /// Always.
    #[default]
    Always,
    /// When the current point satisfies the constraints.
    IfValid,
    /// When no valid point is known yet.
    IfInvalid,
}

/// A built-in stage with its settings, as written in a chain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub enum StageSpec {
    /// Equal torques.
    EqualTorques(#[serde(default)] EqualTorquesSettings),
    /// Fixed point (Fig. 8).
    FixedPoint(#[serde(default)] FixedPointSettings),
    /// Simplex (maximise the sum of normal forces).
    Simplex(#[serde(default)] SimplexSettings),
    /// Gradient descent.
    Gradient(#[serde(default)] GradientSettings),
    /// Certified global optimum.
    Exact(#[serde(default)] ExactSettings),
    /// Minimum total torque under a slip bound.
    MinTorque(#[serde(default)] MinTorqueSettings),
    /// Largest slip margin for a known friction coefficient.
    SlipMargin(#[serde(default)] SlipMarginSettings),
}

impl StageSpec {
    /// The stage's name as written in chain files (`FixedPoint`).
    pub fn variant_name(&self) -> &'static str {
        match self {
            StageSpec::EqualTorques(_) => "EqualTorques",
            StageSpec::FixedPoint(_) => "FixedPoint",
            StageSpec::Simplex(_) => "Simplex",
            StageSpec::Gradient(_) => "Gradient",
            StageSpec::Exact(_) => "Exact",
            StageSpec::MinTorque(_) => "MinTorque",
            StageSpec::SlipMargin(_) => "SlipMargin",
        }
    }

    /// The stage's settings.
    pub fn settings(&self) -> &dyn StageSettings {
        match self {
            StageSpec::EqualTorques(s) => s,
            StageSpec::FixedPoint(s) => s,
            StageSpec::Simplex(s) => s,
            StageSpec::Gradient(s) => s,
            StageSpec::Exact(s) => s,
            StageSpec::MinTorque(s) => s,
            StageSpec::SlipMargin(s) => s,
        }
    }

    /// Checks the stage's settings.
    pub fn validate(&self) -> Result<(), OptimizeError> {
        self.settings()
            .validate()
            .map_err(|source| OptimizeError::Settings {
                stage: Some(self.variant_name()),
                source,
            })
    }

    fn build(&self) -> Arc<dyn Stage> {
        match self {
            StageSpec::EqualTorques(s) => Arc::new(EqualTorques(s.clone())),
            StageSpec::FixedPoint(s) => Arc::new(FixedPoint(s.clone())),
            StageSpec::Simplex(s) => Arc::new(Simplex(s.clone())),
            StageSpec::Gradient(s) => Arc::new(Gradient(s.clone())),
            StageSpec::Exact(s) => Arc::new(Exact(s.clone())),
            StageSpec::MinTorque(s) => Arc::new(MinTorque(s.clone())),
            StageSpec::SlipMargin(s) => Arc::new(SlipMargin(s.clone())),
        }
    }
}

/// One step of a chain file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// The stage.
    pub stage: StageSpec,
    /// When it runs.
    #[serde(default)]
    pub when: Condition,
}

/// Rolling-resistance iteration settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct RollingSettings {
    /// Largest number of re-linearisations of the Hertz-Foeppl torque (default 30); a run that
    /// reaches it unconverged is reported as not converged, never as solved.
    pub iterations: usize,
    /// Converged when the normal forces of the solution differ from those the linearisation
    /// was made at by less than this, relative to the largest normal force (default 1e-6).
    pub tolerance: f64,
}

impl Default for RollingSettings {
    fn default() -> Self {
        RollingSettings {
            iterations: 30,
            tolerance: 1e-6,
        }
    }
}

/// Settings shared by a chain's stages.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ChainSettings {
    /// Smallest admissible normal force, N (default 0.01).
    pub n_min: f64,
    /// The slip measure.
    pub measure: SlipMeasure,
    /// Also compute the certified optimum as the reference of the report (default true).
    pub reference: bool,
    /// Rolling resistance iteration.
    pub rolling: RollingSettings,
}

impl Default for ChainSettings {
    fn default() -> Self {
        ChainSettings {
            n_min: 0.01,
            measure: SlipMeasure::Traction,
            reference: true,
            rolling: RollingSettings::default(),
        }
    }
}

impl ChainSettings {
    /// Checks the settings.
    pub fn validate(&self) -> Result<(), OptimizeError> {
        let chain = |source| OptimizeError::Settings {
            stage: None,
            source,
        };
        SettingError::check(
            self.n_min > 0.0 && self.n_min.is_finite(),
            "n_min",
            self.n_min,
            "a positive number of newtons",
        )
        .map_err(chain)?;
        SettingError::at_least_one("rolling.iterations", self.rolling.iterations).map_err(chain)?;
        SettingError::positive("rolling.tolerance", self.rolling.tolerance).map_err(chain)
    }
}

/// A chain as written in a RON file.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, rename = "Chain")]
pub struct ChainSpec {
    /// Steps in order.
    pub stages: Vec<StepSpec>,
    /// Shared settings.
    #[serde(default)]
    pub settings: ChainSettings,
}

/// One step of a runnable chain.
#[derive(Clone)]
pub(crate) struct Step {
    pub(crate) stage: Arc<dyn Stage>,
    pub(crate) when: Condition,
    /// True for the built-in exact stage: only its certificate becomes the chain's reference.
    pub(crate) certifies: bool,
}

/// A runnable chain: stages with their conditions, and the shared settings.
///
/// ```
/// use quasistatic_optimize::{Chain, ChainSpec, Condition, StageSpec, StepSpec};
/// // The paper's chain, then the certified optimum as a last stage.
/// let mut spec = ChainSpec::paper();
/// spec.stages.push(StepSpec { stage: StageSpec::Exact(Default::default()), when: Condition::Always });
/// let chain = Chain::from_spec(&spec)?;
/// assert_eq!(chain.stage_names(), ["equal_torques", "fixed_point", "simplex", "gradient", "exact"]);
/// # Ok::<(), quasistatic_optimize::OptimizeError>(())
/// ```
#[derive(Clone)]
pub struct Chain {
    steps: Vec<Step>,
    /// Settings.
    pub settings: ChainSettings,
}

impl std::fmt::Debug for Chain {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self
            .steps
            .iter()
            .map(|s| format!("{}({:?})", s.stage.name(), s.when))
            .collect();
        f.debug_struct("Chain")
            .field("steps", &names)
            .field("settings", &self.settings)
            .finish()
    }
}

impl Chain {
    /// The paper's chain (Fig. 7): equal torques; if valid, fixed point; else simplex; then
    /// gradient.
    pub fn paper() -> Chain {
        Chain::build(&ChainSpec::paper())
    }

    /// Only the certified global optimum.
    pub fn exact() -> Chain {
        Chain::single(StageSpec::Exact(ExactSettings::default()))
    }

    /// The equal-torque stage alone (the paper's first check, as a strategy of its own).
    pub fn equal_torques() -> Chain {
        Chain::single(StageSpec::EqualTorques(Default::default()))
    }

    /// One built-in stage with its default settings, always run.
    fn single(stage: StageSpec) -> Chain {
        Chain::build(&ChainSpec {
            stages: vec![StepSpec {
                stage,
                when: Condition::Always,
            }],
            settings: ChainSettings::default(),
        })
    }

    /// The built-in chain called `name`: `exact`, `paper` or `equal_torques`; `None` for any
    /// other name (a chain file, for the caller to read).
    pub fn builtin(name: &str) -> Option<Chain> {
        match name {
            "exact" => Some(Chain::exact()),
            "paper" => Some(Chain::paper()),
            "equal_torques" => Some(Chain::equal_torques()),
            _ => None,
        }
    }

    /// A chain that runs `stages` one after the other, each always, with default settings.
    pub fn of(stages: Vec<StageSpec>) -> Result<Chain, OptimizeError> {
        Chain::from_spec(&ChainSpec {
            stages: stages
                .into_iter()
                .map(|stage| StepSpec {
                    stage,
                    when: Condition::Always,
                })
                .collect(),
            settings: ChainSettings::default(),
        })
    }

    /// Builds a chain from its file form, checking the settings of the chain and of every stage.
    pub fn from_spec(spec: &ChainSpec) -> Result<Chain, OptimizeError> {
        spec.settings.validate()?;
        for step in &spec.stages {
            step.stage.validate()?;
        }
        Ok(Chain::build(spec))
    }

    fn build(spec: &ChainSpec) -> Chain {
        Chain {
            steps: spec
                .stages
                .iter()
                .map(|s| Step {
                    stage: s.stage.build(),
                    when: s.when,
                    certifies: matches!(s.stage, StageSpec::Exact(_)),
                })
                .collect(),
            settings: spec.settings.clone(),
        }
    }

    /// Reads and parses a chain file: a regular file of at most [`MAX_CHAIN_FILE_BYTES`] of
    /// UTF-8 text (a device or a FIFO is refused before it is opened, a huge file before it is
    /// read), then [`Chain::from_ron`].
    pub fn load_file(path: impl AsRef<std::path::Path>) -> Result<Chain, OptimizeError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = quasistatic_files::read_text(path, "a chain file", MAX_CHAIN_FILE_BYTES)
            .map_err(|source| OptimizeError::ChainRead {
                file: file.clone(),
                source,
            })?;
        Chain::from_ron(&text, &file)
    }

    /// Parses a chain file (RON); `file` names it in errors, which carry the line and column of
    /// the offending stage or setting.
    pub fn from_ron(text: &str, file: &str) -> Result<Chain, OptimizeError> {
        let source = quasistatic_model::SourceFile {
            name: file.into(),
            text: text.into(),
        };
        let located = |offset: Option<usize>, message: String| {
            let offset = offset.unwrap_or(0);
            let at = source.location(offset, 1);
            let (line, column) = (at.line, at.column);
            let (src, span) = source.excerpt(offset, 1);
            OptimizeError::ChainFile {
                file: file.into(),
                line,
                column,
                message,
                src: Some(src),
                span: Some(span),
            }
        };
        let spec: ChainSpec = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
            .from_str(text)
            .map_err(|e| {
                let offset = source.offset_of(e.span.start.line, e.span.start.col);
                let (src, span) = source.excerpt(offset, 1);
                OptimizeError::ChainFile {
                    file: file.into(),
                    line: e.span.start.line,
                    column: e.span.start.col,
                    message: format!("{}; the stages are EqualTorques, FixedPoint, Simplex, Gradient, Exact, MinTorque, SlipMargin", e.code),
                    src: Some(src),
                    span: Some(span),
                }
            })?;
        if spec.stages.is_empty() {
            return Err(located(
                text.find("stages"),
                "the chain has no stages".into(),
            ));
        }
        if let Err(e) = spec.settings.validate() {
            return Err(located(text.find("settings"), e.to_string()));
        }
        for (k, step) in spec.stages.iter().enumerate() {
            if let Err(e) = step.stage.validate() {
                // The k-th stage is the m-th occurrence of its name.
                let name = step.stage.variant_name();
                let m = spec.stages[..k]
                    .iter()
                    .filter(|s| s.stage.variant_name() == name)
                    .count();
                let offset = text.match_indices(name).nth(m).map(|(i, _)| i);
                return Err(located(offset, e.to_string()));
            }
        }
        Ok(Chain::build(&spec))
    }

    /// Adds a stage of your own (see [`Stage`] for the contract).
    pub fn push(&mut self, stage: impl Stage + 'static, when: Condition) -> &mut Self {
        self.steps.push(Step {
            stage: Arc::new(stage),
            when,
            certifies: false,
        });
        self
    }

    /// The stages' names, in order.
    pub fn stage_names(&self) -> Vec<&str> {
        self.steps.iter().map(|s| s.stage.name()).collect()
    }

    pub(crate) fn steps(&self) -> &[Step] {
        &self.steps
    }
}

impl ChainSpec {
    /// The paper's chain in file form.
    pub fn paper() -> ChainSpec {
        ChainSpec {
            stages: vec![
                StepSpec {
                    stage: StageSpec::EqualTorques(Default::default()),
                    when: Condition::Always,
                },
                StepSpec {
                    stage: StageSpec::FixedPoint(Default::default()),
                    when: Condition::IfValid,
                },
                StepSpec {
                    stage: StageSpec::Simplex(Default::default()),
                    when: Condition::IfInvalid,
                },
                StepSpec {
                    stage: StageSpec::Gradient(Default::default()),
                    when: Condition::Always,
                },
            ],
            settings: ChainSettings::default(),
        }
    }
}
