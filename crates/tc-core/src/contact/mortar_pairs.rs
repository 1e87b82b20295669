//! Contact pairs of a non-matching interface: one pair per covered slave node
//! with the dual-mortar stencil of [`super::mortar`] as its partner,
//!
//! ```text
//!   δ_j = (u_j − Σ_l w_jl u_l)·(n_j, t_j),   Θ_j = θ_j − Σ_l w_jl θ_l,
//!   D_n⁰ = g0_j,   area_j = D_jj · (thickness, or 2π for an axisymmetric body)
//! ```
//!
//! so that the LCP keeps its structure: only the operators change.

use super::mortar::{mortar_stencils, MortarOptions, MortarStencils};
use super::pair::{NodeRef, Pair, Partner};
use super::thermal::ThermalLaw;
use crate::body::BodySpec;
use crate::error::Result;
use crate::fe::formulation::Formulation;
use crate::load::Load;

/// The pairs of slave body `slave` (its boundary `slave_boundary`) against
/// master body `master` (`master_boundary`), and what the stencils report
/// (left-out slave nodes, the largest normal distance).
#[allow(clippy::too_many_arguments)]
pub fn mortar_pairs(
    specs: &[BodySpec],
    slave: usize,
    slave_boundary: &str,
    master: usize,
    master_boundary: &str,
    normal: Option<[f64; 2]>,
    search_distance: Option<f64>,
    thermal: &ThermalLaw,
) -> Result<(Vec<Pair>, MortarStencils)> {
    let (s, m) = (&specs[slave], &specs[master]);
    let axisymmetric = s.formulation.is_axisymmetric();
    let opt = MortarOptions { normal, axisymmetric, search_distance, ..Default::default() };
    let st = mortar_stencils(&s.mesh, slave_boundary, &m.mesh, master_boundary, &opt)?;
    let scale = match s.formulation {
        Formulation::PlaneStrain => 1.0,
        Formulation::PlaneStress { thickness } => thickness,
        Formulation::Axisymmetric => 2.0 * std::f64::consts::PI,
    };
    let pairs = st
        .stencils
        .iter()
        .map(|x| Pair {
            a: NodeRef { body: slave, node: x.slave },
            partner: Partner::Nodes(x.masters.iter().map(|&(node, w)| (NodeRef { body: master, node }, w)).collect()),
            normal: x.normal,
            gap0: x.gap0,
            gap_load: Load::default(),
            area: Some(x.area * scale),
            thermal: thermal.clone(),
        })
        .collect();
    Ok((pairs, st))
}
