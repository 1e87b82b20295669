//! The explicit inverse of a Lemke basis, stored by its non-trivial columns.
//!
//! A basis B (n×n) of the LCP tableau has three kinds of columns: slacks z_c
//! (the unit vector e_c), and w_j or z0 (dense). When the slack of row c is
//! basic at position k, column c of B⁻¹ is the unit vector e_k, so only the
//! columns of B⁻¹ whose row is *not* covered by a basic slack are stored:
//! n×k numbers for k non-slack basic variables. A pivot and a forward
//! transformation cost O(n·k) instead of O(n²); a contact LCP starts with
//! k = 0 (every pair open) and k stays below n (the slack of every T⁻ row of a
//! sticking pair, of every D_T⁺ row of a pair slipping forward, … is basic).

use faer::Mat;

/// Stored entries (n·k) from which a pivot's sweep is split over two threads:
/// below, a thread's start-up costs more than it saves.
const PARALLEL_MIN: usize = 1 << 20;

/// out += Σ c_j·x_j over the given (x_j, c_j): a multiversioned kernel, split
/// over two threads (each with its own accumulator) when it is large.
pub(super) fn gaxpy(out: &mut [f64], terms: &[(&[f64], f64)]) {
    let n = out.len();
    if n * terms.len() >= PARALLEL_MIN && terms.len() >= 2 {
        let (lo, hi) = terms.split_at(terms.len() / 2);
        let mut other = vec![0.0; n];
        std::thread::scope(|sc| {
            let h = sc.spawn(|| gaxpy_serial(&mut other, hi));
            gaxpy_serial(out, lo);
            h.join().expect("gaxpy thread");
        });
        out.iter_mut().zip(other).for_each(|(a, b)| *a += b);
    } else {
        gaxpy_serial(out, terms);
    }
}

fn gaxpy_serial(out: &mut [f64], terms: &[(&[f64], f64)]) {
    #[inline(always)]
    fn body(out: &mut [f64], terms: &[(&[f64], f64)]) {
        for &(x, c) in terms {
            out.iter_mut().zip(x).for_each(|(o, v)| *o += v * c);
        }
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn avx2(out: &mut [f64], terms: &[(&[f64], f64)]) {
            body(out, terms);
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports the features the function is compiled for.
            unsafe { avx2(out, terms) };
            return;
        }
    }
    body(out, terms);
}

/// One pivot's pass over a run of stored columns: for each column b (slot s),
/// y₁ += b·a1[s], y₂ += b·a2[s] with the old b, then b −= α·(b_p/piv), b_p = b_p/piv,
/// in a single pass (the solver is memory-bound). Slot `skip` only accumulates.
struct Sweep<'a> {
    n: usize,
    p: usize,
    piv: f64,
    alpha: &'a [f64],
    skip: Option<usize>,
    a1: Vec<f64>,
    a2: Vec<f64>,
}

impl Sweep<'_> {
    /// `data` holds the slots from `first` on.
    fn run(&self, data: &mut [f64], first: usize, y1: Option<&mut [f64]>, y2: Option<&mut [f64]>) {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports the features the function is compiled for.
                unsafe { self.run_avx2(data, first, y1, y2) };
                return;
            }
        }
        self.run_generic(data, first, y1, y2);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn run_avx2(&self, data: &mut [f64], first: usize, y1: Option<&mut [f64]>, y2: Option<&mut [f64]>) {
        self.run_generic(data, first, y1, y2);
    }

    #[inline(always)]
    fn run_generic(&self, data: &mut [f64], first: usize, mut y1: Option<&mut [f64]>, mut y2: Option<&mut [f64]>) {
        let n = self.n;
        for (j, col) in data.chunks_exact_mut(n).enumerate() {
            let s = first + j;
            let c1 = if y1.is_some() { self.a1[s] } else { 0.0 };
            let c2 = if y2.is_some() { self.a2[s] } else { 0.0 };
            let upd = self.skip != Some(s);
            let br = if upd { col[self.p] / self.piv } else { 0.0 };
            match (c1 != 0.0, c2 != 0.0, br != 0.0) {
                (false, false, true) => col.iter_mut().zip(self.alpha).for_each(|(b, a)| *b -= a * br),
                (true, false, true) => {
                    let y = y1.as_deref_mut().expect("y1");
                    for ((b, a), yk) in col.iter_mut().zip(self.alpha).zip(y.iter_mut()) {
                        *yk += *b * c1;
                        *b -= a * br;
                    }
                }
                (false, true, true) => {
                    let y = y2.as_deref_mut().expect("y2");
                    for ((b, a), yk) in col.iter_mut().zip(self.alpha).zip(y.iter_mut()) {
                        *yk += *b * c2;
                        *b -= a * br;
                    }
                }
                (true, true, true) => {
                    let (ya, yb) = (y1.as_deref_mut().expect("y1"), y2.as_deref_mut().expect("y2"));
                    for (((b, a), u), v) in col.iter_mut().zip(self.alpha).zip(ya.iter_mut()).zip(yb.iter_mut()) {
                        *u += *b * c1;
                        *v += *b * c2;
                        *b -= a * br;
                    }
                }
                (u1, u2, false) => {
                    if u1 {
                        y1.as_deref_mut().expect("y1").iter_mut().zip(col.iter()).for_each(|(y, b)| *y += b * c1);
                    }
                    if u2 {
                        y2.as_deref_mut().expect("y2").iter_mut().zip(col.iter()).for_each(|(y, b)| *y += b * c2);
                    }
                }
            }
            if upd {
                // α_p = piv, so entry p became 0 before it is set to br
                col[self.p] = br;
            }
        }
    }
}

/// A column of a basis in the block's own row numbering.
pub(super) enum Column {
    /// The unit vector e_c (the slack of row c).
    Slack(usize),
    /// A dense column (length n).
    Dense(Vec<f64>),
}

/// How one column of B⁻¹ is held.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Held {
    /// The slack of this row is basic at `pos`: the column is e_pos.
    Unit { pos: usize },
    /// The column is stored in `slot`.
    Stored { slot: usize },
}

#[derive(Debug, Clone)]
pub(super) struct SlackInverse {
    n: usize,
    /// How column c of B⁻¹ is held: as e_pos (a basic slack covers row c) or stored.
    cols: Vec<Held>,
    /// Row of each slot.
    row: Vec<usize>,
    /// Slot-major storage, n numbers per slot.
    data: Vec<f64>,
}

impl SlackInverse {
    /// The all-slack basis, slack c at position c.
    pub fn identity(n: usize) -> Self {
        SlackInverse { n, cols: (0..n).map(|pos| Held::Unit { pos }).collect(), row: Vec::new(), data: Vec::new() }
    }

    fn col(&self, s: usize) -> &[f64] {
        &self.data[s * self.n..(s + 1) * self.n]
    }

    /// B⁻¹ a: O(n·k).
    pub fn ftran(&self, a: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n];
        for (c, h) in self.cols.iter().enumerate() {
            if let Held::Unit { pos } = *h {
                out[pos] += a[c];
            }
        }
        let terms: Vec<(&[f64], f64)> =
            self.row.iter().enumerate().filter(|&(_, &c)| a[c] != 0.0).map(|(s, &c)| (self.col(s), a[c])).collect();
        gaxpy(&mut out, &terms);
        out
    }

    /// Column c of B⁻¹ (B⁻¹ e_c): O(n).
    pub fn column(&self, c: usize) -> Vec<f64> {
        match self.cols[c] {
            Held::Unit { pos } => {
                let mut e = vec![0.0; self.n];
                e[pos] = 1.0;
                e
            }
            Held::Stored { slot } => self.col(slot).to_vec(),
        }
    }

    /// (B⁻¹)_{i,c}.
    pub fn get(&self, i: usize, c: usize) -> f64 {
        match self.cols[c] {
            Held::Unit { pos } => f64::from(u8::from(pos == i)),
            Held::Stored { slot } => self.data[slot * self.n + i],
        }
    }

    /// Σ_c |(B⁻¹)_{i,c}|·b_c for b ≥ 0: the round-off scale of (B⁻¹ r)_i.
    pub fn row_abs_dot(&self, i: usize, b: &[f64]) -> f64 {
        let mut s = 0.0;
        for c in 0..self.n {
            s += self.get(i, c).abs() * b[c];
        }
        s
    }

    /// Pivots on basis position `p` with α = B⁻¹a of the entering column
    /// (α_p ≠ 0). `out_slack` = Some(c) when the leaving variable is the slack
    /// of row c, `in_slack` = Some(c) when the entering one is. For each given
    /// vector b of `acc`, B⁻¹b is accumulated in the same sweep over the stored
    /// columns and returned for the *new* basis (the solver is memory-bound:
    /// one pass per pivot instead of two).
    pub fn pivot(
        &mut self,
        p: usize,
        alpha: &[f64],
        out_slack: Option<usize>,
        in_slack: Option<usize>,
        acc: [Option<&[f64]>; 2],
    ) -> [Option<Vec<f64>>; 2] {
        let n = self.n;
        let piv = alpha[p];
        let mut ys: [Option<Vec<f64>>; 2] = [acc[0].map(|_| vec![0.0; n]), acc[1].map(|_| vec![0.0; n])];
        for (c, h) in self.cols.iter().enumerate() {
            if let Held::Unit { pos } = *h {
                for (y, a) in ys.iter_mut().zip(&acc) {
                    if let (Some(y), Some(a)) = (y.as_mut(), a) {
                        y[pos] += a[c];
                    }
                }
            }
        }
        // the stored column an entering slack drops (its row becomes covered)
        let dropped = in_slack.map(|c| match self.cols[c] {
            Held::Stored { slot } => slot,
            Held::Unit { .. } => panic!("an entering slack's row is not covered"),
        });
        let coef = |a: Option<&[f64]>| -> Vec<f64> { a.map_or_else(Vec::new, |a| self.row.iter().map(|&c| a[c]).collect()) };
        let job = Sweep { n, p, piv, alpha, skip: dropped, a1: coef(acc[0]), a2: coef(acc[1]) };
        let k = self.row.len();
        let [y1, y2] = &mut ys;
        let (mut y1, mut y2) = (y1.as_deref_mut(), y2.as_deref_mut());
        if n * k >= PARALLEL_MIN && k >= 2 {
            // two halves of the stored columns on two threads, each with its own accumulators
            let half = k / 2;
            let (lo, hi) = self.data.split_at_mut(half * n);
            let mut z1 = y1.as_ref().map(|_| vec![0.0; n]);
            let mut z2 = y2.as_ref().map(|_| vec![0.0; n]);
            std::thread::scope(|sc| {
                let other = sc.spawn(|| job.run(hi, half, z1.as_deref_mut(), z2.as_deref_mut()));
                job.run(lo, 0, y1.as_deref_mut(), y2.as_deref_mut());
                other.join().expect("sweep thread");
            });
            for (y, z) in [(y1, z1), (y2, z2)] {
                if let (Some(y), Some(z)) = (y, z) {
                    y.iter_mut().zip(z).for_each(|(a, b)| *a += b);
                }
            }
        } else {
            job.run(&mut self.data, 0, y1, y2);
        }
        if let Some(c) = in_slack {
            // the entering slack's column of B⁻¹ becomes e_p
            let s = dropped.expect("set above");
            let last = self.row.len() - 1;
            if s != last {
                self.data.copy_within(last * n..(last + 1) * n, s * n);
                let moved = self.row[last];
                self.row[s] = moved;
                self.cols[moved] = Held::Stored { slot: s };
            }
            self.row.pop();
            self.data.truncate(last * n);
            self.cols[c] = Held::Unit { pos: p };
        }
        if let Some(c) = out_slack {
            // the leaving slack's column of B⁻¹ was e_p; it becomes the eta column
            debug_assert!(self.cols[c] == Held::Unit { pos: p });
            let slot = self.row.len();
            self.cols[c] = Held::Stored { slot };
            self.row.push(c);
            self.data.extend(alpha.iter().map(|a| -a / piv));
            self.data[slot * n + p] = 1.0 / piv;
        }
        for y in ys.iter_mut().flatten() {
            let yp = y[p] / piv;
            for (yk, ak) in y.iter_mut().zip(alpha) {
                *yk -= ak * yp;
            }
            y[p] = yp;
        }
        ys
    }

    /// The inverse of the basis whose position k holds `cols[k]`, or None when
    /// it is singular (relative pivot below 1e-13). Cost O(k³ + n·k²) for k
    /// dense columns: the k×k block G = B[R, N] (uncovered rows, dense
    /// positions) is inverted, and B⁻¹[:, R] = [G⁻¹ on N; −B[C, N]·G⁻¹ on the slacks].
    pub fn from_basis(n: usize, cols: &[Column]) -> Option<Self> {
        assert_eq!(cols.len(), n);
        // basis position of the slack of each row, when basic
        let mut pos: Vec<Option<usize>> = vec![None; n];
        let mut dense = Vec::new();
        for (k, c) in cols.iter().enumerate() {
            match c {
                Column::Slack(c) => {
                    if pos[*c].is_some() {
                        return None; // two slacks of one row
                    }
                    pos[*c] = Some(k);
                }
                Column::Dense(v) => {
                    debug_assert_eq!(v.len(), n);
                    dense.push(k);
                }
            }
        }
        let rows: Vec<usize> = (0..n).filter(|&c| pos[c].is_none()).collect();
        let k = rows.len();
        debug_assert_eq!(k, dense.len());
        let dcol = |j: usize| match &cols[dense[j]] {
            Column::Dense(v) => v,
            Column::Slack(_) => unreachable!(),
        };
        let mut data = vec![0.0; n * k];
        if k > 0 {
            let g = Mat::<f64>::from_fn(k, k, |i, j| dcol(j)[rows[i]]);
            let lu = g.partial_piv_lu();
            let u = lu.U();
            let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
            for i in 0..k {
                lo = lo.min(u[(i, i)].abs());
                hi = hi.max(u[(i, i)].abs());
            }
            if !(lo > 1e-13 * hi.max(1e-300)) {
                return None;
            }
            use faer::linalg::solvers::DenseSolveCore;
            let h = lu.inverse();
            let covered: Vec<usize> = (0..n).filter(|&c| pos[c].is_some()).collect();
            let bc = Mat::<f64>::from_fn(covered.len(), k, |i, j| dcol(j)[covered[i]]);
            let t = &bc * &h;
            for s in 0..k {
                let col = &mut data[s * n..(s + 1) * n];
                for j in 0..k {
                    col[dense[j]] = h[(j, s)];
                }
                for (i, &c) in covered.iter().enumerate() {
                    col[pos[c].expect("covered")] = -t[(i, s)];
                }
            }
        }
        let mut cols: Vec<Held> = pos.iter().map(|p| Held::Unit { pos: p.unwrap_or(0) }).collect();
        for (slot, &c) in rows.iter().enumerate() {
            cols[c] = Held::Stored { slot };
        }
        Some(SlackInverse { n, cols, row: rows, data })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_inverse(n: usize, cols: &[Column]) -> Mat<f64> {
        let b = Mat::<f64>::from_fn(n, n, |i, k| match &cols[k] {
            Column::Slack(c) => f64::from(u8::from(*c == i)),
            Column::Dense(v) => v[i],
        });
        use faer::linalg::solvers::DenseSolveCore;
        b.partial_piv_lu().inverse()
    }

    fn check(inv: &SlackInverse, reference: &Mat<f64>) {
        let n = inv.n;
        for i in 0..n {
            for c in 0..n {
                assert!((inv.get(i, c) - reference[(i, c)]).abs() < 1e-10, "({i},{c}): {} vs {}", inv.get(i, c), reference[(i, c)]);
            }
        }
    }

    #[test]
    fn pivots_match_a_dense_inverse() {
        let n = 6;
        let dense_col =
            |j: usize| -> Vec<f64> { (0..n).map(|i| ((i * 7 + j * 3) % 5) as f64 - 1.7 + if i == j { 4.0 } else { 0.0 }).collect() };
        let mut cols: Vec<Column> = (0..n).map(Column::Slack).collect();
        let mut inv = SlackInverse::identity(n);
        // (position, entering): dense enters over a slack, slack enters over a dense, dense over dense, slack over slack
        let steps: Vec<(usize, Column)> = vec![
            (2, Column::Dense(dense_col(2))),
            (4, Column::Dense(dense_col(0))),
            (2, Column::Slack(2)),
            (4, Column::Dense(dense_col(5))),
            (1, Column::Slack(4)),
            (0, Column::Dense(dense_col(1))),
        ];
        for (p, enter) in steps {
            let a: Vec<f64> = match &enter {
                Column::Slack(c) => (0..n).map(|i| f64::from(u8::from(i == *c))).collect(),
                Column::Dense(v) => v.clone(),
            };
            let alpha = inv.ftran(&a);
            let out_slack = match cols[p] {
                Column::Slack(c) => Some(c),
                Column::Dense(_) => None,
            };
            let in_slack = match enter {
                Column::Slack(c) => Some(c),
                Column::Dense(_) => None,
            };
            let b: Vec<f64> = (0..n).map(|i| i as f64 - 2.5).collect();
            let ys = inv.pivot(p, &alpha, out_slack, in_slack, [Some(&b), None]);
            cols[p] = enter;
            let reference = dense_inverse(n, &cols);
            check(&inv, &reference);
            let y = ys[0].as_ref().unwrap();
            for i in 0..n {
                let e: f64 = (0..n).map(|c| reference[(i, c)] * b[c]).sum();
                assert!((y[i] - e).abs() < 1e-10);
            }
            let fresh = SlackInverse::from_basis(n, &cols).unwrap();
            check(&fresh, &reference);
        }
    }

    #[test]
    fn singular_bases_are_refused() {
        let cols = vec![Column::Slack(0), Column::Dense(vec![1.0, 0.0, 0.0]), Column::Slack(2)];
        assert!(SlackInverse::from_basis(3, &cols).is_none());
        let cols = vec![Column::Slack(0), Column::Slack(0), Column::Slack(2)];
        assert!(SlackInverse::from_basis(3, &cols).is_none());
    }
}
