//! The body formulation: which 2-D reduction of 3-D thermo-elasticity a body
//! uses. Coordinates are (x, y) in the plane, or (x, y) = (r, z) with r ≥ 0 for
//! an axisymmetric body. With ΔT = θ − T_ref (T_ref: the body's stress-free
//! temperature, `BodySpec::t_ref`, 0 °C by default):
//!
//! ```text
//!  plane strain (ε_zz = 0)                      ε = (ε_xx, ε_yy, 2ε_xy)ᵀ
//!     C = E/((1+ν)(1−2ν)) [[1−ν, ν, 0], [ν, 1−ν, 0], [0, 0, (1−2ν)/2]]
//!     σ = C ε − β ΔT (1, 1, 0)ᵀ,  β = Eα/(1−2ν);   σ_zz = λ(ε_xx+ε_yy) − β ΔT
//!  plane stress (σ_zz = 0), thickness t          ε = (ε_xx, ε_yy, 2ε_xy)ᵀ
//!     C = E/(1−ν²) [[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]]
//!     σ = C ε − β ΔT (1, 1, 0)ᵀ,  β = Eα/(1−ν)
//!     ε_zz = −ν/(1−ν) (ε_xx+ε_yy) + (1+ν)/(1−ν) α ΔT   (not an unknown)
//!  axisymmetric (r–z, no torsion)                ε = (ε_rr, ε_zz, 2ε_rz, ε_θθ)ᵀ,
//!     ε_rr = ∂u_r/∂r, ε_zz = ∂u_z/∂z, 2ε_rz = ∂u_r/∂z + ∂u_z/∂r, ε_θθ = u_r/r
//!     C = E/((1+ν)(1−2ν)) [[1−ν, ν, 0, ν], [ν, 1−ν, 0, ν], [0, 0, (1−2ν)/2, 0], [ν, ν, 0, 1−ν]]
//!     σ = C ε − β ΔT (1, 1, 0, 1)ᵀ,  β = Eα/(1−2ν)
//! ```
//!
//! Conduction is q = −k ∇θ in the plane (or in r–z) for all three.
//!
//! Integration weight (the measure dV = w dA, dS = w ds of every volume and
//! edge integral — K_uu, K_uθ, K_θθ, tractions, pressures, heat fluxes,
//! convection and the contact traction recovery):
//!
//! ```text
//!  plane strain  w = 1 (per unit thickness: forces N/mm·mm = N per mm of depth)
//!  plane stress  w = t (forces and heat flows are totals over the thickness, N, W)
//!  axisymmetric  w = 2π r (totals over the whole circumference, N, W)
//! ```
//!
//! The axisymmetric convention is ABAQUS's and CalculiX's for CAX elements: a
//! nodal force, a reaction or a contact force P is the force on the whole ring
//! of that node; tractions, pressures, fluxes and the recovered contact
//! pressure stay per unit area (MPa, W/mm²).
//!
//! The axis r = 0. Nodes may lie on it (r ≥ 0 is required: [`Formulation::validate`]
//! names the first node with r < 0). Gauss points are interior to the elements,
//! so r > 0 wherever u_r/r is integrated. Nodal stress recovery evaluates the
//! strain at the nodes, and there u_r/r is 0/0 on the axis: there it uses the
//! limit ε_θθ = ∂u_r/∂r (u_r = 0 on the axis by symmetry, then l'Hôpital), so
//! σ_θθ = σ_rr on the axis, as it must be. The radial displacement of axis
//! nodes is not constrained automatically: the 1/r hoop stiffness makes it
//! ≈ 0; prescribe u_x = 0 on the axis to make it exactly 0.
//!
//! Rigid-body modes: an axisymmetric body has one, the axial translation
//! (`ty`); u_r = const is not rigid (it strains the hoops), and there is no
//! in-plane rotation.

use nalgebra::{Matrix3, Matrix4};

use super::material::Material;
use super::mesh::Mesh;
use crate::error::{Error, Result};
use crate::mode::RigidMode;

/// How a body's 2-D model stands for the 3-D body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Formulation {
    /// ε_zz = 0, per unit thickness (1 mm): today's and the default.
    #[default]
    PlaneStrain,
    /// σ_zz = 0, a plate of `thickness` (mm).
    PlaneStress { thickness: f64 },
    /// A solid of revolution about the y axis: x = r ≥ 0, y = z; weight 2π r.
    Axisymmetric,
}

/// |r| at or below this fraction of the body's size counts as the axis r = 0.
pub const AXIS_TOL: f64 = 1e-10;

impl Formulation {
    /// `"plane_strain"`, `"plane_stress"` or `"axisymmetric"`.
    pub fn name(&self) -> &'static str {
        match self {
            Formulation::PlaneStrain => "plane_strain",
            Formulation::PlaneStress { .. } => "plane_stress",
            Formulation::Axisymmetric => "axisymmetric",
        }
    }

    /// Builds a formulation from its name; `thickness` is required for (and
    /// only accepted with) plane stress. `body` names the owner in the error.
    pub fn parse(body: &str, name: &str, thickness: Option<f64>) -> Result<Self> {
        let f = match (name, thickness) {
            ("plane_strain", None) => Formulation::PlaneStrain,
            ("axisymmetric", None) => Formulation::Axisymmetric,
            ("plane_stress", Some(t)) => Formulation::PlaneStress { thickness: t },
            ("plane_stress", None) => {
                return Err(Error::Input { what: format!("body '{body}': formulation 'plane_stress' needs a thickness") })
            }
            ("plane_strain" | "axisymmetric", Some(t)) => {
                return Err(Error::Input {
                    what: format!("body '{body}': thickness = {t} is only for 'plane_stress' (formulation is '{name}')"),
                })
            }
            _ => {
                return Err(Error::Input {
                    what: format!("body '{body}': unknown formulation '{name}' (expected plane_strain, plane_stress or axisymmetric)"),
                })
            }
        };
        Ok(f)
    }

    /// The plane-stress thickness, `None` otherwise.
    pub fn thickness(&self) -> Option<f64> {
        match self {
            Formulation::PlaneStress { thickness } => Some(*thickness),
            _ => None,
        }
    }

    pub fn is_axisymmetric(&self) -> bool {
        matches!(self, Formulation::Axisymmetric)
    }

    /// Integration weight w at a point whose first coordinate is `x` (= r):
    /// dV = w dA, dS = w ds.
    #[inline]
    pub fn weight(&self, x: f64) -> f64 {
        match self {
            Formulation::PlaneStrain => 1.0,
            Formulation::PlaneStress { thickness } => *thickness,
            Formulation::Axisymmetric => 2.0 * std::f64::consts::PI * x,
        }
    }

    /// The rigid-body modes this formulation has at all.
    pub fn rigid_modes(&self) -> &'static [RigidMode] {
        match self {
            Formulation::Axisymmetric => &[RigidMode::Ty],
            _ => &RigidMode::ALL,
        }
    }

    /// Validates the formulation for a body's mesh and declared free modes:
    /// a finite, positive thickness; r ≥ 0 at every node of an axisymmetric
    /// body (−[`AXIS_TOL`]·size is tolerated as round-off of the axis); only
    /// `ty` declared free for an axisymmetric body.
    pub fn validate(&self, body: &str, mesh: &Mesh, free_modes: &[RigidMode]) -> Result<()> {
        match self {
            Formulation::PlaneStrain => {}
            Formulation::PlaneStress { thickness } => {
                if !thickness.is_finite() || *thickness <= 0.0 {
                    return Err(Error::Input {
                        what: format!("body '{body}': plane_stress thickness = {thickness} is invalid (expected finite and > 0)"),
                    });
                }
            }
            Formulation::Axisymmetric => {
                let tol = AXIS_TOL * size(mesh.coords());
                if let Some((node, p)) = mesh.coords().iter().enumerate().find(|(_, p)| p[0] < -tol) {
                    return Err(Error::NegativeRadius { body: body.to_string(), node, r: p[0] });
                }
                if let Some(m) = free_modes.iter().find(|m| !self.rigid_modes().contains(m)) {
                    return Err(Error::Input {
                        what: format!(
                            "body '{body}': rigid-body mode '{m}' declared free, but an axisymmetric body has only 'ty' (axial translation)"
                        ),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Bounding-box diagonal of a node set.
pub(crate) fn size(x: &[[f64; 2]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in x {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt()
}

/// Plane-stress elasticity matrix (Voigt: xx, yy, xy engineering shear).
pub fn c_plane_stress(mat: &Material) -> Matrix3<f64> {
    let f = mat.e / (1.0 - mat.nu * mat.nu);
    Matrix3::new(f, f * mat.nu, 0.0, f * mat.nu, f, 0.0, 0.0, 0.0, f * (1.0 - mat.nu) / 2.0)
}

/// Plane-stress thermal modulus β = Eα/(1−ν).
pub fn beta_plane_stress(mat: &Material) -> f64 {
    mat.e * mat.alpha / (1.0 - mat.nu)
}

/// Axisymmetric elasticity matrix (Voigt: rr, zz, rz engineering shear, θθ).
pub fn c_axisymmetric(mat: &Material) -> Matrix4<f64> {
    let f = mat.e / ((1.0 + mat.nu) * (1.0 - 2.0 * mat.nu));
    let (a, b, g) = (f * (1.0 - mat.nu), f * mat.nu, f * (1.0 - 2.0 * mat.nu) / 2.0);
    Matrix4::new(a, b, 0.0, b, b, a, 0.0, b, 0.0, 0.0, g, 0.0, b, b, 0.0, a)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Vector3, Vector4};

    const M: Material = Material { e: 200_000.0, nu: 0.3, k: 0.05, alpha: 1.2e-5 };

    #[test]
    fn plane_stress_is_sigma_zz_free_3d() {
        // 3-D isotropic law with σ_zz = 0 solved for ε_zz gives C_ps and β_ps
        let c3 = c_axisymmetric(&M); // the 3-D normal block (rr, zz, ·, θθ) is the isotropic one
        let eps = Vector3::new(1e-3, -4e-4, 0.0);
        let dt = 30.0;
        let beta3 = M.beta();
        let ezz = -M.nu / (1.0 - M.nu) * (eps[0] + eps[1]) + (1.0 + M.nu) / (1.0 - M.nu) * M.alpha * dt;
        let e4 = Vector4::new(eps[0], eps[1], 0.0, ezz);
        let s4 = c3 * e4 - Vector4::new(1.0, 1.0, 0.0, 1.0) * beta3 * dt;
        assert!(s4[3].abs() < 1e-9 * M.e * 1e-3, "σ_zz = {}", s4[3]);
        let sps = c_plane_stress(&M) * eps - Vector3::new(1.0, 1.0, 0.0) * beta_plane_stress(&M) * dt;
        assert!((sps[0] - s4[0]).abs() < 1e-9 && (sps[1] - s4[1]).abs() < 1e-9);
    }

    #[test]
    fn axisymmetric_c_is_isotropic_and_free_expansion_is_stress_free() {
        let c = c_axisymmetric(&M);
        assert!((c - c.transpose()).amax() == 0.0);
        let e = Vector4::new(1.0, 1.0, 0.0, 1.0) * (M.alpha * 40.0);
        let s = c * e - Vector4::new(1.0, 1.0, 0.0, 1.0) * M.beta() * 40.0;
        assert!(s.amax() < 1e-12 * M.e);
    }

    #[test]
    fn parse_and_validate() {
        assert_eq!(Formulation::parse("b", "plane_strain", None).unwrap(), Formulation::PlaneStrain);
        assert_eq!(Formulation::parse("b", "plane_stress", Some(2.0)).unwrap(), Formulation::PlaneStress { thickness: 2.0 });
        assert!(Formulation::parse("b", "plane_stress", None).unwrap_err().to_string().contains("needs a thickness"));
        assert!(Formulation::parse("b", "axisymmetric", Some(1.0)).is_err());
        assert!(Formulation::parse("b", "shell", None).unwrap_err().to_string().contains("unknown formulation 'shell'"));
        let mesh = Mesh::rectangle(-1.0, 1.0, 0.0, 1.0, 2, 1, 1.0, 1.0, crate::fe::mesh::ElementKind::Q4).unwrap();
        assert!(Formulation::PlaneStrain.validate("b", &mesh, &[]).is_ok());
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = Formulation::PlaneStress { thickness: t }.validate("b", &mesh, &[]).unwrap_err();
            assert!(e.to_string().contains("body 'b': plane_stress thickness"), "{e}");
        }
        match Formulation::Axisymmetric.validate("ring", &mesh, &[]) {
            Err(Error::NegativeRadius { body, node, r }) => assert_eq!((body.as_str(), node, r), ("ring", 0, -1.0)),
            other => panic!("{other:?}"),
        }
        let half = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 2, 1, 1.0, 1.0, crate::fe::mesh::ElementKind::Q4).unwrap();
        assert!(Formulation::Axisymmetric.validate("b", &half, &[RigidMode::Ty]).is_ok());
        assert!(Formulation::Axisymmetric.validate("b", &half, &[RigidMode::Tx]).unwrap_err().to_string().contains("'tx'"));
    }
}
