//! Isotropic thermo-elastic material in plane strain.

use crate::error::{Error, Result};
use nalgebra::Matrix3;

/// Isotropic material: Young's modulus `e` (MPa), Poisson's ratio `nu`,
/// conductivity `k` (W/(mm·°C)), expansion coefficient `alpha` (1/°C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub e: f64,
    pub nu: f64,
    pub k: f64,
    pub alpha: f64,
}

impl Material {
    /// Validates the constants; `body` names the owner in the error.
    pub fn validate(&self, body: &str) -> Result<()> {
        let bad = |field, value, expected| Error::Material { body: body.to_string(), field, value, expected };
        if !self.e.is_finite() || self.e <= 0.0 {
            return Err(bad("E", self.e, "finite and > 0"));
        }
        if !self.nu.is_finite() || self.nu <= -1.0 || self.nu >= 0.5 {
            return Err(bad("nu", self.nu, "in (-1, 0.5)"));
        }
        if !self.k.is_finite() || self.k <= 0.0 {
            return Err(bad("k", self.k, "finite and > 0"));
        }
        if !self.alpha.is_finite() {
            return Err(bad("alpha", self.alpha, "finite"));
        }
        Ok(())
    }

    /// Lamé's first parameter λ.
    pub fn lambda(&self) -> f64 {
        self.e * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
    }

    /// Plane-strain elasticity matrix C (Voigt: xx, yy, xy engineering shear).
    pub fn c_plane_strain(&self) -> Matrix3<f64> {
        let f = self.e / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu));
        let (a, b, g) = (f * (1.0 - self.nu), f * self.nu, f * (1.0 - 2.0 * self.nu) / 2.0);
        Matrix3::new(a, b, 0.0, b, a, 0.0, 0.0, 0.0, g)
    }

    /// Thermal modulus β = E·α/(1−2ν): σ = C·ε − β·θ·(1, 1, 0) in plane strain (eq 4).
    pub fn beta(&self) -> f64 {
        self.e * self.alpha / (1.0 - 2.0 * self.nu)
    }
}
