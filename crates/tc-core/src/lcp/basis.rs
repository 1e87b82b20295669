//! The basis and its representation: the two diagonal blocks of the block
//! triangular basis B = [B_mm B_mf; 0 B_ff] (mechanical rows and variables
//! first, followers last), each with its inverse ([`SlackInverse`]) and its
//! basic values
//!
//! ```text
//!   x_f = B_ff⁻¹ r_f,   x_m = B_mm⁻¹ (r_m − B_mf x_f),
//! ```
//!
//! and their upkeep: columns, forward transformations, re-factorisation,
//! drift checks and iterative refinement.

use super::api::Var;
use super::inverse::{self, Column, SlackInverse};
use super::setup::{col_slice, Setup};

/// One diagonal block of the basis: the variable at each position, the
/// inverse and the basic values.
pub(super) struct Block {
    pub(super) basic: Vec<Var>,
    pub(super) inv: SlackInverse,
    pub(super) x: Vec<f64>,
}

impl Block {
    pub(super) fn slacks(global: &[usize]) -> Self {
        Block { basic: global.iter().map(|&i| Var::Z(i)).collect(), inv: SlackInverse::identity(global.len()), x: vec![0.0; global.len()] }
    }
}

pub(super) struct State<'s, 'a> {
    pub(super) s: &'s Setup<'a>,
    /// Scaled right-hand side of the mechanical / follower rows.
    pub(super) rm: Vec<f64>,
    pub(super) rf: Vec<f64>,
    pub(super) m: Block,
    pub(super) f: Block,
    /// B_mf x_f: the followers' load on the mechanical rows.
    pub(super) v: Vec<f64>,
    /// Covering vector on the mechanical rows.
    pub(super) d: Vec<f64>,
    pub(super) pivots: usize,
    /// Restarts after infeasible pairing swaps in the current run.
    pub(super) restarts: usize,
    pub(super) max_restarts: usize,
    pub(super) since_refactor: usize,
    pub(super) refactor_every: usize,
    /// Which covering vector the next phase uses (see `phase`).
    pub(super) covering: u32,
}

pub(super) enum PhaseEnd {
    Solved,
    Infeasible,
}

impl State<'_, '_> {
    pub(super) fn leader_group(&self, v: Var) -> Option<usize> {
        match v {
            Var::W(i) | Var::Z(i) => self.s.leader_group[i],
            Var::Z0 => None,
        }
    }

    /// Column of a mechanical variable on the mechanical rows.
    pub(super) fn col_m(&self, v: Var) -> Column {
        match v {
            Var::Z(i) => Column::Slack(self.s.loc[i]),
            Var::W(i) => Column::Dense(col_slice(&self.s.mm, self.s.loc[i]).iter().map(|a| -a).collect()),
            Var::Z0 => Column::Dense(self.d.iter().map(|a| -a).collect()),
        }
    }

    /// Column of a follower variable on the follower rows.
    pub(super) fn col_f(&self, v: Var) -> Column {
        match v {
            Var::Z(i) => Column::Slack(self.s.loc[i]),
            Var::W(i) => Column::Dense(col_slice(&self.s.ff, self.s.loc[i]).iter().map(|a| -a).collect()),
            Var::Z0 => unreachable!("z0 is mechanical"),
        }
    }

    pub(super) fn ftran_col(inv: &SlackInverse, c: Column) -> Vec<f64> {
        match c {
            Column::Slack(c) => inv.column(c),
            Column::Dense(a) => inv.ftran(&a),
        }
    }

    /// B_mm⁻¹ a for the mechanical column of `v`.
    pub(super) fn alpha_m(&self, v: Var) -> Vec<f64> {
        Self::ftran_col(&self.m.inv, self.col_m(v))
    }

    /// B_mf x_f, over the mechanical rows that the followers load.
    pub(super) fn follower_load(&self) -> Vec<f64> {
        let s = self.s;
        let mut vc = vec![0.0; s.mf_rows.len()];
        let terms: Vec<(&[f64], f64)> = (self.f.basic.iter().zip(&self.f.x).enumerate())
            .filter(|&(_, (b, &x))| matches!(b, Var::W(_)) && x != 0.0)
            .map(|(l, (_, &x))| (col_slice(&s.mf, l), -x))
            .collect();
        inverse::gaxpy(&mut vc, &terms);
        let mut v = vec![0.0; s.mech.len()];
        for (&i, x) in s.mf_rows.iter().zip(vc) {
            v[i] = x;
        }
        v
    }

    /// x_f, then B_mf x_f and x_m, from the current inverses.
    pub(super) fn solve_x(&mut self) {
        self.f.x = self.f.inv.ftran(&self.rf);
        self.v = self.follower_load();
        let rhs: Vec<f64> = self.rm.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        self.m.x = self.m.inv.ftran(&rhs);
    }

    /// Recomputes both inverses from scratch; false when the basis is singular.
    pub(super) fn refactor(&mut self) -> bool {
        let cm: Vec<Column> = self.m.basic.iter().map(|&v| self.col_m(v)).collect();
        let cf: Vec<Column> = self.f.basic.iter().map(|&v| self.col_f(v)).collect();
        let (Some(im), Some(iff)) = (SlackInverse::from_basis(cm.len(), &cm), SlackInverse::from_basis(cf.len(), &cf)) else {
            return false;
        };
        self.m.inv = im;
        self.f.inv = iff;
        self.solve_x();
        self.since_refactor = 0;
        true
    }

    /// rhs − B x for one block (O(n·k)); `col` is the block's dense column of a W or z0.
    pub(super) fn residual<'d>(basic: &[Var], x: &[f64], rhs: &[f64], loc: &[usize], dense: impl Fn(Var) -> Option<&'d [f64]>) -> Vec<f64> {
        let mut res = rhs.to_vec();
        for (&v, &xk) in basic.iter().zip(x) {
            if xk == 0.0 {
                continue;
            }
            match v {
                Var::Z(i) => res[loc[i]] -= xk,
                // the column is −(the dense vector)
                _ => {
                    for (rr, mv) in res.iter_mut().zip(dense(v).expect("dense column")) {
                        *rr += mv * xk;
                    }
                }
            }
        }
        res
    }

    pub(super) fn residual_f(&self) -> Vec<f64> {
        let s = self.s;
        Self::residual(&self.f.basic, &self.f.x, &self.rf, &s.loc, |v| match v {
            Var::W(i) => Some(col_slice(&s.ff, s.loc[i])),
            _ => None,
        })
    }

    pub(super) fn residual_m(&self) -> Vec<f64> {
        let s = self.s;
        let rhs: Vec<f64> = self.rm.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        Self::residual(&self.m.basic, &self.m.x, &rhs, &s.loc, |v| match v {
            Var::W(i) => Some(col_slice(&s.mm, s.loc[i])),
            Var::Z0 => Some(&self.d),
            Var::Z(_) => None,
        })
    }

    pub(super) fn scale(&self) -> f64 {
        self.m.x.iter().chain(&self.f.x).chain(&self.rm).chain(&self.rf).fold(1.0f64, |a, v| a.max(v.abs()))
    }

    /// Re-factorises only when the basic solution has drifted: ‖r − B x‖ costs
    /// O(n·k), a re-factorisation O(k³ + n·k²).
    pub(super) fn check_drift(&mut self) -> bool {
        self.since_refactor = 0;
        let tol = 1e-11 * self.scale();
        if self.residual_f().iter().chain(&self.residual_m()).any(|v| v.abs() > tol) || self.inverse_drifted() {
            self.refactor();
            return true;
        }
        false
    }

    /// x can stay accurate while B_mm⁻¹ drifts (the ratio test then reads wrong
    /// columns): B_mm⁻¹(B_mm p) = p is checked for a fixed probe p, O(n·k)
    /// (measured: 3e-6 after 2300 pivots at 1001 pairs; 1e-5 triggers a re-factorisation).
    pub(super) fn inverse_drifted(&self) -> bool {
        let nm = self.m.x.len();
        let p: Vec<f64> = (0..nm).map(|k| 1.0 + ((k * 7919) % 13) as f64 / 13.0).collect();
        let a = Self::residual(&self.m.basic, &p, &vec![0.0; nm], &self.s.loc, |v| match v {
            Var::W(i) => Some(col_slice(&self.s.mm, self.s.loc[i])),
            Var::Z0 => Some(&self.d),
            Var::Z(_) => None,
        });
        // residual(·) returns 0 − B p
        let q = self.m.inv.ftran(&a);
        let err = q.iter().zip(&p).fold(0.0f64, |e, (qi, pi)| e.max((qi + pi).abs()));
        err > 1e-5
    }

    /// One step of iterative refinement of the basic solution, x += B⁻¹(r − B x),
    /// block by block: it recovers the digits the product-form updates lost.
    pub(super) fn refine(&mut self) {
        let dx = self.f.inv.ftran(&self.residual_f());
        self.f.x.iter_mut().zip(dx).for_each(|(x, d)| *x += d);
        self.v = self.follower_load();
        let dx = self.m.inv.ftran(&self.residual_m());
        self.m.x.iter_mut().zip(dx).for_each(|(x, d)| *x += d);
    }

    /// Sets the complementary basis `wb` (w_i basic where true), pairing imposed.
    pub(super) fn set_basis(&mut self, wb: &[bool]) -> bool {
        let mut wb = wb.to_vec();
        for &(a, b) in &self.s.groups {
            wb[b] = wb[a];
        }
        let pick = |i: usize| if wb[i] { Var::W(i) } else { Var::Z(i) };
        self.m.basic = self.s.mech.iter().map(|&i| pick(i)).collect();
        self.f.basic = self.s.fol.iter().map(|&i| pick(i)).collect();
        self.refactor()
    }

    pub(super) fn basis_bits(&self) -> Vec<bool> {
        let mut b = vec![false; self.s.n];
        for v in self.m.basic.iter().chain(&self.f.basic) {
            if let Var::W(i) = v {
                b[*i] = true;
            }
        }
        b
    }

    pub(super) fn values(&self) -> (Vec<f64>, Vec<f64>) {
        let (mut w, mut z) = (vec![0.0; self.s.n], vec![0.0; self.s.n]);
        for (v, x) in self.m.basic.iter().zip(&self.m.x).chain(self.f.basic.iter().zip(&self.f.x)) {
            match v {
                Var::W(i) => w[*i] = *x,
                Var::Z(i) => z[*i] = *x,
                Var::Z0 => {}
            }
        }
        (w, z)
    }

    /// The mechanical column of `v` as a dense vector when it is a W (for fused transformations).
    pub(super) fn dense_w(&self, v: Var) -> Option<Vec<f64>> {
        match v {
            Var::W(i) => Some(col_slice(&self.s.mm, self.s.loc[i]).iter().map(|a| -a).collect()),
            _ => None,
        }
    }

    pub(super) fn complement(v: Var) -> Var {
        match v {
            Var::W(i) => Var::Z(i),
            Var::Z(i) => Var::W(i),
            Var::Z0 => Var::Z0,
        }
    }
}
