//! `Body`: a mesh, a material and boundary conditions. Every change bumps the
//! body's revision, so that a Problem it joined sets itself up again.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::body::{Bc, Body as CoreBody, BodySpec, Load};
use tc_core::{Formulation, RigidMode};

use crate::convert;
use crate::errors::{guarded, input, to_py, InputError};
use crate::material::Material;
use crate::mesh::Mesh;

fn input_err(s: String) -> PyErr {
    InputError::new_err(s)
}

/// A deformable body: mesh, material, boundary conditions.
///
/// ``formulation`` is "plane_strain" (default, per unit thickness),
/// "plane_stress" (needs ``thickness``, mm; forces are totals over it) or
/// "axisymmetric" (x = r >= 0, y = z; forces and heat flows are totals over
/// the circumference, 2*pi*r). ``t_ref`` is the stress-free temperature
/// (degC): stresses follow theta - t_ref.
///
/// Every load value is ``constant + ramped * lambda`` where lambda is the
/// load factor k/N of increment k; ``ramp=True`` puts ``value`` in the ramped
/// part, ``ramp=False`` in the constant part. A Body may be changed after it
/// joined a Problem: the Problem then sets itself up again before its next solve.
#[pyclass(module = "thermocontact._core")]
pub struct Body {
    pub spec: BodySpec,
    /// Incremented by every change.
    pub revision: u64,
}

/// A load: `value` on the given amplitude channel (or on the ramp / constant
/// channel by `ramp`), plus a constant `base`.
fn load(value: f64, ramp: bool, amplitude: Option<usize>, base: f64) -> Load {
    let l = Load::on(amplitude.unwrap_or(if ramp { Load::RAMP } else { Load::CONSTANT }), value);
    if base != 0.0 {
        l.plus(Load::CONSTANT, base)
    } else {
        l
    }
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
    fn node_list(&self, nodes: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
        convert::indices(nodes, &format!("body '{}': nodes", self.spec.name), input_err)
    }
    fn check_boundary(&self, boundary: &str) -> PyResult<()> {
        self.spec.mesh.boundary(&self.spec.name, boundary).map(|_| ()).map_err(to_py)
    }
    /// Adds a boundary condition if the body stays valid with it.
    fn push(&mut self, bc: Bc) -> PyResult<()> {
        self.spec.bcs.push(bc);
        if let Err(e) = self.spec.validate() {
            self.spec.bcs.pop();
            return Err(to_py(e));
        }
        self.revision += 1;
        Ok(())
    }
}

#[pymethods]
impl Body {
    #[new]
    #[pyo3(signature = (name, mesh, material, gauss=None, *, formulation="plane_strain", thickness=None, t_ref=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &str,
        mesh: &Mesh,
        material: &Material,
        gauss: Option<usize>,
        formulation: &str,
        thickness: Option<f64>,
        t_ref: f64,
    ) -> PyResult<Self> {
        let mut spec = BodySpec::new(name, mesh.inner.clone(), material.inner);
        spec.gauss = gauss;
        spec.formulation = Formulation::parse(name, formulation, thickness).map_err(to_py)?;
        spec.t_ref = t_ref;
        spec.validate().map_err(to_py)?;
        Ok(Body { spec, revision: 0 })
    }
    #[getter]
    fn name(&self) -> &str {
        &self.spec.name
    }
    #[getter]
    fn mesh(&self) -> Mesh {
        Mesh { inner: self.spec.mesh.clone() }
    }
    #[getter]
    fn material(&self) -> Material {
        Material { inner: self.spec.material }
    }
    /// "plane_strain", "plane_stress" or "axisymmetric".
    #[getter]
    fn formulation(&self) -> &'static str {
        self.spec.formulation.name()
    }
    /// Plane-stress thickness (mm); None for the other formulations.
    #[getter]
    fn thickness(&self) -> Option<f64> {
        self.spec.formulation.thickness()
    }
    /// Stress-free (reference) temperature, degC.
    #[getter]
    fn t_ref(&self) -> f64 {
        self.spec.t_ref
    }
    /// Prescribed displacement (mm) of component ``dof`` on a boundary's nodes:
    /// ``base + value·a(t)`` where a is the ramp (``ramp``), the constant 1, or
    /// the amplitude channel ``amplitude`` of the load history.
    #[pyo3(signature = (boundary, dof, value=0.0, ramp=false, *, amplitude=None, base=0.0))]
    fn fix(&mut self, boundary: &str, dof: &str, value: f64, ramp: bool, amplitude: Option<usize>, base: f64) -> PyResult<()> {
        let nodes = self.nodes(boundary)?;
        self.push(Bc::Displacement { nodes, comp: comp(dof)?, value: load(value, ramp, amplitude, base) })
    }
    /// Prescribed displacement on listed nodes (any integer array-like); as ``fix``.
    #[pyo3(signature = (nodes, dof, value=0.0, ramp=false, *, amplitude=None, base=0.0))]
    fn fix_nodes(
        &mut self,
        nodes: &Bound<'_, PyAny>,
        dof: &str,
        value: f64,
        ramp: bool,
        amplitude: Option<usize>,
        base: f64,
    ) -> PyResult<()> {
        let nodes = self.node_list(nodes)?;
        self.push(Bc::Displacement { nodes, comp: comp(dof)?, value: load(value, ramp, amplitude, base) })
    }
    /// Prescribed temperature (degC) on listed nodes (any integer array-like); as ``temperature``.
    #[pyo3(signature = (nodes, value, ramp=true, *, amplitude=None, base=0.0))]
    fn temperature_nodes(&mut self, nodes: &Bound<'_, PyAny>, value: f64, ramp: bool, amplitude: Option<usize>, base: f64) -> PyResult<()> {
        let nodes = self.node_list(nodes)?;
        self.push(Bc::Temperature { nodes, value: load(value, ramp, amplitude, base) })
    }
    /// Prescribed temperature (degC) on a boundary's nodes: ``base + value·a(t)``
    /// (T0 + dT·lambda is ``base=T0, value=dT, ramp=True``).
    #[pyo3(signature = (boundary, value, ramp=true, *, amplitude=None, base=0.0))]
    fn temperature(&mut self, boundary: &str, value: f64, ramp: bool, amplitude: Option<usize>, base: f64) -> PyResult<()> {
        let nodes = self.nodes(boundary)?;
        self.push(Bc::Temperature { nodes, value: load(value, ramp, amplitude, base) })
    }
    /// Surface traction (tx, ty), MPa, times the ramp, the constant 1 or an amplitude channel.
    #[pyo3(signature = (boundary, tx, ty, ramp=true, *, amplitude=None))]
    fn traction(&mut self, boundary: &str, tx: f64, ty: f64, ramp: bool, amplitude: Option<usize>) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.push(Bc::Traction { boundary: boundary.into(), tx: load(tx, ramp, amplitude, 0.0), ty: load(ty, ramp, amplitude, 0.0) })
    }
    /// Normal pressure p (MPa, positive pushes into the body).
    #[pyo3(signature = (boundary, p, ramp=true, *, amplitude=None))]
    fn pressure(&mut self, boundary: &str, p: f64, ramp: bool, amplitude: Option<usize>) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.push(Bc::Pressure { boundary: boundary.into(), p: load(p, ramp, amplitude, 0.0) })
    }
    /// Prescribed heat flux into the body, W/mm^2.
    #[pyo3(signature = (boundary, q, ramp=true, *, amplitude=None))]
    fn heat_flux(&mut self, boundary: &str, q: f64, ramp: bool, amplitude: Option<usize>) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.push(Bc::HeatFlux { boundary: boundary.into(), q: load(q, ramp, amplitude, 0.0) })
    }
    /// Convection h (W/(mm^2 degC)) to an ambient temperature t_inf (degC): ``base + t_inf·a(t)``.
    #[pyo3(signature = (boundary, h, t_inf, ramp=false, *, amplitude=None, base=0.0))]
    fn convection(&mut self, boundary: &str, h: f64, t_inf: f64, ramp: bool, amplitude: Option<usize>, base: f64) -> PyResult<()> {
        self.check_boundary(boundary)?;
        self.push(Bc::Convection { boundary: boundary.into(), h, t_inf: load(t_inf, ramp, amplitude, base) })
    }
    /// Declare the rigid-body motions ("tx", "ty", "rz") the supports leave free (eq 1, 45-49).
    fn free_modes(&mut self, modes: Vec<String>) -> PyResult<()> {
        let mut m = modes
            .iter()
            .map(|s| RigidMode::parse(s).ok_or_else(|| input(format!("unknown rigid-body mode '{s}' (expected tx, ty or rz)"))))
            .collect::<PyResult<Vec<_>>>()?;
        m.sort();
        m.dedup();
        self.spec.free_modes = m;
        self.revision += 1;
        Ok(())
    }
    /// Number of changes made to the body since it was created.
    #[getter]
    fn revision(&self) -> u64 {
        self.revision
    }

    /// Plain thermo-elastic solve without contact at ``load_factor``.
    /// Returns u (n,2), T (n,), stress (n,4) [sxx, syy, sxy, s_out], flux (n,2),
    /// reaction (2,), timings (dict of seconds). s_out is szz (plane strain),
    /// 0 (plane stress) or the hoop stress s_tt (axisymmetric).
    #[pyo3(signature = (load_factor=1.0))]
    fn solve<'py>(&self, py: Python<'py>, load_factor: f64) -> PyResult<Bound<'py, PyDict>> {
        let spec = self.spec.clone();
        let s = guarded(py, move || CoreBody::solve_standalone(spec, load_factor))?;
        let n = s.fields.t.len();
        let d = PyDict::new(py);
        d.set_item("u", Array2::from_shape_fn((n, 2), |(i, j)| s.fields.u[2 * i + j]).into_pyarray(py))?;
        d.set_item("T", convert::vec1(py, s.fields.t.iter().copied()))?;
        d.set_item("stress", Array2::from_shape_fn((n, 4), |(i, j)| s.recovered.stress[i][j]).into_pyarray(py))?;
        d.set_item("flux", Array2::from_shape_fn((n, 2), |(i, j)| s.recovered.flux[i][j]).into_pyarray(py))?;
        d.set_item("reaction", convert::vec1(py, s.reaction))?;
        let t = PyDict::new(py);
        t.set_item("assembly", s.timings.assembly)?;
        t.set_item("factorization", s.timings.factorization)?;
        t.set_item("solve", s.solve_seconds)?;
        d.set_item("timings", t)?;
        Ok(d)
    }

    /// Constrained K_uu (free DOFs) as CSC (indptr, indices, data, n), full symmetric.
    #[allow(clippy::type_complexity)]
    fn stiffness_csc<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<i64>>, Bound<'py, PyArray1<f64>>, usize)> {
        let spec = self.spec.clone();
        let k = guarded(py, move || CoreBody::free_stiffness(spec))?;
        let sym = k.symbolic();
        let ip = convert::ivec1(py, sym.col_ptr().iter().map(|&v| v as i64));
        let ix = convert::ivec1(py, sym.row_idx().iter().map(|&v| v as i64));
        Ok((ip, ix, convert::vec1(py, k.val().iter().copied()), k.nrows()))
    }
    fn __repr__(&self) -> String {
        format!("Body('{}', {} nodes, {} boundary conditions)", self.spec.name, self.spec.mesh.n_nodes(), self.spec.bcs.len())
    }
}
