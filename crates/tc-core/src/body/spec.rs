//! What defines a body: its mesh, material, boundary conditions (eqs 7–11)
//! and declared rigid-body modes, validated before anything is assembled.

use crate::error::{check_finite, Error, Result};
use crate::fe::formulation::Formulation;
use crate::fe::material::Material;
use crate::fe::mesh::Mesh;
pub use crate::load::Load;
use crate::mode::RigidMode;

/// A boundary condition. Node lists are mesh node indices; edge-based loads name a boundary.
#[derive(Debug, Clone, PartialEq)]
pub enum Bc {
    /// u_comp = value on the nodes (comp 0 = x, 1 = y) (eq 7).
    Displacement { nodes: Vec<usize>, comp: usize, value: Load },
    /// θ = value on the nodes (eq 9).
    Temperature { nodes: Vec<usize>, value: Load },
    /// Traction (t_x, t_y) on a boundary, N/mm² (eq 8).
    Traction { boundary: String, tx: Load, ty: Load },
    /// Normal pressure on a boundary (positive pushes into the body).
    Pressure { boundary: String, p: Load },
    /// Heat flux into the body, W/mm² (eq 10).
    HeatFlux { boundary: String, q: Load },
    /// Convection h·(θ − T∞) out of the body (eqs 11, 19, 27).
    Convection { boundary: String, h: f64, t_inf: Load },
}

/// Everything that defines a body.
#[derive(Debug, Clone)]
pub struct BodySpec {
    pub name: String,
    pub mesh: Mesh,
    pub material: Material,
    /// Gauss order per direction; `None` = the element's full integration.
    pub gauss: Option<usize>,
    pub bcs: Vec<Bc>,
    /// Rigid-body motions the supports leave free (eq 1).
    pub free_modes: Vec<RigidMode>,
    /// Plane strain (default), plane stress or axisymmetric (`fe::formulation`).
    pub formulation: Formulation,
    /// Stress-free (reference) temperature T_ref, °C: σ = C ε − β (θ − T_ref) m.
    pub t_ref: f64,
}

impl BodySpec {
    pub fn new(name: &str, mesh: Mesh, material: Material) -> Self {
        BodySpec {
            name: name.to_string(),
            mesh,
            material,
            gauss: None,
            bcs: Vec::new(),
            free_modes: Vec::new(),
            formulation: Formulation::PlaneStrain,
            t_ref: 0.0,
        }
    }

    /// Validates material, loads, node indices; cheap, before any assembly.
    pub fn validate(&self) -> Result<()> {
        self.material.validate(&self.name)?;
        self.formulation.validate(&self.name, &self.mesh, &self.free_modes)?;
        check_finite(&format!("body '{}': t_ref", self.name), &[self.t_ref])?;
        if let Some(g) = self.gauss {
            if !(1..=4).contains(&g) {
                return Err(Error::Input { what: format!("body '{}': Gauss order {g} not in 1..=4", self.name) });
            }
        }
        let nn = self.mesh.n_nodes();
        for (i, bc) in self.bcs.iter().enumerate() {
            let what = format!("body '{}': boundary condition {i}", self.name);
            let (nodes, vals): (Option<&Vec<usize>>, Vec<f64>) = match bc {
                Bc::Displacement { nodes, comp, value } => {
                    if *comp > 1 {
                        return Err(Error::Input { what: format!("{what}: displacement component {comp} (expected 0 or 1)") });
                    }
                    (Some(nodes), value.values())
                }
                Bc::Temperature { nodes, value } => (Some(nodes), value.values()),
                Bc::Traction { boundary, tx, ty } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    (None, [tx.values(), ty.values()].concat())
                }
                Bc::Pressure { boundary, p } | Bc::HeatFlux { boundary, q: p } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    (None, p.values())
                }
                Bc::Convection { boundary, h, t_inf } => {
                    self.mesh.boundary(&self.name, boundary)?;
                    if !(*h >= 0.0) {
                        return Err(Error::Input { what: format!("{what}: convection coefficient h = {h} must be >= 0") });
                    }
                    (None, [vec![*h], t_inf.values()].concat())
                }
            };
            check_finite(&what, &vals)?;
            if let Some(nodes) = nodes {
                if let Some(&n) = nodes.iter().find(|&&n| n >= nn) {
                    return Err(Error::Input { what: format!("{what}: node {n} out of range ({nn} nodes)") });
                }
            }
        }
        Ok(())
    }

    /// Highest amplitude channel any of the body's loads uses.
    pub fn max_channel(&self) -> usize {
        self.bcs
            .iter()
            .map(|bc| match bc {
                Bc::Displacement { value, .. } | Bc::Temperature { value, .. } => value.max_channel(),
                Bc::Traction { tx, ty, .. } => tx.max_channel().max(ty.max_channel()),
                Bc::Pressure { p, .. } | Bc::HeatFlux { q: p, .. } => p.max_channel(),
                Bc::Convection { t_inf, .. } => t_inf.max_channel(),
            })
            .max()
            .unwrap_or(0)
    }

    /// True when some thermal load of this body is non-zero.
    pub fn has_thermal_load(&self) -> bool {
        self.bcs.iter().any(|bc| match bc {
            Bc::Temperature { value, .. } => !value.is_zero(),
            Bc::HeatFlux { q, .. } => !q.is_zero(),
            Bc::Convection { h, t_inf, .. } => *h > 0.0 && !t_inf.is_zero(),
            _ => false,
        })
    }
}
