//! Static condensation onto the contact nodes (eqs 30–35).
//!
//! For body k with contact nodes c (m nodes), the block-triangular system of
//! eq 24 gives, with the prescribed DOFs eliminated,
//!
//! ```text
//!   θ_c = B_θθ q_c + θ̄_c,        B_θθ = E_θᵀ K_θθ⁻¹ E_θ                  (m×m)
//!   u_c = B_uu f_c + B_uθ q_c + ū_c, B_uu = E_uᵀ K_uu⁻¹ E_u              (2m×2m)
//!                                  B_uθ = −E_uᵀ K_uu⁻¹ K_uθ K_θθ⁻¹ E_θ   (2m×m)
//! ```
//!
//! where E selects the free contact DOFs (a prescribed one has a zero row and
//! column). The body's factors order those DOFs last (`body/factor.rs`):
//! P K Pᵀ = L Lᵀ with the trailing m_c×m_c block L_cc, so, with W = L_cc⁻¹,
//!
//! ```text
//!   B_uu = W_uᵀ W_u,   B_θθ = W_θᵀ W_θ                    (dense, O(m³))
//!   K_θθ⁻¹ E_θ = P_θᵀ L_θ⁻ᵀ [0; W_θ]                       (backward sweep, m columns)
//!   B_uθ = −W_uᵀ (L_u⁻¹ P_u K_uθ K_θθ⁻¹ E_θ)_c            (forward sweep, keep the last rows)
//! ```
//!
//! — one half-solve per thermal column instead of full solves for 3m
//! columns; docs/formulation.md §2.1. The sweeps run on column blocks of
//! [`BLOCK`] right-hand sides held as rows, the blocks shared among the
//! worker threads (faer's global parallelism degree). The load terms ū, θ̄ of
//! eq 35 are the contact-node values of a solve with the external loads
//! alone (see [`Body::solve`]).

use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::linalg::triangular_inverse::invert_lower_triangular;
use faer::{Accum, Mat, Par};

use crate::body::{Body, Constrained};
use crate::error::Result;

use crate::memory::{Budget, F64};

/// Condensed flexibility of one body at its contact nodes; DOF order
/// (u_x, u_y) per node for `uu`/`ut` rows, node order as given.
#[derive(Debug, Clone)]
pub struct Flexibility {
    pub nodes: Vec<usize>,
    pub uu: Mat<f64>,
    pub ut: Mat<f64>,
    pub tt: Mat<f64>,
}

/// Right-hand sides in flight per sweep, all workers together (each worker
/// holds `COLUMNS / workers` of them, at least [`MIN_BLOCK`]): 128 runs the
/// supernodal updates near the speed of their dense kernels (docs/formulation.md §2.1).
pub const COLUMNS: usize = 128;
/// The smallest block a worker gets unless memory is short.
pub const MIN_BLOCK: usize = 32;

/// Condenses `body` onto its contact nodes (`body.contact`), without a memory limit.
pub fn condense(body: &Body) -> Flexibility {
    run(body, &Plan::new(body, default_workers(body)))
}

/// [`condense`] with the sweeps shared by exactly `workers` threads.
pub fn condense_threads(body: &Body, workers: usize) -> Flexibility {
    run(body, &Plan::new(body, workers))
}

/// [`condense`], after checking that its work space fits in `budget` (the
/// result's own matrices are reserved there beforehand, see [`bytes_needed`]);
/// the right-hand-side blocks shrink (down to 4 columns, then one worker)
/// before it gives up with `Error::MemoryLimit`.
pub fn condense_within(body: &Body, budget: &Budget) -> Result<Flexibility> {
    let mut plan = Plan::new(body, default_workers(body));
    while budget.check(plan.bytes(), String::new).is_err() && (plan.block > 4 || plan.workers > 1) {
        if plan.block > 4 {
            plan.block /= 2;
        } else {
            plan.workers = 1;
        }
    }
    budget.check(plan.bytes(), || format!("body '{}': the condensation's dense blocks and right-hand sides", body.name()))?;
    Ok(run(body, &plan))
}

/// Threads for the sweeps: faer's global parallelism degree (`RAYON_NUM_THREADS`,
/// `faer::set_global_parallelism`).
pub fn workers() -> usize {
    faer::get_global_parallelism().degree().max(1)
}

/// Below this many free displacement DOFs, or 2 [`MIN_BLOCK`] thermal contact
/// columns, the sweeps run on one thread: a second costs more than it saves there.
pub const PARALLEL_MIN_DOFS: usize = 50_000;

/// [`workers`], or 1 for a small body (see [`PARALLEL_MIN_DOFS`]).
fn default_workers(body: &Body) -> usize {
    let mt = body.therm.as_ref().map_or(0, |t| t.factor.n_last());
    if body.mech.n_free < PARALLEL_MIN_DOFS || mt < 2 * MIN_BLOCK {
        1
    } else {
        workers()
    }
}

/// Sizes of one condensation.
struct Plan {
    /// free contact DOFs (u, θ) and field sizes (u, θ)
    mu: usize,
    mt: usize,
    nu: usize,
    nt: usize,
    workers: usize,
    /// right-hand sides per sweep and worker (at most)
    block: usize,
}

impl Plan {
    fn new(body: &Body, workers: usize) -> Self {
        let (mt, nt) = body.therm.as_ref().map_or((0, 0), |t| (t.factor.n_last(), t.n_free));
        let nu = body.mech.n_free;
        let workers = workers.max(1);
        let block = (COLUMNS / workers).max(MIN_BLOCK);
        Plan { mu: body.mech.factor.n_last(), mt, nu, nt, workers, block }
    }

    /// Start of each block of thermal columns: as few blocks as `block` allows,
    /// a multiple of the workers, of nearly equal width (no thin last block).
    fn blocks(&self) -> Vec<usize> {
        let per_round = self.workers * self.block;
        let n = self.mt.div_ceil(per_round).max(1) * self.workers;
        let n = n.min(self.mt.max(1));
        (0..n).map(|k| k * self.mt / n).collect()
    }

    /// Transient bytes: L_cc, W and WᵀW per field, and each worker's
    /// right-hand sides (θ and u), scratch and result block.
    fn bytes(&self) -> f64 {
        let dense = 3.0 * ((self.mu * self.mu + self.mt * self.mt) as f64);
        if self.mt == 0 || self.mu == 0 {
            return F64 * dense;
        }
        let sweeps = (self.workers * self.block * (self.nt + self.nu + self.mu)) as f64;
        F64 * (dense + sweeps)
    }
}

fn run(body: &Body, plan: &Plan) -> Flexibility {
    let nodes = &body.contact;
    let m = nodes.len();
    let par = faer::get_global_parallelism();
    let wu = trailing_inverse(&body.mech, par);
    let mut uu = Mat::<f64>::zeros(2 * m, 2 * m);
    scatter(&mut uu, &gram(&wu, par), &body.mech.contact, &body.mech.contact);
    let mut ut = Mat::<f64>::zeros(2 * m, m);
    let mut tt = Mat::<f64>::zeros(m, m);
    if let Some(th) = &body.therm {
        let wt = trailing_inverse(th, par);
        scatter(&mut tt, &gram(&wt, par), &th.contact, &th.contact);
        if plan.mu > 0 && plan.mt > 0 {
            let but = coupling(body, th, &wu, &wt, plan);
            scatter(&mut ut, &but, &body.mech.contact, &th.contact);
        }
    }
    Flexibility { nodes: nodes.clone(), uu, ut, tt }
}

/// W = L_cc⁻¹ of a field's factor.
fn trailing_inverse(c: &Constrained, par: Par) -> Mat<f64> {
    let l = c.factor.trailing_block();
    let mut w = Mat::<f64>::zeros(l.nrows(), l.ncols());
    invert_lower_triangular(w.as_mut(), l.as_ref(), par);
    w
}

/// Wᵀ W for lower triangular W: its lower half computed, mirrored.
fn gram(w: &Mat<f64>, par: Par) -> Mat<f64> {
    let n = w.nrows();
    let mut b = Mat::<f64>::zeros(n, n);
    matmul(
        b.as_mut(),
        BlockStructure::TriangularLower,
        Accum::Replace,
        w.transpose(),
        BlockStructure::TriangularUpper,
        w.as_ref(),
        BlockStructure::TriangularLower,
        1.0,
        par,
    );
    for j in 0..n {
        for i in 0..j {
            b[(i, j)] = b[(j, i)];
        }
    }
    b
}

/// Copies the free-DOF block `b` into `out` at the rows and columns of the
/// contact DOFs (`rows[i]`/`cols[j]`: a DOF's place in `b`, `None` when prescribed).
fn scatter(out: &mut Mat<f64>, b: &Mat<f64>, rows: &[Option<usize>], cols: &[Option<usize>]) {
    for (j, cj) in cols.iter().enumerate() {
        let Some(cj) = *cj else { continue };
        for (i, ri) in rows.iter().enumerate() {
            if let Some(ri) = *ri {
                out[(i, j)] = b[(ri, cj)];
            }
        }
    }
}

/// B_uθ on the free contact DOFs (m_u × m_θ): per block of thermal columns
/// j, Y = L_θ⁻ᵀ [0; W_θ e_j] (permuted θ order), Z = P_u K_uθ P_θᵀ Y, the
/// forward sweep L_u⁻¹ Z, and −W_uᵀ times its last m_u rows.
fn coupling(body: &Body, th: &Constrained, wu: &Mat<f64>, wt: &Mat<f64>, plan: &Plan) -> Mat<f64> {
    let (mech, mu, mt, nt, nu) = (&body.mech, plan.mu, plan.mt, plan.nt, plan.nu);
    let starts = plan.blocks();
    let width = (0..starts.len()).map(|k| starts.get(k + 1).copied().unwrap_or(mt) - starts[k]).max().unwrap_or(0);
    // each worker's right-hand sides, allocated once and touched in order (a first
    // touch in the sweeps' scattered order costs a page fault per page)
    let work = || Work { y: Mat::<f64>::zeros(width, nt), z: Mat::<f64>::zeros(width, nu), tmp: vec![0.0; width] };
    let (kut, kut_val, inv_u) = (body.kut.symbolic(), body.kut.val(), mech.factor.inv());
    // free θ index → its DOF (= node)
    let mut t_dof = vec![0usize; nt];
    for (d, f) in th.free.iter().enumerate() {
        if let Some(f) = f {
            t_dof[*f] = d;
        }
    }
    let one = |w: &mut Work, k: usize| -> Mat<f64> {
        let j0 = starts[k];
        let nb = starts.get(k + 1).copied().unwrap_or(mt) - j0;
        w.y.fill(0.0);
        for jj in 0..nb {
            for i in j0 + jj..mt {
                w.y[(jj, nt - mt + i)] = wt[(i, j0 + jj)];
            }
        }
        th.factor.backward_rows(&mut w.y, Par::Seq);
        // Z = P_u K_uθ P_θᵀ Y, θ column by θ column in the thermal factor's order: both
        // factors follow one node order, so the columns of Z it touches are close by
        w.z.fill(0.0);
        for (p, &ft) in th.factor.fwd().iter().enumerate() {
            let c = t_dof[ft];
            w.tmp.copy_from_slice(w.y.col_as_slice(p));
            let range = kut.col_range(c);
            for (r, v) in kut.row_idx()[range.clone()].iter().zip(&kut_val[range]) {
                if let Some(fr) = mech.free[*r] {
                    w.z.col_as_slice_mut(inv_u[fr]).iter_mut().zip(&w.tmp).for_each(|(z, y)| *z += v * y);
                }
            }
        }
        mech.factor.forward_rows(&mut w.z, Par::Seq);
        // −L_cc⁻ᵀ (L⁻¹ Z)_c = −W_uᵀ (…)_c
        let r = w.z.as_ref().subrows(0, nb).subcols(nu - mu, mu).transpose();
        let mut g = Mat::<f64>::zeros(mu, nb);
        matmul(
            g.as_mut(),
            BlockStructure::Rectangular,
            Accum::Replace,
            wu.transpose(),
            BlockStructure::TriangularUpper,
            r,
            BlockStructure::Rectangular,
            -1.0,
            Par::Seq,
        );
        g
    };
    let parts = share(starts.len(), plan.workers, &work, &one);
    let mut out = Mat::<f64>::zeros(mu, mt);
    for (j0, g) in starts.iter().zip(parts) {
        for jj in 0..g.ncols() {
            for i in 0..mu {
                out[(i, j0 + jj)] = g[(i, jj)];
            }
        }
    }
    out
}

/// A worker's right-hand sides (as rows) and scratch.
struct Work {
    y: Mat<f64>,
    z: Mat<f64>,
    tmp: Vec<f64>,
}

/// `f(state, k)` for k in 0..n, shared among `workers` threads (round-robin),
/// each with its own `state()`; results in order.
fn share<S>(n: usize, workers: usize, state: &(dyn Fn() -> S + Sync), f: &(dyn Fn(&mut S, usize) -> Mat<f64> + Sync)) -> Vec<Mat<f64>> {
    let workers = workers.clamp(1, n.max(1));
    let mine = |w: usize| {
        let mut st = state();
        (w..n).step_by(workers).map(|k| (k, f(&mut st, k))).collect::<Vec<_>>()
    };
    if workers == 1 {
        return mine(0).into_iter().map(|(_, g)| g).collect();
    }
    let mut out: Vec<Option<Mat<f64>>> = vec![None; n];
    std::thread::scope(|s| {
        let handles: Vec<_> = (1..workers).map(|w| (w, std::thread::Builder::new().spawn_scoped(s, move || mine(w)))).collect();
        let mut done = mine(0);
        for (w, h) in handles {
            match h {
                Ok(h) => done.extend(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))),
                Err(_) => done.extend(mine(w)), // no thread: do its share here
            }
        }
        for (k, g) in done {
            out[k] = Some(g);
        }
    });
    out.into_iter().map(|g| g.unwrap_or_else(|| Mat::zeros(0, 0))).collect()
}

/// Bytes the dense condensed matrices of a body with `m` contact nodes need.
pub fn bytes_needed(m: usize, thermal: bool) -> f64 {
    let m = m as f64;
    8.0 * (4.0 * m * m + if thermal { 3.0 * m * m } else { 0.0 })
}
