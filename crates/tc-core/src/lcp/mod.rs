//! Lemke's complementary pivoting for the LCP (eqs 55–57)
//!
//! ```text
//!     z = M·w + r,   w ≥ 0,   z ≥ 0,   wᵀz = 0        (M: n×n, r: n)
//! ```
//!
//! with the paper's *pairing constraints* (the modified Lemke of the paper):
//! a group (leader a, follower b) requires w_b basic exactly when w_a is
//! basic (P_i with Q_i), hence z_b basic exactly when z_a is (D_n,i with Θ_i).
//!
//! Design (see docs/formulation.md §5):
//! * [`Setup`] validates, equilibrates (Ruiz row/column scaling, which keeps
//!   complementarity) and splits M once; the load increments only change r.
//!   Every tolerance below is relative to the O(1) scaled data;
//! * followers are slaved to their leaders: follower rows must not depend on
//!   non-follower columns (the block-triangular thermal rows of eq 60), so the
//!   basis is block triangular, B = [B_mm B_mf; 0 B_ff], and the two diagonal
//!   blocks are kept apart: the follower values are x_f = B_ff⁻¹ r_f, the
//!   mechanical ones x_m = B_mm⁻¹ (r_m − B_mf x_f). A mechanical pivot touches
//!   B_mm⁻¹ only; a pairing swap (a forced pivot of the follower) touches B_ff⁻¹
//!   and moves x_m by B_mm⁻¹ Δ(B_mf x_f);
//! * each block's inverse is explicit but stored by its non-trivial columns
//!   only ([`inverse`]): a pivot costs O(n·k) for k non-slack basic variables;
//!   drift is checked every `refactor_every` pivots and repaired by a
//!   re-factorisation, and the final solution is refined once;
//! * lexicographic minimum-ratio rule on the mechanical rows (no cycling under
//!   degeneracy), with Bullet's tie-break in favour of the artificial variable z0;
//!   followers are left out of the ratio test and of the covering vector;
//! * when a swap leaves the basis infeasible (ERRATA item 7), the solver restarts
//!   from the current complementary basis with a fresh covering vector; restarts
//!   are counted, and a repeated basis or `max_restarts` stops it with a typed failure;
//! * every returned solution has been verified against the original data.

use std::borrow::Cow;
use std::collections::HashSet;
use std::fmt;

use faer::Mat;

mod inverse;
use inverse::{Column, SlackInverse};

/// A variable of the pivoting scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Var {
    W(usize),
    Z(usize),
    /// The artificial variable.
    Z0,
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Var::W(i) => write!(f, "w[{i}]"),
            Var::Z(i) => write!(f, "z[{i}]"),
            Var::Z0 => write!(f, "z0"),
        }
    }
}

/// How a solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartKind {
    /// From the all-z basis.
    Cold,
    /// The given basis was already feasible.
    Warm,
    /// Lemke from the given (infeasible) basis with a fresh covering vector.
    WarmLemke,
    /// Lemke from the given (infeasible) basis with the slacks that the new r made
    /// negative exchanged for their complements (see [`Setup::solve`]).
    Predicted,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LcpFailure {
    /// No blocking variable: the entering variable can grow without bound.
    RayTermination { entering: Var, pivots: usize },
    /// The pivot budget ran out.
    PivotLimit { pivots: usize },
    /// A restart after a pairing swap reached a basis seen before.
    Cycling { restarts: usize, pivots: usize },
    /// Too many restarts after pairing swaps.
    RestartLimit { restarts: usize, pivots: usize },
    /// A forced (pairing) pivot had no usable pivot element.
    SingularSwap { group: usize, pivots: usize },
    /// Malformed input.
    Input { reason: String },
    /// The final solution did not pass verification.
    Verification { residual: f64 },
}

impl fmt::Display for LcpFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LcpFailure::RayTermination { entering, pivots } => {
                write!(f, "LCP ray termination: entering variable {entering} is unbounded after {pivots} pivots")
            }
            LcpFailure::PivotLimit { pivots } => write!(f, "LCP pivot limit reached after {pivots} pivots"),
            LcpFailure::Cycling { restarts, pivots } => {
                write!(f, "LCP cycling: restart {restarts} after a pairing swap reached a basis seen before ({pivots} pivots)")
            }
            LcpFailure::RestartLimit { restarts, pivots } => {
                write!(f, "LCP restart limit: {restarts} restarts after pairing swaps ({pivots} pivots)")
            }
            LcpFailure::SingularSwap { group, pivots } => {
                write!(f, "LCP pairing swap of group {group} has no usable pivot element ({pivots} pivots)")
            }
            LcpFailure::Input { reason } => write!(f, "LCP input: {reason}"),
            LcpFailure::Verification { residual } => {
                write!(f, "LCP solution failed verification (relative residual {residual:.3e})")
            }
        }
    }
}

/// Solver settings, validated plain data with defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct LcpOptions {
    /// Pivot budget; `None` = 50·n + 100.
    pub max_pivots: Option<usize>,
    /// Restart budget after infeasible pairing swaps; `None` = 4·groups + 10.
    pub max_restarts: Option<usize>,
    /// Re-factorise the basis every this many pivots.
    pub refactor_every: usize,
    /// Relative residual a solution must reach.
    pub verify_tol: f64,
}

impl Default for LcpOptions {
    fn default() -> Self {
        LcpOptions { max_pivots: None, max_restarts: None, refactor_every: 64, verify_tol: 1e-9 }
    }
}

/// The final basis and its inverse, for warm-starting an LCP with the same M
/// (the load increments change r only): the warm start then costs O(n·k), not
/// a dense factorisation.
#[derive(Debug, Clone)]
pub struct BasisFactor {
    n: usize,
    mech: Vec<Var>,
    mech_inv: SlackInverse,
    fol: Vec<Var>,
    fol_inv: SlackInverse,
}

/// A verified solution.
#[derive(Debug, Clone)]
pub struct LcpSolution {
    pub w: Vec<f64>,
    pub z: Vec<f64>,
    /// `basis[i]` is true when w_i is basic (else z_i is).
    pub basis: Vec<bool>,
    pub pivots: usize,
    pub restarts: usize,
    pub start: StartKind,
    /// Largest relative residual (feasibility, complementarity, equations).
    pub residual: f64,
    /// Followers whose value is negative (sign assumption violated, e.g. ERRATA item 9).
    pub follower_violations: Vec<usize>,
    /// Basis inverse of the scaled problem, reusable by [`solve_warm`] for the same M.
    pub factor: Option<BasisFactor>,
}

/// The problem data. `groups` holds (leader, follower) indices.
pub struct Lcp<'a> {
    pub m: &'a Mat<f64>,
    pub r: &'a [f64],
    pub groups: &'a [(usize, usize)],
}

/// Where a solve starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// From the all-z basis.
    Cold,
    /// From the complementary basis `b` (`b[i]`: w_i basic); the pairing is imposed on it.
    Basis(&'a [bool]),
    /// From a previous solution's basis and inverse, for the same [`Setup`].
    Factor(&'a BasisFactor),
}

/// M and the groups, validated, equilibrated and split into the mechanical and
/// follower blocks once for every right-hand side (O(n²) work and memory).
/// M is borrowed ([`Setup::new`]) or owned ([`Setup::owned`]); verification
/// always uses it unscaled.
pub struct Setup<'a> {
    m: Cow<'a, Mat<f64>>,
    n: usize,
    groups: Vec<(usize, usize)>,
    follower: Vec<bool>,
    leader_group: Vec<Option<usize>>,
    /// Global index of each mechanical / follower local index.
    mech: Vec<usize>,
    fol: Vec<usize>,
    /// Local index of each global index within its block.
    loc: Vec<usize>,
    dr: Vec<f64>,
    dc: Vec<f64>,
    /// Scaled blocks: mechanical rows × mechanical columns; the loaded
    /// mechanical rows `mf_rows` × follower columns; follower × follower.
    mm: Mat<f64>,
    mf: Mat<f64>,
    mf_rows: Vec<usize>,
    ff: Mat<f64>,
    /// Column scales of the original M for [`verify`].
    kappa: Vec<f64>,
}

fn col_slice(m: &Mat<f64>, j: usize) -> &[f64] {
    m.col(j).try_as_col_major().expect("contiguous columns").as_slice()
}

impl<'a> Setup<'a> {
    pub fn new(m: &'a Mat<f64>, groups: &[(usize, usize)]) -> Result<Self, LcpFailure> {
        Self::build(Cow::Borrowed(m), groups)
    }

    fn build(mc: Cow<'a, Mat<f64>>, groups: &[(usize, usize)]) -> Result<Self, LcpFailure> {
        let m: &Mat<f64> = &mc;
        let n = m.nrows();
        if m.ncols() != n {
            return Err(LcpFailure::Input { reason: format!("M is {}×{}, not square", m.nrows(), m.ncols()) });
        }
        for j in 0..n {
            if let Some(i) = col_slice(m, j).iter().position(|v| !v.is_finite()) {
                return Err(LcpFailure::Input { reason: format!("M[{i},{j}] is not finite") });
            }
        }
        let mut follower = vec![false; n];
        let mut leader_group = vec![None; n];
        let mut seen = vec![false; n];
        for (g, &(a, b)) in groups.iter().enumerate() {
            if a >= n || b >= n || a == b || seen[a] || seen[b] {
                return Err(LcpFailure::Input { reason: format!("group {g} ({a}, {b}) is out of range or overlaps another") });
            }
            seen[a] = true;
            seen[b] = true;
            follower[b] = true;
            leader_group[a] = Some(g);
        }
        let mech: Vec<usize> = (0..n).filter(|&i| !follower[i]).collect();
        let fol: Vec<usize> = (0..n).filter(|&i| follower[i]).collect();
        for &j in &mech {
            let col = col_slice(m, j);
            if let Some(&i) = fol.iter().find(|&&i| col[i] != 0.0) {
                return Err(LcpFailure::Input {
                    reason: format!("follower row {i} depends on non-follower column {j} (pairing needs block-triangular rows)"),
                });
            }
        }
        let mut loc = vec![0; n];
        for (l, &i) in mech.iter().enumerate() {
            loc[i] = l;
        }
        for (l, &i) in fol.iter().enumerate() {
            loc[i] = l;
        }
        let (dr, dc) = equilibrate(m);
        let scaled = |rows: &[usize], cols: &[usize]| {
            let mut out = Mat::<f64>::zeros(rows.len(), cols.len());
            for (jl, &j) in cols.iter().enumerate() {
                let src = col_slice(m, j);
                for (il, &i) in rows.iter().enumerate() {
                    out[(il, jl)] = dr[i] * src[i] * dc[j];
                }
            }
            out
        };
        // the followers load only some mechanical rows (no T⁻ row, say): B_mf x_f
        // is formed over those
        let mf_rows: Vec<usize> = (0..mech.len()).filter(|&l| fol.iter().any(|&j| col_slice(m, j)[mech[l]] != 0.0)).collect();
        let loaded: Vec<usize> = mf_rows.iter().map(|&l| mech[l]).collect();
        let (mm, mf, ff) = (scaled(&mech, &mech), scaled(&loaded, &fol), scaled(&fol, &fol));
        let kappa = column_scales(m);
        Ok(Setup { m: mc, n, groups: groups.to_vec(), follower, leader_group, mech, fol, loc, dr, dc, mm, mf, mf_rows, ff, kappa })
    }

    /// The same, owning M (for a matrix built only for the solver, as the staggered method's block).
    pub fn owned(m: Mat<f64>, groups: &[(usize, usize)]) -> Result<Setup<'static>, LcpFailure> {
        Setup::build(Cow::Owned(m), groups)
    }

    /// LCP size n.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves z = M w + r from `start`; a failed warm start falls back to a cold one.
    pub fn solve(&self, r: &[f64], start: Start<'_>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
        let n = self.n;
        if r.len() != n {
            return Err(LcpFailure::Input { reason: format!("M is {n}×{n} but r has {} entries", r.len()) });
        }
        if let Some(i) = r.iter().position(|v| !v.is_finite()) {
            return Err(LcpFailure::Input { reason: format!("r[{i}] is not finite") });
        }
        match start {
            Start::Basis(s) if s.len() != n => {
                return Err(LcpFailure::Input { reason: format!("warm-start basis has {} entries, expected {n}", s.len()) });
            }
            Start::Factor(f) if f.n != n || f.mech.len() != self.mech.len() => {
                return Err(LcpFailure::Input { reason: format!("warm-start factor has size {}, expected {n}", f.n) });
            }
            _ => {}
        }
        // the LCP is homogeneous in (w, z, r): solving with r/‖r‖∞ makes every
        // tolerance relative to O(1) values whatever the scale of the loads
        let rs: Vec<f64> = r.iter().zip(&self.dr).map(|(a, b)| a * b).collect();
        let rnorm = rs.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let rnorm = if rnorm > 0.0 { rnorm } else { 1.0 };
        let nm = self.mech.len();
        let mut st = State {
            s: self,
            rm: self.mech.iter().map(|&i| rs[i] / rnorm).collect(),
            rf: self.fol.iter().map(|&i| rs[i] / rnorm).collect(),
            m: Block::slacks(&self.mech),
            f: Block::slacks(&self.fol),
            v: vec![0.0; nm],
            d: vec![0.0; nm],
            pivots: 0,
            restarts: 0,
            max_restarts: opt.max_restarts.unwrap_or(4 * self.groups.len() + 10),
            since_refactor: 0,
            refactor_every: opt.refactor_every.max(1),
            covering: 0,
        };
        let max_pivots = opt.max_pivots.unwrap_or(50 * n + 100);
        let finish = |st: &mut State<'_, '_>, start: StartKind| -> Result<LcpSolution, LcpFailure> {
            let mut best = None;
            for attempt in 0..2 {
                if attempt == 0 {
                    st.refine();
                } else if !st.refactor() {
                    break;
                }
                let (ws, _) = st.values();
                let w: Vec<f64> = ws.iter().zip(&self.dc).map(|(a, b)| a * b * rnorm).collect();
                let (res, z, viol) = verify_with(&self.m, &self.kappa, r, &w, &self.follower);
                if res <= opt.verify_tol {
                    let basis = st.basis_bits();
                    let n_m = st.m.basic.len();
                    let n_f = st.f.basic.len();
                    let factor = BasisFactor {
                        n,
                        mech: std::mem::take(&mut st.m.basic),
                        mech_inv: std::mem::replace(&mut st.m.inv, SlackInverse::identity(n_m)),
                        fol: std::mem::take(&mut st.f.basic),
                        fol_inv: std::mem::replace(&mut st.f.inv, SlackInverse::identity(n_f)),
                    };
                    return Ok(LcpSolution {
                        factor: Some(factor),
                        w,
                        z,
                        basis,
                        pivots: st.pivots,
                        restarts: st.restarts,
                        start,
                        residual: res,
                        follower_violations: viol,
                    });
                }
                best = Some(best.map_or(res, |b: f64| b.min(res)));
            }
            Err(LcpFailure::Verification { residual: best.unwrap_or(f64::INFINITY) })
        };
        let run = |st: &mut State<'_, '_>, kind: StartKind| -> Result<LcpSolution, LcpFailure> {
            let mut seen: HashSet<Vec<bool>> = HashSet::new();
            let mut kind = kind;
            st.restarts = 0;
            loop {
                let before = st.pivots;
                // one budget for the warm attempt and every cold retry
                match st.phase(max_pivots)? {
                    Step::Solved => {
                        if kind == StartKind::WarmLemke && st.pivots == before {
                            kind = StartKind::Warm;
                        }
                        return finish(st, kind);
                    }
                    Step::Infeasible => {
                        st.restarts += 1;
                        let restarts = st.restarts;
                        if restarts > st.max_restarts {
                            return Err(LcpFailure::RestartLimit { restarts, pivots: st.pivots });
                        }
                        if !st.make_complementary() && !st.set_basis(&vec![false; n]) {
                            // fall back: restart from the all-z basis (it cannot be singular)
                            return Err(LcpFailure::SingularSwap { group: 0, pivots: st.pivots });
                        }
                        if !seen.insert(st.basis_bits()) {
                            return Err(LcpFailure::Cycling { restarts, pivots: st.pivots });
                        }
                    }
                }
            }
        };
        let warm_ok = match start {
            Start::Cold => false,
            Start::Basis(s) => st.set_basis(s),
            Start::Factor(f) => {
                st.m.basic.clone_from(&f.mech);
                st.m.inv = f.mech_inv.clone();
                st.f.basic.clone_from(&f.fol);
                st.f.inv = f.fol_inv.clone();
                st.solve_x();
                st.m.basic.iter().all(|v| *v != Var::Z0)
            }
        };
        if warm_ok {
            let kind = if st.feasible() {
                StartKind::Warm
            } else if st.predict() {
                StartKind::Predicted
            } else {
                StartKind::WarmLemke
            };
            match run(&mut st, kind) {
                Ok(sol) => return Ok(sol),
                Err(LcpFailure::Input { reason }) => return Err(LcpFailure::Input { reason }),
                Err(_) => {}
            }
        }
        // Friction makes M non-copositive, so a ray does not prove that no solution
        // exists: a cold start retries with other covering vectors before giving up.
        let cold = vec![false; n];
        let mut last = None;
        for covering in 0..COLD_ATTEMPTS {
            st.covering = covering;
            st.set_basis(&cold);
            match run(&mut st, StartKind::Cold) {
                Err(e @ LcpFailure::RayTermination { .. }) => last = Some(e),
                other => return other,
            }
        }
        Err(last.expect("at least one attempt"))
    }
}

/// One diagonal block of the basis: the variable at each position, the
/// inverse and the basic values.
struct Block {
    basic: Vec<Var>,
    inv: SlackInverse,
    x: Vec<f64>,
}

impl Block {
    fn slacks(global: &[usize]) -> Self {
        Block { basic: global.iter().map(|&i| Var::Z(i)).collect(), inv: SlackInverse::identity(global.len()), x: vec![0.0; global.len()] }
    }
}

struct State<'s, 'a> {
    s: &'s Setup<'a>,
    /// Scaled right-hand side of the mechanical / follower rows.
    rm: Vec<f64>,
    rf: Vec<f64>,
    m: Block,
    f: Block,
    /// B_mf x_f: the followers' load on the mechanical rows.
    v: Vec<f64>,
    /// Covering vector on the mechanical rows.
    d: Vec<f64>,
    pivots: usize,
    /// Restarts after infeasible pairing swaps in the current run.
    restarts: usize,
    max_restarts: usize,
    since_refactor: usize,
    refactor_every: usize,
    /// Which covering vector the next phase uses (see `phase`).
    covering: u32,
}

enum Step {
    Solved,
    Infeasible,
}

impl State<'_, '_> {
    fn is_leader(&self, v: Var) -> Option<usize> {
        match v {
            Var::W(i) | Var::Z(i) => self.s.leader_group[i],
            Var::Z0 => None,
        }
    }

    /// Column of a mechanical variable on the mechanical rows.
    fn col_m(&self, v: Var) -> Column {
        match v {
            Var::Z(i) => Column::Slack(self.s.loc[i]),
            Var::W(i) => Column::Dense(col_slice(&self.s.mm, self.s.loc[i]).iter().map(|a| -a).collect()),
            Var::Z0 => Column::Dense(self.d.iter().map(|a| -a).collect()),
        }
    }

    /// Column of a follower variable on the follower rows.
    fn col_f(&self, v: Var) -> Column {
        match v {
            Var::Z(i) => Column::Slack(self.s.loc[i]),
            Var::W(i) => Column::Dense(col_slice(&self.s.ff, self.s.loc[i]).iter().map(|a| -a).collect()),
            Var::Z0 => unreachable!("z0 is mechanical"),
        }
    }

    fn ftran_col(inv: &SlackInverse, c: Column) -> Vec<f64> {
        match c {
            Column::Slack(c) => inv.column(c),
            Column::Dense(a) => inv.ftran(&a),
        }
    }

    /// B_mm⁻¹ a for the mechanical column of `v`.
    fn alpha_m(&self, v: Var) -> Vec<f64> {
        Self::ftran_col(&self.m.inv, self.col_m(v))
    }

    /// B_mf x_f, over the mechanical rows that the followers load.
    fn follower_load(&self) -> Vec<f64> {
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
    fn solve_x(&mut self) {
        self.f.x = self.f.inv.ftran(&self.rf);
        self.v = self.follower_load();
        let rhs: Vec<f64> = self.rm.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        self.m.x = self.m.inv.ftran(&rhs);
    }

    /// Recomputes both inverses from scratch; false when the basis is singular.
    fn refactor(&mut self) -> bool {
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
    fn residual<'d>(basic: &[Var], x: &[f64], rhs: &[f64], loc: &[usize], dense: impl Fn(Var) -> Option<&'d [f64]>) -> Vec<f64> {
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

    fn residual_f(&self) -> Vec<f64> {
        let s = self.s;
        Self::residual(&self.f.basic, &self.f.x, &self.rf, &s.loc, |v| match v {
            Var::W(i) => Some(col_slice(&s.ff, s.loc[i])),
            _ => None,
        })
    }

    fn residual_m(&self) -> Vec<f64> {
        let s = self.s;
        let rhs: Vec<f64> = self.rm.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        Self::residual(&self.m.basic, &self.m.x, &rhs, &s.loc, |v| match v {
            Var::W(i) => Some(col_slice(&s.mm, s.loc[i])),
            Var::Z0 => Some(&self.d),
            Var::Z(_) => None,
        })
    }

    fn scale(&self) -> f64 {
        self.m.x.iter().chain(&self.f.x).chain(&self.rm).chain(&self.rf).fold(1.0f64, |a, v| a.max(v.abs()))
    }

    /// Re-factorises only when the basic solution has drifted: ‖r − B x‖ costs
    /// O(n·k), a re-factorisation O(k³ + n·k²).
    fn check_drift(&mut self) -> bool {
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
    fn inverse_drifted(&self) -> bool {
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
    fn refine(&mut self) {
        let dx = self.f.inv.ftran(&self.residual_f());
        self.f.x.iter_mut().zip(dx).for_each(|(x, d)| *x += d);
        self.v = self.follower_load();
        let dx = self.m.inv.ftran(&self.residual_m());
        self.m.x.iter_mut().zip(dx).for_each(|(x, d)| *x += d);
    }

    /// Mechanical pivot on (row, entering) with α = B_mm⁻¹a; the vectors of
    /// `acc` come back transformed by the new B_mm⁻¹ (same sweep).
    fn pivot_m(&mut self, row: usize, alpha: &[f64], entering: Var, acc: [Option<&[f64]>; 2]) -> [Option<Vec<f64>>; 2] {
        let slack = |v: Var| match v {
            Var::Z(i) => Some(self.s.loc[i]),
            _ => None,
        };
        let (out_slack, in_slack) = (slack(self.m.basic[row]), slack(entering));
        let p = alpha[row];
        let xr = self.m.x[row] / p;
        for (xk, ak) in self.m.x.iter_mut().zip(alpha) {
            *xk -= ak * xr;
        }
        self.m.x[row] = xr;
        let ys = self.m.inv.pivot(row, alpha, out_slack, in_slack, acc);
        self.m.basic[row] = entering;
        self.pivots += 1;
        self.since_refactor += 1;
        ys
    }

    /// Forced pivot keeping group `g`'s follower on its leader's side (the
    /// follower block only). Returns Δ(B_mf x_f), which moves x_m by −B_mm⁻¹Δ,
    /// or None when the follower is already on that side.
    fn swap(&mut self, g: usize, leader_now_basic_w: bool) -> Result<Option<Vec<f64>>, LcpFailure> {
        let fg = self.s.groups[g].1;
        let l = self.s.loc[fg];
        let (enter, leave) = if leader_now_basic_w { (Var::W(fg), Var::Z(fg)) } else { (Var::Z(fg), Var::W(fg)) };
        if self.f.basic[l] != leave {
            return Ok(None);
        }
        let alpha = Self::ftran_col(&self.f.inv, self.col_f(enter));
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if alpha[l].abs() <= 1e-12 * amax.max(1e-300) {
            return Err(LcpFailure::SingularSwap { group: g, pivots: self.pivots });
        }
        let xr = self.f.x[l] / alpha[l];
        for (xk, ak) in self.f.x.iter_mut().zip(&alpha) {
            *xk -= ak * xr;
        }
        self.f.x[l] = xr;
        let (out_slack, in_slack) = if leader_now_basic_w { (Some(l), None) } else { (None, Some(l)) };
        self.f.inv.pivot(l, &alpha, out_slack, in_slack, [None, None]);
        self.f.basic[l] = enter;
        self.pivots += 1;
        self.since_refactor += 1;
        let v = self.follower_load();
        let dv = v.iter().zip(&self.v).map(|(a, b)| a - b).collect();
        self.v = v;
        Ok(Some(dv))
    }

    /// Lexicographic comparison of rows i and j of (x, B_mm⁻¹) divided by a_i, a_j.
    fn lex_less(&self, i: usize, ai: f64, j: usize, aj: f64) -> bool {
        let cmp = |a: f64, b: f64| {
            let tol = 1e-11 * (1.0 + a.abs().max(b.abs()));
            if (a - b).abs() <= tol {
                None
            } else {
                Some(a < b)
            }
        };
        if let Some(l) = cmp(self.m.x[i] / ai, self.m.x[j] / aj) {
            return l;
        }
        for c in 0..self.m.x.len() {
            if let Some(l) = cmp(self.m.inv.get(i, c) / ai, self.m.inv.get(j, c) / aj) {
                return l;
            }
        }
        i < j
    }

    /// Minimum-ratio row for a column α, over the mechanical rows with α > tol.
    fn ratio_test(&self, alpha: &[f64]) -> Option<usize> {
        let amax = alpha.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let tol = 1e-11 * amax.max(1e-300);
        let x = &self.m.x;
        let ratio = |k: usize| x[k].max(0.0) / alpha[k];
        let mut best = f64::INFINITY;
        for (k, &a) in alpha.iter().enumerate() {
            if a > tol {
                best = best.min(ratio(k));
            }
        }
        if best == f64::INFINITY {
            return None;
        }
        let ties: Vec<usize> = (0..alpha.len()).filter(|&k| alpha[k] > tol && ratio(k) <= best + 1e-11 * (1.0 + best)).collect();
        // Bullet's fix: among tied rows prefer the artificial variable (it terminates)
        if let Some(&k) = ties.iter().find(|&&k| self.m.basic[k] == Var::Z0) {
            return Some(k);
        }
        let mut r = ties[0];
        for &k in &ties[1..] {
            if self.lex_less(k, alpha[k], r, alpha[r]) {
                r = k;
            }
        }
        Some(r)
    }

    /// Warm-start predictor: the slacks that the new r made negative (a gap
    /// that closes, a friction reserve used up) are exchanged for their
    /// complements in one block, pairing imposed — a principal pivot on those
    /// indices, O(k³ + n·k²) once instead of a pivot each along Lemke's path
    /// from the previous basis. Kept when that basis is non-singular; Lemke
    /// then starts from it (covering vector d = B·1), so a wrong guess costs
    /// pivots, not correctness.
    fn predict(&mut self) -> bool {
        let b = self.abs_rhs();
        let flips: Vec<usize> = (0..self.m.x.len())
            .filter_map(|k| match self.m.basic[k] {
                Var::Z(i) if self.m.x[k] < 0.0 && self.below_roundoff(k, &b) => Some(i),
                _ => None,
            })
            .collect();
        if flips.is_empty() {
            return false;
        }
        let mut bits = self.basis_bits();
        for i in flips {
            bits[i] = true;
        }
        let saved = (self.m.basic.clone(), self.m.inv.clone(), self.f.basic.clone(), self.f.inv.clone());
        if self.set_basis(&bits) {
            return true;
        }
        (self.m.basic, self.m.inv, self.f.basic, self.f.inv) = saved;
        self.solve_x();
        false
    }

    /// Every mechanical basic value is ≥ 0 up to its own round-off level
    /// Σ_j |B⁻¹_kj|·(|r_j| + |v_j|) (a tolerance relative to the row, like
    /// [`verify`]'s, so that a tiny but genuine negative entry of r is pivoted on).
    fn feasible(&self) -> bool {
        let mut b: Option<Vec<f64>> = None;
        (0..self.m.x.len()).all(|k| self.m.x[k] >= 0.0 || !self.below_roundoff(k, b.get_or_insert_with(|| self.abs_rhs())))
    }

    /// |r_m| + |B_mf x_f|: the magnitude of the mechanical right-hand side.
    fn abs_rhs(&self) -> Vec<f64> {
        self.rm.iter().zip(&self.v).map(|(a, v)| a.abs() + v.abs()).collect()
    }

    /// x_k is negative beyond its round-off level 1e-11·Σ_j |B⁻¹_kj|·b_j (b = [`Self::abs_rhs`]).
    fn below_roundoff(&self, k: usize, b: &[f64]) -> bool {
        self.m.x[k] < -1e-11 * self.m.inv.row_abs_dot(k, b)
    }

    fn complement(v: Var) -> Var {
        match v {
            Var::W(i) => Var::Z(i),
            Var::Z(i) => Var::W(i),
            Var::Z0 => Var::Z0,
        }
    }

    /// The mechanical column of `v` as a dense vector when it is a W (for fused transformations).
    fn dense_w(&self, v: Var) -> Option<Vec<f64>> {
        match v {
            Var::W(i) => Some(col_slice(&self.s.mm, self.s.loc[i]).iter().map(|a| -a).collect()),
            _ => None,
        }
    }

    /// One Lemke phase from the current complementary basis.
    fn phase(&mut self, max_pivots: usize) -> Result<Step, LcpFailure> {
        if self.feasible() {
            return Ok(Step::Solved);
        }
        if self.pivots >= max_pivots {
            return Err(LcpFailure::PivotLimit { pivots: self.pivots });
        }
        let nm = self.m.x.len();
        // covering vector: d̃ > 0 in basis coordinates, d = B_mm·d̃; d̃ = 1 first,
        // other positive vectors when a cold start retries after a ray
        let xmax = self.m.x.iter().fold(1.0f64, |a, v| a.max(v.abs()));
        let dt: Vec<f64> = (0..nm)
            .map(|k| match self.covering {
                0 => 1.0,
                1 => 1.0 + (-self.m.x[k]).max(0.0) / xmax,
                c => {
                    // deterministic pseudo-random weights in [0.5, 1.5)
                    let h =
                        (k as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15).wrapping_add(u64::from(c).wrapping_mul(0xBF58_476D_1CE4_E5B9));
                    0.5 + ((h >> 11) as f64) / ((1u64 << 53) as f64)
                }
            })
            .collect();
        let mut d = vec![0.0; nm];
        for (k, &v) in self.m.basic.iter().enumerate() {
            match v {
                Var::Z(i) => d[self.s.loc[i]] += dt[k],
                Var::W(i) => d.iter_mut().zip(col_slice(&self.s.mm, self.s.loc[i])).for_each(|(di, ai)| *di -= dt[k] * ai),
                Var::Z0 => unreachable!("a phase starts from a complementary basis"),
            }
        }
        self.d = d;
        // z0 enters: the lexicographically most negative row leaves
        let mut alpha: Vec<f64> = dt.iter().map(|v| -v).collect();
        let mut row = None;
        for k in 0..nm {
            if self.m.x[k] >= 0.0 {
                continue;
            }
            row = match row {
                None => Some(k),
                Some(r) => Some(if self.lex_less(k, dt[k], r, dt[r]) { k } else { r }),
            };
        }
        let mut row = row.expect("an infeasible row exists");
        let mut entering = Var::Z0;
        loop {
            let out = self.m.basic[row];
            // a leader leaves: its follower follows its new side first (follower
            // block only); the mechanical pivot's sweep also carries Δ(B_mf x_f)
            // and, unless the solve ends here, the next entering column
            let dv = match self.is_leader(out) {
                Some(g) => self.swap(g, matches!(out, Var::Z(_)))?,
                None => None,
            };
            if entering != Var::Z0 {
                // the ratio test read this row as max(x, 0): a value carried within its
                // round-off tolerance below 0 must not make the entering variable negative
                self.m.x[row] = self.m.x[row].max(0.0);
            }
            let a_next = if out == Var::Z0 { None } else { self.dense_w(Self::complement(out)) };
            let [y_next, y_dv] = self.pivot_m(row, &alpha, entering, [a_next.as_deref(), dv.as_deref()]);
            if let Some(y) = y_dv {
                self.m.x.iter_mut().zip(y).for_each(|(x, d)| *x -= d);
            }
            if out == Var::Z0 {
                return Ok(Step::Solved);
            }
            // a swap can leave rows negative (ERRATA item 7): restart from a
            // complementary basis (restarting after every pivot that leaves a row
            // at round-off level below 0 was tried: it turned a soak scene into a
            // false verification alarm)
            if dv.is_some() && !self.feasible() {
                return Ok(Step::Infeasible);
            }
            if self.pivots >= max_pivots {
                return Err(LcpFailure::PivotLimit { pivots: self.pivots });
            }
            entering = Self::complement(out);
            let mut next = y_next;
            if self.since_refactor >= self.refactor_every && self.check_drift() {
                next = None;
                // the re-factorised values may show rows that the updates had
                // carried as ≥ 0 (ill-conditioned bases): restart from there
                // rather than go on with them clamped at 0
                if !self.feasible() {
                    return Ok(Step::Infeasible);
                }
            }
            alpha = next.unwrap_or_else(|| self.alpha_m(entering));
            let Some(r) = self.ratio_test(&alpha) else {
                return Err(LcpFailure::RayTermination { entering, pivots: self.pivots });
            };
            row = r;
        }
    }

    /// Drops z0 from the basis in favour of the driving variable, leaving a complementary basis.
    fn make_complementary(&mut self) -> bool {
        let Some(r0) = self.m.basic.iter().position(|&v| v == Var::Z0) else { return true };
        let mut has = vec![false; self.s.n];
        for v in &self.m.basic {
            if let Var::W(i) | Var::Z(i) = v {
                has[*i] = true;
            }
        }
        // the mechanical index with neither variable basic
        let Some(&i) = self.s.mech.iter().find(|&&i| !has[i]) else { return false };
        for v in [Var::W(i), Var::Z(i)] {
            let alpha = self.alpha_m(v);
            let amax = alpha.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if alpha[r0].abs() > 1e-9 * amax.max(1e-300) {
                let dv = match self.s.leader_group[i] {
                    Some(g) => self.swap(g, matches!(v, Var::W(_))).ok().flatten(),
                    None => None,
                };
                let [_, y] = self.pivot_m(r0, &alpha, v, [None, dv.as_deref()]);
                if let Some(y) = y {
                    self.m.x.iter_mut().zip(y).for_each(|(x, d)| *x -= d);
                }
                return true;
            }
        }
        false
    }

    /// Sets the complementary basis `wb` (w_i basic where true), pairing imposed.
    fn set_basis(&mut self, wb: &[bool]) -> bool {
        let mut wb = wb.to_vec();
        for &(a, b) in &self.s.groups {
            wb[b] = wb[a];
        }
        let pick = |i: usize| if wb[i] { Var::W(i) } else { Var::Z(i) };
        self.m.basic = self.s.mech.iter().map(|&i| pick(i)).collect();
        self.f.basic = self.s.fol.iter().map(|&i| pick(i)).collect();
        self.refactor()
    }

    fn basis_bits(&self) -> Vec<bool> {
        let mut b = vec![false; self.s.n];
        for v in self.m.basic.iter().chain(&self.f.basic) {
            if let Var::W(i) = v {
                b[*i] = true;
            }
        }
        b
    }

    fn values(&self) -> (Vec<f64>, Vec<f64>) {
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
}

/// Ruiz equilibration: row scale `dr`, column scale `dc` with D_r M D_c ≈ unit max-norm rows and columns.
fn equilibrate(m: &Mat<f64>) -> (Vec<f64>, Vec<f64>) {
    let n = m.nrows();
    let (mut dr, mut dc) = (vec![1.0; n], vec![1.0; n]);
    for _ in 0..6 {
        let mut rmax = vec![0.0f64; n];
        let mut cmax = vec![0.0f64; n];
        for j in 0..n {
            let cj = dc[j];
            let mut cm = 0.0f64;
            for ((rm, &v), &ri) in rmax.iter_mut().zip(col_slice(m, j)).zip(&dr) {
                let a = (v * ri * cj).abs();
                *rm = rm.max(a);
                cm = cm.max(a);
            }
            cmax[j] = cm;
        }
        for i in 0..n {
            if rmax[i] > 0.0 {
                dr[i] /= rmax[i].sqrt();
            }
            if cmax[i] > 0.0 {
                dc[i] /= cmax[i].sqrt();
            }
        }
    }
    (dr, dc)
}

/// Relative residual of a candidate solution on the original data, and the followers with negative values.
pub fn verify(m: &Mat<f64>, r: &[f64], w: &[f64], followers: &[bool]) -> (f64, Vec<f64>, Vec<usize>) {
    verify_with(m, &column_scales(m), r, w, followers)
}

/// κ_j = max_i |M_ij|, 1 for a zero column: the scale of w_j in [`verify`].
fn column_scales(m: &Mat<f64>) -> Vec<f64> {
    (0..m.ncols())
        .map(|j| {
            let c = col_slice(m, j).iter().fold(0.0f64, |a, v| a.max(v.abs()));
            if c > 0.0 {
                c
            } else {
                1.0
            }
        })
        .collect()
}

/// [`verify`] with the column scales κ_j = max_i |M_ij| (1 for a zero column) given.
fn verify_with(m: &Mat<f64>, kappa: &[f64], r: &[f64], w: &[f64], followers: &[bool]) -> (f64, Vec<f64>, Vec<usize>) {
    let n = r.len();
    let mut z = r.to_vec();
    let mut zs: Vec<f64> = r.iter().map(|v| v.abs()).collect();
    for j in 0..n {
        if w[j] != 0.0 {
            for ((zi, si), mij) in z.iter_mut().zip(zs.iter_mut()).zip(col_slice(m, j)) {
                let t = mij * w[j];
                *zi += t;
                *si += t.abs();
            }
        }
    }
    let mut res = 0.0f64;
    let mut viol = Vec::new();
    for i in 0..n {
        let s = zs[i].max(kappa[i] * w[i].abs()).max(1e-300);
        let wi = w[i] * kappa[i];
        let comp = z[i].abs().min(wi.abs()) / s;
        let feas = if followers[i] { 0.0 } else { (-z[i]).max(-wi).max(0.0) / s };
        if followers[i] && (z[i] < -1e-9 * s || wi < -1e-9 * s) {
            viol.push(i);
        }
        res = res.max(comp).max(feas);
    }
    (res, z, viol)
}

/// Solves the LCP, warm-started from `start` (`start[i]` true: w_i basic) when given.
pub fn solve(lcp: &Lcp<'_>, start: Option<&[bool]>, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    let setup = Setup::new(lcp.m, lcp.groups)?;
    setup.solve(lcp.r, start.map_or(Start::Cold, Start::Basis), opt)
}

/// Solves the LCP warm-started from a previous solution's basis and inverse;
/// the caller guarantees `lcp.m` and the groups are those of that solution.
pub fn solve_warm(lcp: &Lcp<'_>, prev: &BasisFactor, opt: &LcpOptions) -> Result<LcpSolution, LcpFailure> {
    let setup = Setup::new(lcp.m, lcp.groups)?;
    setup.solve(lcp.r, Start::Factor(prev), opt)
}

/// Covering vectors a cold start tries before reporting a ray termination.
const COLD_ATTEMPTS: u32 = 4;

#[cfg(test)]
mod tests;
