//! Recovery of one increment from its contact state: the contact forces and
//! heat flows are applied to each body as nodal loads and one full solve with
//! the stored factors gives u and θ (plus A φ for free rigid modes); then the
//! reactions, the pair temperatures, and the contact pressure and shear by the
//! consistent edge matrix of body 1's contact edges,
//!
//! ```text
//!   M_Γ p = P,   M_Γ = ∫ N Nᵀ w ds
//! ```
//!
//! with w the body's formulation weight (1, t or 2πr: p is per unit area
//! when P is a total over the thickness or the circumference); lumping would
//! give the 1:4:1 oscillation of quadratic edges.

use std::collections::HashSet;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::Triplet;
use faer::{Mat, Side};

use super::{Increment, Problem};
use crate::body::Body;
use crate::contact::{ContactState, Pair, Partner, Status};
use crate::error::{Error, Result};
use crate::fe::element::edge_mass;
use crate::fe::sparse;
use crate::load::HistoryPoint;

/// The consistent edge mass matrix of one body's contact edges, factorised.
pub(super) struct TractionRecovery {
    /// (pair index, row in the edge mass matrix)
    rows: Vec<(usize, usize)>,
    factor: Llt<usize, f64>,
    n: usize,
}

impl Problem {
    /// Fields, reactions, temperatures and tractions of a contact state at
    /// history point `at`.
    pub(super) fn recover(&self, at: &HistoryPoint, contact: ContactState) -> Increment {
        let amps = &at.amps;
        let (pv, s, q, phi) = (&contact.normal_force, &contact.tangential_force, &contact.heat_flow, &contact.phi);
        let mut fields = Vec::with_capacity(self.bodies.len());
        let mut reactions = Vec::new();
        let mut support_residual = Vec::new();
        for (kb, b) in self.bodies.iter().enumerate() {
            let nn = b.n_nodes();
            let mut fx = vec![0.0; 2 * nn];
            let mut qx = vec![0.0; nn];
            for (i, pr) in self.pairs.iter().enumerate() {
                let (nv, tv) = (pr.normal, pr.tangent());
                for (sd, sg) in pr.sides() {
                    if sd.body != kb {
                        continue;
                    }
                    for x in 0..2 {
                        fx[2 * sd.node + x] += sg * (-pv[i] * nv[x] + s[i] * tv[x]);
                    }
                    qx[sd.node] += -sg * q[i];
                }
            }
            let mut fl = b.solve(amps, Some(&fx), Some(&qx));
            for (m, &(mk, mode)) in self.modes.iter().enumerate() {
                if mk == kb {
                    for v in 0..nn {
                        let x = b.spec.mesh.coords()[v];
                        fl.u[2 * v] += phi[m] * b.modes.value(mode, x, 0);
                        fl.u[2 * v + 1] += phi[m] * b.modes.value(mode, x, 1);
                    }
                }
            }
            // a thermal-mode body: θ = θ_s + c, u = u_s + c u_1 (body/thermal_mode.rs)
            if let (Some(col), Some(tm)) = (self.ops.thermal_modes.iter().position(|&k| k == kb), &b.thermal_mode) {
                let c = contact.thermal_modes.get(col).copied().unwrap_or(0.0);
                fl.t.iter_mut().for_each(|t| *t += c);
                fl.u.iter_mut().zip(&tm.u1).for_each(|(u, d)| *u += c * d);
            }
            let (rt, art) = b.reactions(&fl, amps, Some(&fx));
            reactions.push(rt);
            support_residual.push(art);
            fields.push(fl);
        }
        let t1: Vec<f64> = self.pairs.iter().map(|pr| fields[pr.a.body].t[pr.a.node]).collect();
        let t2: Vec<f64> = self
            .pairs
            .iter()
            .map(|pr| match &pr.partner {
                Partner::Nodes(v) => v.iter().map(|(b, w)| w * fields[b.body].t[b.node]).sum(),
                Partner::Rigid { temperature, .. } => temperature.as_ref().map_or(f64::NAN, |t| t.at(amps)),
            })
            .collect();
        let (pressure, shear) = self.tractions(pv, s);
        let conductance = self
            .pairs
            .iter()
            .enumerate()
            .map(|(i, pr)| {
                if !self.ops.thermal[i] {
                    return 0.0;
                }
                let a = self.areas[i];
                let closed = contact.status[i] != Status::Open;
                let h = pr.thermal.conductance(closed, pv[i] / a, contact.gap[i], a);
                if h.is_infinite() {
                    h
                } else {
                    h / a
                }
            })
            .collect();
        Increment {
            time: at.time,
            step: at.step,
            contact,
            pressure,
            shear,
            t1,
            t2,
            conductance,
            fields,
            reactions,
            support_residual,
            lcp_seconds: 0.0,
        }
    }

    /// Pressure and shear (MPa) at the pairs from their forces (NaN where no
    /// contact edge of body 1 has all its nodes paired).
    fn tractions(&self, pv: &[f64], s: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let p = self.pairs.len();
        let (mut pr, mut sh) = (vec![f64::NAN; p], vec![f64::NAN; p]);
        for tr in &self.tractions {
            let mut rhs = Mat::<f64>::zeros(tr.n, 2);
            for &(i, r) in &tr.rows {
                rhs[(r, 0)] = pv[i];
                rhs[(r, 1)] = s[i];
            }
            tr.factor.solve_in_place(rhs.as_mut());
            for &(i, r) in &tr.rows {
                pr[i] = rhs[(r, 0)];
                sh[i] = rhs[(r, 1)];
            }
        }
        (pr, sh)
    }
}

/// The edge mass matrices of body-1 sides (edges of any boundary whose nodes
/// are all paired), and each pair's tributary area ∫N ds over those edges
/// (NaN for a slave node on none of them).
pub(super) fn traction_recovery(bodies: &[Body], pairs: &[Pair]) -> Result<(Vec<TractionRecovery>, Vec<f64>)> {
    let mut out = Vec::new();
    let mut areas = vec![f64::NAN; pairs.len()];
    let mut sides: Vec<usize> = pairs.iter().map(|q| q.a.body).collect();
    sides.sort_unstable();
    sides.dedup();
    for kb in sides {
        let mesh = &bodies[kb].spec.mesh;
        let mut pair_of = vec![None; mesh.n_nodes()];
        for (i, q) in pairs.iter().enumerate() {
            if q.a.body == kb {
                pair_of[q.a.node] = Some(i);
            }
        }
        let k = mesh.kind().edge_nodes();
        let mut seen = HashSet::new();
        let mut row: Vec<Option<usize>> = vec![None; mesh.n_nodes()];
        let mut rows = Vec::new();
        let mut trip = Vec::new();
        for name in mesh.boundary_names() {
            for ed in mesh.boundary("", &name)?.chunks(k) {
                if ed.iter().any(|&v| pair_of[v].is_none()) {
                    continue;
                }
                let mut key = ed.to_vec();
                key.sort_unstable();
                if !seen.insert(key) {
                    continue;
                }
                for &v in ed {
                    if row[v].is_none() {
                        row[v] = Some(rows.len());
                        rows.push((pair_of[v].expect("paired"), rows.len()));
                    }
                }
                let x: Vec<[f64; 2]> = ed.iter().map(|&v| mesh.coords()[v]).collect();
                // weighted like the formulation (t, 2πr): areas in mm² except plane strain (mm)
                let (me, fe) = edge_mass(&x, &bodies[kb].spec.formulation);
                for (a, &v) in ed.iter().enumerate() {
                    let i = pair_of[v].expect("paired");
                    areas[i] = if areas[i].is_nan() { fe[a] } else { areas[i] + fe[a] };
                }
                for a in 0..k {
                    for b in 0..k {
                        trip.push(Triplet::new(row[ed[a]].expect("set above"), row[ed[b]].expect("set above"), me[a][b]));
                    }
                }
            }
        }
        if rows.is_empty() {
            continue;
        }
        let n = rows.len();
        let mm = sparse::from_triplets(n, n, &trip);
        let fail = |e: String| Error::Factorization { body: bodies[kb].name().to_string(), matrix: "contact edge mass", detail: e };
        let sym = SymbolicLlt::try_new(mm.symbolic(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        let factor = Llt::try_new_with_symbolic(sym, mm.as_ref(), Side::Lower).map_err(|e| fail(format!("{e:?}")))?;
        out.push(TractionRecovery { rows, factor, n });
    }
    Ok((out, areas))
}
