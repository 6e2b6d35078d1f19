//! `Scenario`: a validated scenario (a `herd_sim::LoadedScenario`), loaded from a file or
//! text, changed with the dotted keys of batch sweeps, written back as resolved TOML.

use crate::errors::ScenarioError;
use crate::errors::scenario_error;
use herd_sim::keypath::KeyPath;
use herd_sim::{LoadedScenario, ScenarioError as LoadError, load_scenario, parse_scenario};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};

/// A scenario, parsed, resolved (every default filled in) and validated, as `herd run` and
/// `herd check` read it.
///
/// Build one with `Scenario.from_file(path)` or `Scenario.from_toml(text)`; derive variants
/// with `with_overrides({"leaders.stiffness": 20.0})`. A Scenario never changes.
#[pyclass(module = "swarm_herding", name = "Scenario", frozen)]
#[derive(Debug)]
pub struct PyScenario {
    pub(crate) loaded: LoadedScenario,
}

impl PyScenario {
    /// [`PyScenario::with_overrides`], callable from Rust.
    pub(crate) fn with_overrides_dict(&self, overrides: &Bound<'_, PyDict>) -> PyResult<Self> {
        let mut table: toml::Table =
            toml::from_str(&self.loaded.resolved_toml()).expect("a resolved scenario parses as TOML");
        let origin = &self.loaded.origin;
        let mut applied = Vec::with_capacity(overrides.len());
        for (k, v) in overrides.iter() {
            let text: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "override keys are dotted key strings like \"leaders.stiffness\", got {k}"
                ))
            })?;
            let key = KeyPath::parse(&text)
                .map_err(|e| ScenarioError::new_err(format!("{}: override: {e}", origin.display())))?;
            let value = to_toml(&v)
                .map_err(|what| ScenarioError::new_err(format!("{}: override `{key}`: {what}", origin.display())))?;
            key.set(&mut table, &value)
                .map_err(|e| ScenarioError::new_err(format!("{}: override `{key}`: {e}", origin.display())))?;
            applied.push(key);
        }
        let text = toml::to_string(&table).expect("a TOML table serialises");
        parse_scenario(&text, origin).map(|loaded| Self { loaded }).map_err(|e| override_error(origin, &applied, &e))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads, parses, resolves and validates the scenario file at `path`.
    ///
    /// Raises ScenarioError with the CLI's text (file:line:column: key `...`: problem).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        load_scenario(&path).map(|loaded| Self { loaded }).map_err(|e| scenario_error(&e))
    }

    /// Parses, resolves and validates scenario TOML text. `origin` (default "<string>.toml")
    /// names the text in error messages, and its file stem is the run name when the text
    /// sets no `name`.
    #[staticmethod]
    #[pyo3(signature = (text, origin = None))]
    fn from_toml(text: &str, origin: Option<PathBuf>) -> PyResult<Self> {
        let origin = origin.unwrap_or_else(|| PathBuf::from("<string>.toml"));
        parse_scenario(text, &origin).map(|loaded| Self { loaded }).map_err(|e| scenario_error(&e))
    }

    /// A new Scenario with values replaced by dotted keys, exactly as a batch file's sweep
    /// sets them on its base scenario: `{"leaders.stiffness": 20.0, "world.obstacles[0].radius":
    /// 1.5, "followers.law": "lloyd"}`. Values: bool, int, float, str, and lists and dicts of
    /// them. The result is validated again; a bad key or value raises ScenarioError naming
    /// the key.
    fn with_overrides(&self, overrides: &Bound<'_, PyDict>) -> PyResult<Self> {
        self.with_overrides_dict(overrides)
    }

    /// The resolved scenario as TOML text, every default filled in (what `herd check` prints
    /// and a run writes as `scenario.toml`).
    fn to_toml(&self) -> String {
        self.loaded.resolved_toml()
    }

    /// The run name (`name`, default the file stem).
    #[getter]
    fn name(&self) -> &str {
        &self.loaded.config.name
    }

    /// Where the scenario came from (a file, or the `origin` given to from_toml).
    #[getter]
    fn origin(&self) -> String {
        self.loaded.origin.display().to_string()
    }

    fn __repr__(&self) -> String {
        format!("Scenario(name={:?}, origin={:?})", self.loaded.config.name, self.loaded.origin.display().to_string())
    }
}

/// A scenario error after overrides: about an overridden key (or one inside it, or around
/// it), it names the override; else it is located in the original file as the CLI would.
fn override_error(origin: &Path, applied: &[KeyPath], e: &LoadError) -> PyErr {
    let (key, message) = match e {
        LoadError::Parse { key, message, .. } => (key.clone(), message.clone()),
        LoadError::Invalid { key, message, .. } => (Some(key.clone()), message.clone()),
        LoadError::Read { .. } => return scenario_error(e),
    };
    let about = key.as_deref().and_then(|k| KeyPath::parse(k).ok());
    let concerns = |o: &KeyPath| about.as_ref().is_some_and(|k| k.starts_with(o) || o.starts_with(k));
    let key_text = key.as_deref().map(|k| format!("key `{k}`: ")).unwrap_or_default();
    match applied.iter().find(|o| concerns(o)) {
        Some(o) if about.as_ref() == Some(o) => {
            ScenarioError::new_err(format!("{}: override `{o}`: {message}", origin.display()))
        }
        Some(o) => ScenarioError::new_err(format!("{}: override `{o}`: {key_text}{message}", origin.display())),
        None => {
            let list = applied.iter().map(KeyPath::to_string).collect::<Vec<_>>().join(", ");
            ScenarioError::new_err(format!("{}: with overrides of {list}: {key_text}{message}", origin.display()))
        }
    }
}

/// A Python value as a TOML value.
fn to_toml(v: &Bound<'_, PyAny>) -> Result<toml::Value, String> {
    // bool before int: Python's bool is an int.
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract().map_err(|e: PyErr| e.to_string())?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| format!("{v} does not fit a 64-bit integer"))?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract().map_err(|e: PyErr| e.to_string())?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract().map_err(|e: PyErr| e.to_string())?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> =
            v.try_iter().map_err(|e| e.to_string())?.collect::<PyResult<_>>().map_err(|e| e.to_string())?;
        return items.iter().map(to_toml).collect::<Result<_, _>>().map(toml::Value::Array);
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k.extract().map_err(|_| format!("table keys must be strings, got {k}"))?;
            t.insert(k, to_toml(&item)?);
        }
        return Ok(toml::Value::Table(t));
    }
    // NumPy scalars and anything else that is a number.
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    let type_name = v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    Err(format!("cannot write a value of type {type_name} into a scenario (bool, int, float, str, list or dict)"))
}
