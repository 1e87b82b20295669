//! The linear system of one guess of the sets (docs/methods.md, `active_set`):
//! its unknowns, matrix and right-hand side, and what its solution does to
//! the contact conditions (δ, the violated inequalities, the contact state).

use super::*;

impl ActiveSet<'_> {
    /// The unknowns of `sets`: closed pairs (P), sticking ones (S), conducting
    /// thermal pairs (Q); then come φ and the thermal levels.
    pub(super) fn indices(&self, sets: &Sets) -> [Vec<usize>; 3] {
        let pairs = self.form.pairs;
        let p = pairs.len();
        let c_idx: Vec<usize> = (0..p).filter(|&i| sets.closed[i]).collect();
        let k_idx: Vec<usize> = c_idx.iter().copied().filter(|&i| self.friction[i] && sets.stick[i]).collect();
        // a gap conductance conducts across an open gap too
        let conducts = |i: usize| sets.closed[i] || matches!(&pairs[i].thermal, ThermalLaw::Conductance { open: Some(_), .. });
        let t_idx: Vec<usize> = (0..p).filter(|&i| self.thermal[i] && conducts(i)).collect();
        [c_idx, k_idx, t_idx]
    }

    /// The linear system of `sets` in its unknowns (P_C, S_K, Q of closed
    /// thermal pairs, φ, levels): the matrix, the right-hand side and the
    /// index lists. `hold`: every thermal mode's level held at 0 instead of
    /// its balance.
    pub(super) fn system(
        &self,
        sets: &Sets,
        step: &Step<'_>,
        lin: Option<&Linear>,
        hold: bool,
    ) -> (DMatrix<f64>, DVector<f64>, [Vec<usize>; 3]) {
        let idx = self.indices(sets);
        (self.matrix(sets, lin, hold, &idx), self.rhs(sets, step, lin, hold, &idx), idx)
    }

    /// The matrix of [`Self::system`]: the rows are the unknowns' conditions
    /// in the same order (D_n = 0, D_T = 0, the thermal law, equilibrium of
    /// the free modes, heat balance of the thermal modes).
    pub(super) fn matrix(&self, sets: &Sets, lin: Option<&Linear>, hold: bool, idx: &[Vec<usize>; 3]) -> DMatrix<f64> {
        let (ops, mu, pairs) = (self.form.ops, self.form.mu, self.form.pairs);
        let nm = ops.a.ncols();
        let npsi = ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let n = nc + nk + nt + nm + npsi;
        let base = nc + nk + nt + nm;
        let slip = |i: usize| self.friction[i] && !sets.stick[i];
        let mut a = DMatrix::<f64>::zeros(n, n);
        // the δ rows of the system: D_n of closed pairs, D_T of sticking ones
        let rows: Vec<usize> = c_idx.iter().map(|&i| 2 * i).chain(k_idx.iter().map(|&k| 2 * k + 1)).collect();
        // column u of the system over those rows: the column of δ per unit of
        // unknown u (columns of W, C, A, Ψ; a slipping pair's S = −μ s P folded in)
        fn col(m: &faer::Mat<f64>, j: usize) -> &[f64] {
            m.col_as_slice(j)
        }
        let fill = |u: usize, a: &mut DMatrix<f64>, x: &[f64], y: Option<(&[f64], f64)>| {
            let mut dst = a.column_mut(u);
            match y {
                None => rows.iter().enumerate().for_each(|(row, &r)| dst[row] = x[r]),
                Some((y, c)) => rows.iter().enumerate().for_each(|(row, &r)| dst[row] = x[r] + c * y[r]),
            }
        };
        for (u, &i) in c_idx.iter().enumerate() {
            // −W_n − μ s W_T for a slipping pair
            let wt = slip(i).then(|| (col(&ops.w, 2 * i + 1), mu * sets.dir[i]));
            fill(u, &mut a, col(&ops.w, 2 * i), wt);
            a.view_mut((0, u), (rows.len(), 1)).neg_mut();
        }
        for (u, &k) in k_idx.iter().enumerate() {
            fill(nc + u, &mut a, col(&ops.w, 2 * k + 1), None);
        }
        for (u, &t) in t_idx.iter().enumerate() {
            fill(nc + nk + u, &mut a, col(&ops.c, t), None);
        }
        for m in 0..nm {
            fill(nc + nk + nt + m, &mut a, col(&ops.a, m), None);
        }
        for k in 0..npsi {
            fill(base + k, &mut a, col(&ops.psi, k), None);
        }
        for (row, &t) in t_idx.iter().enumerate() {
            let row = nc + nk + row;
            match lin.filter(|_| !pairs[t].thermal.is_linear()) {
                // Q = H(P) Θ linearised at (P⁰, Θ⁰): H⁰ Θ + H'⁰ Θ⁰ (P − P⁰) − Q = 0, Θ = T Q + c_θ
                Some(l) => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = l.h[t] * ops.t[(t, t2)] - if t == t2 { 1.0 } else { 0.0 };
                    }
                    for k in 0..npsi {
                        a[(row, base + k)] = l.h[t] * ops.psi_theta[(t, k)];
                    }
                    if sets.closed[t] {
                        let u = c_idx.binary_search(&t).expect("a closed pair");
                        a[(row, u)] += l.dh[t] * l.theta[t];
                    }
                }
                None => {
                    for (col, &t2) in t_idx.iter().enumerate() {
                        a[(row, nc + nk + col)] = ops.t[(t, t2)] - if t == t2 { ops.resistance[t] } else { 0.0 };
                    }
                    for k in 0..npsi {
                        a[(row, base + k)] = ops.psi_theta[(t, k)];
                    }
                }
            }
        }
        for m in 0..nm {
            let row = nc + nk + nt + m;
            for (u, &i) in c_idx.iter().enumerate() {
                let mut v = -ops.a[(2 * i, m)];
                if slip(i) {
                    v -= mu * sets.dir[i] * ops.a[(2 * i + 1, m)];
                }
                a[(row, u)] = v;
            }
            for (u, &k) in k_idx.iter().enumerate() {
                a[(row, nc + u)] = ops.a[(2 * k + 1, m)];
            }
        }
        // heat balance of each thermal-mode body: Σ (−Ψ_θ[i, k] Q_i) + q_ext,k = 0;
        // with no conducting pair on it, its level is held at 0 instead
        for k in 0..npsi {
            let row = base + k;
            let touched: Vec<(usize, f64)> =
                t_idx.iter().enumerate().filter(|(_, &t)| ops.psi_theta[(t, k)] != 0.0).map(|(u, &t)| (u, ops.psi_theta[(t, k)])).collect();
            if touched.is_empty() || hold {
                a[(row, row)] = 1.0;
            } else {
                for (u, v) in touched {
                    a[(row, nc + nk + u)] = -v;
                }
            }
        }
        a
    }

    /// The right-hand side of [`Self::system`].
    pub(super) fn rhs(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>, hold: bool, idx: &[Vec<usize>; 3]) -> DVector<f64> {
        let (ops, pairs) = (self.form.ops, self.form.pairs);
        let nm = ops.a.ncols();
        let npsi = ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let base = nc + nk + nt + nm;
        let mut b = DVector::<f64>::zeros(base + npsi);
        for (row, &i) in c_idx.iter().enumerate() {
            b[row] = step.lt.gap0[i] - step.lt.c[2 * i];
        }
        for (row, &k) in k_idx.iter().enumerate() {
            b[nc + row] = step.dt_prev[k] - step.lt.c[2 * k + 1];
        }
        for (row, &t) in t_idx.iter().enumerate() {
            b[nc + nk + row] = match lin.filter(|_| !pairs[t].thermal.is_linear()) {
                Some(l) if sets.closed[t] => -l.h[t] * step.lt.c_theta[t] + l.dh[t] * l.theta[t] * l.p[t],
                Some(l) => -l.h[t] * step.lt.c_theta[t],
                None => -step.lt.c_theta[t],
            };
        }
        for m in 0..nm {
            b[nc + nk + nt + m] = -step.lt.h[m];
        }
        for k in 0..npsi {
            let touched = t_idx.iter().any(|&t| ops.psi_theta[(t, k)] != 0.0);
            if touched && !hold {
                b[base + k] = -step.lt.heat_in.get(k).copied().unwrap_or(0.0);
            }
        }
        b
    }

    pub(super) fn unpack(&self, sets: &Sets, y: &DVector<f64>, idx: &[Vec<usize>; 3]) -> Forces {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let nm = self.form.ops.a.ncols();
        let npsi = self.form.ops.n_thermal_modes();
        let [c_idx, k_idx, t_idx] = idx;
        let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
        let slip = |i: usize| self.friction[i] && !sets.stick[i];
        let (mut pv, mut s, mut q) = (vec![0.0; p], vec![0.0; p], vec![0.0; p]);
        for (u, &i) in c_idx.iter().enumerate() {
            pv[i] = y[u];
            if slip(i) {
                s[i] = -mu * sets.dir[i] * y[u];
            }
        }
        for (u, &k) in k_idx.iter().enumerate() {
            s[k] = y[nc + u];
        }
        for (u, &t) in t_idx.iter().enumerate() {
            q[t] = y[nc + nk + u];
        }
        let phi = (0..nm).map(|m| y[nc + nk + nt + m]).collect();
        let c = (0..npsi).map(|k| y[nc + nk + nt + nm + k]).collect();
        Forces { pv, s, q, phi, c }
    }

    /// δ = W F + C Q + A φ + Ψ c + c, as dense mat-vecs (F = (−P, S) per pair).
    pub(super) fn delta(&self, f: &Forces, step: &Step<'_>) -> Vec<f64> {
        let ops = self.form.ops;
        let p = f.pv.len();
        let fv = faer::Col::<f64>::from_fn(2 * p, |r| if r % 2 == 0 { -f.pv[r / 2] } else { f.s[r / 2] });
        let mut d = &ops.w * &fv + &ops.c * faer::ColRef::from_slice(&f.q);
        if !f.phi.is_empty() {
            d += &ops.a * faer::ColRef::from_slice(&f.phi);
        }
        if !f.c.is_empty() {
            d += &ops.psi * faer::ColRef::from_slice(&f.c);
        }
        (0..2 * p).map(|r| d[r] + step.lt.c[r]).collect()
    }

    /// The conditions `f` violates under `sets`, each with its size relative
    /// to the length or force scale; `rel`: the tolerance relative to those
    /// scales.
    pub(in crate::methods) fn check(&self, sets: &Sets, f: &Forces, step: &Step<'_>, rel: f64) -> Check {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let delta = self.delta(f, step);
        let gap: Vec<f64> = (0..p).map(|i| step.lt.gap0[i] - delta[2 * i]).collect();
        let slip: Vec<f64> = (0..p).map(|i| delta[2 * i + 1] - step.dt_prev[i]).collect();
        let lscale = delta.iter().chain(&step.lt.gap0).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let fscale = f.pv.iter().chain(&f.s).fold(0.0f64, |a, v| a.max(v.abs())).max(1e-300);
        let (tl, tf) = (rel * lscale, rel * fscale);
        let mut changes: Vec<(f64, usize, Change)> = Vec::new();
        for i in 0..p {
            if sets.closed[i] {
                if f.pv[i] < -tf {
                    changes.push((-f.pv[i] / fscale, i, Change::Open));
                    continue;
                }
                if self.friction[i] {
                    if sets.stick[i] {
                        if f.s[i].abs() > mu * f.pv[i] + tf {
                            changes.push(((f.s[i].abs() - mu * f.pv[i]) / fscale, i, Change::Slip));
                        }
                    } else if sets.dir[i] * slip[i] < -tl {
                        changes.push((slip[i].abs() / lscale, i, Change::Stick));
                    }
                }
            } else if gap[i] < -tl {
                changes.push((-gap[i] / lscale, i, Change::Close));
            }
        }
        Check { changes, gap, slip, delta, lscale }
    }

    /// The contact state of consistent `sets` and their forces.
    pub(in crate::methods) fn state(&self, sets: &Sets, f: Forces, c: &Check, iterations: usize) -> ContactState {
        let mu = self.form.mu;
        let p = self.form.pairs.len();
        let status =
            (0..p).map(|i| Status::classify(sets.closed[i], self.friction[i].then_some(!sets.stick[i]), c.slip[i], mu, c.lscale)).collect();
        let heat_reversed = (0..p).filter(|&i| f.q[i] < 0.0).collect();
        let slip = (0..p).map(|i| if sets.closed[i] && self.friction[i] && sets.stick[i] { 0.0 } else { c.slip[i] }).collect();
        ContactState {
            normal_force: f.pv,
            tangential_force: f.s,
            heat_flow: f.q,
            phi: f.phi,
            thermal_modes: f.c,
            gap: (0..p).map(|i| if sets.closed[i] { 0.0 } else { c.gap[i] }).collect(),
            slip,
            delta_t: (0..p).map(|i| c.delta[2 * i + 1]).collect(),
            status,
            heat_reversed,
            stats: SolveStats {
                pivots: 0,
                restarts: 0,
                start: StartKind::Cold,
                residual: 0.0,
                iterations,
                penetration: 0.0,
                elastic_slip: 0.0,
                thermal_change: 0.0,
                method: "",
                sub_increments: 1,
            },
        }
    }
}
