//! Lemke's complementary pivoting for the LCP (eqs 55–57)
//!
//! ```text
//!     z = M·w + r,   w ≥ 0,   z ≥ 0,   wᵀz = 0        (M: n×n, r: n)
//! ```
//!
//! with the paper's *pairing constraints* (the modified Lemke of the paper):
//! a group (leader a, follower b) requires w_b basic exactly when w_a is
//! basic (P_i with Q_i), hence z_b basic exactly when z_a is (D_n,i with Θ_i).
//!
//! One concept per file (docs/formulation.md §5):
//! * [`api`]: the types — variables, options, outcomes, starts;
//! * [`setup`]: [`Setup`] validates, equilibrates (Ruiz row/column scaling, which keeps
//!   complementarity) and splits M once; the load increments only change r.
//!   Every tolerance below is relative to the O(1) scaled data;
//! * followers are slaved to their leaders: follower rows must not depend on
//!   non-follower columns (the block-triangular thermal rows of eq 60), so the
//!   basis is block triangular, B = [B_mm B_mf; 0 B_ff], and the two diagonal
//!   blocks are kept apart: the follower values are x_f = B_ff⁻¹ r_f, the
//!   mechanical ones x_m = B_mm⁻¹ (r_m − B_mf x_f). A mechanical pivot touches
//!   B_mm⁻¹ only; a pairing swap (a forced pivot of the follower) touches B_ff⁻¹
//!   and moves x_m by B_mm⁻¹ Δ(B_mf x_f);
//! * each block's inverse is explicit but stored by its non-trivial columns
//!   only ([`inverse`]): a pivot costs O(n·k) for k non-slack basic variables;
//!   drift is checked every `refactor_every` pivots and repaired by a
//!   re-factorisation, and the final solution is refined once;
//! * lexicographic minimum-ratio rule on the mechanical rows (no cycling under
//!   degeneracy), with Bullet's tie-break in favour of the artificial variable z0;
//!   followers are left out of the ratio test and of the covering vector;
//! * when a swap leaves the basis infeasible (formulation.md §6, item 7), the solver restarts
//!   from the current complementary basis with a fresh covering vector; restarts
//!   are counted, and a repeated basis or `max_restarts` stops it with a typed failure;
//! * [`basis`], [`inverse`]: the basis representation; [`pivoting`]: the
//!   pivot, the swap, the ratio test; [`lemke`]: phases, restarts, retries;
//!   [`warm`]: warm starts and the predictor;
//! * [`verify`]: every returned solution has been verified against the original data.
//!
//! The module knows nothing of contact: M, r and the groups are plain data.

pub mod api;
mod basis;
mod inverse;
mod lemke;
mod pivoting;
pub mod setup;
pub mod text;
pub mod verify;
mod warm;

pub use api::{BasisFactor, Lcp, LcpFailure, LcpOptions, LcpSolution, Start, StartKind, Var};
pub use setup::Setup;
pub use verify::verify;

/// Solves the LCP once, from the all-z basis or from the complementary basis
/// `start` (`start[i]`: w_i basic). For a sequence of right-hand sides with
/// one M, build a [`Setup`] once and call [`Setup::solve`] per r instead.
pub fn solve(lcp: &Lcp<'_>, start: Option<&[bool]>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    let setup = Setup::new(lcp.m, lcp.groups)?;
    setup.solve(lcp.r, start.map_or(Start::Cold, Start::Basis), opt)
}

#[cfg(test)]
mod tests;
