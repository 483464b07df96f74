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
pub fn value_to_py(py: Python<'_>, v: &Value) -> PyResult<Py<PyAny>> {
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

/// A Python value as JSON, for the library's serde documents: None, bools, ints, floats
/// (±inf and NaN as the strings "inf", "-inf", "nan", which poe_core::serde_f64 reads), strings,
/// dicts with string keys, and lists, tuples and NumPy arrays or scalars (through `tolist()`).
///
/// # Errors
/// TypeError for anything else.
pub fn py_to_value(v: &Bound<'_, PyAny>) -> PyResult<Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyString, PyTuple};
    if v.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if v.is_instance_of::<PyInt>() {
        if let Ok(i) = v.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Ok(Value::from(v.extract::<u64>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        let x: f64 = v.extract()?;
        return Ok(match serde_json::Number::from_f64(x) {
            Some(n) => Value::Number(n),
            None if x.is_nan() => Value::from("nan"),
            None => Value::from(if x > 0.0 { "inf" } else { "-inf" }),
        });
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract::<String>()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, x) in d.iter() {
            let key: String =
                k.extract().map_err(|_| pyo3::exceptions::PyTypeError::new_err("option keys must be strings"))?;
            m.insert(key, py_to_value(&x)?);
        }
        return Ok(Value::Object(m));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        return Ok(Value::Array(v.try_iter()?.map(|x| py_to_value(&x?)).collect::<PyResult<Vec<_>>>()?));
    }
    if let Ok(list) = v.call_method0("tolist") {
        return py_to_value(&list);
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "cannot use a {} as an option value (expected numbers, strings, lists or dicts)",
        v.get_type().name()?
    )))
}
