//! # tc-core
//!
//! Two-dimensional thermo-mechanical frictional contact, after the paper in
//! `shared/paper` (eq numbers cited throughout): plane-strain thermo-elastic
//! Q8/Q4 finite elements with steady conduction, static condensation onto the
//! contact nodes, and a linear complementarity problem with pairing constraints
//! (P with Q, D_n with Θ) solved by a modified Lemke algorithm over load increments.
//!
//! Modules follow the method:
//! [`mesh`] → [`element`] → [`assembly`] → [`body`] (constraints, factorisation)
//! → [`condensation`] → [`contact`] (the LCP of eqs 55–62) → [`lcp`] (the solver)
//! → [`increments`] (the load path, recovery).

pub mod assembly;
pub mod body;
pub mod condensation;
pub mod contact;
pub mod element;
pub mod error;
pub mod increments;
pub mod lcp;
pub mod material;
pub mod mesh;
pub mod penalty;
pub mod rigid;
pub mod staggered;

pub use body::{Bc, Body, BodySpec, Load};
pub use error::{Error, Result};
pub use increments::{Method, Pair, Problem, SolveOptions};
pub use material::Material;
pub use mesh::{ElementKind, Mesh};
pub use rigid::RigidMode;
