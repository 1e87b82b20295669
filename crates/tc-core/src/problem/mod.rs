//! A contact problem: bodies, pairs and the load path.
//!
//! [`Problem::new`] ([`setup`]) validates, assembles, factorises and condenses
//! once; [`Problem::solve`] ([`solve`]) runs the load increments k = 1..N at
//! load factor λ = k/N for one friction coefficient: per increment it builds
//! r (M depends only on μ and is built once per solve), calls the chosen
//! method ([`crate::methods`]) and recovers the fields, stresses, contact
//! tractions and reactions ([`recovery`]). Bodies with free rigid modes get an
//! a-priori equilibrium check per increment ([`equilibrium`]). The state
//! carried between increments is the previous contact state (its δ_t, since
//! the slip of eq 38 is incremental, and its statuses) and whatever the
//! method keeps (Lemke: the LCP basis).

pub mod equilibrium;
pub mod geometry;
pub mod options;
pub mod recovery;
pub mod robust;
pub mod setup;
pub mod solve;
pub mod verify;

use crate::body::{Body, Fields};
use crate::condensation::Flexibility;
use crate::contact::{ContactNodes, ContactState, Operators, Pair};
use crate::load::History;
use crate::mode::RigidMode;

pub use options::{Method, SolveOptions};
use recovery::TractionRecovery;

/// Stage timings (seconds).
#[derive(Debug, Clone, Default)]
pub struct Timings {
    pub assembly: f64,
    pub factorization: f64,
    pub condensation: f64,
    pub lcp_build: f64,
    pub lcp: f64,
    pub recovery: f64,
}

/// Result of one increment: the contact state and what recovery adds to it.
#[derive(Debug, Clone)]
pub struct Increment {
    /// Load time at the end of the increment, and its 0-based step.
    pub time: f64,
    pub step: usize,
    pub contact: ContactState,
    /// Contact pressure and shear traction on body 1 (MPa), consistent recovery.
    pub pressure: Vec<f64>,
    pub shear: Vec<f64>,
    /// Temperatures of each pair's two sides (°C; the partner side weighted like
    /// its nodes); NaN for an adiabatic rigid side.
    pub t1: Vec<f64>,
    pub t2: Vec<f64>,
    /// The thermal contact conductance h each pair had, W/(mm²·°C): ∞ for a
    /// closed pair in perfect contact, 0 for an open or insulated one.
    pub conductance: Vec<f64>,
    pub fields: Vec<Fields>,
    /// Total reaction at the real supports of each body (x, y).
    pub reactions: Vec<[f64; 2]>,
    /// Largest |reaction| at an artificial (rigid-mode) support: ~0 at equilibrium.
    pub support_residual: Vec<f64>,
    /// Wall time of this increment's contact solve (s): the methods tried at
    /// its (sub-)increments, without the recoveries and verifications of
    /// their states.
    pub lcp_seconds: f64,
}

/// Result of a solve.
#[derive(Debug, Clone)]
pub struct Solution {
    pub mu: f64,
    /// The load history that was run.
    pub history: History,
    pub method: Method,
    pub increments: Vec<Increment>,
    pub lcp_size: usize,
    pub friction_rows: usize,
    pub thermal_rows: usize,
    pub timings: Timings,
}

/// A set-up problem: bodies factorised, contact condensed.
pub struct Problem {
    pub bodies: Vec<Body>,
    pub pairs: Vec<Pair>,
    /// Whether the problem solves for temperature.
    pub thermal: bool,
    /// The free rigid modes (body, mode), in LCP order.
    pub modes: Vec<(usize, RigidMode)>,
    contact: ContactNodes,
    flex: Vec<Flexibility>,
    ops: Operators,
    tractions: Vec<TractionRecovery>,
    /// Tributary area of each pair's slave node (mm per unit thickness).
    pub areas: Vec<f64>,
    /// Position of each pair's slave node.
    pub positions: Vec<[f64; 2]>,
    pub setup_timings: Timings,
    memory_limit_mb: f64,
    /// Bytes the set-up holds (matrices and factors; `memory::Budget`).
    held_bytes: f64,
}

impl Problem {
    /// Condensed flexibility of body k (for tests and diagnostics).
    pub fn flexibility(&self, k: usize) -> &Flexibility {
        &self.flex[k]
    }

    /// The bodies whose temperature only their contacts fix (a thermal mode
    /// each), in the order of `ContactState::thermal_modes`: their names.
    pub fn thermal_mode_bodies(&self) -> &[String] {
        &self.ops.thermal_mode_names
    }
}
