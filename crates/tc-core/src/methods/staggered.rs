//! The staggered ("zigzag") method cited in the paper's introduction: with the
//! contact status fixed, the thermal problem is linear (closed pairs Θ = 0,
//! open pairs Q = 0); its heat flows load the mechanical LCP (the rows of
//! eq 60 without the thermal block), whose solution gives a new status; repeat
//! until the status repeats. A status seen before that is not the current one
//! is a cycle: reported as [`Error::StatusOscillation`], never as an answer.
//! A body whose temperature only its contacts fix (a thermal mode) adds its
//! level c and its heat balance to the thermal solve; the mechanical LCP is
//! then loaded by the levels' displacements Ψ c as well (formulation.md §9.1).

use std::collections::HashSet;

use super::mechanical::MechanicalLcp;
use super::{ContactMethod, Formulation, Step};
use crate::contact::{rhs_with_levels, with_levels, ContactState, Status};
use crate::error::{Error, Result};
use crate::lcp::{LcpOptions, LcpSolution};

/// The staggered iteration over the mechanical LCP, set up once per solve.
pub struct Staggered<'f> {
    form: &'f Formulation<'f>,
    mech: MechanicalLcp<'f>,
    warm_start: bool,
    max_iter: usize,
}

impl<'f> Staggered<'f> {
    pub fn new(form: &'f Formulation<'f>, options: &LcpOptions, warm_start: bool, max_iter: usize) -> Self {
        Staggered { form, mech: MechanicalLcp::new(form, options), warm_start, max_iter }
    }
}

impl ContactMethod for Staggered<'_> {
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState> {
        let p = self.form.pairs.len();
        let closed = step.prev.map_or(vec![false; p], |s| s.status.iter().map(|x| *x != Status::Open).collect());
        if !self.warm_start {
            self.mech.forget_basis();
        }
        let (sol, it, levels) = self.iterate(step, closed)?;
        let mut st = if levels.is_empty() {
            self.form.state(&sol, step.lt, step.dt_prev)
        } else {
            let mut st = self.form.state(&sol, &with_levels(step.lt, self.form.ops, &levels), step.dt_prev);
            st.thermal_modes = levels;
            st
        };
        st.stats.iterations = it;
        Ok(st)
    }
}

impl Staggered<'_> {
    /// One increment: `closed` is the starting status per pair (the previous
    /// increment's). Returns the solution in the full layout (its r with the
    /// levels folded in), the number of status iterations and the thermal
    /// modes' levels.
    fn iterate(&mut self, step: &Step<'_>, mut closed: Vec<bool>) -> Result<(LcpSolution, usize, Vec<f64>)> {
        let (increment, r) = (step.increment, step.r);
        let (m, lay) = (self.form.m(), &self.form.layout);
        let npsi = self.form.ops.n_thermal_modes();
        let h = lay.therm.len();
        let mut seen: HashSet<Vec<bool>> = HashSet::new();
        let mut pivots = 0;
        for it in 1..=self.max_iter {
            // thermal solve with the status fixed: closed rows Θ − RQ = 0, open Q = 0
            let c: Vec<usize> = (0..h).filter(|&j| closed[lay.therm[j]]).collect();
            let mut q = vec![0.0; h];
            let mut levels = Vec::new();
            if npsi > 0 {
                levels = self.levels_solve(step, &c, &mut q)?;
            } else if !c.is_empty() {
                let a = nalgebra::DMatrix::from_fn(c.len(), c.len(), |i, j| m[(lay.q(c[i]), lay.q(c[j]))]);
                let b = nalgebra::DVector::from_fn(c.len(), |i, _| -r[lay.q(c[i])]);
                let x = super::dense::solve(&a, &b)
                    .ok_or_else(|| Error::Verification { increment, detail: "singular thermal block in the staggered method".into() })?;
                for (i, &j) in c.iter().enumerate() {
                    q[j] = x[i];
                }
            }
            let shifted = if npsi > 0 { rhs_with_levels(lay, self.form.ops, r, &levels) } else { r.to_vec() };
            let sol = self.mech.solve(increment, &shifted, &q)?;
            pivots += sol.pivots;
            let new: Vec<bool> = (0..lay.p).map(|i| sol.basis[i]).collect();
            if lay.therm.iter().all(|&i| new[i] == closed[i]) {
                let conducting: Vec<bool> = lay.therm.iter().map(|&i| closed[i]).collect();
                if let Some(k) = self.trapped(&c) {
                    // a heated body with no way out warms without bound: its expansion
                    // closes first the pair its level closes first (active_set/ too)
                    if let Some(i) = self.closing_pair(k, &c, &sol.z, step) {
                        closed[i] = true;
                        continue;
                    }
                    let ops = self.form.ops;
                    return Err(Error::HeatTrapped {
                        increment,
                        body: ops.thermal_mode_names[k].clone(),
                        heat_in: step.lt.heat_in.get(k).copied().unwrap_or(0.0),
                    });
                }
                return Ok((self.mech.full_solution(&shifted, &sol, &q, &conducting, pivots, true), it, levels));
            }
            let key: Vec<bool> = lay.therm.iter().map(|&i| new[i]).collect();
            if !seen.insert(key) {
                let flips = lay.therm.iter().copied().filter(|&i| new[i] != closed[i]).collect();
                return Err(Error::StatusOscillation { increment, iterations: it, pairs: flips });
            }
            closed = new;
        }
        Err(Error::StatusOscillation { increment, iterations: self.max_iter, pairs: Vec::new() })
    }
}

impl Staggered<'_> {
    /// The thermal-mode body (its column) that none of the conducting thermal
    /// rows `c` touches, if any.
    fn trapped(&self, c: &[usize]) -> Option<usize> {
        let (ops, lay) = (self.form.ops, &self.form.layout);
        (0..ops.n_thermal_modes()).find(|&k| !c.iter().any(|&j| ops.psi_theta[(lay.therm[j], k)] != 0.0))
    }

    /// The open thermal pair of mode `k` (not among the conducting rows `c`)
    /// whose gap (`z[i]` = D_n) closes first as the level moves the way the
    /// body's heat input drives it; `None` when none closes so.
    fn closing_pair(&self, k: usize, c: &[usize], z: &[f64], step: &Step<'_>) -> Option<usize> {
        let (ops, lay) = (self.form.ops, &self.form.layout);
        let heat = step.lt.heat_in.get(k).copied().unwrap_or(0.0);
        if heat == 0.0 {
            return None;
        }
        let scale = (0..ops.psi.nrows()).fold(0.0f64, |m, r| m.max(ops.psi[(r, k)].abs()));
        (0..lay.therm.len())
            .filter(|j| !c.contains(j))
            .map(|j| lay.therm[j])
            .filter(|&i| ops.psi_theta[(i, k)] != 0.0)
            .filter_map(|i| {
                let closing = heat.signum() * ops.psi[(2 * i, k)];
                (closing > 1e-12 * scale).then(|| (z[i].max(0.0) / closing, i))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, i)| i)
    }

    /// The thermal solve with the status fixed and the thermal modes' levels as
    /// unknowns: the closed rows Θ − R Q = (T − R) Q + Ψ_θ c + c_θ = 0 and each
    /// body's balance −Ψ_θᵀ Q + q_ext = 0; a body no closed row touches is
    /// held at c = 0 meanwhile. Fills `q` (per thermal row), returns c.
    fn levels_solve(&self, step: &Step<'_>, c: &[usize], q: &mut [f64]) -> Result<Vec<f64>> {
        let (m, lay, ops) = (self.form.m(), &self.form.layout, self.form.ops);
        let (nc, npsi) = (c.len(), ops.n_thermal_modes());
        let psi_t = |j: usize, k: usize| ops.psi_theta[(lay.therm[c[j]], k)];
        let a = nalgebra::DMatrix::from_fn(nc + npsi, nc + npsi, |row, col| match (row < nc, col < nc) {
            (true, true) => m[(lay.q(c[row]), lay.q(c[col]))],
            (true, false) => psi_t(row, col - nc),
            (false, true) => -psi_t(col, row - nc),
            (false, false) => 0.0,
        });
        let mut a = a;
        let mut b = nalgebra::DVector::from_fn(nc + npsi, |row, _| {
            if row < nc {
                -step.r[lay.q(c[row])]
            } else {
                -step.lt.heat_in.get(row - nc).copied().unwrap_or(0.0)
            }
        });
        for k in 0..npsi {
            if (0..nc).all(|j| psi_t(j, k) == 0.0) {
                a[(nc + k, nc + k)] = 1.0;
                b[nc + k] = 0.0;
            }
        }
        let x = super::dense::solve(&a, &b).ok_or_else(|| Error::Verification {
            increment: step.increment,
            detail: "singular thermal system in the staggered method (the levels of the bodies heated through their contacts)".into(),
        })?;
        for (i, &j) in c.iter().enumerate() {
            q[j] = x[i];
        }
        Ok((0..npsi).map(|k| x[nc + k]).collect())
    }
}
