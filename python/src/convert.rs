//! Conversions between Python values and cedem's: override dictionaries to
//! `--set KEY=VALUE` strings, JSON and TOML values to Python objects, bead
//! vectors to numpy arrays.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// The TOML value of a Python value: `bool`, `int`, `float`, `str`, a list
/// or tuple of these, a dict (an inline table), or a numpy scalar or array.
fn toml_value(key: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        let i: i64 = v.extract().map_err(|_| {
            PyValueError::new_err(format!(
                "override `{key}`: {v} does not fit a 64-bit integer"
            ))
        })?;
        return Ok(toml::Value::Integer(i));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items = v
            .try_iter()?
            .map(|item| toml_value(key, &item?))
            .collect::<PyResult<Vec<_>>>()?;
        return Ok(toml::Value::Array(items));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("override `{key}`: table keys must be str"))
            })?;
            t.insert(k, toml_value(key, &item)?);
        }
        return Ok(toml::Value::Table(t));
    }
    // numpy scalars and arrays: their Python values.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return toml_value(key, &plain);
        }
    }
    // Other numbers: integers first, then floats.
    if let Ok(i) = v.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "override `{key}`: cannot turn a {} into a scenario value (give a bool, int, float, str, \
         list or dict)",
        v.get_type().name()?
    )))
}

/// The `--set KEY=VALUE` arguments of `overrides`, then `run.seed=N` for a
/// `seed`: `overrides` is a dict of dotted keys to Python values (written as
/// TOML literals, strings quoted), or a list of `"KEY=VALUE"` strings taken
/// as they are.
pub fn set_args(overrides: Option<&Bound<'_, PyAny>>, seed: Option<u64>) -> PyResult<Vec<String>> {
    let mut args = Vec::new();
    if let Some(o) = overrides.filter(|o| !o.is_none()) {
        if let Ok(d) = o.cast::<PyDict>() {
            for (k, v) in d.iter() {
                let key: String = k
                    .extract()
                    .map_err(|_| PyTypeError::new_err("override keys must be dotted str keys"))?;
                args.push(format!("{key}={}", toml_value(&key, &v)?));
            }
        } else if o.is_instance_of::<PyString>() {
            return Err(PyTypeError::new_err(
                "overrides must be a dict {\"key\": value} or a list of \"KEY=VALUE\" strings",
            ));
        } else {
            for item in o.try_iter()? {
                let item = item?;
                args.push(item.extract().map_err(|_| {
                    PyTypeError::new_err("a list of overrides holds \"KEY=VALUE\" strings")
                })?);
            }
        }
    }
    if let Some(s) = seed {
        args.push(format!("run.seed={s}"));
    }
    Ok(args)
}

/// A JSON value as a Python object (`null` → `None`, objects → dicts).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(json_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Object(map) => {
            let d = PyDict::new(py);
            for (k, item) in map {
                d.set_item(k, json_to_py(py, item)?)?;
            }
            d.into_any()
        }
    })
}

/// A TOML value as a Python object (tables → dicts, datetimes → str).
pub fn toml_to_py<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use toml::Value;
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(toml_to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, item) in t {
                d.set_item(k, toml_to_py(py, item)?)?;
            }
            d.into_any()
        }
    })
}

/// An `(n, 2)` float64 array of `xy` pairs (a copy).
pub fn xy_array<'py>(
    py: Python<'py>,
    xy: impl ExactSizeIterator<Item = [f64; 2]>,
) -> Bound<'py, PyArray2<f64>> {
    let n = xy.len();
    let flat: Vec<f64> = xy.flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("two values per row")
        .into_pyarray(py)
}

/// A one-dimensional array (a copy).
pub fn array<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, v)
}

/// A numpy array of Python strings (dtype `str`) from names.
pub fn str_array<'py>(py: Python<'py>, names: Vec<&str>) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "str")?;
    np.call_method("array", (PyList::new(py, names)?,), Some(&kwargs))
}
