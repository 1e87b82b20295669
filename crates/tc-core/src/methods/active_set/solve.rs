//! Solving a set's system: the thermal and mechanical blocks from kept,
//! low-rank-updated factors (linear thermal laws), one dense LU when a
//! nonlinear law couples them, and an equilibrated SVD when the system is
//! singular (a free rigid mode no closed pair fixes).

use super::*;

impl ActiveSet<'_> {
    /// Solves the linear system of `sets`: (P, S, Q, φ) per pair/mode; `None`
    /// when it is singular.
    pub(in crate::methods) fn solve_sets(&self, sets: &Sets, step: &Step<'_>) -> Option<Forces> {
        self.solve_linearised(sets, step, None).map(|(f, _)| f)
    }

    /// [`Self::solve_sets`] with the conductance laws linearised by `lin`.
    /// With thermal modes whose balance the linearised laws cannot meet yet
    /// (h(p) = 0 at a zero pressure: every heat flow of the body held at 0),
    /// the levels are held at 0 for this step; the bool says so, and such a
    /// solution is never the answer.
    pub(super) fn solve_linearised(&self, sets: &Sets, step: &Step<'_>, lin: Option<&Linear>) -> Option<(Forces, bool)> {
        let idx = self.indices(sets);
        let b = self.rhs(sets, step, lin, false, &idx);
        // nothing closed and no free mode: every unknown is zero
        if b.is_empty() {
            return Some((self.unpack(sets, &DVector::zeros(0), &idx), false));
        }
        // a linearisation (only nonlinear laws have one) couples P into the thermal rows
        let y = match lin {
            Some(_) => dense::solve(&self.matrix(sets, lin, false, &idx), &b),
            None => self.solve_cached(sets, false, &idx, &b),
        };
        if let Some(y) = y {
            return Some((self.unpack(sets, &y, &idx), false));
        }
        let Some(lin) = lin.filter(|_| self.form.ops.n_thermal_modes() > 0) else {
            return None;
        };
        // at P = 0 a law that vanishes there conducts nothing, and its
        // linearisation at Θ = 0 neither: a heated body pressed by nothing
        // but its own expansion would be held at c = 0 forever. Those pairs'
        // conductances are frozen instead, at σ times the law's value at its
        // nominal pressure, σ chosen (bisection in log σ) so that the
        // pressures the frozen state makes call for the same total
        // conductance; Newton goes on from that state (a step, never an
        // answer: the law is checked after it)
        let frozen = |sigma: f64| {
            let lin = self.frozen_at_nominal(&sets.closed, lin, sigma);
            let a = self.matrix(sets, Some(&lin), false, &idx);
            let y = dense::solve(&a, &self.rhs(sets, step, Some(&lin), false, &idx))?;
            Some(self.unpack(sets, &y, &idx))
        };
        let mismatch = |f: &Forces, sigma: f64| self.frozen_mismatch(&sets.closed, lin, f, sigma);
        let (mut lo, mut hi) = (-30.0f64, 30.0f64); // log10 σ
        let mut best = None;
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let Some(f) = frozen(10f64.powf(mid)) else { break };
            // too large a σ: too little expansion, the law asks for less
            if mismatch(&f, 10f64.powf(mid)) < 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
            best = Some(f);
            if hi - lo < 1e-3 {
                break;
            }
        }
        if let Some(f) = best {
            return Some((f, false));
        }
        let (a, b, idx) = self.system(sets, step, Some(lin), true);
        let y = dense::solve(&a, &b)?;
        Some((self.unpack(sets, &y, &idx), true))
    }

    /// The system of `sets` with linear thermal laws, solved from its factors:
    /// the thermal rows hold no mechanical unknown, so the thermal block (Q,
    /// levels) is solved first and the mechanical one (P, S, φ) after it —
    /// two LUs of a third and two thirds of the size cost a third of one.
    /// The factors are kept: the next iteration's sets differ in a few pairs
    /// (a low-rank update of them), the next increment (same M, new loads)
    /// mostly keeps the sets, and then costs two triangular solves.
    pub(super) fn solve_cached(&self, sets: &Sets, hold: bool, idx: &[Vec<usize>; 3], b: &DVector<f64>) -> Option<DVector<f64>> {
        let ops = self.form.ops;
        let dims = (self.form.pairs.len(), ops.a.ncols(), ops.n_thermal_modes());
        Factored::solve(&mut self.factors.borrow_mut(), (sets.key(), hold), idx, dims, b, || self.matrix(sets, None, hold, idx))
    }

    /// A solution of a singular system of `sets` (least norm, or with one
    /// null vector the member that meets the contact conditions if one does:
    /// [`Self::solve_singular_family`]), and whether the system is consistent
    /// at all (its least-squares residual at the round-off of its terms).
    pub(in crate::methods) fn solve_singular(&self, sets: &Sets, step: &Step<'_>) -> (Forces, bool) {
        let (f, consistent, _) = self.solve_singular_family(sets, step, 1e-12);
        (f, consistent)
    }

    /// A singular system's solutions, y₀ + N t (least norm y₀, null space N),
    /// for the enumeration: `(member, consistent, decides)`. With up to
    /// [`FAMILY_MAX`] null vectors (free rigid modes no closed pair fixes: a
    /// free body balanced on one pair, or sliding along a frictionless plane)
    /// every contact condition is linear in t, so the t that meet them all
    /// form a polyhedron, decided by Fourier–Motzkin elimination: the member
    /// returned is one inside it (the least motion), or y₀ when it is empty —
    /// then no member is a state, and `decides` says the member's check
    /// decides for the family. With more null vectors (or a polyhedron whose
    /// elimination would exceed 10⁶ constraints) it decides only when none of
    /// them moves a force, a gap or a friction pair's slip.
    pub(in crate::methods) fn solve_singular_family(&self, sets: &Sets, step: &Step<'_>, rel: f64) -> (Forces, bool, bool) {
        let (a, b, idx) = self.system(sets, step, None, false);
        let Some((y, null)) = singular_solve(&a, &b, &idx, self.form.ops.a.ncols()) else {
            return (self.unpack(sets, &DVector::zeros(b.len()), &idx), false, false);
        };
        let f0 = self.unpack(sets, &y, &idx);
        let (mu, p) = (self.form.mu, self.form.pairs.len());
        // what a unit step along z moves: forces, and δ (without its constant part)
        let moves = |z: &DVector<f64>| {
            let fz = self.unpack(sets, z, &idx);
            let dz: Vec<f64> = self.delta(&fz, step).iter().zip(&step.lt.c).map(|(d, c)| d - c).collect();
            (fz, dz)
        };
        // z has unit norm: what it moves, it moves by O(1)
        let small = |v: f64| v.abs() <= 1e-10;
        let moved: Vec<_> = null.iter().map(|z| moves(z)).collect();
        let invariant = moved.iter().all(|(fz, dz)| {
            fz.pv.iter().chain(&fz.s).chain(&fz.q).all(|v| small(*v))
                && (0..p).all(|i| small(dz[2 * i]) && (!self.friction[i] || small(dz[2 * i + 1])))
        });
        if invariant || null.len() > FAMILY_MAX {
            return (f0, true, invariant);
        }
        let c0 = self.check(sets, &f0, step, rel);
        let fscale = f0.pv.iter().chain(&f0.s).fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        let (tl, tf) = (rel * c0.lscale, rel * fscale);
        // constraints a + b·t ≥ 0 over the family's coordinates t, with the
        // check's tolerance (tol) and without it
        let along = |get: &dyn Fn(&Forces, &[f64]) -> f64| moved.iter().map(|(fz, dz)| get(fz, dz)).collect::<Vec<f64>>();
        let mut cons: Vec<(f64, f64, Vec<f64>)> = Vec::new();
        for i in 0..p {
            if sets.closed[i] {
                cons.push((f0.pv[i], tf, along(&|fz, _| fz.pv[i])));
                if self.friction[i] {
                    if sets.stick[i] {
                        cons.push((mu * f0.pv[i] - f0.s[i], tf, along(&|fz, _| mu * fz.pv[i] - fz.s[i])));
                        cons.push((mu * f0.pv[i] + f0.s[i], tf, along(&|fz, _| mu * fz.pv[i] + fz.s[i])));
                    } else {
                        let d = sets.dir[i];
                        cons.push((d * c0.slip[i], tl, along(&|_, dz| d * dz[2 * i + 1])));
                    }
                }
            } else {
                cons.push((c0.gap[i], tl, along(&|_, dz| -dz[2 * i])));
            }
        }
        // the elimination's constraints grow as m^(2^(k−1)): beyond a million, undecided
        if (cons.len() as f64).powi(1 << (null.len() - 1)) > 1e6 {
            return (f0, true, false);
        }
        let solve_with = |share: f64| {
            let rows: Vec<(f64, Vec<f64>)> = cons.iter().map(|(a, tol, b)| (a + share * tol, b.clone())).collect();
            feasible_point(&rows, null.len())
        };
        // the smallest motion that meets every condition strictly, else one that
        // meets them within half the tolerance, else within it; none: no member
        // of the family does
        let Some(t) = solve_with(0.0).or_else(|| solve_with(0.5)).or_else(|| solve_with(1.0)) else {
            return (f0, true, true);
        };
        // the null vectors are exact to round-off only: a far member must still
        // solve the equations
        let mut member = y.clone();
        for (z, tj) in null.iter().zip(&t) {
            member += z * *tj;
        }
        let r = &a * &member - &b;
        let size = (&a * &y).amax() + b.amax();
        if r.amax() > 1e-9 * size.max(1e-300) && t.iter().any(|v| *v != 0.0) {
            return (f0, true, false);
        }
        (self.unpack(sets, &member, &idx), true, true)
    }
}

/// Families of up to this many free coordinates are decided exactly (by
/// Fourier–Motzkin elimination, whose constraints grow as m^(2^k)).
const FAMILY_MAX: usize = 3;

/// A point t (length k) with a_j + b_j·t ≥ 0 for every row (a_j, b_j), or
/// `None` when there is none: Fourier–Motzkin elimination of the last
/// coordinate (every pair of a lower and an upper bound on it gives a
/// constraint on the others), then back-substitution, each coordinate taken
/// nearest 0 within its bounds (the least motion of the family).
fn feasible_point(rows: &[(f64, Vec<f64>)], k: usize) -> Option<Vec<f64>> {
    if k == 0 {
        return rows.iter().all(|(a, _)| *a >= 0.0).then(Vec::new);
    }
    let last = k - 1;
    let (mut lower, mut upper, mut rest) = (Vec::new(), Vec::new(), Vec::new());
    for (a, b) in rows {
        let c = b[last];
        if c > 0.0 {
            lower.push((a / c, b[..last].iter().map(|v| v / c).collect::<Vec<f64>>()));
        // t_k ≥ −(a' + b'·t')
        } else if c < 0.0 {
            upper.push((a / -c, b[..last].iter().map(|v| v / -c).collect::<Vec<f64>>()));
        // t_k ≤ a' + b'·t'
        } else {
            rest.push((*a, b[..last].to_vec()));
        }
    }
    // lower: t_k ≥ −(al + bl·t'), upper: t_k ≤ au + bu·t'  ⇒  al + au + (bl + bu)·t' ≥ 0
    for (al, bl) in &lower {
        for (au, bu) in &upper {
            rest.push((al + au, bl.iter().zip(bu).map(|(x, y)| x + y).collect()));
        }
    }
    let mut t = feasible_point(&rest, last)?;
    let dot = |b: &[f64]| b.iter().zip(&t).map(|(x, y)| x * y).sum::<f64>();
    let lo = lower.iter().map(|(a, b)| -(a + dot(b))).fold(f64::NEG_INFINITY, f64::max);
    let hi = upper.iter().map(|(a, b)| a + dot(b)).fold(f64::INFINITY, f64::min);
    if lo > hi {
        return None; // round-off of the elimination
    }
    t.push(0.0f64.clamp(lo, hi));
    Some(t)
}

/// A solution of a singular set system A y = b (linear thermal laws) and
/// its null space, or `None` when it has no solution. The thermal block is
/// regular (each closed pair's own conduction) and solved by LU; the
/// singular mechanical block, whose rows (gaps, slips, mode equilibrium) and
/// columns (forces, modes) differ in units, is equilibrated (rows and
/// columns to unit max-norm) before its SVD, so that the cut-off of its
/// singular values sees the rigid mode, not the units.
fn singular_solve(a: &DMatrix<f64>, b: &DVector<f64>, idx: &[Vec<usize>; 3], nm: usize) -> Option<(DVector<f64>, Vec<DVector<f64>>)> {
    let n = b.len();
    let npsi = n - idx.iter().map(Vec::len).sum::<usize>() - nm;
    let (mech, therm, _) = blocks(idx, 0, nm, npsi);
    let sub = |r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])]);
    let pick = |v: &[usize]| DVector::from_fn(v.len(), |i, _| b[v[i]]);
    // the thermal block holds no mechanical unknown (the levels' rows included)
    let xt = dense::solve(&sub(&therm, &therm), &pick(&therm))?;
    let am = sub(&mech, &mech);
    let rhs = pick(&mech) - sub(&mech, &therm) * &xt;
    let nmech = mech.len();
    // an all-zero row or column (a mode no pair sees) keeps scale 1
    let inv = |m: f64| if m > 0.0 { 1.0 / m } else { 1.0 };
    let row: Vec<f64> = (0..nmech).map(|i| inv(am.row(i).amax())).collect();
    let col: Vec<f64> = (0..nmech).map(|j| inv(am.column(j).amax())).collect();
    let scaled = DMatrix::from_fn(nmech, nmech, |i, j| row[i] * am[(i, j)] * col[j]);
    let svd = scaled.svd(true, true);
    let smax = svd.singular_values.amax();
    let pinv = |v: &DVector<f64>| -> Option<DVector<f64>> {
        let ys = svd.solve(&DVector::from_fn(nmech, |i, _| row[i] * v[i]), 1e-12 * smax).ok()?;
        Some(DVector::from_fn(nmech, |j, _| col[j] * ys[j]))
    };
    // one step of refinement: the SVD's solution is good to ~1e-9 here
    let mut ym = pinv(&rhs)?;
    ym -= pinv(&(&am * &ym - &rhs))?;
    // consistent: every row's residual near the round-off of its terms (lenient:
    // an inconsistent set taken for consistent fails the check of its member,
    // while a consistent one taken for inconsistent would be skipped)
    let r = &am * &ym - &rhs;
    let terms: Vec<f64> = (0..nmech).map(|i| rhs[i].abs() + (0..nmech).map(|j| (am[(i, j)] * ym[j]).abs()).sum::<f64>()).collect();
    // rows of one kind share units (gaps, slips, the modes' equilibrium): a row
    // that is round-off of its kind (the x-equilibrium of a vertical load) is
    // measured against the kind's largest terms
    let (nc, nk) = (idx[0].len(), idx[1].len());
    let kind = |i: usize| usize::from(i >= nc) + usize::from(i >= nc + nk);
    let mut kind_max = [0.0f64; 3];
    (0..nmech).for_each(|i| kind_max[kind(i)] = kind_max[kind(i)].max(terms[i]));
    let consistent = (0..nmech).all(|i| r[i].abs() <= 1e-7 * terms[i] + 1e-10 * kind_max[kind(i)]);
    if !consistent {
        return None;
    }
    let mut y = DVector::zeros(n);
    therm.iter().zip(xt.iter()).for_each(|(&k, v)| y[k] = *v);
    mech.iter().zip(ym.iter()).for_each(|(&k, v)| y[k] = *v);
    let vt = svd.v_t.as_ref()?;
    let null = (0..svd.singular_values.len())
        .filter(|&k| svd.singular_values[k] <= 1e-12 * smax)
        .map(|k| {
            let mut z = DVector::zeros(n);
            mech.iter().enumerate().for_each(|(j, &m)| z[m] = col[j] * vt[(k, j)]);
            let norm = z.norm();
            z / norm.max(1e-300)
        })
        .collect();
    Some((y, null))
}

/// The sets (and the hold flag) a matrix was built for.
type SetKey = (Vec<u8>, bool);

/// A set's system (linear thermal laws) in two blocks, each from a kept
/// reference factorisation ([`dense::Reference`]: the sets of the next
/// iteration, or of the next increment, differ from it in a few pairs):
/// thermal unknowns (Q, levels) and mechanical ones (P, S, φ); A_mt couples
/// the thermal unknowns into the mechanical rows.
pub(super) struct Factored {
    mech: Slot,
    therm: Slot,
    a_mt: DMatrix<f64>,
    a_mt_at: SetKey,
}

/// Positions in a set's unknown vector of its thermal and mechanical
/// unknowns, and every unknown's key (pair i: P 4i, S 4i+1, Q 4i+2; then φ
/// and the levels from 4p on).
fn blocks(idx: &[Vec<usize>; 3], p: usize, nm: usize, npsi: usize) -> (Vec<usize>, Vec<usize>, Vec<u64>) {
    let [c_idx, k_idx, t_idx] = idx;
    let (nc, nk, nt) = (c_idx.len(), k_idx.len(), t_idx.len());
    let n = nc + nk + nt + nm + npsi;
    let therm = (nc + nk..nc + nk + nt).chain(nc + nk + nt + nm..n).collect();
    let mech = (0..nc + nk).chain(nc + nk + nt..nc + nk + nt + nm).collect();
    let p4 = 4 * p as u64;
    let keys = c_idx
        .iter()
        .map(|&i| 4 * i as u64)
        .chain(k_idx.iter().map(|&i| 4 * i as u64 + 1))
        .chain(t_idx.iter().map(|&i| 4 * i as u64 + 2))
        .chain((0..(nm + npsi) as u64).map(|m| p4 + m))
        .collect();
    (mech, therm, keys)
}

/// A block's reference, the sets it was built at, and the sets last solved
/// by an update of it.
type Slot = Option<(dense::Reference, SetKey, Option<SetKey>)>;

/// Solves one block `a` x = `b` over `keys`: from its reference when that
/// was built at `key`, else by a low-rank update of it, else from a new
/// reference (replacing the old one). Sets met a second time get a
/// reference of their own: they are the converged sets, met again at the
/// next increment, whose solves then cost two triangular solves.
fn block_solve(slot: &mut Slot, key: &SetKey, keys: Vec<u64>, a: DMatrix<f64>, b: &DVector<f64>) -> Option<DVector<f64>> {
    if let Some((r, at, last)) = slot.as_mut() {
        if at == key {
            return r.solve(b);
        }
        // an update beyond an eighth of the size costs about a factorisation
        let max_rank = if keys.len() < 64 { 0 } else { keys.len() / 8 };
        if last.as_ref() != Some(key) {
            if let Some(x) = r.solve_updated(&keys, &a, b, max_rank) {
                *last = Some(key.clone());
                return Some(x);
            }
        }
    }
    let r = dense::Reference::new(keys, a)?;
    let x = r.solve(b);
    *slot = Some((r, key.clone(), None));
    x
}

impl Factored {
    /// The solve of `sets` (key `key`, unknowns `idx`, right-hand side `b`)
    /// from `cache`, which it updates; `matrix` builds the set's system when needed.
    fn solve(
        cache: &mut Option<Factored>,
        key: SetKey,
        idx: &[Vec<usize>; 3],
        (p, nm, npsi): (usize, usize, usize),
        b: &DVector<f64>,
        matrix: impl FnOnce() -> DMatrix<f64>,
    ) -> Option<DVector<f64>> {
        let (mech, therm, keys) = blocks(idx, p, nm, npsi);
        let pick = |v: &[usize]| DVector::from_fn(v.len(), |i, _| b[v[i]]);
        let (bm, bt) = (pick(&mech), pick(&therm));
        let mut y = DVector::zeros(b.len());
        let mut scatter = |pos: &[usize], x: &DVector<f64>| pos.iter().zip(x.iter()).for_each(|(&r, v)| y[r] = *v);
        // the same sets as the factors: two triangular solves, no matrix built
        let at = |s: &Slot| s.as_ref().is_some_and(|(_, at, _)| *at == key);
        if let Some(f) = cache.as_ref().filter(|f| at(&f.mech) && at(&f.therm) && f.a_mt_at == key) {
            let (Some((mr, ..)), Some((tr, ..))) = (&f.mech, &f.therm) else { unreachable!("checked above") };
            let xt = tr.solve(&bt)?;
            let xm = mr.solve(&(bm - &f.a_mt * &xt))?;
            scatter(&therm, &xt);
            scatter(&mech, &xm);
            return Some(y);
        }
        let a = matrix();
        let sub = |r: &[usize], c: &[usize]| DMatrix::from_fn(r.len(), c.len(), |i, j| a[(r[i], c[j])]);
        let keys_of = |v: &[usize]| v.iter().map(|&i| keys[i]).collect::<Vec<u64>>();
        let (mut slot_m, mut slot_t) = match cache.take() {
            Some(f) => (f.mech, f.therm),
            None => (None, None),
        };
        let a_mt = sub(&mech, &therm);
        let xt = block_solve(&mut slot_t, &key, keys_of(&therm), sub(&therm, &therm), &bt);
        let xm = xt.as_ref().and_then(|xt| block_solve(&mut slot_m, &key, keys_of(&mech), sub(&mech, &mech), &(bm - &a_mt * xt)));
        *cache = Some(Factored { mech: slot_m, therm: slot_t, a_mt, a_mt_at: key });
        let (xt, xm) = (xt?, xm?);
        scatter(&therm, &xt);
        scatter(&mech, &xm);
        Some(y)
    }
}

#[cfg(test)]
mod tests {
    use super::feasible_point;

    fn meets(rows: &[(f64, Vec<f64>)], t: &[f64]) -> bool {
        rows.iter().all(|(a, b)| a + b.iter().zip(t).map(|(x, y)| x * y).sum::<f64>() >= -1e-12)
    }

    #[test]
    fn fourier_motzkin_finds_a_point_or_proves_there_is_none() {
        // the triangle t1 ≥ 1, t2 ≥ 1, t1 + t2 ≤ 3: its point nearest 0 coordinate-wise
        let tri = vec![(-1.0, vec![1.0, 0.0]), (-1.0, vec![0.0, 1.0]), (3.0, vec![-1.0, -1.0])];
        let t = feasible_point(&tri, 2).expect("feasible");
        assert!(meets(&tri, &t), "{t:?}");
        // and with t1 + t2 ≥ 4 as well: empty
        let mut empty = tri.clone();
        empty.push((-4.0, vec![1.0, 1.0]));
        assert!(feasible_point(&empty, 2).is_none());
        // three coordinates: the unit cube shifted to [2, 3]^3 cut by t1 + t2 + t3 ≤ 6.5
        let mut cube: Vec<(f64, Vec<f64>)> = Vec::new();
        for j in 0..3 {
            let e = |s: f64| (0..3).map(|i| if i == j { s } else { 0.0 }).collect::<Vec<f64>>();
            cube.push((-2.0, e(1.0)));
            cube.push((3.0, e(-1.0)));
        }
        cube.push((6.5, vec![-1.0; 3]));
        let t = feasible_point(&cube, 3).expect("feasible");
        assert!(meets(&cube, &t), "{t:?}");
        cube.push((-8.0, vec![1.0, 1.0, 0.0])); // t1 + t2 ≥ 8 > 6
        assert!(feasible_point(&cube, 3).is_none());
        // a constraint free of t decides alone
        assert!(feasible_point(&[(-1.0, vec![0.0])], 1).is_none());
        assert_eq!(feasible_point(&[(1.0, vec![0.0])], 1), Some(vec![0.0]));
    }
}
