//! `Material`: isotropic thermo-elastic constants.

use pyo3::prelude::*;

use tc_core::Material as CoreMaterial;

use crate::errors::to_py;

/// Isotropic thermo-elastic material: E (MPa), nu, k (W/(mm degC)),
/// alpha (1/degC). Immutable: its attributes are read-only.
#[pyclass(module = "thermocontact._core", frozen)]
#[derive(Clone)]
pub struct Material {
    pub inner: CoreMaterial,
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
    /// Young's modulus, MPa.
    #[getter(E)]
    fn e(&self) -> f64 {
        self.inner.e
    }
    /// Poisson's ratio.
    #[getter]
    fn nu(&self) -> f64 {
        self.inner.nu
    }
    /// Conductivity, W/(mm degC).
    #[getter]
    fn k(&self) -> f64 {
        self.inner.k
    }
    /// Thermal expansion coefficient, 1/degC.
    #[getter]
    fn alpha(&self) -> f64 {
        self.inner.alpha
    }
    fn __repr__(&self) -> String {
        format!("Material(E={}, nu={}, k={}, alpha={})", self.inner.e, self.inner.nu, self.inner.k, self.inner.alpha)
    }
}
