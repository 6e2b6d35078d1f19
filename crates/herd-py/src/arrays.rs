//! `Vec2` slices to and from (n, 2) `float64` NumPy arrays. Arrays handed out are fresh
//! copies: writing to them never changes the run.

use herd_core::Vec2;
use numpy::ndarray::{Array1, Array2};
use numpy::{PyArray1, PyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// An (n, 2) array holding `points` (one allocation, moved into NumPy without a copy).
pub(crate) fn points<'py>(py: Python<'py>, points: &[Vec2]) -> Bound<'py, PyArray2<f64>> {
    let mut flat = Vec::with_capacity(2 * points.len());
    for p in points {
        flat.push(p.x);
        flat.push(p.y);
    }
    let array = Array2::from_shape_vec((points.len(), 2), flat).expect("2 values per point");
    PyArray2::from_owned_array(py, array)
}

/// A length-2 array holding `p`.
pub(crate) fn point<'py>(py: Python<'py>, p: Vec2) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_owned_array(py, Array1::from_vec(vec![p.x, p.y]))
}

/// `value` as `n` points: anything NumPy reads as an (n, 2) array of numbers; `what` names
/// it in messages. Shape and finiteness are checked here, so the message can name the row.
pub(crate) fn points_from(value: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<Vec2>> {
    let py = value.py();
    let array: PyReadonlyArrayDyn<'_, f64> = match value.extract() {
        Ok(a) => a,
        Err(_) => {
            let np = py.import("numpy")?;
            let converted = np
                .call_method1("asarray", (value, "float64"))
                .map_err(|e| PyValueError::new_err(format!("{what}: expected an ({n}, 2) array of numbers: {e}")))?;
            converted.extract()?
        }
    };
    let shape = array.shape();
    if shape != [n, 2] {
        return Err(PyValueError::new_err(format!(
            "{what}: expected an array of shape ({n}, 2), got shape {}",
            shape_text(shape)
        )));
    }
    let view = array.as_array();
    let mut out = Vec::with_capacity(n);
    for (i, row) in view.outer_iter().enumerate() {
        let p = Vec2::new(row[0], row[1]);
        if !(p.x.is_finite() && p.y.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{what}: row {i} is [{}, {}], every value must be finite",
                p.x, p.y
            )));
        }
        out.push(p);
    }
    Ok(out)
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => format!("({})", shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    }
}
