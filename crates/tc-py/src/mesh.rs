//! `Mesh`: node coordinates, Q8/Q4 elements and named boundaries.

use std::collections::BTreeMap;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::{ElementKind, Mesh as CoreMesh};

use crate::convert;
use crate::errors::{guarded, to_py, MemoryLimitError, MeshError};

fn mesh_err(s: String) -> PyErr {
    MeshError::new_err(s)
}

/// 2-D mesh of Q8 (8-node serendipity) or Q4 quadrilaterals.
///
/// ``elements`` is (n_elements, 8) for Q8 (corners counter-clockwise, then the
/// mid-side nodes of edges 1-2, 2-3, 3-4, 4-1) or (n_elements, 4) for Q4.
/// ``boundaries`` maps a name to its edges, (n_edges, 3) ``[start, mid, end]``
/// for Q8 or (n_edges, 2) for Q4. Elements given clockwise are re-oriented.
/// Any array-like is accepted (lists, int arrays of any integer dtype).
#[pyclass(module = "thermocontact._core", frozen)]
#[derive(Clone)]
pub struct Mesh {
    pub inner: CoreMesh,
}

#[pymethods]
impl Mesh {
    #[new]
    #[pyo3(signature = (coords, elements, boundaries=None))]
    fn new(
        py: Python<'_>,
        coords: &Bound<'_, PyAny>,
        elements: &Bound<'_, PyAny>,
        boundaries: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (n, c) = convert::matrix(coords, 2, "coords", mesh_err)?;
        let coords: Vec<[f64; 2]> = (0..n).map(|i| [c[2 * i], c[2 * i + 1]]).collect();
        let (_, k, elems) = convert::index_rows(elements, "elements", mesh_err)?;
        let kind = match k {
            8 => ElementKind::Q8,
            4 => ElementKind::Q4,
            k => return Err(mesh_err(format!("elements must have 8 (Q8) or 4 (Q4) columns, got {k}"))),
        };
        let mut b = BTreeMap::new();
        if let Some(d) = boundaries {
            for (key, v) in d.iter() {
                let name: String = key.extract()?;
                let (_, cols, edges) = convert::index_rows(&v, &format!("boundary '{name}'"), mesh_err)?;
                if cols != kind.edge_nodes() {
                    return Err(mesh_err(format!("boundary '{name}': edges must have {} columns for {}", kind.edge_nodes(), kind.name())));
                }
                b.insert(name, edges);
            }
        }
        let inner = guarded(py, || CoreMesh::new(coords, kind, elems, b))?;
        Ok(Mesh { inner })
    }

    /// Structured mesh of [x0, x1] x [y0, y1] with nx by ny elements;
    /// boundaries 'bottom', 'right', 'top', 'left'. ``grading_*`` is the ratio
    /// of consecutive element sizes (> 1 grows along +axis); ``element`` is
    /// "Q8" or "Q4" (``kind`` is its older name). A mesh above
    /// ``memory_limit_mb`` raises MemoryLimitError before anything is allocated.
    #[staticmethod]
    #[pyo3(signature = (x0, x1, y0, y1, nx, ny, grading_x=1.0, grading_y=1.0, element=None, *, kind=None, memory_limit_mb=2048.0))]
    #[allow(clippy::too_many_arguments)]
    fn rectangle(
        py: Python<'_>,
        x0: f64,
        x1: f64,
        y0: f64,
        y1: f64,
        nx: usize,
        ny: usize,
        grading_x: f64,
        grading_y: f64,
        element: Option<&str>,
        kind: Option<&str>,
        memory_limit_mb: f64,
    ) -> PyResult<Self> {
        let k = ElementKind::parse(element.or(kind).unwrap_or("Q8")).map_err(to_py)?;
        let mb = CoreMesh::rectangle_bytes(nx, ny, k) / 1e6;
        if mb > memory_limit_mb {
            return Err(MemoryLimitError::new_err(format!(
                "Mesh.rectangle: {nx} x {ny} {} elements need about {mb:.4e} MB, above the memory limit of {memory_limit_mb} MB",
                k.name()
            )));
        }
        let inner = guarded(py, || CoreMesh::rectangle(x0, x1, y0, y1, nx, ny, grading_x, grading_y, k))?;
        Ok(Mesh { inner })
    }

    /// Node coordinates (n, 2), mm.
    #[getter]
    fn coords<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::points(py, self.inner.coords())
    }
    /// Element connectivity (n_elements, 8 or 4), 0-based.
    #[getter]
    fn elements<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        convert::index_table(py, self.inner.elements(), self.inner.kind().nodes())
    }
    /// "Q8" or "Q4".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }
    #[getter]
    fn n_nodes(&self) -> usize {
        self.inner.n_nodes()
    }
    #[getter]
    fn n_elements(&self) -> usize {
        self.inner.n_elements()
    }
    /// Names of the boundaries, sorted.
    #[getter]
    fn boundary_names(&self) -> Vec<String> {
        self.inner.boundary_names()
    }
    /// Edges of a boundary, (n_edges, 3) for Q8 or (n_edges, 2) for Q4.
    fn boundary_edges<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<i64>>> {
        let e = self.inner.boundary("mesh", name).map_err(to_py)?;
        Ok(convert::index_table(py, e, self.inner.kind().edge_nodes()))
    }
    /// Unique nodes of a boundary, ordered along it when its edges form a chain.
    fn boundary_nodes<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray1<i64>>> {
        let n = self.inner.boundary_nodes("mesh", name).map_err(to_py)?;
        Ok(convert::ivec1(py, n.into_iter().map(|v| v as i64)))
    }
    /// Averaged outward unit normals at the nodes of ``boundary_nodes(name)``, (n, 2).
    fn boundary_normals<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.boundary_normals("mesh", name).map_err(to_py)?;
        Ok(convert::points(py, &n))
    }
    fn __repr__(&self) -> String {
        format!(
            "Mesh({} {} elements, {} nodes, boundaries {:?})",
            self.inner.n_elements(),
            self.inner.kind().name(),
            self.inner.n_nodes(),
            self.inner.boundary_names()
        )
    }
}
