//! The typed option classes of `plan()`: `NrOptions`, `SiPoeOptions`, `CsaOptions` and
//! `DqnIkOptions`, each wrapping the library's options struct. Their keywords are the struct's
//! serialized field names (poe_ik::planner::overrides), so the wheel keeps no list of option
//! names of its own: a misspelt keyword is a TypeError that lists the valid ones, a bad value an
//! InvalidInputError naming the option. Nested options (e.g. `ik` of NrOptions) are dicts that
//! merge into the defaults field by field.

use super::values::{py_to_value, value_to_py};
use crate::errors;
use poe_ik::ik::tracking::TrackingOptions;
use poe_ik::planner::{CsaMethod, overrides};
use poe_ik::planners::dqn_ik::DqnIkOptions as RustDqnIk;
use poe_ik::planners::si_poe::SiPoeOptions as RustSiPoe;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// The keywords as JSON, without the constructor-only ones in `skip`.
fn keywords(options: Option<&Bound<'_, PyDict>>, skip: &[&str]) -> PyResult<Map<String, Value>> {
    let mut m = Map::new();
    if let Some(d) = options {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            if !skip.contains(&key.as_str()) {
                m.insert(key, py_to_value(&v)?);
            }
        }
    }
    Ok(m)
}

/// `base` with the keywords applied; an unknown name is a TypeError, a bad value bad input.
fn build<T: Serialize + DeserializeOwned>(base: &T, given: &Map<String, Value>, class: &str) -> PyResult<T> {
    let names = overrides::names(base);
    if let Some(bad) = given.keys().find(|k| !names.contains(k)) {
        return Err(PyTypeError::new_err(format!(
            "{class}() got an unexpected keyword argument '{bad}' (options: {})",
            names.join(", ")
        )));
    }
    overrides::apply(base, given, class).map_err(|e| errors::invalid_input(format!("{class}: {e}")))
}

fn to_dict<'py, T: Serialize>(py: Python<'py>, x: &T) -> PyResult<Bound<'py, PyDict>> {
    let v = serde_json::to_value(x).map_err(|e| errors::internal(e.to_string()))?;
    let d = PyDict::new(py);
    if let Value::Object(m) = v {
        for (k, x) in &m {
            d.set_item(k, value_to_py(py, x)?)?;
        }
    }
    Ok(d)
}

fn repr<T: Serialize>(class: &str, x: &T) -> String {
    let text = serde_json::to_string(x).unwrap_or_default();
    format!("{class}({text})")
}

/// The common methods of an option class around `$rust`, whose defaults `$base` makes from the
/// keywords.
macro_rules! option_class {
    ($py:ident, $rust:ty, $skip:expr, $base:expr) => {
        #[pymethods]
        impl $py {
            #[new]
            #[pyo3(signature = (**options))]
            fn new(options: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                let base: $rust = $base(options)?;
                let given = keywords(options, $skip)?;
                Ok($py { inner: build(&base, &given, stringify!($py))? })
            }
            /// The option names (the keywords the constructor takes).
            #[staticmethod]
            fn names() -> PyResult<Vec<String>> {
                Ok(overrides::names(&$base(None)?))
            }
            /// Every option and its value.
            fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                to_dict(py, &self.inner)
            }
            fn __repr__(&self) -> String {
                repr(stringify!($py), &self.inner)
            }
            fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
                other.cast::<$py>().is_ok_and(|o| o.get().inner == self.inner)
            }
        }
    };
}

/// Options of method "nr" (and of CSA's NR stage): the IK per sample (`ik`, a dict of
/// poe_ik::ik::IkOptions fields: eps_omega, eps_v, max_iterations, damping, …), the largest joint
/// step between samples `max_joint_step` [rad or m] (0.25) and `rate_damping` (1e-6).
#[pyclass(module = "poe_py._poe", frozen)]
pub struct NrOptions {
    pub inner: TrackingOptions,
}
option_class!(NrOptions, TrackingOptions, &[], nr_base);

fn nr_base(_: Option<&Bound<'_, PyDict>>) -> PyResult<TrackingOptions> {
    Ok(TrackingOptions::default())
}

/// Options of method "si-poe" (poe_ik::planners::si_poe::SiPoeOptions). `mode="faithful"` starts
/// from the published algorithm's defaults (Table 5.1), else the default mode's; the other
/// keywords replace single options (particles, max_iterations, margin, …; `names()` lists them).
/// The plan's seed replaces `seed`.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct SiPoeOptions {
    pub inner: RustSiPoe,
}
option_class!(SiPoeOptions, RustSiPoe, &[], si_poe_base);

fn si_poe_base(o: Option<&Bound<'_, PyDict>>) -> PyResult<RustSiPoe> {
    let faithful = match o.map(|d| d.get_item("mode")).transpose()?.flatten() {
        Some(m) => m.extract::<String>()? == "faithful",
        None => false,
    };
    Ok(if faithful { RustSiPoe::faithful() } else { RustSiPoe::default() })
}

/// Options of method "csa": `solver` ("pso", "q-learning" or "dqn"), `fit` (a dict of the
/// solvers' options: pso, q_learning, dqn) and `tracking` (the NR stage, as NrOptions' fields).
#[pyclass(module = "poe_py._poe", frozen)]
pub struct CsaOptions {
    pub inner: CsaMethod,
}
option_class!(CsaOptions, CsaMethod, &[], csa_base);

fn csa_base(_: Option<&Bound<'_, PyDict>>) -> PyResult<CsaMethod> {
    Ok(CsaMethod::default())
}

/// Options of method "dqn" (poe_ik::planners::dqn_ik::DqnIkOptions). `faithful=True` starts from
/// Table 6.1's setting, else the practical one; the other keywords replace single options
/// (step, exploration, goal_fitness, max_steps_per_waypoint, dqn, …; `names()` lists them). The
/// plan's seed replaces `seed`.
#[pyclass(module = "poe_py._poe", frozen)]
pub struct DqnIkOptions {
    pub inner: RustDqnIk,
}
option_class!(DqnIkOptions, RustDqnIk, &["faithful"], dqn_base);

fn dqn_base(o: Option<&Bound<'_, PyDict>>) -> PyResult<RustDqnIk> {
    let faithful = match o.map(|d| d.get_item("faithful")).transpose()?.flatten() {
        Some(f) => f.extract::<bool>()?,
        None => false,
    };
    Ok(if faithful { RustDqnIk::faithful() } else { RustDqnIk::default() })
}
