//! Node-to-node contact: the pair frame, the condensed contact operators of
//! eq 36, and the LCP of eqs 55–62 (with the corrections of docs/formulation.md).
//!
//! Conventions (docs/formulation.md §3): at pair i, n is body 1's outward unit
//! normal, t = ±(−n_y, n_x) with t_x > 0 (or t_y > 0 when t_x = 0). The force
//! on body 1 is −P·n + S·t, on body 2 the opposite; P ≥ 0 is compressive, S is
//! the tangential force on body 1 along t, Q the heat flowing from body 1 into
//! body 2. The relative displacement δ = ((u¹ − u²)·n, (u¹ − u²)·t) is
//!
//! ```text
//!   δ = W F + C Q + A φ + c,   F_i = (−P_i, S_i),   Θ = T Q + c_θ   (eq 36)
//! ```
//!
//! the gap is D_n = D_n⁰ − δ_n (eq 12) and the incremental slip
//! D_T = δ_t − δ_t,prev (eq 38).

use faer::Mat;

use crate::body::{Body, Load};
use crate::condensation::Flexibility;
use crate::rigid::RigidMode;

/// A node of a deformable body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct NodeRef {
    pub body: usize,
    pub node: usize,
}

/// A contact pair: node `a` of body 1 against node `b` of body 2, or against
/// a rigid fixed body when `b` is `None` (optionally at a prescribed temperature).
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    pub a: NodeRef,
    pub b: Option<NodeRef>,
    /// Body 1's outward unit normal.
    pub normal: [f64; 2],
    /// Initial gap D_n⁰ (mm).
    pub gap0: f64,
    /// Temperature of the rigid body; `None` = adiabatic rigid body (no thermal row).
    pub rigid_temperature: Option<Load>,
}

impl Pair {
    /// Unit tangent with t_x > 0 (or t_y > 0 when t_x = 0).
    pub fn tangent(&self) -> [f64; 2] {
        let t = [-self.normal[1], self.normal[0]];
        if t[0] > 1e-14 || (t[0].abs() <= 1e-14 && t[1] > 0.0) {
            t
        } else {
            [-t[0], -t[1]]
        }
    }
    /// The pair's sides: (node, sign +1 for body 1, −1 for body 2).
    pub fn sides(&self) -> impl Iterator<Item = (NodeRef, f64)> {
        std::iter::once((self.a, 1.0)).chain(self.b.map(|b| (b, -1.0)))
    }
}

/// The free rigid modes of the problem, in LCP order.
pub fn free_modes(bodies: &[Body]) -> Vec<(usize, RigidMode)> {
    bodies.iter().enumerate().flat_map(|(k, b)| b.spec.free_modes.iter().map(move |&m| (k, m))).collect()
}

/// Contact operators of eq 36 in the pair frame.
pub struct Operators {
    /// 2p×2p, rows/cols (i,n), (i,t) interleaved.
    pub w: Mat<f64>,
    /// 2p×p: δ per unit Q.
    pub c: Mat<f64>,
    /// 2p×nφ: δ per unit rigid-mode amplitude; Aᵀ F is the modes' contact load.
    pub a: Mat<f64>,
    /// p×p: Θ per unit Q (negative definite on thermal pairs, ERRATA item 6).
    pub t: Mat<f64>,
    /// Pairs with a thermal row.
    pub thermal: Vec<bool>,
    /// Pairs whose tangential relative motion is blocked (no friction row needed).
    pub tangent_blocked: Vec<bool>,
}

/// `local[k][node]` = index of `node` among body k's contact nodes.
pub fn operators(bodies: &[Body], flex: &[Flexibility], local: &[Vec<usize>], pairs: &[Pair], thermal: bool) -> Operators {
    let p = pairs.len();
    let modes = free_modes(bodies);
    let mut w = Mat::<f64>::zeros(2 * p, 2 * p);
    let mut c = Mat::<f64>::zeros(2 * p, p);
    let mut a = Mat::<f64>::zeros(2 * p, modes.len());
    let mut t = Mat::<f64>::zeros(p, p);
    let frames: Vec<[[f64; 2]; 2]> = pairs.iter().map(|q| [q.normal, q.tangent()]).collect();
    let th: Vec<bool> = pairs.iter().map(|q| thermal && (q.b.is_some() || q.rigid_temperature.is_some())).collect();
    for i in 0..p {
        for (si, ssi) in pairs[i].sides() {
            let (k, li) = (si.body, local[si.body][si.node]);
            let f = &flex[k];
            for j in 0..p {
                for (sj, ssj) in pairs[j].sides() {
                    if sj.body != k {
                        continue;
                    }
                    let lj = local[k][sj.node];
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
    Operators { w, c, a, t, thermal: th, tangent_blocked }
}

/// Layout of the LCP unknowns (docs/formulation.md §4):
/// w = [P (p) | T⁺ (f) | D_T⁻ (f) | φ⁺ (m) | φ⁻ (m) | Q (h)],
/// z = [D_n (p) | D_T⁺ (f) | T⁻ (f) | V⁺ (m) | V⁻ (m) | Θ (h)],
/// with f friction pairs, m free rigid modes, h thermal pairs.
#[derive(Debug, Clone)]
pub struct Layout {
    pub p: usize,
    /// Pair of each friction row.
    pub fric: Vec<usize>,
    pub n_modes: usize,
    /// Pair of each thermal row.
    pub therm: Vec<usize>,
}

impl Layout {
    pub fn new(ops: &Operators, mu: f64, n_modes: usize) -> Self {
        let p = ops.thermal.len();
        let fric = if mu > 0.0 { (0..p).filter(|&i| !ops.tangent_blocked[i]).collect() } else { Vec::new() };
        let therm = (0..p).filter(|&i| ops.thermal[i]).collect();
        Layout { p, fric, n_modes, therm }
    }
    pub fn n(&self) -> usize {
        self.p + 2 * self.fric.len() + 2 * self.n_modes + self.therm.len()
    }
    pub fn tplus(&self, j: usize) -> usize {
        self.p + j
    }
    pub fn sminus(&self, j: usize) -> usize {
        self.p + self.fric.len() + j
    }
    pub fn phi(&self, m: usize) -> usize {
        self.p + 2 * self.fric.len() + m
    }
    pub fn q(&self, j: usize) -> usize {
        self.p + 2 * self.fric.len() + 2 * self.n_modes + j
    }
    /// Pairing groups (P_i, Q_i): the paper's additional constraint below eq 62.
    pub fn groups(&self) -> Vec<(usize, usize)> {
        self.therm.iter().enumerate().map(|(j, &i)| (i, self.q(j))).collect()
    }
    /// Pairs that a variable index refers to (for error messages).
    pub fn pair_of(&self, v: usize) -> Option<usize> {
        let f = self.fric.len();
        if v < self.p {
            Some(v)
        } else if v < self.p + 2 * f {
            Some(self.fric[(v - self.p) % f])
        } else if v < self.p + 2 * f + 2 * self.n_modes {
            None
        } else {
            self.therm.get(v - self.p - 2 * f - 2 * self.n_modes).copied()
        }
    }
}

/// M of eq 60 for friction coefficient μ, derived column by column from the
/// affine map w → (P, S, Q, φ): S = T⁺ − μP on friction pairs (eq 40), φ = φ⁺ − φ⁻.
pub fn lcp_matrix(ops: &Operators, lay: &Layout, mu: f64) -> Mat<f64> {
    let n = lay.n();
    let p = lay.p;
    let f = lay.fric.len();
    let nm = lay.n_modes;
    let mut m = Mat::<f64>::zeros(n, n);
    let mut fpos = vec![usize::MAX; p];
    for (j, &i) in lay.fric.iter().enumerate() {
        fpos[i] = j;
    }
    // the rows' response to a unit change dF (2p) of the pair forces
    let put_force_column = |m: &mut Mat<f64>, col: usize, df: &[(usize, f64)]| {
        for i in 0..p {
            let dn: f64 = df.iter().map(|&(k, v)| ops.w[(2 * i, k)] * v).sum();
            m[(i, col)] -= dn; // D_n = D_n⁰ − δ_n
        }
        for (j, &i) in lay.fric.iter().enumerate() {
            let dt: f64 = df.iter().map(|&(k, v)| ops.w[(2 * i + 1, k)] * v).sum();
            m[(p + j, col)] += dt; // D_T⁺ = δ_t − δ_t,prev + D_T⁻
        }
        for md in 0..nm {
            let e: f64 = df.iter().map(|&(k, v)| ops.a[(k, md)] * v).sum();
            m[(p + 2 * f + md, col)] -= e; // V⁺ = −(Aᵀ F + h)
            m[(p + 2 * f + nm + md, col)] += e; // V⁻ = Aᵀ F + h
        }
    };
    for i in 0..p {
        // P_i: F_(i,n) = −P_i, and S_i = T⁺_i − μ P_i on friction pairs
        let mut df = vec![(2 * i, -1.0)];
        if fpos[i] != usize::MAX {
            df.push((2 * i + 1, -mu));
            m[(p + f + fpos[i], i)] += 2.0 * mu; // T⁻ = 2μP − T⁺ (eqs 40, 41)
        }
        put_force_column(&mut m, i, &df);
    }
    for (j, &i) in lay.fric.iter().enumerate() {
        put_force_column(&mut m, lay.tplus(j), &[(2 * i + 1, 1.0)]);
        m[(p + f + j, lay.tplus(j))] -= 1.0;
        m[(p + j, lay.sminus(j))] += 1.0;
    }
    for md in 0..nm {
        for i in 0..p {
            m[(i, lay.phi(md))] -= ops.a[(2 * i, md)];
            m[(i, lay.phi(md) + nm)] += ops.a[(2 * i, md)];
        }
        for (j, &i) in lay.fric.iter().enumerate() {
            m[(p + j, lay.phi(md))] += ops.a[(2 * i + 1, md)];
            m[(p + j, lay.phi(md) + nm)] -= ops.a[(2 * i + 1, md)];
        }
    }
    for (jq, &iq) in lay.therm.iter().enumerate() {
        let col = lay.q(jq);
        for i in 0..p {
            m[(i, col)] -= ops.c[(2 * i, iq)];
        }
        for (j, &i) in lay.fric.iter().enumerate() {
            m[(p + j, col)] += ops.c[(2 * i + 1, iq)];
        }
        for (jr, &ir) in lay.therm.iter().enumerate() {
            m[(lay.q(jr), col)] = ops.t[(ir, iq)];
        }
    }
    m
}

/// Load terms of one increment: c (2p), c_θ (p), h (modes).
pub struct LoadTerms {
    pub c: Vec<f64>,
    pub c_theta: Vec<f64>,
    pub h: Vec<f64>,
}

/// r of eq 61, corrected (ERRATA items 1–3): D_n⁰ − c_n; c_t − δ_t,prev; 0; −h; h; c_θ.
pub fn lcp_rhs(lay: &Layout, pairs: &[Pair], lt: &LoadTerms, dt_prev: &[f64]) -> Vec<f64> {
    let p = lay.p;
    let f = lay.fric.len();
    let nm = lay.n_modes;
    let mut r = vec![0.0; lay.n()];
    for i in 0..p {
        r[i] = pairs[i].gap0 - lt.c[2 * i];
    }
    for (j, &i) in lay.fric.iter().enumerate() {
        r[p + j] = lt.c[2 * i + 1] - dt_prev[i];
    }
    for md in 0..nm {
        r[p + 2 * f + md] = -lt.h[md];
        r[p + 2 * f + nm + md] = lt.h[md];
    }
    for (j, &i) in lay.therm.iter().enumerate() {
        r[lay.q(j)] = lt.c_theta[i];
    }
    // Entries at the round-off level of their block are zero in exact arithmetic
    // (e.g. the tangential row of an open pair at rest): left as ±1e-19 they
    // would be data for the LCP, whose solution is then judged relative to them.
    let amax = |v: &mut dyn Iterator<Item = f64>| v.fold(0.0f64, |a, x| a.max(x.abs()));
    let dscale = amax(&mut lt.c.iter().copied().chain(pairs.iter().map(|q| q.gap0)).chain(dt_prev.iter().copied()));
    let tscale = amax(&mut lt.c_theta.iter().copied());
    let hscale = amax(&mut lt.h.iter().copied());
    for (i, v) in r.iter_mut().enumerate() {
        let scale = if i < p + 2 * f {
            dscale
        } else if i < p + 2 * f + 2 * nm {
            hscale
        } else {
            tscale
        };
        if v.abs() <= 1e-13 * scale {
            *v = 0.0;
        }
    }
    r
}

/// c and c_θ from each body's contact-node values ū, θ̄ (eqs 35, 37).
pub fn load_terms(pairs: &[Pair], local: &[Vec<usize>], ubar: &[Vec<f64>], tbar: &[Vec<f64>], h: Vec<f64>, lam: f64) -> LoadTerms {
    let p = pairs.len();
    let mut c = vec![0.0; 2 * p];
    let mut ct = vec![0.0; p];
    for (i, q) in pairs.iter().enumerate() {
        let fr = [q.normal, q.tangent()];
        for (s, sg) in q.sides() {
            let l = local[s.body][s.node];
            for (al, e) in fr.iter().enumerate() {
                c[2 * i + al] += sg * (e[0] * ubar[s.body][2 * l] + e[1] * ubar[s.body][2 * l + 1]);
            }
            ct[i] += sg * tbar[s.body][l];
        }
        if q.b.is_none() {
            if let Some(t) = q.rigid_temperature {
                ct[i] -= t.at(lam);
            }
        }
    }
    LoadTerms { c, c_theta: ct, h }
}
