//! The condensed contact operators of eq 36 in the pair frame:
//!
//! ```text
//!   δ = W F + C Q + A φ + c,   F_i = (−P_i, S_i),   Θ = T Q + c_θ
//! ```
//!
//! W = Σ_k G_kᵀ B_uu,k G_k (G_k maps pair forces to body k's nodal forces),
//! C = Σ_k G_kᵀ B_uθ,k H_k, A = Σ_k G_kᵀ R_k (rigid modes at the contact
//! nodes), T = Σ_k H_kᵀ B_θθ,k H_k (docs/formulation.md §3). A body whose
//! temperature only its contacts fix adds a level c_k (`body::thermal_mode`):
//! δ gains Ψ c, Θ gains Ψ_θ c, and its heat balance −Ψ_θᵀ Q + q_ext = 0 is a
//! row of its own (formulation.md §9.1).

use faer::Mat;

use super::pair::{free_modes, ContactNodes, Pair};
use super::thermal::{Conductance, ThermalLaw};
use crate::body::Body;
use crate::condensation::Flexibility;

/// Contact operators of eq 36 in the pair frame.
pub struct Operators {
    /// 2p×2p, rows/cols (i,n), (i,t) interleaved.
    pub w: Mat<f64>,
    /// 2p×p: δ per unit Q.
    pub c: Mat<f64>,
    /// 2p×nφ: δ per unit rigid-mode amplitude; Aᵀ F is the modes' contact load.
    pub a: Mat<f64>,
    /// p×p: Θ per unit Q (negative definite on thermal pairs: formulation.md §6, item 6).
    pub t: Mat<f64>,
    /// Pairs with a thermal row.
    pub thermal: Vec<bool>,
    /// Pairs whose tangential relative motion is blocked (no friction row needed).
    pub tangent_blocked: Vec<bool>,
    /// Contact resistance R = 1/(hA) of each thermal pair while closed (0: perfect contact).
    pub resistance: Vec<f64>,
    /// The bodies with a thermal mode (a temperature level c fixed only by the contacts), in column order.
    pub thermal_modes: Vec<usize>,
    /// Their names (for messages).
    pub thermal_mode_names: Vec<String>,
    /// 2p×nψ: δ per unit level c (Gᵀ u_1 of the body).
    pub psi: Mat<f64>,
    /// p×nψ: Θ per unit level c (+1 where the body is side 1, −1 side 2); the
    /// heat the body receives from pair i is −Ψ_θ[i, k] Q_i.
    pub psi_theta: Mat<f64>,
}

impl Operators {
    /// The number of thermal modes.
    pub fn n_thermal_modes(&self) -> usize {
        self.thermal_modes.len()
    }
}

/// The operators of `pairs`; `flex[k]` is body k's flexibility at
/// `contact.nodes[k]`, `areas` the pairs' tributary areas.
pub fn operators(bodies: &[Body], flex: &[Flexibility], contact: &ContactNodes, pairs: &[Pair], areas: &[f64], thermal: bool) -> Operators {
    let p = pairs.len();
    let modes = free_modes(bodies);
    let mut w = Mat::<f64>::zeros(2 * p, 2 * p);
    let mut c = Mat::<f64>::zeros(2 * p, p);
    let mut a = Mat::<f64>::zeros(2 * p, modes.len());
    let mut t = Mat::<f64>::zeros(p, p);
    let frames: Vec<[[f64; 2]; 2]> = pairs.iter().map(|q| [q.normal, q.tangent()]).collect();
    let th: Vec<bool> = pairs.iter().map(|q| thermal && q.conducts()).collect();
    let thermal_modes: Vec<usize> = (0..bodies.len()).filter(|&k| thermal && bodies[k].thermal_mode.is_some()).collect();
    let thermal_mode_names = thermal_modes.iter().map(|&k| bodies[k].name().to_string()).collect();
    let mut psi = Mat::<f64>::zeros(2 * p, thermal_modes.len());
    let mut psi_theta = Mat::<f64>::zeros(p, thermal_modes.len());
    for i in 0..p {
        for (si, ssi) in pairs[i].sides() {
            let (k, li) = (si.body, contact.local(si));
            let f = &flex[k];
            for j in 0..p {
                for (sj, ssj) in pairs[j].sides() {
                    if sj.body != k {
                        continue;
                    }
                    let lj = contact.local(sj);
                    for (al, ea) in frames[i].iter().enumerate() {
                        for (be, eb) in frames[j].iter().enumerate() {
                            let mut v = 0.0;
                            for x in 0..2 {
                                for y in 0..2 {
                                    v += ea[x] * f.uu[(2 * li + x, 2 * lj + y)] * eb[y];
                                }
                            }
                            w[(2 * i + al, 2 * j + be)] += ssi * ssj * v;
                        }
                        if th[j] {
                            // heat input −σ_j Q_j at body k's node of pair j
                            let v: f64 = (0..2).map(|x| ea[x] * f.ut[(2 * li + x, lj)]).sum();
                            c[(2 * i + al, j)] += ssi * (-ssj) * v;
                        }
                    }
                    if th[i] && th[j] {
                        t[(i, j)] += ssi * (-ssj) * f.tt[(li, lj)];
                    }
                }
            }
            if let (Some(col), Some(tm)) = (thermal_modes.iter().position(|&b| b == k), &bodies[k].thermal_mode) {
                let u = [tm.u1[2 * si.node], tm.u1[2 * si.node + 1]];
                for (al, ea) in frames[i].iter().enumerate() {
                    psi[(2 * i + al, col)] += ssi * (ea[0] * u[0] + ea[1] * u[1]);
                }
                psi_theta[(i, col)] += ssi;
            }
            let x = bodies[k].spec.mesh.coords()[si.node];
            for (col, &(mk, mode)) in modes.iter().enumerate() {
                if mk != k {
                    continue;
                }
                let r = [bodies[k].modes.value(mode, x, 0), bodies[k].modes.value(mode, x, 1)];
                for (al, ea) in frames[i].iter().enumerate() {
                    a[(2 * i + al, col)] += ssi * (ea[0] * r[0] + ea[1] * r[1]);
                }
            }
        }
    }
    let wmax = (0..p).fold(0.0f64, |m, i| m.max(w[(2 * i, 2 * i)]).max(w[(2 * i + 1, 2 * i + 1)]));
    let tangent_blocked =
        (0..p).map(|i| w[(2 * i + 1, 2 * i + 1)] <= 1e-10 * wmax && (0..modes.len()).all(|m| a[(2 * i + 1, m)].abs() <= 1e-10)).collect();
    let resistance = pairs
        .iter()
        .zip(areas)
        .map(|(q, &area)| match &q.thermal {
            ThermalLaw::Conductance { closed: Conductance::Constant(h), open: None } => 1.0 / (h * area),
            _ => 0.0,
        })
        .collect();
    Operators { w, c, a, t, thermal: th, tangent_blocked, resistance, thermal_modes, thermal_mode_names, psi, psi_theta }
}
