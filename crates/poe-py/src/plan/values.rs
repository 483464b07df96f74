//! The plan's JSON metrics and options as Python values (ints stay ints, number lists become
//! arrays).

use crate::convert::vec1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::Value;
/// Whether `v` is a number that JSON holds as an integer.
pub(super) fn is_int(v: &Value) -> bool {
    v.is_i64() || v.is_u64()
}

/// A list of numbers as a 1-D NumPy array: int64 when every entry is an integer (counts),
/// float64 otherwise.
pub(super) fn numbers_to_py<'py>(py: Python<'py>, a: &[Value]) -> Bound<'py, PyAny> {
    if !a.is_empty() && a.iter().all(is_int) {
        let v: Vec<i64> = a.iter().map(|x| x.as_i64().unwrap_or(i64::MAX)).collect();
        numpy::PyArray::from_vec(py, v).into_any()
    } else {
        vec1(py, &a.iter().filter_map(Value::as_f64).collect::<Vec<_>>())
    }
}

/// JSON metrics as Python: numbers as int/float, a list of numbers as a 1-D array, a list of
/// equally long lists of numbers (a table, e.g. DQN-IK's joint_action_counts) as a 2-D array,
/// other lists as lists, objects as dicts.
pub(super) fn value_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
    let numbers = |a: &[Value]| a.iter().all(Value::is_number);
    Ok(match v {
        Value::Null => py.None(),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        Value::Number(x) => match (x.as_i64(), x.as_f64()) {
            (Some(i), _) if !x.is_f64() => i.into_pyobject(py)?.into_any().unbind(),
            (_, Some(f)) => f.into_pyobject(py)?.into_any().unbind(),
            _ => py.None(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        Value::Array(a) if numbers(a) => numbers_to_py(py, a).unbind(),
        Value::Array(rows)
            if rows.iter().all(|r| r.as_array().is_some_and(|r| !r.is_empty() && numbers(r)))
                && rows.windows(2).all(|w| w[0].as_array().map(Vec::len) == w[1].as_array().map(Vec::len)) =>
        {
            let flat: Vec<Value> = rows.iter().filter_map(Value::as_array).flatten().cloned().collect();
            let cols = flat.len() / rows.len();
            numbers_to_py(py, &flat).call_method1("reshape", ((rows.len(), cols),))?.unbind()
        }
        Value::Array(a) => {
            let items = a.iter().map(|x| value_to_py(py, x)).collect::<PyResult<Vec<_>>>()?;
            pyo3::types::PyList::new(py, items)?.into_any().unbind()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any().unbind()
        }
    })
}

pub(super) fn opt_f64(py: Python<'_>, x: Option<f64>) -> Py<PyAny> {
    match x {
        Some(v) => v.into_pyobject(py).map(|v| v.into_any().unbind()).unwrap_or(py.None()),
        None => py.None(),
    }
}
