//! # tc-core
//!
//! Two-dimensional thermo-mechanical frictional contact, after the paper in
//! `shared/paper` (eq numbers cited throughout): plane-strain thermo-elastic
//! Q8/Q4 finite elements with steady conduction, static condensation onto the
//! contact nodes, and a linear complementarity problem with pairing constraints
//! (P with Q, D_n with Θ) solved by a modified Lemke algorithm over load increments.
//!
//! Modules follow the method, each using only those before it
//! (docs/architecture.md):
//! [`mode`], [`lcp`] (the solver, which knows nothing of contact), [`load`]
//! (amplitude channels, the load history) → [`error`] → [`memory`] (the
//! set-up's memory ledger) → [`fe`] (mesh, material,
//! elements, assembly) → [`body`] (boundary conditions, constraints,
//! contact-last ordering and factorisation, rigid modes) → [`condensation`]
//! (eqs 30–35) → [`contact`] (pairs, operators of eq 36, the LCP of eqs
//! 55–62, the contact state) → [`methods`] (Lemke, staggered, penalty, ...) →
//! [`problem`] (set-up, the load loop, recovery).

pub mod body;
pub mod condensation;
pub mod contact;
pub mod error;
pub mod fe;
pub mod lcp;
pub mod load;
pub mod memory;
pub mod methods;
pub mod mode;
pub mod problem;

pub use body::{Bc, Body, BodySpec};
pub use contact::{ContactState, NodeRef, Pair, Status};
pub use error::{Error, Result};
pub use fe::formulation::Formulation;
pub use fe::material::Material;
pub use fe::mesh::{ElementKind, Mesh};
pub use load::{History, HistoryPoint, Load};
pub use mode::RigidMode;
pub use problem::{Increment, Method, Problem, Solution, SolveOptions};
