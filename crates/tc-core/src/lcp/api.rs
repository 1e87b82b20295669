//! The solver's public types: variables, options, outcomes, where a solve starts.

use std::fmt;

use faer::Mat;

use super::inverse::SlackInverse;

/// A variable of the pivoting scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Var {
    W(usize),
    Z(usize),
    /// The artificial variable.
    Z0,
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Var::W(i) => write!(f, "w[{i}]"),
            Var::Z(i) => write!(f, "z[{i}]"),
            Var::Z0 => write!(f, "z0"),
        }
    }
}

/// How a solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartKind {
    /// From the all-z basis.
    Cold,
    /// The given basis was already feasible.
    Warm,
    /// Lemke from the given (infeasible) basis with a fresh covering vector.
    WarmLemke,
    /// Lemke from the given (infeasible) basis with the slacks that the new r made
    /// negative exchanged for their complements (see [`Setup::solve`]).
    Predicted,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LcpFailure {
    /// No blocking variable: the entering variable can grow without bound.
    RayTermination { entering: Var, pivots: usize },
    /// The pivot budget ran out.
    PivotLimit { pivots: usize },
    /// A restart after a pairing swap reached a basis seen before.
    Cycling { restarts: usize, pivots: usize },
    /// Too many restarts after pairing swaps.
    RestartLimit { restarts: usize, pivots: usize },
    /// A forced (pairing) pivot had no usable pivot element.
    SingularSwap { group: usize, pivots: usize },
    /// Malformed input.
    Input { reason: String },
    /// The final solution did not pass verification.
    Verification { residual: f64 },
}

impl fmt::Display for LcpFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LcpFailure::RayTermination { entering, pivots } => {
                write!(f, "LCP ray termination: entering variable {entering} is unbounded after {pivots} pivots")
            }
            LcpFailure::PivotLimit { pivots } => write!(f, "LCP pivot limit reached after {pivots} pivots"),
            LcpFailure::Cycling { restarts, pivots } => {
                write!(f, "LCP cycling: restart {restarts} after a pairing swap reached a basis seen before ({pivots} pivots)")
            }
            LcpFailure::RestartLimit { restarts, pivots } => {
                write!(f, "LCP restart limit: {restarts} restarts after pairing swaps ({pivots} pivots)")
            }
            LcpFailure::SingularSwap { group, pivots } => {
                write!(f, "LCP pairing swap of group {group} has no usable pivot element ({pivots} pivots)")
            }
            LcpFailure::Input { reason } => write!(f, "LCP input: {reason}"),
            LcpFailure::Verification { residual } => {
                write!(f, "LCP solution failed verification (relative residual {residual:.3e})")
            }
        }
    }
}

/// Solver settings, validated plain data with defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LcpOptions {
    /// Pivot budget; `None` = 50·n + 100.
    pub max_pivots: Option<usize>,
    /// Restart budget after infeasible pairing swaps; `None` = 4·groups + 10.
    pub max_restarts: Option<usize>,
    /// Re-factorise the basis every this many pivots.
    pub refactor_every: usize,
    /// Relative residual a solution must reach.
    pub verify_tol: f64,
}

impl Default for LcpOptions {
    fn default() -> Self {
        LcpOptions { max_pivots: None, max_restarts: None, refactor_every: 64, verify_tol: 1e-9 }
    }
}

/// The final basis and its inverse, for warm-starting an LCP with the same M
/// (the load increments change r only): the warm start then costs O(n·k), not
/// a dense factorisation.
#[derive(Debug, Clone)]
pub struct BasisFactor {
    pub(super) n: usize,
    pub(super) mech: Vec<Var>,
    pub(super) mech_inv: SlackInverse,
    pub(super) fol: Vec<Var>,
    pub(super) fol_inv: SlackInverse,
}

/// A verified solution.
#[derive(Debug, Clone)]
pub struct LcpSolution {
    pub w: Vec<f64>,
    pub z: Vec<f64>,
    /// `basis[i]` is true when w_i is basic (else z_i is).
    pub basis: Vec<bool>,
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    /// Largest relative residual (feasibility, complementarity, equations).
    pub residual: f64,
    /// Followers whose value is negative (a negative heat flow, say).
    pub follower_violations: Vec<usize>,
    /// Basis inverse of the scaled problem, reusable through [`Start::Factor`] for the same [`Setup`].
    pub factor: Option<BasisFactor>,
}

/// The problem data. `groups` holds (leader, follower) indices.
pub struct Lcp<'a> {
    pub m: &'a Mat<f64>,
    pub r: &'a [f64],
    pub groups: &'a [(usize, usize)],
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// From the all-z basis.
    Cold,
    /// From the complementary basis `b` (`b[i]`: w_i basic); the pairing is imposed on it.
    Basis(&'a [bool]),
    /// From a previous solution's basis and inverse, for the same [`Setup`].
    Factor(&'a BasisFactor),
}
