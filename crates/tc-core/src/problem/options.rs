//! Solver options: plain data with defaults and one validator that every
//! entry point uses (the bindings, and through them the scene loader).

use crate::error::{Error, Result};
use crate::lcp::LcpOptions;
use crate::methods::conductance::ConductanceOptions;
use crate::methods::penalty::PenaltyOptions;

/// Solution method of the contact conditions (docs/methods.md).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Method {
    /// The paper's paired LCP, modified Lemke (the default).
    #[default]
    Lemke,
    /// "Zigzag": thermal solve with the contact status fixed, then the
    /// mechanical LCP, until the status repeats.
    Staggered,
    /// Penalty normal and tangential stiffness, regularised Coulomb friction,
    /// thermal conductance switched by the status; semi-smooth Newton.
    Penalty,
    /// Exact primal–dual active sets (semi-smooth Newton on the complementarity conditions).
    ActiveSet,
    /// Every assignment of the contact statuses (small problems: up to 2^18
    /// assignments); exact, and a proof when none is consistent.
    Enumeration,
}

impl Method {
    pub const ALL: [Method; 5] = [Method::Lemke, Method::Staggered, Method::Penalty, Method::ActiveSet, Method::Enumeration];

    pub fn name(self) -> &'static str {
        match self {
            Method::Lemke => "lemke",
            Method::Staggered => "staggered",
            Method::Penalty => "penalty",
            Method::ActiveSet => "active_set",
            Method::Enumeration => "enumeration",
        }
    }

    pub fn parse(s: &str) -> Result<Self> {
        Method::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| Error::Option {
            key: "method",
            value: format!("'{s}'"),
            expected: "lemke, staggered, penalty, active_set or enumeration",
        })
    }
}

/// Options of a solve.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    pub method: Method,
    pub lcp: LcpOptions,
    /// Warm-start each increment from the previous basis.
    pub warm_start: bool,
    /// Enforce the pairing constraint (P with Q, D_n with Θ). Off only to
    /// demonstrate what goes wrong without it.
    pub pairing: bool,
    /// Iteration limit of the staggered, penalty and active-set methods (the
    /// active set's: at least pairs/16, its late iterations are cheap updates).
    pub max_iterations: usize,
    pub penalty: PenaltyOptions,
    /// The outer iteration of pressure- or gap-dependent thermal laws.
    pub conductance: ConductanceOptions,
    /// When the chosen method fails or its state is refused: try the others
    /// (Lemke cold, active set, staggered), then cut the increment back.
    pub fallback: bool,
    /// Halvings of a failed increment at most (2^max_cutbacks sub-increments).
    pub max_cutbacks: usize,
    /// Seconds per increment that the fallbacks, the cutbacks and the
    /// enumeration may take once the chosen method has failed: a large scene
    /// gets a clear refusal instead of hours of retries.
    pub fallback_seconds: f64,
    /// With the default method (Lemke) and the fallback on, a problem with at
    /// least this many contact pairs is solved by the active-set method first
    /// and Lemke after it: from there Lemke is the slower (its warm
    /// increments 5× the active set's at 501 pairs, its cold ones ∝ pairs³)
    /// and its explicit basis inverse drifts past ~1750 pairs
    /// (docs/benchmarks.md, "Large contact problems").
    pub active_set_pairs: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            method: Method::Lemke,
            lcp: LcpOptions::default(),
            warm_start: true,
            pairing: true,
            max_iterations: 50,
            penalty: Default::default(),
            conductance: Default::default(),
            fallback: true,
            max_cutbacks: 4,
            fallback_seconds: 300.0,
            active_set_pairs: 500,
        }
    }
}

impl SolveOptions {
    /// Checks every value; the error names the option.
    pub fn validate(&self) -> Result<()> {
        let bad = |key: &'static str, v: f64, expected: &'static str| Error::Option { key, value: format!("{v}"), expected };
        let positive = |key, v: f64| if v > 0.0 && v.is_finite() { Ok(()) } else { Err(bad(key, v, "finite and > 0")) };
        positive("verify_tol", self.lcp.verify_tol)?;
        positive("penalty_factor", self.penalty.factor)?;
        for (key, v) in
            [("kn", self.penalty.kn), ("kt", self.penalty.kt), ("hc", self.penalty.hc), ("penetration_tol", self.penalty.penetration_tol)]
        {
            if let Some(v) = v {
                positive(key, v)?;
            }
        }
        if self.lcp.max_pivots == Some(0) {
            return Err(Error::Option { key: "max_pivots", value: "0".into(), expected: ">= 1" });
        }
        if self.max_iterations == 0 {
            return Err(Error::Option { key: "max_iterations", value: "0".into(), expected: ">= 1" });
        }
        positive("thermal_tol", self.conductance.tol)?;
        positive("fallback_seconds", self.fallback_seconds)?;
        if self.conductance.max_iterations == 0 {
            return Err(Error::Option { key: "max_thermal_iterations", value: "0".into(), expected: ">= 1" });
        }
        if self.max_cutbacks > 10 {
            return Err(Error::Option { key: "max_cutbacks", value: format!("{}", self.max_cutbacks), expected: "<= 10" });
        }
        if self.active_set_pairs == 0 {
            return Err(Error::Option { key: "active_set_pairs", value: "0".into(), expected: ">= 1" });
        }
        if self.lcp.refactor_every == 0 {
            return Err(Error::Option { key: "refactor_every", value: "0".into(), expected: ">= 1" });
        }
        Ok(())
    }
}
