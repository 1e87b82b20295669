//! The thermal mode of a body whose temperature no boundary fixes (no
//! prescribed temperature, no convection): K_θθ is singular with the null
//! vector 1 (1ᵀ K_θθ = 0), as K_uu is with a free rigid mode. One artificial
//! support θ_a = 0 makes it factorisable; the true field is θ = θ_s + c·1,
//! θ_s the supported solution and c a free scalar fixed by the contacts. The
//! support's reaction must vanish, which is the body's heat balance
//! (docs/formulation.md §9.1). A uniform rise c strains the body by c·u_1,
//! K_uu u_1 = −K_uθ 1 with its mechanical supports at zero.

/// The artificial temperature support and the displacement response to a unit
/// uniform temperature increment.
#[derive(Debug, Clone)]
pub struct ThermalMode {
    /// The node held at θ_s = 0.
    pub support: usize,
    /// u_1: displacements (2n) for θ ≡ 1 on top of θ_s, supports at zero.
    pub u1: Vec<f64>,
}

/// The node for the artificial support: the first one not in contact (so that
/// every contact temperature stays a free DOF of the condensation), else node 0.
pub fn support_node(avoid: &[bool]) -> usize {
    avoid.iter().position(|a| !a).unwrap_or(0)
}
