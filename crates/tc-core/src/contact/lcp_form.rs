//! The LCP of eqs 55–62 (with the corrections of docs/formulation.md §6):
//! M from the contact operators, once per friction coefficient, and r from
//! the load terms, once per increment.

use faer::Mat;

use super::layout::Layout;
use super::operators::Operators;
use super::pair::{ContactNodes, Pair, Partner};

/// M of eq 60 for friction coefficient μ, derived column by column from the
/// affine map w → (P, S, Q, φ): S = T⁺ − μP on friction pairs (eq 40), φ = φ⁺ − φ⁻.
pub fn lcp_matrix(ops: &Operators, lay: &Layout, mu: f64) -> Mat<f64> {
    let n = lay.n();
    let p = lay.p;
    let f = lay.fric.len();
    let nm = lay.n_modes;
    let mut m = Mat::<f64>::zeros(n, n);
    let mut fpos = vec![None; p];
    for (j, &i) in lay.fric.iter().enumerate() {
        fpos[i] = Some(j);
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
        if let Some(j) = fpos[i] {
            df.push((2 * i + 1, -mu));
            m[(p + f + j, i)] += 2.0 * mu; // T⁻ = 2μP − T⁺ (eqs 40, 41)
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
        // a finite conductance h: the closed pair's row reads Θ − Q/(hA) = 0
        m[(col, col)] -= ops.resistance[iq];
    }
    m
}

/// Load terms of one increment: D_n⁰ (p), c (2p), c_θ (p), h (modes).
pub struct LoadTerms {
    /// The initial gap of each pair at this increment (it may follow a load).
    pub gap0: Vec<f64>,
    pub c: Vec<f64>,
    pub c_theta: Vec<f64>,
    pub h: Vec<f64>,
    /// The magnitude each entry of c and c_θ has its round-off relative to: its
    /// bodies' largest contact-node values and its obstacle's terms.
    pub c_abs: Vec<f64>,
    pub c_theta_abs: Vec<f64>,
    /// The external heat input of each thermal-mode body (W/mm, the
    /// operators' `thermal_modes` order): its heat balance's load. Empty
    /// until the problem fills it in.
    pub heat_in: Vec<f64>,
}

/// r of eq 61, corrected (formulation.md §6, items 1–3): D_n⁰ − c_n; c_t − δ_t,prev; 0; −h; h; c_θ.
pub fn lcp_rhs(lay: &Layout, lt: &LoadTerms, dt_prev: &[f64]) -> Vec<f64> {
    let p = lay.p;
    let f = lay.fric.len();
    let nm = lay.n_modes;
    let mut r = vec![0.0; lay.n()];
    for i in 0..p {
        r[i] = lt.gap0[i] - lt.c[2 * i];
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
    // Entries at the round-off level of their own terms are zero in exact
    // arithmetic (e.g. the tangential row of an open pair at rest, a difference
    // of two equal displacements): left as ±1e-19 they would be data for the
    // LCP, whose solution is then judged relative to them. Each row is judged
    // against its own terms, so that a far, large gap elsewhere does not wipe
    // out a small one.
    let hscale = lt.h.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    for i in 0..p {
        if r[i].abs() <= 1e-13 * (lt.gap0[i].abs() + lt.c_abs[2 * i]) {
            r[i] = 0.0;
        }
    }
    for (j, &i) in lay.fric.iter().enumerate() {
        if r[p + j].abs() <= 1e-13 * (lt.c_abs[2 * i + 1] + dt_prev[i].abs()) {
            r[p + j] = 0.0;
        }
    }
    for v in &mut r[p + 2 * f..p + 2 * f + 2 * nm] {
        if v.abs() <= 1e-13 * hscale {
            *v = 0.0;
        }
    }
    for (j, &i) in lay.therm.iter().enumerate() {
        if r[lay.q(j)].abs() <= 1e-13 * lt.c_theta_abs[i] {
            r[lay.q(j)] = 0.0;
        }
    }
    r
}

/// c and c_θ from each body's contact-node values ū, θ̄ (eqs 35, 37), in the
/// order of `contact.nodes`, with the rigid obstacles' temperatures and
/// motions at the channel amplitudes `amps` (`x[i]`: pair i's slave node
/// position); `h` is the free modes' external load.
pub fn load_terms(
    pairs: &[Pair],
    contact: &ContactNodes,
    x: &[[f64; 2]],
    ubar: &[Vec<f64>],
    tbar: &[Vec<f64>],
    h: Vec<f64>,
    amps: &[f64],
) -> LoadTerms {
    let p = pairs.len();
    let mut c = vec![0.0; 2 * p];
    let mut ct = vec![0.0; p];
    let mut c_abs = vec![0.0; 2 * p];
    let mut ct_abs = vec![0.0; p];
    // the round-off of ū, θ̄ at a node is relative to the body's largest values
    let scale = |v: &Vec<f64>| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let u_scale: Vec<f64> = ubar.iter().map(scale).collect();
    let t_scale: Vec<f64> = tbar.iter().map(scale).collect();
    for (i, q) in pairs.iter().enumerate() {
        let fr = [q.normal, q.tangent()];
        for (s, sg) in q.sides() {
            let l = contact.local(s);
            for (al, e) in fr.iter().enumerate() {
                let v = sg * (e[0] * ubar[s.body][2 * l] + e[1] * ubar[s.body][2 * l + 1]);
                c[2 * i + al] += v;
                c_abs[2 * i + al] += sg.abs() * u_scale[s.body];
            }
            ct[i] += sg * tbar[s.body][l];
            ct_abs[i] += sg.abs() * t_scale[s.body];
        }
        if let Partner::Rigid { temperature, motion } = &q.partner {
            if let Some(t) = temperature {
                let v = t.at(amps);
                ct[i] -= v;
                ct_abs[i] += v.abs();
            }
            // body 2 is the obstacle: δ = (u_a − u_obstacle)·(n, t)
            if let Some(mv) = motion {
                let ur = mv.displacement(x[i], amps);
                for (al, e) in fr.iter().enumerate() {
                    let v = e[0] * ur[0] + e[1] * ur[1];
                    c[2 * i + al] -= v;
                    c_abs[2 * i + al] += v.abs();
                }
            }
        }
    }
    let gap0 = pairs.iter().map(|q| q.gap_at(amps)).collect();
    LoadTerms { gap0, c, c_theta: ct, h, c_abs, c_theta_abs: ct_abs, heat_in: Vec::new() }
}

/// The load terms with the thermal-mode levels `c` folded in: δ gains Ψ c and
/// Θ gains Ψ_θ c (formulation.md §9.1), so a state of the paired layout built
/// from them carries the levels' displacements and temperature jumps.
pub fn with_levels(lt: &LoadTerms, ops: &Operators, c: &[f64]) -> LoadTerms {
    let mut cc = lt.c.clone();
    let mut ct = lt.c_theta.clone();
    for (k, &ck) in c.iter().enumerate() {
        cc.iter_mut().enumerate().for_each(|(r, v)| *v += ops.psi[(r, k)] * ck);
        ct.iter_mut().enumerate().for_each(|(i, v)| *v += ops.psi_theta[(i, k)] * ck);
    }
    LoadTerms {
        gap0: lt.gap0.clone(),
        c: cc,
        c_theta: ct,
        h: lt.h.clone(),
        c_abs: lt.c_abs.clone(),
        c_theta_abs: lt.c_theta_abs.clone(),
        heat_in: lt.heat_in.clone(),
    }
}

/// r of [`lcp_rhs`] with the levels `c` folded in, from an r without them:
/// D_n rows − (Ψ c)_n, friction rows + (Ψ c)_t, thermal rows + Ψ_θ c.
pub fn rhs_with_levels(lay: &Layout, ops: &Operators, r: &[f64], c: &[f64]) -> Vec<f64> {
    let mut out = r.to_vec();
    for (k, &ck) in c.iter().enumerate() {
        for i in 0..lay.p {
            out[i] -= ops.psi[(2 * i, k)] * ck;
        }
        for (j, &i) in lay.fric.iter().enumerate() {
            out[lay.p + j] += ops.psi[(2 * i + 1, k)] * ck;
        }
        for (j, &i) in lay.therm.iter().enumerate() {
            out[lay.q(j)] += ops.psi_theta[(i, k)] * ck;
        }
    }
    out
}
