//! `thermocontact._core`: thin PyO3 bindings over tc-core. The bindings only
//! convert: numpy arrays in (borrowed read-only), numpy arrays out (moved),
//! every core error raised as a specific Python exception, panics caught, the
//! GIL released while the core computes.

use std::panic::{catch_unwind, AssertUnwindSafe};

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::body::{Bc, Body as CoreBody, BodySpec, Load};
use tc_core::contact::{NodeRef, Pair};
use tc_core::increments::{Solution, SolveOptions, Status};
use tc_core::lcp::{LcpFailure, StartKind};
use tc_core::{ElementKind, Error, Material as CoreMaterial, Mesh as CoreMesh, Problem as CoreProblem, RigidMode};

create_exception!(_core, ThermocontactError, PyException, "Base class of every thermocontact error.");
create_exception!(_core, InputError, ThermocontactError, "Invalid input (names the body, node, element, pair or key).");
create_exception!(_core, MaterialError, InputError, "A material constant out of range.");
create_exception!(_core, MeshError, InputError, "Invalid mesh: indices, degenerate or inverted elements, coincident nodes.");
create_exception!(_core, BoundaryError, InputError, "Unknown boundary, or boundary conditions that leave a field undetermined.");
create_exception!(_core, ContactError, InputError, "Invalid contact pair.");
create_exception!(_core, RigidBodyError, InputError, "Rigid-body motions left free but undeclared, or declared but constrained.");
create_exception!(_core, MemoryLimitError, InputError, "The dense condensed matrices would exceed the memory limit.");
create_exception!(_core, SolverError, ThermocontactError, "The solve failed; the message names the increment and pairs.");
create_exception!(_core, FactorizationError, SolverError, "A sparse Cholesky factorisation failed.");
create_exception!(_core, LcpRayTermination, SolverError, "Lemke's method ended on a secondary ray: no solution found.");
create_exception!(_core, PivotLimit, SolverError, "Lemke's method reached its pivot limit.");
create_exception!(_core, CyclingError, SolverError, "Restarts after pairing swaps repeated a basis or exceeded their limit.");
create_exception!(_core, NoEquilibrium, SolverError, "No equilibrium exists for a body with free rigid-body motion.");
create_exception!(_core, VerificationError, SolverError, "A computed solution failed its verification.");
create_exception!(_core, StatusOscillation, SolverError, "The staggered method's contact status cycles.");
create_exception!(_core, NewtonDivergence, SolverError, "The penalty method's Newton iteration did not converge.");
create_exception!(_core, PenetrationError, SolverError, "The penalty method's penetration exceeds its tolerance.");

fn to_py(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Material { .. } => MaterialError::new_err(msg),
        Error::Mesh { .. } | Error::BadElement { .. } => MeshError::new_err(msg),
        Error::UnknownBoundary { .. } | Error::FreeTemperature { .. } => BoundaryError::new_err(msg),
        Error::FreeRigidModes { .. } | Error::ConstrainedRigidMode { .. } => RigidBodyError::new_err(msg),
        Error::Pair { .. } => ContactError::new_err(msg),
        Error::MemoryLimit { .. } => MemoryLimitError::new_err(msg),
        Error::NonFinite { .. } | Error::Input { .. } => InputError::new_err(msg),
        Error::Factorization { .. } => FactorizationError::new_err(msg),
        Error::NoEquilibrium { .. } => NoEquilibrium::new_err(msg),
        Error::Verification { .. } => VerificationError::new_err(msg),
        Error::StatusOscillation { .. } => StatusOscillation::new_err(msg),
        Error::NewtonDivergence { .. } => NewtonDivergence::new_err(msg),
        Error::Penetration { .. } => PenetrationError::new_err(msg),
        Error::Lcp { failure, .. } => match failure {
            LcpFailure::RayTermination { .. } => LcpRayTermination::new_err(msg),
            LcpFailure::PivotLimit { .. } => PivotLimit::new_err(msg),
            LcpFailure::Cycling { .. } | LcpFailure::RestartLimit { .. } => CyclingError::new_err(msg),
            LcpFailure::Verification { .. } => VerificationError::new_err(msg),
            LcpFailure::SingularSwap { .. } | LcpFailure::Input { .. } => SolverError::new_err(msg),
        },
    }
}

/// Runs core work without the GIL; a panic becomes a ThermocontactError.
fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> tc_core::Result<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(r) => r.map_err(to_py),
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(ThermocontactError::new_err(format!("internal error (please report): {what}")))
        }
    }
}

fn input(what: String) -> PyErr {
    InputError::new_err(what)
}

#[pyclass(module = "thermocontact._core", frozen)]
#[derive(Clone)]
struct Mesh {
    inner: CoreMesh,
}

#[pymethods]
impl Mesh {
    #[new]
    #[pyo3(signature = (coords, elements, boundaries=None))]
    fn new(
        py: Python<'_>,
        coords: PyReadonlyArray2<'_, f64>,
        elements: PyReadonlyArray2<'_, i64>,
        boundaries: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let c = coords.as_array();
        if c.ncols() != 2 {
            return Err(MeshError::new_err(format!("coords must be (n, 2), got {:?}", c.shape())));
        }
        let e = elements.as_array();
        let kind = match e.ncols() {
            8 => ElementKind::Q8,
            4 => ElementKind::Q4,
            k => return Err(MeshError::new_err(format!("elements must have 8 (Q8) or 4 (Q4) columns, got {k}"))),
        };
        let coords: Vec<[f64; 2]> = c.rows().into_iter().map(|r| [r[0], r[1]]).collect();
        let idx = |v: i64, what: &str| usize::try_from(v).map_err(|_| MeshError::new_err(format!("{what}: negative node index {v}")));
        let elems = e.iter().map(|&v| idx(v, "elements")).collect::<PyResult<Vec<_>>>()?;
        let mut b = std::collections::BTreeMap::new();
        if let Some(d) = boundaries {
            for (k, v) in d.iter() {
                let name: String = k.extract()?;
                let arr: PyReadonlyArray2<'_, i64> = v.extract()?;
                let a = arr.as_array();
                if a.ncols() != kind.edge_nodes() {
                    return Err(MeshError::new_err(format!(
                        "boundary '{name}': edges must have {} columns for {}",
                        kind.edge_nodes(),
                        kind.name()
                    )));
                }
                b.insert(name.clone(), a.iter().map(|&x| idx(x, &name)).collect::<PyResult<Vec<_>>>()?);
            }
        }
        let inner = guarded(py, || CoreMesh::new(coords, kind, elems, b))?;
        Ok(Mesh { inner })
    }

    #[staticmethod]
    #[pyo3(signature = (x0, x1, y0, y1, nx, ny, grading_x=1.0, grading_y=1.0, kind="Q8"))]
    #[allow(clippy::too_many_arguments)]
    fn rectangle(x0: f64, x1: f64, y0: f64, y1: f64, nx: usize, ny: usize, grading_x: f64, grading_y: f64, kind: &str) -> PyResult<Self> {
        let k = ElementKind::parse(kind).map_err(to_py)?;
        Ok(Mesh { inner: CoreMesh::rectangle(x0, x1, y0, y1, nx, ny, grading_x, grading_y, k).map_err(to_py)? })
    }

    #[getter]
    fn coords<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<f64>> {
        let c = self.inner.coords();
        Array2::from_shape_fn((c.len(), 2), |(i, j)| c[i][j]).into_pyarray(py)
    }
    #[getter]
    fn elements<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray2<i64>> {
        let k = self.inner.kind().nodes();
        let e = self.inner.elements();
        Array2::from_shape_fn((e.len() / k, k), |(i, j)| e[i * k + j] as i64).into_pyarray(py)
    }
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
    #[getter]
    fn boundary_names(&self) -> Vec<String> {
        self.inner.boundary_names()
    }
    fn boundary_edges<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, numpy::PyArray2<i64>>> {
        let e = self.inner.boundary("mesh", name).map_err(to_py)?;
        let k = self.inner.kind().edge_nodes();
        Ok(Array2::from_shape_fn((e.len() / k, k), |(i, j)| e[i * k + j] as i64).into_pyarray(py))
    }
    fn boundary_nodes<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, numpy::PyArray1<i64>>> {
        let n = self.inner.boundary_nodes("mesh", name).map_err(to_py)?;
        Ok(Array1::from_iter(n.into_iter().map(|v| v as i64)).into_pyarray(py))
    }
    /// Averaged outward unit normals at the nodes of ``boundary_nodes(name)``, (n, 2).
    fn boundary_normals<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let n = self.inner.boundary_normals("mesh", name).map_err(to_py)?;
        Ok(Array2::from_shape_fn((n.len(), 2), |(i, j)| n[i][j]).into_pyarray(py))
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

#[pyclass(module = "thermocontact._core", frozen)]
#[derive(Clone)]
struct Material {
    inner: CoreMaterial,
}

#[pymethods]
impl Material {
    #[new]
    #[allow(non_snake_case)]
    fn new(E: f64, nu: f64, k: f64, alpha: f64) -> PyResult<Self> {
        let inner = CoreMaterial { e: E, nu, k, alpha };
        inner.validate("").map_err(to_py)?;
        Ok(Material { inner })
    }
    #[getter(E)]
    fn e(&self) -> f64 {
        self.inner.e
    }
    #[getter]
    fn nu(&self) -> f64 {
        self.inner.nu
    }
    #[getter]
    fn k(&self) -> f64 {
        self.inner.k
    }
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.alpha
    }
    fn __repr__(&self) -> String {
        format!("Material(E={}, nu={}, k={}, alpha={})", self.inner.e, self.inner.nu, self.inner.k, self.inner.alpha)
    }
}

#[pyclass(module = "thermocontact._core")]
struct Body {
    spec: BodySpec,
}

fn comp(dof: &str) -> PyResult<usize> {
    match dof {
        "x" => Ok(0),
        "y" => Ok(1),
        _ => Err(input(format!("dof must be 'x' or 'y', got '{dof}'"))),
    }
}

impl Body {
    fn nodes(&self, boundary: &str) -> PyResult<Vec<usize>> {
        self.spec.mesh.boundary_nodes(&self.spec.name, boundary).map_err(to_py)
    }
    fn check_boundary(&self, boundary: &str) -> PyResult<()> {
        self.spec.mesh.boundary(&self.spec.name, boundary).map(|_| ()).map_err(to_py)
    }
}

#[pymethods]
impl Body {
    #[new]
    #[pyo3(signature = (name, mesh, material, gauss=None))]
    fn new(name: &str, mesh: &Mesh, material: &Material, gauss: Option<usize>) -> PyResult<Self> {
        let mut spec = BodySpec::new(name, mesh.inner.clone(), material.inner);
        spec.gauss = gauss;
        spec.validate().map_err(to_py)?;
        Ok(Body { spec })
    }
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }
    #[getter]
    fn mesh(&self) -> Mesh {
        Mesh { inner: self.spec.mesh.clone() }
    }
    #[pyo3(signature = (boundary, dof, value=0.0, ramp=false))]
    fn fix(&mut self, boundary: &str, dof: &str, value: f64, ramp: bool) -> PyResult<()> {
        let nodes = self.nodes(boundary)?;
        self.spec.bcs.push(Bc::Displacement { nodes, comp: comp(dof)?, value: Load::new(value, ramp) });
        self.spec.validate().map_err(to_py)
    }
    #[pyo3(signature = (nodes, dof, value=0.0, ramp=false))]
    fn fix_nodes(&mut self, nodes: PyReadonlyArray1<'_, i64>, dof: &str, value: f64, ramp: bool) -> PyResult<()> {
        let nodes = nodes
            .as_array()
            .iter()
            .map(|&v| usize::try_from(v).map_err(|_| input(format!("body '{}': negative node index {v}", self.spec.name))))
            .collect::<PyResult<Vec<_>>>()?;
        self.spec.bcs.push(Bc::Displacement { nodes, comp: comp(dof)?, value: Load::new(value, ramp) });
        self.spec.validate().map_err(|e| {
            self.spec.bcs.pop();
            to_py(e)
        })
    }
    #[pyo3(signature = (nodes, value, ramp=true))]
    fn temperature_nodes(&mut self, nodes: PyReadonlyArray1<'_, i64>, value: f64, ramp: bool) -> PyResult<()> {
        let nodes = nodes
            .as_array()
            .iter()
            .map(|&v| usize::try_from(v).map_err(|_| input(format!("body '{}': negative node index {v}", self.spec.name))))
            .collect::<PyResult<Vec<_>>>()?;
        self.spec.bcs.push(Bc::Temperature { nodes, value: Load::new(value, ramp) });
        self.spec.validate().map_err(|e| {
            self.spec.bcs.pop();
            to_py(e)
        })
    }
    #[pyo3(signature = (boundary, value, ramp=true))]
    fn temperature(&mut self, boundary: &str, value: f64, ramp: bool) -> PyResult<()> {
        let nodes = self.nodes(boundary)?;
        self.spec.bcs.push(Bc::Temperature { nodes, value: Load::new(value, ramp) });
        self.spec.validate().map_err(to_py)
    }
    #[pyo3(signature = (boundary, tx, ty, ramp=true))]
    fn traction(&mut self, boundary: &str, tx: f64, ty: f64, ramp: bool) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.spec.bcs.push(Bc::Traction { boundary: boundary.into(), tx: Load::new(tx, ramp), ty: Load::new(ty, ramp) });
        self.spec.validate().map_err(to_py)
    }
    #[pyo3(signature = (boundary, p, ramp=true))]
    fn pressure(&mut self, boundary: &str, p: f64, ramp: bool) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.spec.bcs.push(Bc::Pressure { boundary: boundary.into(), p: Load::new(p, ramp) });
        self.spec.validate().map_err(to_py)
    }
    #[pyo3(signature = (boundary, q, ramp=true))]
    fn heat_flux(&mut self, boundary: &str, q: f64, ramp: bool) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.spec.bcs.push(Bc::HeatFlux { boundary: boundary.into(), q: Load::new(q, ramp) });
        self.spec.validate().map_err(to_py)
    }
    #[pyo3(signature = (boundary, h, t_inf, ramp=false))]
    fn convection(&mut self, boundary: &str, h: f64, t_inf: f64, ramp: bool) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.spec.bcs.push(Bc::Convection { boundary: boundary.into(), h, t_inf: Load::new(t_inf, ramp) });
        self.spec.validate().map_err(|e| {
            self.spec.bcs.pop();
            to_py(e)
        })
    }
    fn free_modes(&mut self, modes: Vec<String>) -> PyResult<()> {
        let mut m = modes.iter().map(|s| RigidMode::parse(s)).collect::<tc_core::Result<Vec<_>>>().map_err(to_py)?;
        m.sort();
        m.dedup();
        self.spec.free_modes = m;
        Ok(())
    }

    /// Plain thermo-elastic solve without contact.
    #[pyo3(signature = (load_factor=1.0))]
    fn solve<'py>(&self, py: Python<'py>, load_factor: f64) -> PyResult<Bound<'py, PyDict>> {
        let spec = self.spec.clone();
        let (b, f, st, fl, r, ts) = guarded(py, move || {
            let n = spec.mesh.n_nodes();
            let thermal = spec.has_thermal_load();
            let b = CoreBody::new(spec, thermal, &vec![false; n])?;
            let t0 = std::time::Instant::now();
            let f = b.solve(load_factor, None, None);
            let (st, fl) = b.stresses(&f);
            let (r, _) = b.reactions(&f, load_factor, None);
            let ts = t0.elapsed().as_secs_f64();
            Ok((b.timings, f, st, fl, r, ts))
        })?;
        let n = st.len();
        let d = PyDict::new(py);
        d.set_item("u", Array2::from_shape_fn((n, 2), |(i, j)| f.u[2 * i + j]).into_pyarray(py))?;
        d.set_item("T", Array1::from(f.t).into_pyarray(py))?;
        d.set_item("stress", Array2::from_shape_fn((n, 4), |(i, j)| st[i][j]).into_pyarray(py))?;
        d.set_item("flux", Array2::from_shape_fn((n, 2), |(i, j)| fl[i][j]).into_pyarray(py))?;
        d.set_item("reaction", Array1::from(r.to_vec()).into_pyarray(py))?;
        let t = PyDict::new(py);
        t.set_item("assembly", b.assembly)?;
        t.set_item("factorization", b.factorization)?;
        t.set_item("solve", ts)?;
        d.set_item("timings", t)?;
        Ok(d)
    }

    /// Constrained K_uu (free DOFs) as CSC: (indptr, indices, data, n).
    fn stiffness_csc<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, numpy::PyArray1<i64>>, Bound<'py, numpy::PyArray1<i64>>, Bound<'py, numpy::PyArray1<f64>>, usize)> {
        let spec = self.spec.clone();
        let (ip, ix, dv, n) = guarded(py, move || {
            let nn = spec.mesh.n_nodes();
            let b = CoreBody::new(spec, false, &vec![false; nn])?;
            let k = &b.mech.k;
            let free = &b.mech.free;
            let sym = k.symbolic();
            let (mut ip, mut ix, mut dv) = (vec![0i64], Vec::new(), Vec::new());
            for c in 0..k.ncols() {
                if free[c] == usize::MAX {
                    continue;
                }
                let range = sym.col_range(c);
                let mut col: Vec<(i64, f64)> = sym.row_idx()[range.clone()]
                    .iter()
                    .zip(&k.val()[range])
                    .filter(|(r, _)| free[**r] != usize::MAX)
                    .map(|(r, v)| (free[*r] as i64, *v))
                    .collect();
                col.sort_by_key(|e| e.0);
                for (r, v) in col {
                    ix.push(r);
                    dv.push(v);
                }
                ip.push(ix.len() as i64);
            }
            Ok((ip, ix, dv, b.mech.n_free))
        })?;
        Ok((Array1::from(ip).into_pyarray(py), Array1::from(ix).into_pyarray(py), Array1::from(dv).into_pyarray(py), n))
    }
    fn __repr__(&self) -> String {
        format!("Body('{}', {} nodes, {} boundary conditions)", self.spec.name, self.spec.mesh.n_nodes(), self.spec.bcs.len())
    }
}

#[pyclass(module = "thermocontact._core")]
struct Problem {
    specs: Vec<BodySpec>,
    pairs: Vec<Pair>,
    built: Option<std::sync::Arc<CoreProblem>>,
    memory_limit_mb: f64,
}

const KNOWN_OPTIONS: [&str; 12] = [
    "method",
    "max_pivots",
    "max_restarts",
    "warm_start",
    "pairing",
    "verify_tol",
    "max_iterations",
    "penalty_factor",
    "kn",
    "kt",
    "hc",
    "penetration_tol",
];

macro_rules! opt_get {
    ($d:expr, $key:expr, $t:ty) => {{
        let r: PyResult<Option<$t>> = match $d {
            Some(d) => match d.get_item($key)? {
                Some(v) if !v.is_none() => Ok(Some(v.extract::<$t>().map_err(|e| input(format!("option '{}': {}", $key, e)))?)),
                _ => Ok(None),
            },
            None => Ok(None),
        };
        r
    }};
}

/// Integer node indices from any array-like (int64 copy).
fn int_array(x: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<i64>> {
    let np = x.py().import("numpy")?;
    let a = np.call_method1("asarray", (x,))?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if kind != "i" && kind != "u" {
        return Err(ContactError::new_err(format!("add_pairs: {what} must hold integer node indices (got dtype kind '{kind}')")));
    }
    let a = np.call_method1("ascontiguousarray", (a.call_method1("astype", ("int64",))?.call_method0("ravel")?,))?;
    let arr: PyReadonlyArray1<'_, i64> = a.extract()?;
    Ok(arr.as_array().to_vec())
}

/// Floats from any array-like broadcast to `shape` (row-major copy).
fn float_array(x: &Bound<'_, PyAny>, shape: &[usize], what: &str) -> PyResult<Vec<f64>> {
    let py = x.py();
    let np = py.import("numpy")?;
    let a = np.call_method1("asarray", (x, "float64")).map_err(|e| ContactError::new_err(format!("add_pairs: {what}: {e}")))?;
    let shp = pyo3::types::PyTuple::new(py, shape)?;
    let b = np
        .call_method1("broadcast_to", (a, shp))
        .map_err(|e| ContactError::new_err(format!("add_pairs: {what} cannot be broadcast to shape {shape:?}: {e}")))?;
    let c = np.call_method1("ascontiguousarray", (b.call_method0("ravel")?,))?;
    let arr: PyReadonlyArray1<'_, f64> = c.extract()?;
    Ok(arr.as_array().to_vec())
}

#[pymethods]
impl Problem {
    #[new]
    #[pyo3(signature = (bodies, memory_limit_mb=2048.0))]
    fn new(bodies: Vec<PyRef<'_, Body>>, memory_limit_mb: f64) -> PyResult<Self> {
        if !(memory_limit_mb > 0.0) {
            return Err(input(format!("memory_limit_mb = {memory_limit_mb} must be > 0")));
        }
        Ok(Problem { specs: bodies.iter().map(|b| b.spec.clone()).collect(), pairs: Vec::new(), built: None, memory_limit_mb })
    }

    #[pyo3(signature = (body1, nodes1, body2, nodes2, normals, gaps, rigid_temperature=None, rigid_temperature_ramp=false))]
    #[allow(clippy::too_many_arguments)]
    fn add_pairs(
        &mut self,
        body1: usize,
        nodes1: &Bound<'_, PyAny>,
        body2: Option<usize>,
        nodes2: Option<&Bound<'_, PyAny>>,
        normals: &Bound<'_, PyAny>,
        gaps: &Bound<'_, PyAny>,
        rigid_temperature: Option<f64>,
        rigid_temperature_ramp: bool,
    ) -> PyResult<()> {
        let n1 = int_array(nodes1, "nodes1")?;
        let p = n1.len();
        // array-likes are accepted; a single normal or gap is broadcast to every pair
        let nrv = float_array(normals, &[p, 2], "normals")?;
        let g = float_array(gaps, &[p], "gaps")?;
        let nr = |i: usize, j: usize| nrv[2 * i + j];
        let n2: Option<Vec<i64>> = nodes2.map(|a| int_array(a, "nodes2")).transpose()?;
        if body2.is_some() != n2.is_some() || n2.as_ref().is_some_and(|v| v.len() != p) {
            return Err(ContactError::new_err("add_pairs: body2 and nodes2 must be given together, with one node per pair".to_string()));
        }
        if body2.is_some() && rigid_temperature.is_some() {
            return Err(ContactError::new_err("add_pairs: rigid_temperature applies to a rigid body (body2=None) only".to_string()));
        }
        let base = self.pairs.len();
        let ix = |v: i64, i: usize| {
            usize::try_from(v).map_err(|_| ContactError::new_err(format!("contact pair {}: negative node index {v}", base + i)))
        };
        let mut new = Vec::with_capacity(p);
        for i in 0..p {
            new.push(Pair {
                a: NodeRef { body: body1, node: ix(n1[i], i)? },
                b: match (&body2, &n2) {
                    (Some(b), Some(v)) => Some(NodeRef { body: *b, node: ix(v[i], i)? }),
                    _ => None,
                },
                normal: [nr(i, 0), nr(i, 1)],
                gap0: g[i],
                rigid_temperature: rigid_temperature.map(|t| Load::new(t, rigid_temperature_ramp)),
            });
        }
        self.pairs.extend(new);
        self.built = None;
        Ok(())
    }

    #[getter]
    fn n_pairs(&self) -> usize {
        self.pairs.len()
    }

    /// Factorise and condense; returns stage timings (s).
    fn setup<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (specs, pairs, lim) = (self.specs.clone(), self.pairs.clone(), self.memory_limit_mb);
        let pb = guarded(py, move || CoreProblem::new(specs, pairs, lim))?;
        let t = &pb.setup_timings;
        let d = PyDict::new(py);
        d.set_item("assembly", t.assembly)?;
        d.set_item("factorization", t.factorization)?;
        d.set_item("condensation", t.condensation)?;
        d.set_item("thermal", pb.thermal)?;
        self.built = Some(std::sync::Arc::new(pb));
        Ok(d)
    }

    #[pyo3(signature = (mu, increments, options=None))]
    fn solve<'py>(
        &mut self,
        py: Python<'py>,
        mu: f64,
        increments: i64,
        options: Option<Bound<'py, PyDict>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if increments < 1 {
            return Err(input(format!("increments = {increments} must be >= 1")));
        }
        let mut opt = SolveOptions::default();
        if let Some(d) = &options {
            for k in d.keys() {
                let k: String = k.extract()?;
                if !KNOWN_OPTIONS.contains(&k.as_str()) {
                    return Err(input(format!("unknown solver option '{k}' (known: {})", KNOWN_OPTIONS.join(", "))));
                }
            }
        }
        opt.lcp.max_pivots = opt_get!(&options, "max_pivots", usize)?;
        opt.lcp.max_restarts = opt_get!(&options, "max_restarts", usize)?;
        if let Some(v) = opt_get!(&options, "warm_start", bool)? {
            opt.warm_start = v;
        }
        if let Some(v) = opt_get!(&options, "pairing", bool)? {
            opt.pairing = v;
        }
        if let Some(v) = opt_get!(&options, "verify_tol", f64)? {
            opt.lcp.verify_tol = v;
        }
        if let Some(v) = opt_get!(&options, "method", String)? {
            opt.method = tc_core::Method::parse(&v).map_err(to_py)?;
        }
        if let Some(v) = opt_get!(&options, "max_iterations", usize)? {
            opt.max_iterations = v;
        }
        if let Some(v) = opt_get!(&options, "penalty_factor", f64)? {
            if !(v > 0.0 && v.is_finite()) {
                return Err(input(format!("option 'penalty_factor' = {v} must be finite and > 0")));
            }
            opt.penalty.factor = v;
        }
        opt.penalty.kn = opt_get!(&options, "kn", f64)?;
        opt.penalty.kt = opt_get!(&options, "kt", f64)?;
        opt.penalty.hc = opt_get!(&options, "hc", f64)?;
        opt.penalty.penetration_tol = opt_get!(&options, "penetration_tol", f64)?;
        if self.built.is_none() {
            self.setup(py)?;
        }
        let pb = self.built.clone().expect("set up above");
        let pb2 = pb.clone();
        let sol = guarded(py, move || pb2.solve(mu, increments as usize, &opt))?;
        solution_dict(py, &pb, &sol)
    }
    fn __repr__(&self) -> String {
        format!("Problem({} bodies, {} pairs)", self.specs.len(), self.pairs.len())
    }
}

fn solution_dict<'py>(py: Python<'py>, pb: &CoreProblem, sol: &Solution) -> PyResult<Bound<'py, PyDict>> {
    let k = sol.increments.len();
    let p = pb.pairs.len();
    let d = PyDict::new(py);
    d.set_item("mu", sol.mu)?;
    d.set_item("method", sol.method.name())?;
    d.set_item("increments", k)?;
    d.set_item("load_factor", Array1::from_iter(sol.increments.iter().map(|i| i.lam)).into_pyarray(py))?;
    let xy: Vec<[f64; 2]> = pb.pairs.iter().map(|q| pb.bodies[q.a.body].spec.mesh.coords()[q.a.node]).collect();
    d.set_item("pair_x", Array1::from_iter(xy.iter().map(|c| c[0])).into_pyarray(py))?;
    d.set_item("pair_y", Array1::from_iter(xy.iter().map(|c| c[1])).into_pyarray(py))?;
    let grid = |f: &dyn Fn(&tc_core::increments::Increment) -> &Vec<f64>| Array2::from_shape_fn((k, p), |(a, b)| f(&sol.increments[a])[b]);
    d.set_item("P", grid(&|i| &i.p).into_pyarray(py))?;
    d.set_item("S_T", grid(&|i| &i.s).into_pyarray(py))?;
    d.set_item("Q", grid(&|i| &i.q).into_pyarray(py))?;
    d.set_item("gap", grid(&|i| &i.gap).into_pyarray(py))?;
    d.set_item("slip", grid(&|i| &i.slip).into_pyarray(py))?;
    d.set_item("pressure", grid(&|i| &i.pressure).into_pyarray(py))?;
    d.set_item("shear", grid(&|i| &i.shear).into_pyarray(py))?;
    d.set_item("T1", grid(&|i| &i.t1).into_pyarray(py))?;
    d.set_item("T2", grid(&|i| &i.t2).into_pyarray(py))?;
    let code = |s: Status| s as i8;
    d.set_item("status", Array2::from_shape_fn((k, p), |(a, b)| code(sol.increments[a].status[b])).into_pyarray(py))?;
    d.set_item("pivots", Array1::from_iter(sol.increments.iter().map(|i| i.pivots as i64)).into_pyarray(py))?;
    d.set_item("lcp_seconds", Array1::from_iter(sol.increments.iter().map(|i| i.lcp_seconds)).into_pyarray(py))?;
    d.set_item("iterations", Array1::from_iter(sol.increments.iter().map(|i| i.iterations as i64)).into_pyarray(py))?;
    d.set_item("penetration", Array1::from_iter(sol.increments.iter().map(|i| i.penetration)).into_pyarray(py))?;
    d.set_item("elastic_slip", Array1::from_iter(sol.increments.iter().map(|i| i.elastic_slip)).into_pyarray(py))?;
    d.set_item("restarts", Array1::from_iter(sol.increments.iter().map(|i| i.restarts as i64)).into_pyarray(py))?;
    d.set_item("warm", Array1::from_iter(sol.increments.iter().map(|i| i.start != StartKind::Cold)).into_pyarray(py))?;
    d.set_item("residual", Array1::from_iter(sol.increments.iter().map(|i| i.residual)).into_pyarray(py))?;
    d.set_item("thermal_violations", Array1::from_iter(sol.increments.iter().map(|i| i.thermal_violations.len() as i64)).into_pyarray(py))?;
    d.set_item(
        "support_residual",
        Array1::from_iter(sol.increments.iter().map(|i| i.support_residual.iter().cloned().fold(0.0, f64::max))).into_pyarray(py),
    )?;
    let nm = pb.modes.len();
    d.set_item("rigid", Array2::from_shape_fn((k, nm), |(a, b)| sol.increments[a].phi[b]).into_pyarray(py))?;
    d.set_item("lcp_size", sol.lcp_size)?;
    d.set_item("friction_rows", sol.friction_rows)?;
    d.set_item("thermal_rows", sol.thermal_rows)?;
    let bodies = pyo3::types::PyList::empty(py);
    for (b, body) in pb.bodies.iter().enumerate() {
        let n = body.n_nodes();
        let bd = PyDict::new(py);
        bd.set_item("name", body.name())?;
        bd.set_item("u", Array3::from_shape_fn((k, n, 2), |(a, i, j)| sol.increments[a].fields[b].u[2 * i + j]).into_pyarray(py))?;
        bd.set_item("T", Array2::from_shape_fn((k, n), |(a, i)| sol.increments[a].fields[b].t[i]).into_pyarray(py))?;
        let mut st = Array3::<f64>::zeros((k, n, 4));
        let mut fl = Array3::<f64>::zeros((k, n, 2));
        for (a, inc) in sol.increments.iter().enumerate() {
            let (s, q) = body.stresses(&inc.fields[b]);
            for i in 0..n {
                for j in 0..4 {
                    st[(a, i, j)] = s[i][j];
                }
                fl[(a, i, 0)] = q[i][0];
                fl[(a, i, 1)] = q[i][1];
            }
        }
        bd.set_item("stress", st.into_pyarray(py))?;
        bd.set_item("flux", fl.into_pyarray(py))?;
        bd.set_item("reaction", Array2::from_shape_fn((k, 2), |(a, j)| sol.increments[a].reactions[b][j]).into_pyarray(py))?;
        bodies.append(bd)?;
    }
    d.set_item("bodies", bodies)?;
    let t = &sol.timings;
    let td = PyDict::new(py);
    for (name, v) in [
        ("assembly", t.assembly),
        ("factorization", t.factorization),
        ("condensation", t.condensation),
        ("lcp_build", t.lcp_build),
        ("lcp", t.lcp),
        ("recovery", t.recovery),
    ] {
        td.set_item(name, v)?;
    }
    d.set_item("timings", td)?;
    Ok(d)
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<Mesh>()?;
    m.add_class::<Material>()?;
    m.add_class::<Body>()?;
    m.add_class::<Problem>()?;
    for (name, ty) in [
        ("ThermocontactError", py.get_type::<ThermocontactError>()),
        ("InputError", py.get_type::<InputError>()),
        ("MaterialError", py.get_type::<MaterialError>()),
        ("MeshError", py.get_type::<MeshError>()),
        ("BoundaryError", py.get_type::<BoundaryError>()),
        ("ContactError", py.get_type::<ContactError>()),
        ("RigidBodyError", py.get_type::<RigidBodyError>()),
        ("MemoryLimitError", py.get_type::<MemoryLimitError>()),
        ("SolverError", py.get_type::<SolverError>()),
        ("FactorizationError", py.get_type::<FactorizationError>()),
        ("LcpRayTermination", py.get_type::<LcpRayTermination>()),
        ("PivotLimit", py.get_type::<PivotLimit>()),
        ("CyclingError", py.get_type::<CyclingError>()),
        ("NoEquilibrium", py.get_type::<NoEquilibrium>()),
        ("VerificationError", py.get_type::<VerificationError>()),
        ("StatusOscillation", py.get_type::<StatusOscillation>()),
        ("NewtonDivergence", py.get_type::<NewtonDivergence>()),
        ("PenetrationError", py.get_type::<PenetrationError>()),
    ] {
        m.add(name, ty)?;
    }
    Ok(())
}
