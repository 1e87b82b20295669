//! Pressure- and gap-dependent conductance laws inside the active set:
//! Q = H(P) Θ linearised at the current state for Newton's method within
//! fixed sets, and the law's residual that ends it.

use super::*;

/// The conductance laws linearised at (P⁰, Θ⁰), per pair: H = h(p)·A (or
/// h_g(g)·A open), dH/dP, Θ⁰ and P⁰.
#[derive(Clone)]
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

    /// H of pair i at the normal force `pv` (closed) or the gap (open). Below
    /// P = 0 a closed pair's law is continued linearly, H(0) + `slope`·P, so
    /// that Newton's method within fixed sets sees a smooth system (with the
    /// law cut at 0 a step to P < 0 loses the derivative and stalls there);
    /// a state is only accepted with P ≥ 0, where this is the law itself.
    fn conductance(&self, i: usize, closed: bool, pv: f64, gap: f64, slope: f64) -> f64 {
        let (law, area) = (&self.form.pairs[i].thermal, self.form.areas[i]);
        let h = law.conductance(closed, pv.max(0.0) / area, gap.max(0.0), area);
        if closed && pv < 0.0 {
            h + slope * pv
        } else {
            h
        }
    }

    /// dH/dP of pair i's closed law at P = 0⁺: the one-sided difference over
    /// 1e-9 of the largest pressure of `pv`, as [`Self::linearise`] takes it.
    fn slope_at_zero(&self, i: usize, e: f64) -> f64 {
        let (law, area) = (&self.form.pairs[i].thermal, self.form.areas[i]);
        (law.conductance(true, e, 0.0, area) - law.conductance(true, 0.0, 0.0, area)) / (e * area)
    }

    /// The pressure step of [`Self::slope_at_zero`]: 1e-9 of the largest of `pv`.
    fn zero_step(&self, pv: &[f64]) -> f64 {
        let pmax = (0..pv.len()).map(|j| pv[j].max(0.0) / self.form.areas[j]).fold(0.0f64, f64::max);
        (1e-9 * pmax).max(1e-300)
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
            if closed[i] {
                // dH/dP = h'(p): a central difference (one-sided at p = 0)
                let e = (1e-6 * pr).max(1e-9 * pmax).max(1e-300);
                let lo = (pr - e).max(0.0);
                let hi = pr + e;
                dh[i] = (law.conductance(true, hi, 0.0, areas[i]) - law.conductance(true, lo, 0.0, areas[i])) / ((hi - lo) * areas[i]);
            }
            h[i] = self.conductance(i, closed[i], pv[i], gap[i], dh[i]);
        }
        Linear { h, dh, theta, p: pv.to_vec() }
    }

    /// The pairs [`Self::frozen_at_nominal`] freezes: closed, at P ≤ 0, of a
    /// law that conducts nothing there.
    fn frozen_pairs<'a>(&'a self, closed: &'a [bool], lin: &'a Linear) -> impl Iterator<Item = usize> + 'a {
        (0..self.form.pairs.len()).filter(move |&i| self.thermal[i] && closed[i] && lin.p[i] <= 0.0 && lin.h[i] <= 0.0)
    }

    /// `lin` with each closed pair at P ≤ 0 of a law that conducts nothing
    /// there given the constant H = σ·h(nominal pressure)·A instead.
    pub(super) fn frozen_at_nominal(&self, closed: &[bool], lin: &Linear, sigma: f64) -> Linear {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        let mut out = lin.clone();
        for i in self.frozen_pairs(closed, lin) {
            if let ThermalLaw::Conductance { closed: law, .. } = &pairs[i].thermal {
                out.h[i] = sigma * law.at(law.nominal()) * areas[i];
                out.dh[i] = 0.0;
            }
        }
        out
    }

    /// Σ H_law(P) − Σ H_frozen over the frozen pairs of the state `f` solved
    /// with σ: > 0 when the pressures call for more conductance than frozen.
    pub(super) fn frozen_mismatch(&self, closed: &[bool], lin: &Linear, f: &Forces, sigma: f64) -> f64 {
        let (pairs, areas) = (self.form.pairs, self.form.areas);
        self.frozen_pairs(closed, lin)
            .map(|i| {
                let ThermalLaw::Conductance { closed: law, .. } = &pairs[i].thermal else { return 0.0 };
                law.at(f.pv[i].max(0.0) / areas[i]) * areas[i] - sigma * law.at(law.nominal()) * areas[i]
            })
            .sum()
    }

    /// The largest |Q − H(P) Θ| of the nonlinear laws, relative to the heat flows.
    pub(super) fn law_residual(&self, closed: &[bool], f: &Forces, gap: &[f64], step: &Step<'_>) -> f64 {
        let pairs = self.form.pairs;
        let e = self.zero_step(&f.pv);
        let theta = self.theta(&f.q, &f.c, step);
        let qs = f.q.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let mut worst = 0.0f64;
        for i in (0..pairs.len()).filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear()) {
            let h = self.conductance(i, closed[i], f.pv[i], gap[i], self.slope_at_zero(i, e));
            let hs = (h * theta[i]).abs();
            worst = worst.max((f.q[i] - h * theta[i]).abs() / qs.max(hs).max(1e-300));
        }
        worst
    }
}

/// Newton steps within one fixed set before it is given up.
const NEWTON_MAX: usize = 60;
/// Fixed-point steps (H frozen) before Newton's, where a search asks for them.
pub(in crate::methods) const PICARD: usize = 6;

impl Forces {
    /// (1 − a)·self + a·other, every unknown.
    fn towards(&self, other: &Forces, a: f64) -> Forces {
        let mix = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(u, v)| u + a * (v - u)).collect();
        Forces {
            pv: mix(&self.pv, &other.pv),
            s: mix(&self.s, &other.s),
            q: mix(&self.q, &other.q),
            phi: mix(&self.phi, &other.phi),
            c: mix(&self.c, &other.c),
        }
    }
}

impl ActiveSet<'_> {
    /// Σ (Q − H(P) Θ)² over the nonlinear laws: the merit of Newton's line search.
    fn law_defect(&self, closed: &[bool], f: &Forces, gap: &[f64], step: &Step<'_>) -> f64 {
        let pairs = self.form.pairs;
        let e = self.zero_step(&f.pv);
        let theta = self.theta(&f.q, &f.c, step);
        (0..pairs.len())
            .filter(|&i| self.thermal[i] && !pairs[i].thermal.is_linear())
            .map(|i| {
                let h = self.conductance(i, closed[i], f.pv[i], gap[i], self.slope_at_zero(i, e));
                (f.q[i] - h * theta[i]).powi(2)
            })
            .sum()
    }

    /// The solution of the fixed `sets` under the nonlinear laws, by Newton's
    /// method on Q = H(P) Θ from the state `start` (P, Q, levels; zero when
    /// `None`), after `picard` fixed-point steps, damped: every solution of a linearised system meets the
    /// linear equations, so does every mix of two, and the step towards the
    /// next one is halved until Σ (Q − H Θ)² falls. `None` when it does not
    /// converge (to a law residual of 1e-11) in [`NEWTON_MAX`] steps or a
    /// step's system is singular. A root, not the root: with the sets fixed
    /// the equations are still nonlinear.
    pub(in crate::methods) fn solve_fixed_nonlinear(
        &self,
        sets: &Sets,
        step: &Step<'_>,
        start: Option<&ContactState>,
        picard: usize,
    ) -> Option<Forces> {
        let p = self.form.pairs.len();
        let mut lin = match start {
            Some(s) => self.linearise(&sets.closed, &s.normal_force, &s.heat_flow, &s.thermal_modes, &s.gap, step),
            None => self.linearise(&sets.closed, &vec![0.0; p], &vec![0.0; p], &[], &step.lt.gap0, step),
        };
        let gap_of = |f: &Forces| self.check(sets, f, step, 1e-12).gap;
        let mut cur: Option<(Forces, f64)> = None;
        for it in 0..NEWTON_MAX {
            // the first steps hold H at its value (a fixed point, H ≥ 0): from a
            // rough start Newton on the bilinear Q = H(P) Θ can reach a root with
            // P < 0 and a negative H, while the physical one stays unvisited
            if it < picard {
                lin.dh.iter_mut().for_each(|d| *d = 0.0);
            }
            let (next, held) = self.solve_linearised(sets, step, Some(&lin))?;
            if held || [&next.pv, &next.q, &next.c].iter().any(|v| v.iter().any(|x| !x.is_finite())) {
                return None;
            }
            let (f, gap, merit) = match cur.take() {
                None => {
                    let gap = gap_of(&next);
                    let m = self.law_defect(&sets.closed, &next, &gap, step);
                    (next, gap, m)
                }
                Some((old, m0)) => {
                    let mut a = 1.0;
                    loop {
                        let f = old.towards(&next, a);
                        let gap = gap_of(&f);
                        let m = self.law_defect(&sets.closed, &f, &gap, step);
                        if m <= (1.0 - 1e-4 * a) * m0 || a < 1.0 / 64.0 {
                            break (f, gap, m);
                        }
                        a *= 0.5;
                    }
                }
            };
            if self.law_residual(&sets.closed, &f, &gap, step) <= 1e-11 {
                return Some(f);
            }
            lin = self.linearise(&sets.closed, &f.pv, &f.q, &f.c, &gap, step);
            cur = Some((f, merit));
        }
        None
    }
}
