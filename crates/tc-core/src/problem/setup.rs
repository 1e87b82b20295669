//! Set-up of a problem, once: validation of the bodies and pairs, the memory
//! estimate (before anything is allocated), assembly and factorisation of
//! each body, condensation onto the contact nodes, the contact operators and
//! the traction recovery.
//!
//! Memory ([`Budget`]): the dense condensed and operator matrices are
//! reserved first (checked before anything is allocated; the methods' own
//! matrices — the LCP's, the active set's — when a solve builds them,
//! `robust::Chain`); each body's
//! assembled matrices are then held, each factor is checked after its
//! symbolic phase (nnz(L) known) and before its numeric one, and each
//! condensation's dense blocks and right-hand-side columns before they are
//! allocated. The ledger's total stays with the problem for the solve's own
//! check (`solve.rs`).

use std::collections::{HashMap, HashSet};
use std::time::Instant;

use super::geometry;
use super::recovery::traction_recovery;
use super::{Problem, Timings};
use crate::body::{Body, BodySpec};
use crate::condensation::{bytes_needed, condense_within, Flexibility};
use crate::contact::{free_modes, operators, ContactNodes, NodeRef, Pair, Partner, ThermalLaw};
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
        let thermal =
            specs.iter().any(|s| s.has_thermal_load()) || pairs.iter().any(|p| p.rigid_temperature().is_some_and(|t| !t.is_zero()));
        let contact = contact_nodes(&specs, &pairs)?;
        geometry::check_pairs(&specs, &pairs, thermal)?;
        let n_modes: usize = specs.iter().map(|s| s.free_modes.len()).sum();
        let p = pairs.len();
        // the methods' own matrices (the LCP's, the active set's) are checked
        // when a solve builds them (`robust::Chain`)
        let dense: f64 = contact.nodes.iter().map(|n| bytes_needed(n.len(), thermal)).sum::<f64>()
            + 8.0 * ((4 * p * p + 3 * p * p + 2 * p * n_modes) as f64);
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
        let (tractions, edge_areas) = traction_recovery(&bodies, &pairs)?;
        let areas = pair_areas(&pairs, &edge_areas)?;
        let t0 = Instant::now();
        let flex = bodies.iter().map(|b| condense_within(b, &budget)).collect::<Result<Vec<Flexibility>>>()?;
        // an overflow here (E or k near the ends of the floating-point range)
        // would reach the methods as a non-finite LCP: name the body instead
        for (b, f) in bodies.iter().zip(&flex) {
            for (name, m) in [("displacement", &f.uu), ("thermo-mechanical", &f.ut), ("thermal", &f.tt)] {
                if (0..m.ncols()).any(|j| (0..m.nrows()).any(|i| !m[(i, j)].is_finite())) {
                    return Err(Error::Input {
                        what: format!(
                            "body '{}': the condensed {name} flexibility at the contact nodes is not finite                              (floating-point overflow: are the material constants E, k, alpha in the units                              of docs/scene_format.md, N/mm^2, W/(mm degC), 1/degC?)",
                            b.spec.name
                        ),
                    });
                }
            }
        }
        let ops = operators(&bodies, &flex, &contact, &pairs, &areas, thermal);
        // a body heated only through its contacts needs a pair that can conduct:
        // without one nothing ever fixes its temperature level
        for (k, name) in ops.thermal_mode_names.iter().enumerate() {
            if !(0..pairs.len()).any(|i| ops.thermal[i] && ops.psi_theta[(i, k)] != 0.0) {
                return Err(Error::FreeTemperature { body: name.clone() });
            }
        }
        timings.condensation = t0.elapsed().as_secs_f64();
        let modes = free_modes(&bodies);
        let positions = pairs.iter().map(|q| bodies[q.a.body].spec.mesh.coords()[q.a.node]).collect();
        Ok(Problem {
            bodies,
            pairs,
            thermal,
            modes,
            contact,
            flex,
            ops,
            tractions,
            areas,
            positions,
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
    #[derive(PartialEq)]
    enum Role {
        Slave,
        Partner,
    }
    let mut role: HashMap<NodeRef, Role> = HashMap::new();
    for (i, q) in pairs.iter().enumerate() {
        check_finite(&format!("contact pair {i}"), &[q.normal[0], q.normal[1], q.gap0])?;
        let nl = (q.normal[0].powi(2) + q.normal[1].powi(2)).sqrt();
        if (nl - 1.0).abs() > 1e-6 {
            return Err(Error::Pair { pair: i, reason: format!("normal ({}, {}) is not a unit vector", q.normal[0], q.normal[1]) });
        }
        check_finite(&format!("contact pair {i}: gap load"), &q.gap_load.values())?;
        if let Partner::Rigid { temperature, motion } = &q.partner {
            if let Some(t) = temperature {
                check_finite(&format!("contact pair {i}: rigid temperature"), &t.values())?;
            }
            if let Some(m) = motion {
                let v = [m.ux.values(), m.uy.values(), m.rotation.values(), m.center.to_vec()].concat();
                check_finite(&format!("contact pair {i}: rigid motion"), &v)?;
            }
        }
        if let Partner::Nodes(v) = &q.partner {
            if v.is_empty() {
                return Err(Error::Pair { pair: i, reason: "no partner node".into() });
            }
            check_finite(&format!("contact pair {i}: partner weights"), &v.iter().map(|x| x.1).collect::<Vec<_>>())?;
        }
        if let Some(a) = q.area {
            if !(a > 0.0 && a.is_finite()) {
                return Err(Error::Pair { pair: i, reason: format!("tributary area {a} must be finite and > 0") });
            }
        }
        q.thermal.check(&format!("contact pair {i}: thermal law")).map_err(|reason| Error::Pair { pair: i, reason })?;
        for (k, (s, _)) in q.sides().enumerate() {
            let Some(spec) = specs.get(s.body) else {
                return Err(Error::Pair { pair: i, reason: format!("body index {} out of range", s.body) });
            };
            if s.node >= spec.mesh.n_nodes() {
                return Err(Error::Pair { pair: i, reason: format!("node {} out of range for body '{}'", s.node, spec.name) });
            }
            if k > 0 && s.body == q.a.body {
                return Err(Error::Pair { pair: i, reason: "both sides on the same body".into() });
            }
            // a slave node belongs to one pair and is nobody's partner; partner nodes
            // may be shared (mortar stencils, a coarse side against a fine one)
            let taken = match role.get(&s) {
                Some(Role::Slave) => true,
                Some(Role::Partner) => k == 0,
                None => false,
            };
            if taken {
                return Err(Error::Pair { pair: i, reason: format!("node {} of body '{}' is already in another pair", s.node, spec.name) });
            }
            role.insert(s, if k == 0 { Role::Slave } else { Role::Partner });
            contact.insert(s);
        }
        // a pair's force is per unit depth, a total over a thickness or over a circumference: both sides must agree
        let partner_body = match &q.partner {
            Partner::Nodes(v) => v.first().and_then(|(r, _)| specs.get(r.body)),
            Partner::Rigid { .. } => None,
        };
        if let Some(b) = partner_body {
            let a = &specs[q.a.body];
            if a.formulation != b.formulation {
                let name = |s: &BodySpec| match s.formulation.thickness() {
                    Some(t) => format!("'{}' is plane_stress (thickness {t})", s.name),
                    None => format!("'{}' is {}", s.name, s.formulation.name()),
                };
                return Err(Error::Pair { pair: i, reason: format!("the bodies' formulations differ: {} and {}", name(a), name(b)) });
            }
        }
    }
    Ok(contact)
}

/// Each pair's tributary area: given, or ∫N ds of its slave node over body 1's
/// contact edges (`edge_areas`, NaN where the node is on no such edge).
fn pair_areas(pairs: &[Pair], edge_areas: &[f64]) -> Result<Vec<f64>> {
    pairs
        .iter()
        .zip(edge_areas)
        .enumerate()
        .map(|(i, (q, &e))| {
            let a = q.area.unwrap_or(e);
            if matches!(q.thermal, ThermalLaw::Conductance { .. }) {
                if !(a > 0.0) {
                    return Err(Error::Pair {
                        pair: i,
                        reason: "a conductance law needs the pair's tributary area, but its slave node is on no edge whose nodes \
                                 are all paired (give the area)"
                            .into(),
                    });
                }
            }
            Ok(a)
        })
        .collect()
}
