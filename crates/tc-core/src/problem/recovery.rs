//! Recovery of the increments from their contact states: the contact forces
//! and heat flows are applied to each body as nodal loads and full solves with
//! the stored factors give u and θ (plus A φ for free rigid modes) — the
//! load loop defers recovery to its end, so that the solves of all increments
//! are one multi-right-hand-side solve per body and field (in batches of
//! [`BATCH`] increments); then per increment the reactions, the pair
//! temperatures, and the contact pressure and shear by the consistent edge
//! matrix of body 1's contact edges,
//!
//! ```text
//!   M_Γ p = P,   M_Γ = ∫ N Nᵀ ds
//! ```
//!
//! (lumping would give the 1:4:1 oscillation of quadratic edges).

use std::collections::HashSet;

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::Triplet;
use faer::{Mat, Side};

use super::{Increment, Problem};
use crate::body::{Body, Case, Fields};
use crate::contact::{ContactState, Pair};
use crate::error::{Error, Result};
use crate::fe::element::edge_mass;
use crate::fe::sparse;

/// The consistent edge mass matrix of one body's contact edges, factorised.
pub(super) struct TractionRecovery {
    /// (pair index, row in the edge mass matrix)
    rows: Vec<(usize, usize)>,
    factor: Llt<usize, f64>,
    n: usize,
}

/// Increments recovered per multi-right-hand-side solve.
pub const BATCH: usize = 32;

/// What the load loop keeps of an increment until its recovery.
pub(super) struct Solved {
    pub lam: f64,
    pub contact: ContactState,
    pub lcp_seconds: f64,
}

impl Problem {
    /// Fields, reactions, temperatures and tractions of the solved increments, in order.
    pub(super) fn recover_all(&self, solved: Vec<Solved>) -> Vec<Increment> {
        let mut out = Vec::with_capacity(solved.len());
        let mut rest = solved.into_iter().peekable();
        while rest.peek().is_some() {
            let batch: Vec<Solved> = rest.by_ref().take(BATCH).collect();
            out.extend(self.recover_batch(batch));
        }
        out
    }

    fn recover_batch(&self, batch: Vec<Solved>) -> Vec<Increment> {
        // per body: the nodal loads of each increment's contact forces, then one solve for all
        let mut fields: Vec<Vec<Fields>> = vec![Vec::with_capacity(self.bodies.len()); batch.len()];
        let mut reactions: Vec<Vec<[f64; 2]>> = vec![Vec::new(); batch.len()];
        let mut support_residual: Vec<Vec<f64>> = vec![Vec::new(); batch.len()];
        for (kb, b) in self.bodies.iter().enumerate() {
            let loads: Vec<(Vec<f64>, Vec<f64>)> = batch.iter().map(|s| self.contact_loads(kb, b, &s.contact)).collect();
            let cases: Vec<Case<'_>> =
                batch.iter().zip(&loads).map(|(s, (fx, qx))| Case { lam: s.lam, f_extra: Some(fx), q_extra: Some(qx) }).collect();
            let solved = b.solve_many(&cases);
            for (i, (mut fl, s)) in solved.into_iter().zip(&batch).enumerate() {
                self.add_modes(kb, b, &s.contact.phi, &mut fl);
                let (rt, art) = b.reactions(&fl, s.lam, Some(&loads[i].0));
                reactions[i].push(rt);
                support_residual[i].push(art);
                fields[i].push(fl);
            }
        }
        batch
            .into_iter()
            .zip(fields)
            .zip(reactions.into_iter().zip(support_residual))
            .map(|((s, fields), (reactions, support_residual))| self.increment(s, fields, reactions, support_residual))
            .collect()
    }

    /// Nodal forces (2n) and heat inputs (n) of body `kb` from a contact state.
    fn contact_loads(&self, kb: usize, b: &Body, contact: &ContactState) -> (Vec<f64>, Vec<f64>) {
        let (pv, s, q) = (&contact.normal_force, &contact.tangential_force, &contact.heat_flow);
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
        (fx, qx)
    }

    /// u += A φ for body `kb`'s free rigid modes.
    fn add_modes(&self, kb: usize, b: &Body, phi: &[f64], fl: &mut Fields) {
        for (m, &(mk, mode)) in self.modes.iter().enumerate() {
            if mk == kb {
                for v in 0..b.n_nodes() {
                    let x = b.spec.mesh.coords()[v];
                    fl.u[2 * v] += phi[m] * b.modes.value(mode, x, 0);
                    fl.u[2 * v + 1] += phi[m] * b.modes.value(mode, x, 1);
                }
            }
        }
    }

    fn increment(&self, s: Solved, fields: Vec<Fields>, reactions: Vec<[f64; 2]>, support_residual: Vec<f64>) -> Increment {
        let Solved { lam, contact, lcp_seconds } = s;
        let t1: Vec<f64> = self.pairs.iter().map(|pr| fields[pr.a.body].t[pr.a.node]).collect();
        let t2: Vec<f64> = self
            .pairs
            .iter()
            .map(|pr| match pr.b {
                Some(b) => fields[b.body].t[b.node],
                None => pr.rigid_temperature.map_or(f64::NAN, |t| t.at(lam)),
            })
            .collect();
        let (pressure, shear) = self.tractions(&contact.normal_force, &contact.tangential_force);
        Increment { lam, contact, pressure, shear, t1, t2, fields, reactions, support_residual, lcp_seconds }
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

/// The edge mass matrices of body-1 sides: edges of any boundary whose nodes are all paired.
pub(super) fn traction_recovery(bodies: &[Body], pairs: &[Pair]) -> Result<Vec<TractionRecovery>> {
    let mut out = Vec::new();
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
                let (me, _) = edge_mass(&x);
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
    Ok(out)
}
