//! Fill-reducing orderings that put a given index set last, for condensation
//! from the trailing block of a Cholesky factor ([`super::factor`]).
//!
//! For a symmetric n×n pattern A and m distinct indices c = (c_1, …, c_m),
//! the permutation P (`fwd[new] = old`, `inv[old] = new`) has
//!
//! ```text
//!   fwd[n−m+k] = c_k  (k < m: c last, in the given order),   fwd[..n−m] fill-reducing,
//! ```
//!
//! and is the better, by nnz(L) of P A Pᵀ = L Lᵀ, of two candidates:
//!
//! * `InteriorAmd`: AMD of A_ii (A without the rows and columns c), c appended;
//! * `MovedAmd`: AMD of A, the entries of c then moved, stably, to the end.
//!
//! Neither is better everywhere (on structured grids the winner changes from
//! size to size). nnz(L) is counted from the elimination tree and the column
//! counts of Gilbert, Ng and Peyton ([`factor_nnz`], O(nnz(A) α(n)), no
//! symbolic factorisation). A may hold one triangle or both; row indices need
//! not be sorted.
//!
//! A body orders its *nodes* once ([`candidates`] of the mesh's node graph, the
//! assembled pattern of K_θθ, contact nodes last) and both fields follow that
//! order ([`expand`]: node v's DOFs 2v, 2v+1 for u), restricted to their free
//! DOFs ([`best`]): AMD treats a node's two displacement DOFs as one
//! supervariable anyway (the node order gives K_uu the same nnz(L) as AMD of
//! K_uu itself on the examples), one ordering serves both factors, and the
//! condensation's coupling K_uθ reads both fields' vectors in nearly the same
//! order.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::amd;
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};

/// How the indices before the trailing set were ordered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// AMD of the block without the trailing set, that set appended.
    InteriorAmd,
    /// AMD of the whole matrix, the trailing set moved last.
    MovedAmd,
    /// Nested dissection of the block without the trailing set (AMD in its
    /// leaves; [`super::dissection`]), that set appended.
    InteriorNd,
}

impl Rule {
    pub fn name(self) -> &'static str {
        match self {
            Rule::InteriorAmd => "AMD of the interior, contact DOFs appended",
            Rule::MovedAmd => "AMD of the whole matrix, contact DOFs moved last",
            Rule::InteriorNd => "nested dissection of the interior, contact DOFs appended",
        }
    }
}

/// A permutation with the trailing set last, and what it costs.
#[derive(Debug, Clone)]
pub struct Ordering {
    /// `fwd[new] = old`.
    pub fwd: Vec<usize>,
    /// `inv[old] = new`.
    pub inv: Vec<usize>,
    pub rule: Rule,
    /// nnz(L) of the factor in this order (diagonal included, no supernode padding).
    pub nnz_l: usize,
}

/// A candidate order of the indices of some pattern, with how it was made.
#[derive(Debug, Clone)]
pub struct Candidate {
    pub rule: Rule,
    /// The indices, first to last (the trailing set at the end).
    pub order: Vec<usize>,
}

/// The best of the contact-last candidates for `a` with `last` last.
/// Errors (as text): an index of `last` out of range or repeated, or AMD's
/// own failure (its work space could not be allocated).
pub fn contact_last(a: SymbolicSparseColMatRef<'_, usize>, last: &[usize]) -> Result<Ordering, String> {
    let identity: Vec<Option<usize>> = (0..a.nrows()).map(Some).collect();
    best(&candidates(a, last)?, &identity, a)
}

/// The contact-last candidates of pattern `a` (InteriorAmd, MovedAmd and,
/// for an interior larger than the dissection's leaves, InteriorNd; only the
/// AMD itself when `last` is empty), the two AMDs on two threads when faer's
/// global parallelism has two and `a` is large.
pub fn candidates(a: SymbolicSparseColMatRef<'_, usize>, last: &[usize]) -> Result<Vec<Candidate>, String> {
    let n = a.nrows();
    let mut is_last = vec![false; n];
    for &c in last {
        if c >= n || std::mem::replace(&mut is_last[c], true) {
            return Err(format!("trailing index {c} is out of range (n = {n}) or repeated"));
        }
    }
    let rules: &[Rule] = if last.is_empty() { &[Rule::MovedAmd] } else { &[Rule::InteriorAmd, Rule::MovedAmd] };

    let one = |rule: Rule| -> Result<Candidate, String> {
        let mut order: Vec<usize> = match rule {
            Rule::InteriorAmd => {
                let (interior, pattern) = without(a, &is_last);
                amd_order(pattern.as_ref())?.into_iter().map(|k| interior[k]).collect()
            }
            Rule::MovedAmd => amd_order(a)?.into_iter().filter(|&i| !is_last[i]).collect(),
            Rule::InteriorNd => {
                let (interior, pattern) = without(a, &is_last);
                super::dissection::order(pattern.as_ref(), &|p| amd_order(p))?.into_iter().map(|k| interior[k]).collect()
            }
        };
        order.extend_from_slice(last);
        Ok(Candidate { rule, order })
    };
    let threads = faer::get_global_parallelism().degree();
    let two: Result<Vec<Candidate>, String> = if rules.len() == 2 && threads >= 2 && n >= PARALLEL_MIN {
        std::thread::scope(|s| {
            let other = std::thread::Builder::new().spawn_scoped(s, || one(rules[1]));
            let first = one(rules[0])?;
            let second = match other {
                Ok(h) => h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))?,
                Err(_) => one(rules[1])?, // no thread: here
            };
            Ok(vec![first, second])
        })
    } else {
        rules.iter().map(|&r| one(r)).collect()
    };
    let mut c = two?;
    // dissection pays only where the interior is larger than its leaves
    if !last.is_empty() && n - last.len() > super::dissection::LEAF {
        c.push(one(Rule::InteriorNd)?);
    }
    Ok(c)
}

/// Node candidates expanded to DOFs: node v's DOFs `per_node·v + c`,
/// c = 0..per_node, in that order (displacements: (u_x, u_y)).
pub fn expand(nodes: &[Candidate], per_node: usize) -> Vec<Candidate> {
    nodes
        .iter()
        .map(|c| Candidate { rule: c.rule, order: c.order.iter().flat_map(|&v| (0..per_node).map(move |k| per_node * v + k)).collect() })
        .collect()
}

/// The candidate whose order, restricted to the indices `keep` maps (`keep[i]
/// = Some(k)`: index i of the candidates is index k of `kept`, the pattern
/// that is factorised), gives the smaller nnz(L) of `kept` (the dissection's
/// counted [`ND_BIAS`] times).
///
/// The candidates are orders of a larger pattern (the assembled matrix, or the
/// mesh's node graph) rather than of `kept` itself: eliminating indices never
/// adds fill, and on the structured grids of the examples AMD orders the
/// assembled pattern much better than the constrained one (Example 1
/// refined, r = 32: nnz(L) of K_uu 46.6 M against 63.9 M; docs/formulation.md §2.1).
pub fn best(candidates: &[Candidate], keep: &[Option<usize>], kept: SymbolicSparseColMatRef<'_, usize>) -> Result<Ordering, String> {
    let n = kept.nrows();
    if keep.iter().flatten().count() != n || keep.iter().flatten().any(|&k| k >= n) {
        return Err(format!("the kept indices do not map onto the {n} of the factorised matrix"));
    }
    let mut found: Option<Ordering> = None;
    for c in candidates {
        if c.order.len() != keep.len() || c.order.iter().any(|&i| i >= keep.len()) {
            return Err(format!("a candidate orders {} indices, not the {}", c.order.len(), keep.len()));
        }
        let fwd: Vec<usize> = c.order.iter().filter_map(|&i| keep[i]).collect();
        if fwd.len() != n {
            return Err("a candidate order repeats an index".into());
        }
        let mut inv = vec![usize::MAX; n];
        for (new, &old) in fwd.iter().enumerate() {
            if std::mem::replace(&mut inv[old], new) != usize::MAX {
                return Err("a candidate order repeats an index".into());
            }
        }
        let nnz_l = factor_nnz(kept, &inv);
        let cost = |rule: Rule, nnz: usize| nnz as f64 * if rule == Rule::InteriorNd { ND_BIAS } else { 1.0 };
        if found.as_ref().is_none_or(|b| cost(c.rule, nnz_l) < cost(b.rule, b.nnz_l)) {
            found = Some(Ordering { fwd, inv, rule: c.rule, nnz_l });
        }
    }
    found.ok_or_else(|| "no candidate ordering".to_string())
}

/// The dissection is taken only where its nnz(L) is below 1/ND_BIAS of the
/// AMDs': at equal nnz(L) its factor is slower (smaller supernodes in its
/// leaves; Example 1 refined 32×, 5.1e5 DOFs: 6.6 s against AMD's 4.8 s at a
/// smaller nnz(L)), while where it pays it pays by far (a 2000 × 6 strip with
/// 4001 contact pairs: the factorisation 60 s → 9.9 s).
const ND_BIAS: f64 = 1.25;

/// Indices from which the two candidates are computed on two threads.
pub const PARALLEL_MIN: usize = 20_000;

/// AMD of a symmetric pattern: `fwd`.
fn amd_order(a: SymbolicSparseColMatRef<'_, usize>) -> Result<Vec<usize>, String> {
    let n = a.nrows();
    let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
    let req = amd::order_maybe_unsorted_scratch::<usize>(n, a.compute_nnz());
    let mut mem =
        MemBuffer::try_new(req).map_err(|_| format!("AMD work space ({} MB) could not be allocated", req.size_bytes() / 1_000_000))?;
    amd::order_maybe_unsorted(&mut fwd, &mut inv, a, amd::Control::default(), MemStack::new(&mut mem))
        .map_err(|e| format!("AMD: {e:?}"))?;
    Ok(fwd)
}

/// The indices not in the trailing set (increasing) and the pattern of A restricted to them.
fn without(a: SymbolicSparseColMatRef<'_, usize>, is_last: &[bool]) -> (Vec<usize>, SymbolicSparseColMat<usize>) {
    let n = a.nrows();
    let interior: Vec<usize> = (0..n).filter(|&i| !is_last[i]).collect();
    let mut local = vec![usize::MAX; n];
    for (k, &i) in interior.iter().enumerate() {
        local[i] = k;
    }
    let (mut ptr, mut row) = (Vec::with_capacity(interior.len() + 1), Vec::new());
    ptr.push(0);
    for &j in &interior {
        row.extend(a.row_idx()[a.col_range(j)].iter().map(|&r| local[r]).filter(|&r| r != usize::MAX));
        ptr.push(row.len());
    }
    let ni = interior.len();
    (interior, SymbolicSparseColMat::new_unsorted_checked(ni, ni, ptr, None, row))
}

/// nnz(L) of P A Pᵀ = L Lᵀ (`inv[old] = new`, diagonal included) in
/// O(nnz(A) α(n)): the elimination tree, its postorder and the column counts
/// of Gilbert, Ng and Peyton (1994), as CSparse's `cs_etree`, `cs_post`,
/// `cs_counts` (T. Davis, *Direct Methods for Sparse Linear Systems*, §4.1–4.5).
pub fn factor_nnz(a: SymbolicSparseColMatRef<'_, usize>, inv: &[usize]) -> usize {
    let n = a.nrows();
    // the strictly upper and strictly lower patterns of P A Pᵀ, by columns
    let (up_ptr, up_row, lo_ptr, lo_row) = permuted_patterns(a, inv);
    const NONE: usize = usize::MAX;
    // elimination tree (path-compressed ancestors)
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        for &i0 in &up_row[up_ptr[k]..up_ptr[k + 1]] {
            let mut i = i0;
            while i != NONE && i < k {
                let next = ancestor[i];
                ancestor[i] = k;
                if next == NONE {
                    parent[i] = k;
                }
                i = next;
            }
        }
    }
    // postorder of the forest
    let (mut head, mut next) = (vec![NONE; n], vec![NONE; n]);
    for j in (0..n).rev() {
        if parent[j] != NONE {
            next[j] = head[parent[j]];
            head[parent[j]] = j;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&j| parent[j] == NONE) {
        stack.push(root);
        while let Some(&p) = stack.last() {
            let i = head[p];
            if i == NONE {
                stack.pop();
                post.push(p);
            } else {
                head[p] = next[i];
                stack.push(i);
            }
        }
    }
    // column counts: leaves of the row subtrees, least common ancestors by path compression
    let mut delta = vec![0isize; n];
    let mut first = vec![NONE; n];
    for (k, &j0) in post.iter().enumerate() {
        delta[j0] = isize::from(first[j0] == NONE);
        let mut j = j0;
        while j != NONE && first[j] == NONE {
            first[j] = k;
            j = parent[j];
        }
    }
    let mut anc: Vec<usize> = (0..n).collect();
    let (mut maxfirst, mut prevleaf) = (vec![NONE; n], vec![NONE; n]);
    for &j in &post {
        if parent[j] != NONE {
            delta[parent[j]] -= 1;
        }
        for &i in &lo_row[lo_ptr[j]..lo_ptr[j + 1]] {
            // is j a leaf of row i's subtree? (i > j by construction)
            if maxfirst[i] != NONE && first[j] <= maxfirst[i] {
                continue;
            }
            maxfirst[i] = first[j];
            let jprev = std::mem::replace(&mut prevleaf[i], j);
            delta[j] += 1;
            if jprev != NONE {
                // a later leaf: the least common ancestor of jprev and j loses one
                let mut q = jprev;
                while q != anc[q] {
                    q = anc[q];
                }
                let mut s = jprev;
                while s != q {
                    let up = anc[s];
                    anc[s] = q;
                    s = up;
                }
                delta[q] -= 1;
            }
        }
        if parent[j] != NONE {
            anc[j] = parent[j];
        }
    }
    for j in 0..n {
        if parent[j] != NONE {
            delta[parent[j]] += delta[j];
        }
    }
    delta.iter().map(|&c| c.max(0) as usize).sum()
}

/// (upper ptr, upper rows, lower ptr, lower rows) of P A Pᵀ without its diagonal:
/// column j of "upper" holds the i < j, of "lower" the i > j (A: one triangle or both;
/// an entry stored twice appears twice, which the counts ignore).
fn permuted_patterns(a: SymbolicSparseColMatRef<'_, usize>, inv: &[usize]) -> (Vec<usize>, Vec<usize>, Vec<usize>, Vec<usize>) {
    let n = a.nrows();
    let (mut up_ptr, mut lo_ptr) = (vec![0usize; n + 1], vec![0usize; n + 1]);
    for j in 0..n {
        for &i in &a.row_idx()[a.col_range(j)] {
            let (p, q) = (inv[i], inv[j]);
            if p != q {
                up_ptr[p.max(q) + 1] += 1;
                lo_ptr[p.min(q) + 1] += 1;
            }
        }
    }
    for j in 0..n {
        up_ptr[j + 1] += up_ptr[j];
        lo_ptr[j + 1] += lo_ptr[j];
    }
    let (mut up_next, mut lo_next) = (up_ptr.clone(), lo_ptr.clone());
    let (mut up_row, mut lo_row) = (vec![0usize; up_ptr[n]], vec![0usize; lo_ptr[n]]);
    for j in 0..n {
        for &i in &a.row_idx()[a.col_range(j)] {
            let (p, q) = (inv[i], inv[j]);
            if p != q {
                let (lo, hi) = (p.min(q), p.max(q));
                up_row[up_next[hi]] = lo;
                up_next[hi] += 1;
                lo_row[lo_next[lo]] = hi;
                lo_next[lo] += 1;
            }
        }
    }
    (up_ptr, up_row, lo_ptr, lo_row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::perm::PermRef;
    use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, CholeskySymbolicParams, SymmetricOrdering};
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::Side;

    /// The 5-point Laplacian pattern of an nx × ny grid, lower triangle.
    fn grid(nx: usize, ny: usize) -> SymbolicSparseColMat<usize> {
        let id = |i: usize, j: usize| j * nx + i;
        let (mut ptr, mut row) = (vec![0usize], Vec::new());
        for j in 0..ny {
            for i in 0..nx {
                row.push(id(i, j));
                if i + 1 < nx {
                    row.push(id(i + 1, j));
                }
                if j + 1 < ny {
                    row.push(id(i, j + 1));
                }
                ptr.push(row.len());
            }
        }
        SymbolicSparseColMat::new_checked(nx * ny, nx * ny, ptr, None, row)
    }

    #[test]
    fn trailing_set_is_last_in_order_and_nnz_matches_faer() {
        let a = grid(12, 9);
        let top: Vec<usize> = (0..12).rev().map(|i| 8 * 12 + i).collect();
        let o = contact_last(a.as_ref(), &top).unwrap();
        assert_eq!(&o.fwd[o.fwd.len() - top.len()..], &top[..]);
        for (new, &old) in o.fwd.iter().enumerate() {
            assert_eq!(o.inv[old], new);
        }
        // faer's simplicial symbolic factor in the same order has exactly nnz(L) entries
        let params =
            CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL, ..Default::default() };
        let perm = PermRef::new_checked(&o.fwd, &o.inv, o.fwd.len());
        let sym = factorize_symbolic_cholesky(a.as_ref(), Side::Lower, SymmetricOrdering::Custom(perm), params).unwrap();
        assert_eq!(sym.len_val(), o.nnz_l);
        // the best of the candidates
        for rule in [Rule::InteriorAmd, Rule::MovedAmd, Rule::InteriorNd] {
            assert!(o.nnz_l <= candidate_nnz(a.as_ref(), &top, rule), "{rule:?}");
        }
    }

    fn candidate_nnz(a: SymbolicSparseColMatRef<'_, usize>, last: &[usize], rule: Rule) -> usize {
        let n = a.nrows();
        let mut is_last = vec![false; n];
        last.iter().for_each(|&c| is_last[c] = true);
        let mut fwd: Vec<usize> = match rule {
            Rule::MovedAmd => amd_order(a).unwrap().into_iter().filter(|&i| !is_last[i]).collect(),
            Rule::InteriorAmd => {
                let (interior, p) = without(a, &is_last);
                amd_order(p.as_ref()).unwrap().into_iter().map(|k| interior[k]).collect()
            }
            Rule::InteriorNd => {
                let (interior, p) = without(a, &is_last);
                super::super::dissection::order(p.as_ref(), &|q| amd_order(q)).unwrap().into_iter().map(|k| interior[k]).collect()
            }
        };
        fwd.extend_from_slice(last);
        let mut inv = vec![0; n];
        fwd.iter().enumerate().for_each(|(k, &o)| inv[o] = k);
        factor_nnz(a, &inv)
    }

    /// A long strip with its bottom edge last (a refined contact edge): the
    /// dissection's factor is a fraction of AMD's (whose front carries every
    /// contact index it has passed), the order is a permutation, and the
    /// contact-last choice takes it.
    #[test]
    fn dissection_wins_on_a_long_strip_with_its_edge_last() {
        let (nx, ny) = (600, 5);
        let a = grid(nx, ny);
        let bottom: Vec<usize> = (0..nx).collect();
        let nd = candidate_nnz(a.as_ref(), &bottom, Rule::InteriorNd);
        let amd = candidate_nnz(a.as_ref(), &bottom, Rule::InteriorAmd).min(candidate_nnz(a.as_ref(), &bottom, Rule::MovedAmd));
        // the trailing block alone is dense: nx (nx + 1) / 2
        let dense = nx * (nx + 1) / 2;
        assert!(nd < dense + (amd - dense) / 4, "nested dissection {nd} against AMD {amd} (dense trailing block {dense})");
        let o = contact_last(a.as_ref(), &bottom).unwrap();
        assert_eq!(o.rule, Rule::InteriorNd);
        assert_eq!(o.nnz_l, nd);
        let mut seen = o.fwd.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..nx * ny).collect::<Vec<_>>());
    }

    #[test]
    fn dissection_orders_disconnected_parts_and_grids_as_permutations() {
        for (nx, ny) in [(40, 40), (300, 2), (17, 1)] {
            let a = grid(nx, ny);
            let o = super::super::dissection::order(a.as_ref(), &|q| amd_order(q)).unwrap();
            let mut seen = o.clone();
            seen.sort_unstable();
            assert_eq!(seen, (0..nx * ny).collect::<Vec<_>>(), "{nx} x {ny}");
        }
        // two components: a grid and its copy, no edge between them
        let g = grid(30, 20);
        let n = 600;
        let (mut ptr, mut row) = (vec![0usize], Vec::new());
        for part in 0..2 {
            for j in 0..n {
                row.extend(g.row_idx()[g.col_range(j)].iter().map(|&i| i + part * n));
                ptr.push(row.len());
            }
        }
        let two = SymbolicSparseColMat::new_checked(2 * n, 2 * n, ptr, None, row);
        let o = super::super::dissection::order(two.as_ref(), &|q| amd_order(q)).unwrap();
        let mut seen = o.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..2 * n).collect::<Vec<_>>());
    }

    #[test]
    fn column_counts_match_faer_on_random_patterns() {
        let params =
            CholeskySymbolicParams { supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL, ..Default::default() };
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move |m: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % m as u64) as usize
        };
        for n in [1usize, 2, 7, 30, 90] {
            // lower triangle: diagonal plus random entries, some columns repeated in both triangles
            let mut cols: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
            for _ in 0..2 * n {
                let (i, j) = (next(n), next(n));
                let (i, j) = (i.max(j), i.min(j));
                if !cols[j].contains(&i) {
                    cols[j].push(i);
                }
            }
            let (mut ptr, mut row) = (vec![0usize], Vec::new());
            for c in &mut cols {
                c.sort_unstable();
                row.extend_from_slice(c);
                ptr.push(row.len());
            }
            let a = SymbolicSparseColMat::new_checked(n, n, ptr, None, row);
            let mut fwd: Vec<usize> = (0..n).collect();
            for k in (1..n).rev() {
                fwd.swap(k, next(k + 1));
            }
            let mut inv = vec![0; n];
            fwd.iter().enumerate().for_each(|(k, &o)| inv[o] = k);
            let perm = PermRef::new_checked(&fwd, &inv, n);
            let sym = factorize_symbolic_cholesky(a.as_ref(), Side::Lower, SymmetricOrdering::Custom(perm), params).unwrap();
            assert_eq!(factor_nnz(a.as_ref(), &inv), sym.len_val(), "n = {n}");
        }
    }

    #[test]
    fn bad_trailing_sets_are_errors() {
        let a = grid(3, 3);
        assert!(contact_last(a.as_ref(), &[1, 1]).is_err());
        assert!(contact_last(a.as_ref(), &[9]).is_err());
        let all: Vec<usize> = (0..9).collect();
        let o = contact_last(a.as_ref(), &all).unwrap();
        assert_eq!(o.fwd, all);
    }
}
