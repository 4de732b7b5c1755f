//! Python bindings of quasistatic (PyO3): the extension module `quasistatic._native`, wrapped
//! by the pure-Python package `quasistatic` (`python/quasistatic`), which adds the tables
//! (pandas when installed) and the Dask sweeps.
//!
//! Every call that computes releases the GIL; batches run on rayon's pool. Errors become
//! Python exceptions (`quasistatic.ModelError` and siblings of `quasistatic.QuasistaticError`)
//! carrying the located message and, as attributes, the file, line, column and hint.
//!
//! The Python classes, their methods and the module's registration here; the conversions at
//! the boundary (errors, chain, terrain and strategy arguments) in `convert.rs`, the design
//! sweeps in `sweeps.rs`.

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use quasistatic::capability::{ClimbSettings, Obstacle};
use quasistatic::model::State;
use quasistatic::optimize::ChainReport;
use quasistatic::placement::{NamedChain, Path, Station, TraverseReport};
use std::sync::Arc;

pyo3::create_exception!(
    quasistatic,
    QuasistaticError,
    PyException,
    "Any error of quasistatic; `file`, `line`, `column` and `hint` say where and how to fix it (None when unknown)."
);
pyo3::create_exception!(
    quasistatic,
    ModelError,
    QuasistaticError,
    "A model file, parameter override or state that is wrong."
);
pyo3::create_exception!(
    quasistatic,
    TerrainError,
    QuasistaticError,
    "A terrain file or shorthand that is wrong."
);
pyo3::create_exception!(
    quasistatic,
    ChainError,
    QuasistaticError,
    "An optimiser chain (file or name) that is wrong, or an optimisation that cannot run."
);
pyo3::create_exception!(
    quasistatic,
    PlacementError,
    QuasistaticError,
    "A rover that cannot be placed on a terrain, or a capability analysis that cannot run."
);

mod convert;
mod import;
mod sweeps;

use convert::{OrRaise, argument, chain_of, status_name, strategies_of, terrain_of, with_measure};

/// A state of a model: one value per state variable, kinematic loops closed.
#[pyclass(frozen, module = "quasistatic", name = "State")]
#[derive(Clone)]
struct PyState {
    inner: State,
    name: Option<String>,
}

#[pymethods]
impl PyState {
    /// The named state it started from (None for the model's defaults).
    #[getter]
    fn name(&self) -> Option<String> {
        self.name.clone()
    }

    /// The values by variable name, in the model's order.
    #[getter]
    fn values<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, v) in self.inner.names().iter().zip(&self.inner.values) {
            d.set_item(n, v)?;
        }
        Ok(d)
    }

    fn __getitem__(&self, name: &str) -> PyResult<f64> {
        self.inner
            .names()
            .iter()
            .position(|n| n == name)
            .map(|i| self.inner.values[i])
            .ok_or_else(|| {
                pyo3::exceptions::PyKeyError::new_err(format!("no state variable `{name}`"))
            })
    }

    fn __len__(&self) -> usize {
        self.inner.values.len()
    }

    fn __repr__(&self) -> String {
        let values: Vec<String> = self
            .inner
            .names()
            .iter()
            .zip(&self.inner.values)
            .filter(|(_, v)| **v != 0.0)
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        format!(
            "State({}{})",
            self.name
                .as_ref()
                .map(|n| format!("{n:?}, "))
                .unwrap_or_default(),
            values.join(", ")
        )
    }
}

/// The optimum of a chain at a state (see `Pipeline.optimize`).
#[pyclass(frozen, module = "quasistatic", name = "OptimizeResult")]
struct PyOptimizeResult {
    report: ChainReport,
}

#[pymethods]
impl PyOptimizeResult {
    /// `solved`, `infeasible`, `failed` or `not_converged`.
    #[getter]
    fn status(&self) -> String {
        status_name(self.report.status)
    }

    /// The slip measure at the optimum, `max_i |T_i|/N_i` (or the cone ratio); None unless
    /// solved.
    #[getter]
    fn max_ratio(&self) -> Option<f64> {
        self.report.solution_ratio()
    }

    /// Torque per motor joint (N m), of the reported point.
    #[getter]
    fn torques<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (j, t) in &self.report.torques {
            d.set_item(j, t)?;
        }
        Ok(d)
    }

    /// Forces per wheel part: `contact`, `normal`, `tangential`, `ratio`, and `lateral`,
    /// `cone_ratio`, `rolling_coefficient` where they apply (as the command line's JSON).
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for w in &self.report.contacts {
            let c = PyDict::new(py);
            c.set_item("contact", &w.contact)?;
            c.set_item("normal", w.normal)?;
            c.set_item("tangential", w.tangential)?;
            c.set_item("ratio", w.ratio)?;
            if let Some(l) = w.lateral {
                c.set_item("lateral", l)?;
            }
            if let Some(r) = w.cone_ratio {
                c.set_item("cone_ratio", r)?;
            }
            if let Some(r) = w.rolling_coefficient {
                c.set_item("rolling_coefficient", r)?;
            }
            d.set_item(&w.wheel, c)?;
        }
        Ok(d)
    }

    /// The stage trace: per stage `name`, `status`, `objective`, `iterations`, `micros`.
    #[getter]
    fn stages<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.report.stages)?)
    }

    /// The bounds on the optimum (`lower`, `upper`, `certified`, `note`), when computed.
    #[getter]
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.report.reference)?)
    }

    /// Which point the numbers describe: `solution`, `least_violation` or `best_invalid`.
    #[getter]
    fn point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.report.point)?)
    }

    /// The re-check of a solution against the full model, when there is one.
    #[getter]
    fn verification<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.report.verification)?)
    }

    /// Why it is infeasible or failed, when it is.
    #[getter]
    fn infeasibility<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, &self.report.infeasibility)?)
    }

    /// The library's warnings about this run.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.report.warnings.clone()
    }

    /// The unknowns of interest `U` of the reported point, in the reduced system's order.
    #[getter]
    fn unknowns(&self) -> Vec<f64> {
        self.report.unknowns.clone()
    }

    fn __repr__(&self) -> String {
        match self.report.solution_ratio() {
            Some(r) => format!("OptimizeResult(status='solved', max_ratio={r})"),
            None => format!(
                "OptimizeResult(status='{}')",
                status_name(self.report.status)
            ),
        }
    }
}

/// A model and its once-per-model structure; every method takes a `State`.
#[pyclass(frozen, module = "quasistatic", name = "Pipeline")]
struct PyPipeline {
    inner: Arc<quasistatic::Pipeline>,
}

fn overrides(params: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, f64)>> {
    let Some(d) = params else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| Ok((k.extract::<String>()?, v.extract::<f64>()?)))
        .collect()
}

/// A `UserWarning` per driven wheel without a contact, as the command line warns.
fn warn_wheels_without_contact(py: Python<'_>, model: &quasistatic::model::Model) -> PyResult<()> {
    for (part, joint) in model.wheels_without_contact() {
        let message = std::ffi::CString::new(format!(
            "part `{}` is driven by `{}` but has no contact: a wheel that touches nothing spins freely and the rover loses that support; add a contact for it under `contacts`",
            model.part(part).name,
            model.joint(joint).name
        ))
        .unwrap_or_default();
        let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
        PyErr::warn(py, &category, &message, 1)?;
    }
    Ok(())
}

#[pymethods]
impl PyPipeline {
    /// Loads a model file, with parameters overridden by `params` (a design variant).
    #[staticmethod]
    #[pyo3(signature = (path, params = None))]
    fn load(
        py: Python<'_>,
        path: std::path::PathBuf,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let params = overrides(params)?;
        let p = py
            .detach(|| quasistatic::Pipeline::load_with(&path, &params))
            .or_raise(py)?;
        warn_wheels_without_contact(py, p.model())?;
        Ok(PyPipeline { inner: Arc::new(p) })
    }

    /// Parses a model given as text; `file` names it in errors.
    #[staticmethod]
    #[pyo3(signature = (text, params = None, file = "<string>"))]
    fn from_str(
        py: Python<'_>,
        text: &str,
        params: Option<&Bound<'_, PyDict>>,
        file: &str,
    ) -> PyResult<Self> {
        let params = overrides(params)?;
        let model = py
            .detach(|| quasistatic::model::load_str_with(text, file, &params))
            .or_raise(py)?;
        warn_wheels_without_contact(py, &model)?;
        Ok(PyPipeline {
            inner: Arc::new(quasistatic::Pipeline::new(model)),
        })
    }

    /// The model's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.model().name().to_string()
    }

    /// The model's named states.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.inner
            .model()
            .scenarios()
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// The model's state variables.
    #[getter]
    fn variables(&self) -> Vec<String> {
        self.inner.model().default_state().names().to_vec()
    }

    /// A state: the named one (or the defaults), then `set` (variable -> value), with the
    /// kinematic loops closed.
    #[pyo3(signature = (name = None, set = None))]
    fn state(
        &self,
        py: Python<'_>,
        name: Option<&str>,
        set: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<PyState> {
        let model = self.inner.model();
        let assignments = overrides(set)?;
        let mut state = model.state(name).or_raise(py)?;
        for (var, value) in &assignments {
            model.set(&mut state, var, *value).or_raise(py)?;
        }
        model.close(&mut state).or_raise(py)?;
        Ok(PyState {
            inner: state,
            name: name.map(str::to_string),
        })
    }

    /// The mobility analysis at a state: `grubler` (the paper's count) and `rank` (mobility,
    /// hyperstatism, ...), as the command line's JSON.
    fn mobility<'py>(&self, py: Python<'py>, state: &PyState) -> PyResult<Bound<'py, PyAny>> {
        let r = py
            .detach(|| self.inner.mobility(&state.inner))
            .or_raise(py)?;
        Ok(pythonize::pythonize(py, &r)?)
    }

    /// The reduced system `M U = R` at a state, as the command line's JSON but with `M`
    /// (rows x cols) and `R` as NumPy arrays.
    fn reduce<'py>(&self, py: Python<'py>, state: &PyState) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.inner;
        let unknowns = &p.plan().equations().unknowns()[..p.plan().interest()];
        let (reduced, space) = py
            .detach(|| -> Result<_, quasistatic::Error> {
                let reduced = p.reduce(&state.inner)?;
                let space = reduced
                    .solution_space(unknowns)
                    .map_err(quasistatic::Error::from)?;
                Ok((reduced, space))
            })
            .or_raise(py)?;
        let numpy = py.import("numpy")?;
        let m = numpy
            .call_method1("array", (reduced.m(),))?
            .call_method1("reshape", ((reduced.rows(), reduced.cols()),))?;
        let r = numpy.call_method1("array", (reduced.r().to_vec(),))?;
        let names: Vec<&str> = unknowns.iter().map(|u| u.name.as_str()).collect();
        let d = PyDict::new(py);
        d.set_item("model", p.model().name())?;
        d.set_item("rows", reduced.rows())?;
        d.set_item("cols", reduced.cols())?;
        d.set_item("rank", space.rank)?;
        d.set_item("solution_dim", space.dimension)?;
        d.set_item("consistent", space.consistent)?;
        let list = PyList::empty(py);
        for u in unknowns {
            let e = PyDict::new(py);
            e.set_item("name", &u.name)?;
            e.set_item("part", &u.part)?;
            e.set_item("joint", &u.joint)?;
            e.set_item("kind", pythonize::pythonize(py, &u.kind)?)?;
            list.append(e)?;
        }
        d.set_item("unknowns", list)?;
        d.set_item("M", m)?;
        d.set_item("R", r)?;
        let free: Vec<&str> = space.free.iter().map(|&f| names[f]).collect();
        d.set_item("free", free)?;
        let affine = PyDict::new(py);
        for (u, a) in unknowns.iter().zip(&space.affine) {
            let coefs = PyDict::new(py);
            for (&f, &v) in space.free.iter().zip(&a.coefficients) {
                coefs.set_item(names[f], v)?;
            }
            let e = PyDict::new(py);
            e.set_item("offset", a.offset)?;
            e.set_item("coefficients", coefs)?;
            affine.set_item(&u.name, e)?;
        }
        d.set_item("affine", affine)?;
        Ok(d)
    }

    /// Optimal wheel torques at a state with `chain` (`"paper"`, `"exact"`,
    /// `"equal_torques"` or a chain file) and the slip `measure` (`"paper"` or `"cone"`;
    /// default: the chain's).
    #[pyo3(signature = (state, chain = "paper", measure = None))]
    fn optimize(
        &self,
        py: Python<'_>,
        state: &PyState,
        chain: &str,
        measure: Option<&str>,
    ) -> PyResult<PyOptimizeResult> {
        let chain = with_measure(chain_of(py, chain, None)?, measure)?;
        let report = py
            .detach(|| self.inner.optimize(&state.inner, &chain))
            .or_raise(py)?;
        Ok(PyOptimizeResult { report })
    }

    /// Median microseconds per state of the reduction and of `chain` on one core, `repeat`
    /// runs each (the GIL released), as `quasistatic bench` measures them: a dict with
    /// `reduce_us`, `optimize_us`, `repeat`, `status` and `max_ratio` (None unless solved).
    /// The chain runs without the certified reference beside it.
    #[pyo3(signature = (state, chain = "paper", repeat = 1000, measure = None))]
    fn bench<'py>(
        &self,
        py: Python<'py>,
        state: &PyState,
        chain: &str,
        repeat: usize,
        measure: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut chain = with_measure(chain_of(py, chain, None)?, measure)?;
        chain.settings.reference = false;
        let b = py
            .detach(|| self.inner.bench(&state.inner, &chain, repeat))
            .or_raise(py)?;
        let d = PyDict::new(py);
        d.set_item("reduce_us", b.reduce_us)?;
        d.set_item("optimize_us", b.optimize_us)?;
        d.set_item("repeat", b.repeat)?;
        d.set_item("status", status_name(b.report.status))?;
        d.set_item("max_ratio", b.report.solution_ratio())?;
        Ok(d)
    }

    /// `optimize` over many states in parallel (the GIL released): on every core, or on
    /// `threads` threads; results keep the input order. The first state that cannot be
    /// optimised raises.
    #[pyo3(signature = (states, chain = "paper", measure = None, threads = None))]
    fn optimize_batch(
        &self,
        py: Python<'_>,
        states: Vec<PyRef<'_, PyState>>,
        chain: &str,
        measure: Option<&str>,
        threads: Option<usize>,
    ) -> PyResult<Vec<PyOptimizeResult>> {
        let chain = with_measure(chain_of(py, chain, None)?, measure)?;
        let parallelism = parallelism_of(threads)?;
        // Borrowed, not copied: the Python objects stay alive for the call.
        let states: Vec<&State> = states.iter().map(|s| &s.inner).collect();
        let reports = py.detach(|| self.inner.optimize_batch(&states, &chain, &parallelism));
        reports
            .into_iter()
            .map(|r| r.map(|report| PyOptimizeResult { report }).or_raise(py))
            .collect()
    }

    /// The rover placed on `terrain` (a shorthand such as `"step:at=0.5,height=0.1"` or a
    /// terrain file) with its root at station `at`: the position report as the command
    /// line's `place --json` (dict).
    #[pyo3(signature = (terrain, at = 0.0, y = 0.0, heading = 0.0, chains = vec!["equal_torques".to_string(), "paper".to_string(), "exact".to_string()]))]
    fn place<'py>(
        &self,
        py: Python<'py>,
        terrain: &str,
        at: f64,
        y: f64,
        heading: f64,
        chains: Vec<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let path = path_of(at, at, 1.0, y, heading)?;
        let report = self.travel(py, terrain, &path, &chains)?;
        match report.positions.first() {
            Some(p) => Ok(pythonize::pythonize(py, p)?),
            None => Err(PlacementError::new_err("no position was placed")),
        }
    }

    /// The MJCF text (a MuJoCo model) of the rover in its pose, with the torques of `chain`
    /// as the controls of the keyframe `qs_pose` and the wheels' friction `mu`: placed on
    /// `terrain` at station `at` (as `place`), or without a terrain `state` (default: the
    /// model's defaults) on the plane through its contact points, as `quasistatic export`.
    /// With `climbing`, where a wheel is in a step's corner, the torques that climb it (the
    /// ground contact released) instead of those that hold the rover still on both points.
    #[pyo3(signature = (state = None, terrain = None, at = 0.0, y = 0.0, heading = 0.0, chain = "exact", mu = 1.0, climbing = false))]
    #[allow(clippy::too_many_arguments)]
    fn to_mjcf(
        &self,
        py: Python<'_>,
        state: Option<&PyState>,
        terrain: Option<&str>,
        at: f64,
        y: f64,
        heading: f64,
        chain: &str,
        mu: f64,
        climbing: bool,
    ) -> PyResult<String> {
        // On a terrain the chain runs as `place` runs it (the built-in exact chain as the
        // reference), without one as `optimize` runs it, as given.
        let spec = match terrain {
            Some(_) => strategies_of(py, &[(chain.to_string(), None)])?,
            None => vec![NamedChain::new(chain, chain_of(py, chain, None)?)],
        };
        let terrain = terrain.map(|t| terrain_of(py, t, None)).transpose()?;
        if let Some(v) = [at, y, heading, mu].into_iter().find(|v| !v.is_finite()) {
            return Err(argument(
                format!("a station coordinate or mu is {v}"),
                "give finite numbers",
            ));
        }
        let defaults;
        let state = match state {
            Some(s) => &s.inner,
            None => {
                defaults = self.inner.state(None, &[]).or_raise(py)?;
                &defaults
            }
        };
        let station = Station { x: at, y, heading };
        let export = quasistatic::MjcfExport {
            state,
            terrain: terrain.as_ref().map(|t| (t, station)),
            chain: &spec[0],
            mu,
            climbing,
        };
        py.detach(|| self.inner.to_mjcf(&export)).or_raise(py)
    }

    /// A traversal of `terrain` from `start` to `stop` every `step` metres (the positions
    /// just after contact events added): the columns of the command line's `traverse --csv`
    /// (`s`, `status`, `lifted`, `z`, `static_margin`, `force_angle`, the state variables,
    /// then `<chain>_status`, `<chain>_max_ratio`, `<chain>_load_spread`), and the summary.
    #[pyo3(signature = (terrain, start, stop, step, y = 0.0, heading = 0.0, chains = vec!["equal_torques".to_string(), "paper".to_string(), "exact".to_string()]))]
    #[allow(clippy::too_many_arguments)]
    fn traverse<'py>(
        &self,
        py: Python<'py>,
        terrain: &str,
        start: f64,
        stop: f64,
        step: f64,
        y: f64,
        heading: f64,
        chains: Vec<String>,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
        let path = path_of(start, stop, step, y, heading)?;
        let report = self.travel(py, terrain, &path, &chains)?;
        let columns = traverse_columns(py, &report)?;
        Ok((columns, pythonize::pythonize(py, &report.summary)?))
    }

    /// The climbing envelope over a step (or `stairs` of `count` steps every `run` metres):
    /// one row per height and strategy (`height`, `h_over_r`, `strategy`, `required_mu`,
    /// `failure`, as `climb --csv`), and `h_max` (mu -> strategy -> largest height).
    #[pyo3(signature = (obstacle = "step", heights = "0.5r:4r:0.5r", mus = vec![0.5, 0.8, 1.0], chains = vec!["equal_torques".to_string(), "paper".to_string(), "exact".to_string()], spacing = None, refine = 4, run = 0.3, count = 3))]
    #[allow(clippy::too_many_arguments)]
    fn climb<'py>(
        &self,
        py: Python<'py>,
        obstacle: &str,
        heights: &str,
        mus: Vec<f64>,
        chains: Vec<String>,
        spacing: Option<f64>,
        refine: usize,
        run: f64,
        count: u64,
    ) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
        let p = &self.inner;
        let obstacle = match obstacle {
            "step" => Obstacle::Step,
            "stairs" if run.is_finite() && run > 0.0 && count > 0 => {
                Obstacle::Stairs { run, count }
            }
            "stairs" => {
                return Err(argument(
                    "stairs need a positive run and count".into(),
                    "for example run=0.3, count=3",
                ));
            }
            other => {
                return Err(argument(
                    format!("unknown obstacle `{other}`"),
                    "give \"step\" or \"stairs\"",
                ));
            }
        };
        if let Some(mu) = mus.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
            return Err(argument(
                format!("the friction coefficient {mu} is not positive"),
                "give positive numbers",
            ));
        }
        let heights: quasistatic::capability::Heights = heights.parse().or_raise(py)?;
        let settings = ClimbSettings {
            obstacle,
            heights,
            mus,
            spacing,
            refine: refine.min(30),
        };
        let specs: Vec<(String, Option<String>)> =
            chains.iter().map(|c| (c.clone(), None)).collect();
        let chains = strategies_of(py, &specs)?;
        let report = py.detach(|| p.climb(&chains, &settings)).or_raise(py)?;
        let d = PyDict::new(py);
        let mut height = Vec::new();
        let mut h_over_r = Vec::new();
        let mut strategy = Vec::new();
        let mut required = Vec::new();
        let mut failure = Vec::new();
        for h in &report.heights {
            for NamedChain { name, .. } in &chains {
                height.push(h.height);
                h_over_r.push(h.h_over_r);
                strategy.push(name.clone());
                required.push(
                    h.required_mu
                        .get(name.as_str())
                        .copied()
                        .flatten()
                        .unwrap_or(f64::NAN),
                );
                failure.push(h.failure.get(name.as_str()).cloned().flatten());
            }
        }
        d.set_item("height", height)?;
        d.set_item("h_over_r", h_over_r)?;
        d.set_item("strategy", strategy)?;
        d.set_item("required_mu", required)?;
        d.set_item("failure", failure)?;
        Ok((d, pythonize::pythonize(py, &report.h_max)?))
    }
}

impl PyPipeline {
    /// The traversal of `path` on `terrain` with the chains named `chains`, as the command
    /// line runs it (`Pipeline::traverse`).
    fn travel(
        &self,
        py: Python<'_>,
        terrain: &str,
        path: &Path,
        chains: &[String],
    ) -> PyResult<TraverseReport> {
        let terrain = terrain_of(py, terrain, None)?;
        let specs: Vec<(String, Option<String>)> =
            chains.iter().map(|c| (c.clone(), None)).collect();
        let chains = strategies_of(py, &specs)?;
        py.detach(|| {
            self.inner
                .traverse(&terrain, path, &chains, &Default::default())
        })
        .or_raise(py)
    }
}

/// A path from `from` to `to` every `step` at `y` and `heading`, checked by the library.
fn path_of(from: f64, to: f64, step: f64, y: f64, heading: f64) -> PyResult<Path> {
    Path::new(from, to, step)
        .and_then(|p| p.with_y(y))
        .and_then(|p| p.with_heading(heading))
        .map_err(|e| argument(e.to_string(), e.help()))
}

/// The columns of the command line's traverse table.
fn traverse_columns<'py>(py: Python<'py>, r: &TraverseReport) -> PyResult<Bound<'py, PyDict>> {
    let vars = r.state_names();
    let chains = r.chain_names();
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let d = PyDict::new(py);
    let ps = &r.positions;
    d.set_item("s", ps.iter().map(|p| p.s).collect::<Vec<_>>())?;
    d.set_item(
        "status",
        ps.iter().map(|p| p.status.as_str()).collect::<Vec<_>>(),
    )?;
    d.set_item(
        "lifted",
        ps.iter().map(|p| p.lifted.join(" ")).collect::<Vec<_>>(),
    )?;
    d.set_item("z", ps.iter().map(|p| nan(p.z)).collect::<Vec<_>>())?;
    d.set_item(
        "static_margin",
        ps.iter()
            .map(|p| nan(p.stability.as_ref().map(|s| s.static_margin)))
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "force_angle",
        ps.iter()
            .map(|p| nan(p.stability.as_ref().map(|s| s.force_angle)))
            .collect::<Vec<_>>(),
    )?;
    for v in &vars {
        d.set_item(
            v,
            ps.iter()
                .map(|p| nan(p.state.get(v).copied()))
                .collect::<Vec<_>>(),
        )?;
    }
    for c in &chains {
        d.set_item(
            format!("{c}_status"),
            ps.iter()
                .map(|p| p.strategy(c).map_or("", |s| s.status.as_str()))
                .collect::<Vec<_>>(),
        )?;
        // The numeric columns of a chain, read from its report without copying it.
        type Figure = fn(&quasistatic::placement::StrategyReport) -> Option<f64>;
        let figures: [(&str, Figure); 4] = [
            ("max_ratio", |s| s.max_ratio),
            ("required_mu", |s| s.required_mu),
            ("climb_mu", |s| s.passing_mu()),
            ("load_spread", |s| s.load_spread),
        ];
        for (column, figure) in figures {
            d.set_item(
                format!("{c}_{column}"),
                ps.iter()
                    .map(|p| nan(p.strategy(c).and_then(figure)))
                    .collect::<Vec<_>>(),
            )?;
        }
    }
    Ok(d)
}

/// The extension module.
#[pymodule]
#[pyo3(name = "_native")]
fn quasistatic_native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyPipeline>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PyOptimizeResult>()?;
    m.add_function(wrap_pyfunction!(sweeps::evaluate_designs, m)?)?;
    m.add_function(wrap_pyfunction!(import::import_model, m)?)?;
    m.add("QuasistaticError", py.get_type::<QuasistaticError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("TerrainError", py.get_type::<TerrainError>())?;
    m.add("ChainError", py.get_type::<ChainError>())?;
    m.add("PlacementError", py.get_type::<PlacementError>())?;
    Ok(())
}

/// The threads of a batch: every core (`None`), or `threads` of them.
fn parallelism_of(threads: Option<usize>) -> PyResult<quasistatic::Parallelism> {
    match threads {
        None => Ok(quasistatic::Parallelism::Global),
        Some(0) => Err(pyo3::exceptions::PyValueError::new_err(
            "threads is 0: give at least 1, or None for every core",
        )),
        Some(1) => Ok(quasistatic::Parallelism::Sequential),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| quasistatic::Parallelism::Pool(std::sync::Arc::new(pool)))
            .map_err(|e| {
                pyo3::exceptions::PyRuntimeError::new_err(format!(
                    "cannot start a pool of {n} threads: {e}"
                ))
            }),
    }
}
