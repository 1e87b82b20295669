//! Pressure- and gap-dependent conductance laws inside the active set:
//! Q = H(P) Θ linearised at the current state for Newton's method within
//! fixed sets, and the law's residual that ends it.

use super::*;

/// The conductance laws linearised at (P⁰, Θ⁰), per pair: H = h(p)·A (or
/// h_g(g)·A open), dH/dP, Θ⁰ and P⁰.
pub(in crate::methods) struct Linear {
    pub(super) h: Vec<f64>,
    pub(super) dh: Vec<f64>,
    pub(super) theta: Vec<f64>,
    pub(super) p: Vec<f64>,
}

impl ActiveSet<'_> {
    /// Θ = T Q + Ψ_θ c + c_θ of the thermal pairs (0 elsewhere).
    pub(super) fn theta(&self, q: &[f64], c: &[f64], step: &Step<'_>) -> Vec<f64> {
        let (ops, p) = (self.form.ops, self.form.pairs.len());
        let mut tq = &ops.t * faer::ColRef::from_slice(q);
        if !c.is_empty() {
            tq += &ops.psi_theta * faer::ColRef::from_slice(c);
        }
        (0..p).map(|i| if self.thermal[i] { tq[i] + step.lt.c_theta[i] } else { 0.0 }).collect()
    }

    /// The laws linearised at the forces `pv`, heat flows `q` and gaps `gap`.
    pub(super) fn linearise(&self, closed: &[bool], pv: &[f64], q: &[f64], c: &[f64], gap: &[f64], step: &Step<'_>) -> Linear {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        let p = pairs.len();
        let theta = self.theta(q, c, step);
        let pmax = (0..p).map(|i| pv[i].max(0.0) / areas[i]).fold(0.0f64, f64::max);
        let mut h = vec![0.0; p];
        let mut dh = vec![0.0; p];
        for i in (0..p).filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear()) {
            let law = &pairs[i].thermal;
            let pr = pv[i].max(0.0) / areas[i];
            h[i] = law.conductance(closed[i], pr, gap[i].max(0.0), areas[i]);
            if closed[i] {
                // dH/dP = h'(p): a central difference (one-sided at p = 0)
                let e = (1e-6 * pr).max(1e-9 * pmax).max(1e-300);
                let lo = (pr - e).max(0.0);
                let hi = pr + e;
                dh[i] = (law.conductance(true, hi, 0.0, areas[i]) - law.conductance(true, lo, 0.0, areas[i])) / ((hi - lo) * areas[i]);
            }
        }
        Linear { h, dh, theta, p: pv.to_vec() }
    }

    /// The largest |Q − H(P) Θ| of the nonlinear laws, relative to the heat flows.
    pub(super) fn law_residual(&self, closed: &[bool], f: &Forces, gap: &[f64], step: &Step<'_>) -> f64 {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        let theta = self.theta(&f.q, &f.c, step);
        let qs = f.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for i in (0..pairs.len()).filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear()) {
            let h = pairs[i].thermal.conductance(closed[i], f.pv[i].max(0.0) / areas[i], gap[i].max(0.0), areas[i]);
            let hs = (h * theta[i]).abs();
            worst = worst.max((f.q[i] - h * theta[i]).abs() / qs.max(hs).max(1e-300));
        }
        worst
    }
}
