//! Set-up of a problem, once: validation of the bodies and pairs, the memory
//! estimate (before anything is allocated), assembly and factorisation of
//! each body, condensation onto the contact nodes, the contact operators and
//! the traction recovery.
//!
//! Memory ([`Budget`]): the dense condensed, operator and LCP matrices are
//! reserved first (checked before anything is allocated); each body's
//! assembled matrices are then held, each factor is checked after its
//! symbolic phase (nnz(L) known) and before its numeric one, and each
//! condensation's dense blocks and right-hand-side columns before they are
//! allocated. The ledger's total stays with the problem for the solve's own
//! check (`solve.rs`).

use std::collections::HashSet;
use std::time::Instant;

use super::recovery::traction_recovery;
use super::{Problem, Timings};
use crate::body::{Body, BodySpec};
use crate::condensation::{bytes_needed, condense_within, Flexibility};
use crate::contact::{free_modes, operators, ContactNodes, Pair};
use crate::error::{check_finite, Error, Result};
use crate::memory::Budget;

impl Problem {
    /// Validates, assembles, factorises and condenses. `memory_limit_mb`
    /// bounds what the set-up allocates (checked before each large allocation).
    pub fn new(specs: Vec<BodySpec>, pairs: Vec<Pair>, memory_limit_mb: f64) -> Result<Self> {
        if specs.is_empty() {
            return Err(Error::Input { what: "the problem has no bodies".into() });
        }
        for s in &specs {
            s.validate()?;
        }
        let mut names = HashSet::new();
        for s in &specs {
            if !names.insert(s.name.clone()) {
                return Err(Error::Input { what: format!("two bodies are named '{}'", s.name) });
            }
        }
        let thermal = specs.iter().any(|s| s.has_thermal_load()) || pairs.iter().any(|p| p.rigid_temperature.is_some_and(|t| !t.is_zero()));
        let contact = contact_nodes(&specs, &pairs)?;
        let n_modes: usize = specs.iter().map(|s| s.free_modes.len()).sum();
        let p = pairs.len();
        let dense: f64 = contact.nodes.iter().map(|n| bytes_needed(n.len(), thermal)).sum::<f64>()
            + 8.0 * ((4 * p * p + 3 * p * p + 2 * p * n_modes) as f64)
            + 8.0 * 3.0 * ((4 * p + 2 * n_modes).pow(2) as f64);
        let mut budget = Budget::new(memory_limit_mb);
        budget.reserve(dense, || "the dense condensed matrices".into())?;
        let mut timings = Timings::default();
        let mut bodies = Vec::with_capacity(specs.len());
        for (k, s) in specs.into_iter().enumerate() {
            let b = Body::with_budget(s, thermal, &contact.nodes[k], &mut budget)?;
            timings.assembly += b.timings.assembly;
            timings.factorization += b.timings.factorization;
            bodies.push(b);
        }
        let t0 = Instant::now();
        let flex = bodies.iter().map(|b| condense_within(b, &budget)).collect::<Result<Vec<Flexibility>>>()?;
        let ops = operators(&bodies, &flex, &contact, &pairs, thermal);
        timings.condensation = t0.elapsed().as_secs_f64();
        let tractions = traction_recovery(&bodies, &pairs)?;
        let modes = free_modes(&bodies);
        Ok(Problem {
            bodies,
            pairs,
            thermal,
            modes,
            contact,
            flex,
            ops,
            tractions,
            setup_timings: timings,
            memory_limit_mb,
            held_bytes: budget.held(),
        })
    }
}

/// Validates the pairs and collects each body's contact nodes.
fn contact_nodes(specs: &[BodySpec], pairs: &[Pair]) -> Result<ContactNodes> {
    let counts: Vec<usize> = specs.iter().map(|s| s.mesh.n_nodes()).collect();
    let mut contact = ContactNodes::new(&counts);
    for (i, q) in pairs.iter().enumerate() {
        check_finite(&format!("contact pair {i}"), &[q.normal[0], q.normal[1], q.gap0])?;
        let nl = (q.normal[0].powi(2) + q.normal[1].powi(2)).sqrt();
        if (nl - 1.0).abs() > 1e-6 {
            return Err(Error::Pair { pair: i, reason: format!("normal ({}, {}) is not a unit vector", q.normal[0], q.normal[1]) });
        }
        if let Some(t) = q.rigid_temperature {
            check_finite(&format!("contact pair {i}: rigid temperature"), &[t.constant, t.ramped])?;
        }
        for (s, _) in q.sides() {
            let Some(spec) = specs.get(s.body) else {
                return Err(Error::Pair { pair: i, reason: format!("body index {} out of range", s.body) });
            };
            if s.node >= spec.mesh.n_nodes() {
                return Err(Error::Pair { pair: i, reason: format!("node {} out of range for body '{}'", s.node, spec.name) });
            }
            if !contact.insert(s) {
                return Err(Error::Pair { pair: i, reason: format!("node {} of body '{}' is already in another pair", s.node, spec.name) });
            }
        }
        if q.b.is_some_and(|b| b.body == q.a.body) {
            return Err(Error::Pair { pair: i, reason: "both sides on the same body".into() });
        }
    }
    Ok(contact)
}
