//! numpy and array-like conversions shared by the classes: node indices
//! (any integer array-like), floats broadcast to a shape, and the output
//! arrays.

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

/// Integer indices from any array-like (a list, a tuple, an int array of any
/// integer dtype), flattened. `err` makes the exception from a message.
pub fn indices(x: &Bound<'_, PyAny>, what: &str, err: fn(String) -> PyErr) -> PyResult<Vec<usize>> {
    let np = x.py().import("numpy")?;
    let a = np.call_method1("asarray", (x,)).map_err(|e| err(format!("{what}: {e}")))?;
    let size: usize = a.getattr("size")?.extract()?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if size > 0 && kind != "i" && kind != "u" {
        return Err(err(format!("{what} must hold integer node indices (got dtype kind '{kind}')")));
    }
    let a = np.call_method1("ascontiguousarray", (a.call_method1("astype", ("int64",))?.call_method0("ravel")?,))?;
    let arr: PyReadonlyArray1<'_, i64> = a.extract()?;
    arr.as_array().iter().map(|&v| usize::try_from(v).map_err(|_| err(format!("{what}: negative index {v}")))).collect()
}

/// Floats from any array-like broadcast to `shape` (row-major copy).
pub fn floats(x: &Bound<'_, PyAny>, shape: &[usize], what: &str, err: fn(String) -> PyErr) -> PyResult<Vec<f64>> {
    let py = x.py();
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (x, "float64")).map_err(|e| err(format!("{what}: {e}")))?;
    let shp = PyTuple::new(py, shape)?;
    let b = np.call_method1("broadcast_to", (a, shp)).map_err(|e| err(format!("{what} cannot be broadcast to shape {shape:?}: {e}")))?;
    let c = np.call_method1("ascontiguousarray", (b.call_method0("ravel")?,))?;
    let arr: PyReadonlyArray1<'_, f64> = c.extract()?;
    Ok(arr.as_array().to_vec())
}

/// Floats of shape (rows, cols) from any array-like, with the shape taken from the data.
pub fn matrix(x: &Bound<'_, PyAny>, cols: usize, what: &str, err: fn(String) -> PyErr) -> PyResult<(usize, Vec<f64>)> {
    let np = x.py().import("numpy")?;
    let a = np.call_method1("asarray", (x, "float64")).map_err(|e| err(format!("{what}: {e}")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != cols {
        return Err(err(format!("{what} must be (n, {cols}), got {shape:?}")));
    }
    Ok((shape[0], floats(&a, &shape, what, err)?))
}

/// Integer rows of width `cols` from any array-like.
pub fn index_rows(x: &Bound<'_, PyAny>, what: &str, err: fn(String) -> PyErr) -> PyResult<(usize, usize, Vec<usize>)> {
    let np = x.py().import("numpy")?;
    let a = np.call_method1("asarray", (x,)).map_err(|e| err(format!("{what}: {e}")))?;
    let shape: Vec<usize> = a.getattr("shape")?.extract()?;
    if shape.len() != 2 {
        return Err(err(format!("{what} must be a 2-D array, got shape {shape:?}")));
    }
    Ok((shape[0], shape[1], indices(&a, what, err)?))
}

/// A load from Python: a number (constant), or a list of ``[channel, value]``
/// pairs (Σ value · a_channel(t)).
pub fn load(x: &Bound<'_, PyAny>, what: &str, err: fn(String) -> PyErr) -> PyResult<tc_core::Load> {
    if let Ok(v) = x.extract::<f64>() {
        return Ok(tc_core::Load::on(tc_core::Load::CONSTANT, v));
    }
    let bad = |e: PyErr| err(format!("{what} must be a number or a list of [channel, value] pairs: {e}"));
    let rows: Vec<Vec<f64>> = x.extract().map_err(bad)?;
    let mut l = tc_core::Load::default();
    for r in rows {
        if r.len() != 2 || r[0] < 0.0 || r[0].fract() != 0.0 {
            return Err(err(format!("{what}: {r:?} is not a [channel, value] pair")));
        }
        l = l.plus(r[0] as usize, r[1]);
    }
    Ok(l)
}

pub fn vec1<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_iter(v).into_pyarray(py)
}

pub fn ivec1<'py>(py: Python<'py>, v: impl IntoIterator<Item = i64>) -> Bound<'py, PyArray1<i64>> {
    Array1::from_iter(v).into_pyarray(py)
}

/// (n, 2) array of points.
pub fn points<'py>(py: Python<'py>, p: &[[f64; 2]]) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((p.len(), 2), |(i, j)| p[i][j]).into_pyarray(py)
}

/// (rows, k) array of a flat index list.
pub fn index_table<'py>(py: Python<'py>, flat: &[usize], k: usize) -> Bound<'py, PyArray2<i64>> {
    Array2::from_shape_fn((flat.len() / k, k), |(i, j)| flat[i * k + j] as i64).into_pyarray(py)
}
