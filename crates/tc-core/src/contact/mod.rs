//! Node-to-node contact: the pairs ([`pair`]), the condensed contact operators
//! of eq 36 ([`operators`]), the LCP of eqs 55–62 ([`layout`], [`lcp_form`])
//! and the contact state a method returns ([`state`]).
//!
//! Conventions (docs/formulation.md §3): at pair i, n is body 1's outward unit
//! normal, t = ±(−n_y, n_x) with t_x > 0 (or t_y > 0 when t_x = 0). The force
//! on body 1 is −P·n + S·t, on body 2 the opposite; P ≥ 0 is compressive, S is
//! the tangential force on body 1 along t, Q the heat flowing from body 1 into
//! body 2. The relative displacement δ = ((u¹ − u²)·n, (u¹ − u²)·t) is
//!
//! ```text
//!   δ = W F + C Q + A φ + c,   F_i = (−P_i, S_i),   Θ = T Q + c_θ   (eq 36)
//! ```
//!
//! the gap is D_n = D_n⁰ − δ_n (eq 12) and the incremental slip
//! D_T = δ_t − δ_t,prev (eq 38).

pub mod layout;
pub mod lcp_form;
pub mod mortar;
pub mod mortar_pairs;
pub mod operators;
pub mod pair;
pub mod state;
pub mod thermal;

pub use layout::Layout;
pub use lcp_form::{lcp_matrix, lcp_rhs, load_terms, rhs_with_levels, with_levels, LoadTerms};
pub use operators::{operators, Operators};
pub use pair::{free_modes, ContactNodes, NodeRef, Pair, Partner, RigidMotion};
pub use state::{ContactState, Formulation, SolveStats, Status};
pub use thermal::{Conductance, ThermalLaw};
