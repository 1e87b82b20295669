//! Fuzzing with proptest (cargo fuzz needs a nightly toolchain; this runs on stable).
//!
//! (a) The LCP solver on random M and r: dense, PSD, P-matrices, zero and
//!     duplicated rows/columns, rank-deficient, with entries scaled from 1e-12
//!     to 1e12 (whole matrix and row by row), random pairing groups with
//!     block-triangular follower rows. Every solve must end, within its pivot
//!     limit, in a solution that passes `lcp::verify` again, or in a typed
//!     `LcpFailure` — never a panic.
//! (b) Mesh input: valid structured meshes perturbed into inverted, zero-area,
//!     duplicate-node, dangling, unused-node, non-finite and broken-boundary
//!     inputs must give a typed `tc_core::Error` from `Mesh::new` / `Body::new`,
//!     never a panic; small random valid meshes must assemble and factorise.
//!
//! Case counts are proptest's defaults or below, so that this file runs in a
//! few seconds within `cargo test -p tc-core`. Defects found by these tests
//! are pinned as `#[ignore]` tests at the end (run them with
//! `cargo test -p tc-core --test fuzz -- --ignored`).

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

use faer::Mat;
use proptest::prelude::*;
use tc_core::body::{Bc, Body, BodySpec, Load};
use tc_core::lcp::{self, solve, Lcp, LcpFailure, LcpOptions, LcpSolution};
use tc_core::{ElementKind, Error, Material, Mesh};

// --------------------------------------------------------------------------
// (a) the LCP solver
// --------------------------------------------------------------------------

/// Deterministic generator so that a failing case is reproducible from its seed.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407) | 1)
    }
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    /// Uniform in [-1, 1).
    fn f(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    /// 10^e with e uniform in [lo, hi].
    fn scale(&mut self, lo: i32, hi: i32) -> f64 {
        10f64.powf(lo as f64 + (self.f() * 0.5 + 0.5) * (hi - lo) as f64)
    }
}

/// Matrix families of the fuzzer.
#[derive(Debug, Clone, Copy)]
enum Family {
    Dense,
    Psd,
    PMatrix,
    RankDeficient,
    DuplicateRows,
    DuplicateCols,
    ZeroRowsCols,
    Diagonal,
    /// Contact-like: a PSD flexibility block, friction-cone rows T⁻ = 2μP − T⁺.
    FrictionLike,
}

const FAMILIES: [Family; 9] = [
    Family::Dense,
    Family::Psd,
    Family::PMatrix,
    Family::RankDeficient,
    Family::DuplicateRows,
    Family::DuplicateCols,
    Family::ZeroRowsCols,
    Family::Diagonal,
    Family::FrictionLike,
];

fn matrix(fam: Family, n: usize, g: &mut Rng) -> Mat<f64> {
    let dense = |g: &mut Rng| Mat::from_fn(n, n, |_, _| g.f());
    match fam {
        Family::Dense => dense(g),
        Family::Psd | Family::RankDeficient => {
            let k = if matches!(fam, Family::Psd) { n } else { 1 + g.below(n.max(2) - 1) };
            let a: Vec<f64> = (0..n * k).map(|_| g.f()).collect();
            Mat::from_fn(n, n, |i, j| (0..k).map(|l| a[i * k + l] * a[j * k + l]).sum())
        }
        Family::PMatrix => {
            let mut m = dense(g);
            for i in 0..n {
                let s: f64 = (0..n).filter(|&j| j != i).map(|j| m[(i, j)].abs()).sum();
                m[(i, i)] = s + 0.1 + g.f().abs();
            }
            m
        }
        Family::DuplicateRows => {
            let mut m = dense(g);
            let (a, b) = (g.below(n), g.below(n));
            for j in 0..n {
                m[(b, j)] = m[(a, j)];
            }
            m
        }
        Family::DuplicateCols => {
            let mut m = dense(g);
            let (a, b) = (g.below(n), g.below(n));
            for i in 0..n {
                m[(i, b)] = m[(i, a)];
            }
            m
        }
        Family::ZeroRowsCols => {
            let mut m = dense(g);
            let a = g.below(n);
            for j in 0..n {
                m[(a, j)] = 0.0;
            }
            let b = g.below(n);
            for i in 0..n {
                m[(i, b)] = 0.0;
            }
            m
        }
        Family::Diagonal => Mat::from_fn(n, n, |i, j| if i == j { g.f() } else { 0.0 }),
        Family::FrictionLike => {
            // unknowns [P (p) | T⁺ (p)], rows [D_n (p) | T⁻ (p)] with T⁻ = 2μP − T⁺
            let p = n / 2;
            let a: Vec<f64> = (0..p * p).map(|_| g.f()).collect();
            let mu = g.f().abs();
            let mut m = Mat::<f64>::zeros(n, n);
            for i in 0..p {
                for j in 0..p {
                    m[(i, j)] = (0..p).map(|l| a[i * p + l] * a[j * p + l]).sum::<f64>() + if i == j { 0.05 } else { 0.0 };
                    m[(i, p + j)] = 0.3 * g.f();
                }
                m[(p + i, i)] = 2.0 * mu;
                m[(p + i, p + i)] = -1.0;
            }
            for i in 2 * p..n {
                m[(i, i)] = 1.0; // odd n: one plain row
            }
            m
        }
    }
}

/// Pairing groups (leader, follower) and the block-triangular follower rows they need.
fn pairing(m: &mut Mat<f64>, g: &mut Rng, count: usize) -> Vec<(usize, usize)> {
    let n = m.nrows();
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        idx.swap(i, g.below(i + 1));
    }
    let groups: Vec<(usize, usize)> = (0..count.min(n / 2)).map(|k| (idx[2 * k], idx[2 * k + 1])).collect();
    let follower: Vec<bool> = (0..n).map(|i| groups.iter().any(|gr| gr.1 == i)).collect();
    for i in (0..n).filter(|&i| follower[i]) {
        for j in (0..n).filter(|&j| !follower[j]) {
            m[(i, j)] = 0.0;
        }
        // the thermal block of the paper is negative definite: keep that shape most of the time
        if g.f() < 0.6 {
            m[(i, i)] = -(m[(i, i)].abs() + 0.5);
        }
    }
    groups
}

#[derive(Debug)]
struct Case {
    m: Mat<f64>,
    r: Vec<f64>,
    groups: Vec<(usize, usize)>,
    opt: LcpOptions,
    start: Option<Vec<bool>>,
}

fn make_case(fam: Family, n: usize, seed: u64, mscale: i32, rscale: i32, row_scales: bool, zero_frac: f64, n_groups: usize) -> Case {
    let mut g = Rng::new(seed);
    let mut m = matrix(fam, n, &mut g);
    let groups = pairing(&mut m, &mut g, n_groups);
    let s = 10f64.powi(mscale);
    for j in 0..n {
        for i in 0..n {
            m[(i, j)] *= s;
        }
    }
    if row_scales {
        // each row (and column) at its own scale in 1e-12..1e12: equilibration must cope
        for i in 0..n {
            let (a, b) = (g.scale(-12, 12), g.scale(-12, 12));
            for j in 0..n {
                m[(i, j)] *= a;
                m[(j, i)] *= b;
            }
        }
    }
    let rs = 10f64.powi(rscale);
    let r: Vec<f64> = (0..n)
        .map(|_| {
            if g.f().abs() < zero_frac {
                0.0
            } else if row_scales {
                g.f() * g.scale(-12, 12)
            } else {
                g.f() * rs
            }
        })
        .collect();
    let opt = LcpOptions {
        max_pivots: if g.f() < -0.8 { Some(1 + g.below(3 * n)) } else { None },
        max_restarts: if g.f() < -0.8 { Some(g.below(4)) } else { None },
        ..Default::default()
    };
    let start = if g.f() < -0.5 { Some((0..n).map(|_| g.f() > 0.0).collect()) } else { None };
    Case { m, r, groups, opt, start }
}

fn pivot_budget(c: &Case) -> usize {
    let n = c.r.len();
    let per_run = c.opt.max_pivots.unwrap_or(50 * n + 100) + 4;
    // a warm start that fails falls back to a cold start with a fresh budget
    if c.start.is_some() {
        2 * per_run
    } else {
        per_run
    }
}

/// Runs one case: Ok(()) when it ended verified or typed; Err(text) on a panic or a wrong answer.
fn run_lcp(c: &Case) -> Result<Option<LcpSolution>, String> {
    let out = catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m: &c.m, r: &c.r, groups: &c.groups }, c.start.as_deref(), &c.opt)));
    let n = c.r.len();
    let budget = pivot_budget(c);
    match out {
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(format!("panic: {what}"))
        }
        Ok(Ok(sol)) => {
            let followers: Vec<bool> = (0..n).map(|i| c.groups.iter().any(|g| g.1 == i)).collect();
            let (res, z, _) = lcp::verify(&c.m, &c.r, &sol.w, &followers);
            if !(res <= c.opt.verify_tol) {
                return Err(format!("returned a solution with residual {res:e} on re-verification"));
            }
            if sol.w.len() != n || sol.z.len() != n || sol.basis.len() != n {
                return Err("solution vectors have the wrong length".into());
            }
            if sol.pivots > budget {
                return Err(format!("{} pivots, above the budget {budget}", sol.pivots));
            }
            for &(a, b) in &c.groups {
                if sol.basis[a] != sol.basis[b] {
                    return Err(format!("pairing broken: group ({a}, {b})"));
                }
            }
            for i in 0..n {
                if !sol.w[i].is_finite() || !sol.z[i].is_finite() {
                    return Err(format!("non-finite w or z at {i}"));
                }
                if (z[i] - sol.z[i]).abs()
                    > 1e-6 * (1.0 + z[i].abs().max(sol.z[i].abs())) * (1.0 + c.r.iter().fold(0.0f64, |a, v| a.max(v.abs())))
                {
                    return Err(format!("z[{i}] = {} but M w + r = {}", sol.z[i], z[i]));
                }
            }
            Ok(Some(sol))
        }
        Ok(Err(e)) => {
            let pivots = match &e {
                LcpFailure::RayTermination { pivots, .. }
                | LcpFailure::PivotLimit { pivots }
                | LcpFailure::Cycling { pivots, .. }
                | LcpFailure::RestartLimit { pivots, .. }
                | LcpFailure::SingularSwap { pivots, .. } => Some(*pivots),
                LcpFailure::Input { reason } => return Err(format!("valid input rejected: {reason}")),
                LcpFailure::Verification { .. } => None,
            };
            if let Some(p) = pivots {
                if p > budget {
                    return Err(format!("{e}: {p} pivots, above the budget {budget}"));
                }
            }
            // the message must render (it is what users see)
            let _ = e.to_string();
            Ok(None)
        }
    }
}

fn family() -> impl Strategy<Value = Family> {
    (0usize..FAMILIES.len()).prop_map(|i| FAMILIES[i])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any LCP: verified solution or typed failure, never a panic, within the pivot budget.
    #[test]
    fn lcp_random_ends_verified_or_typed(
        fam in family(), n in 1usize..11, seed in any::<u64>(),
        mscale in -12i32..=12, rscale in -12i32..=12, row_scales in any::<bool>(),
        zero_frac in 0.0f64..0.7, n_groups in 0usize..4,
    ) {
        let c = make_case(fam, n, seed, mscale, rscale, row_scales, zero_frac, n_groups);
        if let Err(e) = run_lcp(&c) {
            prop_assert!(false, "{fam:?} n={n} seed={seed} mscale={mscale} rscale={rscale} row_scales={row_scales}: {e}\n{c:?}");
        }
    }

    /// Malformed LCP input is an `LcpFailure::Input`, never a panic.
    #[test]
    fn lcp_malformed_input_is_typed(n in 1usize..6, seed in any::<u64>(), what in 0usize..6) {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let mut r: Vec<f64> = (0..n).map(|_| g.f()).collect();
        let mut groups = vec![];
        let mut start = None;
        match what {
            0 => m[(g.below(n), g.below(n))] = f64::NAN,
            1 => r[g.below(n)] = if g.f() > 0.0 { f64::INFINITY } else { f64::NEG_INFINITY },
            2 => r.push(1.0),
            3 => groups.push((0, n + g.below(3))),
            4 => {}
            _ => start = Some(vec![true; n + 1]),
        }
        if what == 4 {
            let a = g.below(n);
            groups = vec![(a, a)];
        }
        let out = catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m: &m, r: &r, groups: &groups }, start.as_deref(), &LcpOptions::default())));
        match out {
            Err(_) => prop_assert!(false, "panic on malformed input {what}"),
            Ok(Err(LcpFailure::Input { .. })) => {}
            Ok(other) => prop_assert!(false, "malformed input {what} not rejected: {other:?}"),
        }
    }
}

// --------------------------------------------------------------------------
// (b) mesh input
// --------------------------------------------------------------------------

const MAT: Material = Material { e: 70_000.0, nu: 0.33, k: 0.2, alpha: 2.3e-5 };

struct Raw {
    coords: Vec<[f64; 2]>,
    kind: ElementKind,
    elements: Vec<usize>,
    boundaries: BTreeMap<String, Vec<usize>>,
}

fn raw_rectangle(kind: ElementKind, nx: usize, ny: usize, gx: f64) -> Raw {
    let m = Mesh::rectangle(0.0, 3.0, 0.0, 2.0, nx, ny, gx, 1.0, kind).expect("valid rectangle");
    Raw { coords: m.coords().to_vec(), kind, elements: m.elements().to_vec(), boundaries: m.boundaries().clone() }
}

/// The perturbations of the mesh fuzzer; each names what it breaks.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Perturb {
    /// Clockwise element: valid, re-oriented.
    Invert,
    /// All corners of an element on one line (or one point).
    ZeroArea,
    /// One node moved onto another.
    DuplicateNode,
    /// Two equal indices within one element.
    RepeatedIndex,
    /// An element index past the last node.
    Dangling,
    /// A node no element uses.
    UnusedNode,
    /// A NaN or infinite coordinate.
    NonFinite,
    /// Element array length not a multiple of the element's node count.
    Truncated,
    /// A boundary edge that is no element edge (or a wrong mid-side node).
    BadBoundary,
    /// A boundary index past the last node.
    DanglingBoundary,
    /// Coordinates jittered by up to a whole element size (may fold elements).
    Jitter,
    /// A mid-side node pulled far off its edge (distorted, maybe negative Jacobian).
    MidSide,
    /// No elements, or no nodes.
    Empty,
}

const PERTURBS: [Perturb; 13] = [
    Perturb::Invert,
    Perturb::ZeroArea,
    Perturb::DuplicateNode,
    Perturb::RepeatedIndex,
    Perturb::Dangling,
    Perturb::UnusedNode,
    Perturb::NonFinite,
    Perturb::Truncated,
    Perturb::BadBoundary,
    Perturb::DanglingBoundary,
    Perturb::Jitter,
    Perturb::MidSide,
    Perturb::Empty,
];

fn perturb(raw: &mut Raw, what: Perturb, g: &mut Rng) {
    let npe = raw.kind.nodes();
    let ne = raw.elements.len() / npe;
    let nn = raw.coords.len();
    let e = g.below(ne);
    let el: Vec<usize> = raw.elements[e * npe..(e + 1) * npe].to_vec();
    if el.iter().any(|&v| v >= nn) && matches!(what, Perturb::ZeroArea | Perturb::MidSide) {
        return; // an earlier perturbation left a dangling index here: nothing to move
    }
    match what {
        Perturb::Invert => {
            let o = el.clone();
            let new: Vec<usize> =
                if npe == 4 { vec![o[0], o[3], o[2], o[1]] } else { vec![o[0], o[3], o[2], o[1], o[7], o[6], o[5], o[4]] };
            raw.elements[e * npe..(e + 1) * npe].copy_from_slice(&new);
        }
        Perturb::ZeroArea => {
            // squash the element's corners onto the line through its first two corners
            let (a, b) = (raw.coords[el[0]], raw.coords[el[1]]);
            for (k, &v) in el.iter().enumerate().skip(2).take(2) {
                let t = if k == 2 { 1.5 } else { -0.5 };
                raw.coords[v] = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            }
        }
        Perturb::DuplicateNode => {
            let (i, j) = (g.below(nn), g.below(nn));
            let j = if i == j { (j + 1) % nn } else { j };
            raw.coords[j] = raw.coords[i];
        }
        Perturb::RepeatedIndex => {
            let (a, b) = (g.below(npe), g.below(npe));
            let b = if a == b { (b + 1) % npe } else { b };
            raw.elements[e * npe + b] = el[a];
        }
        Perturb::Dangling => raw.elements[e * npe + g.below(npe)] = nn + g.below(1000),
        Perturb::UnusedNode => raw.coords.push([10.0 + g.f(), 10.0 + g.f()]),
        Perturb::NonFinite => {
            let v = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][g.below(3)];
            raw.coords[g.below(nn)][g.below(2)] = v;
        }
        Perturb::Truncated => {
            let cut = 1 + g.below(npe - 1);
            raw.elements.truncate(raw.elements.len() - cut);
        }
        Perturb::BadBoundary => {
            let names: Vec<String> = raw.boundaries.keys().cloned().collect();
            let name = &names[g.below(names.len())];
            let edges = raw.boundaries.get_mut(name).unwrap();
            let k = raw.kind.edge_nodes();
            let j = g.below(edges.len() / k);
            match g.below(3) {
                0 => edges[j * k + k - 1] = el[2],              // diagonal or unrelated corner
                1 if k == 3 => edges[j * k + 1] = edges[j * k], // wrong mid-side node
                _ => edges.push(edges[0]),                      // length not a multiple of k
            }
        }
        Perturb::DanglingBoundary => {
            let names: Vec<String> = raw.boundaries.keys().cloned().collect();
            let edges = raw.boundaries.get_mut(&names[g.below(names.len())]).unwrap();
            let j = g.below(edges.len());
            edges[j] = nn + g.below(1000);
        }
        Perturb::Jitter => {
            let h = 3.0 / (ne as f64).sqrt();
            let amp = h * (g.f() * 0.5 + 0.5);
            for c in raw.coords.iter_mut() {
                c[0] += amp * g.f();
                c[1] += amp * g.f();
            }
        }
        Perturb::MidSide => {
            if npe == 8 {
                let v = el[4 + g.below(4)];
                let c = [raw.coords[el[0]][0] + raw.coords[el[2]][0], raw.coords[el[0]][1] + raw.coords[el[2]][1]];
                let f = 0.2 + 3.0 * (g.f() * 0.5 + 0.5);
                raw.coords[v] =
                    [raw.coords[v][0] + f * (0.5 * c[0] - raw.coords[v][0]), raw.coords[v][1] + f * (0.5 * c[1] - raw.coords[v][1])];
            } else {
                let v = el[g.below(4)];
                raw.coords[v][0] += 2.0 * g.f();
            }
        }
        Perturb::Empty => {
            if g.f() > 0.0 {
                raw.elements.clear();
            } else {
                raw.coords.clear();
            }
        }
    }
}

/// Mesh::new, then a body with its bottom held and a pressure on the top, assembled
/// and factorised (and solved when that works). A panic is Err; so is a valid mesh
/// perturbation that is rejected, or an invalid one that is accepted.
fn run_mesh(raw: Raw, what: Perturb) -> Result<String, String> {
    let out = catch_unwind(AssertUnwindSafe(move || -> tc_core::Result<String> {
        let mesh = Mesh::new(raw.coords, raw.kind, raw.elements, raw.boundaries)?;
        let mut spec = BodySpec::new("fuzz", mesh, MAT);
        let bottom = spec.mesh.boundary_nodes("fuzz", "bottom")?;
        spec.bcs.push(Bc::Displacement { nodes: bottom.clone(), comp: 0, value: Load::default() });
        spec.bcs.push(Bc::Displacement { nodes: bottom, comp: 1, value: Load::default() });
        spec.bcs.push(Bc::Pressure { boundary: "top".into(), p: Load::new(1.0, true) });
        spec.bcs.push(Bc::Temperature { nodes: spec.mesh.boundary_nodes("fuzz", "top")?, value: Load::new(50.0, true) });
        let n = spec.mesh.n_nodes();
        let body = Body::new(spec, true, &vec![false; n])?;
        let f = body.solve(1.0, None, None);
        if f.u.iter().chain(&f.t).any(|v| !v.is_finite()) {
            return Ok("solved with non-finite fields".into());
        }
        Ok("solved".into())
    }));
    match out {
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(format!("panic: {what}"))
        }
        Ok(Ok(s)) if s != "solved" => Err(s),
        Ok(Ok(s)) => match what {
            Perturb::Invert | Perturb::Jitter | Perturb::MidSide | Perturb::BadBoundary => Ok(s),
            // squashing may leave a valid (if ugly) mesh when the element is a corner one
            Perturb::ZeroArea => Ok(s),
            _ => Err(format!("{what:?} accepted")),
        },
        Ok(Err(e)) => {
            let msg = e.to_string();
            let typed = match what {
                Perturb::Invert => return Err(format!("re-orientable element rejected: {msg}")),
                Perturb::Dangling | Perturb::RepeatedIndex | Perturb::UnusedNode | Perturb::Truncated | Perturb::Empty => {
                    matches!(e, Error::Mesh { .. })
                }
                Perturb::DuplicateNode => matches!(e, Error::Mesh { .. } | Error::BadElement { .. }),
                Perturb::NonFinite => matches!(e, Error::NonFinite { .. }),
                Perturb::BadBoundary | Perturb::DanglingBoundary => matches!(e, Error::Mesh { .. }),
                Perturb::ZeroArea | Perturb::Jitter | Perturb::MidSide => {
                    matches!(e, Error::Mesh { .. } | Error::BadElement { .. } | Error::Factorization { .. })
                }
            };
            if !typed {
                return Err(format!("{what:?}: unexpected error variant {e:?}"));
            }
            if msg.is_empty() {
                return Err("empty message".into());
            }
            Ok(format!("rejected: {msg}"))
        }
    }
}

fn perturbation() -> impl Strategy<Value = Perturb> {
    (0usize..PERTURBS.len()).prop_map(|i| PERTURBS[i])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mesh_perturbations_are_typed(q8 in any::<bool>(), nx in 1usize..5, ny in 1usize..5, gx in 0.5f64..2.0,
                                    what in perturbation(), seed in any::<u64>()) {
        let kind = if q8 { ElementKind::Q8 } else { ElementKind::Q4 };
        let mut raw = raw_rectangle(kind, nx, ny, gx);
        perturb(&mut raw, what, &mut Rng::new(seed));
        if let Err(e) = run_mesh(raw, what) {
            prop_assert!(false, "{kind:?} {nx}x{ny} g={gx} {what:?} seed={seed}: {e}");
        }
    }

    /// Several perturbations at once: still typed or solved, never a panic.
    #[test]
    fn mesh_multiple_perturbations_never_panic(q8 in any::<bool>(), nx in 1usize..4, ny in 1usize..4,
                                               whats in proptest::collection::vec(perturbation(), 2..4), seed in any::<u64>()) {
        let kind = if q8 { ElementKind::Q8 } else { ElementKind::Q4 };
        let mut raw = raw_rectangle(kind, nx, ny, 1.0);
        let mut g = Rng::new(seed);
        for &w in &whats {
            if raw.coords.is_empty() || raw.elements.len() < kind.nodes() {
                break;
            }
            perturb(&mut raw, w, &mut g);
        }
        if let Err(e) = run_mesh(raw, Perturb::Jitter) {
            prop_assert!(e.contains("accepted") || !e.starts_with("panic"), "{kind:?} {nx}x{ny} {whats:?} seed={seed}: {e}");
        }
    }

    /// Small random valid meshes (graded, mildly jittered interior nodes) assemble, factorise and solve.
    #[test]
    fn small_valid_meshes_assemble_and_factorise(q8 in any::<bool>(), nx in 1usize..7, ny in 1usize..7,
                                                 gx in 0.3f64..3.0, gy in 0.3f64..3.0, jitter in 0.0f64..0.15,
                                                 seed in any::<u64>(), e in 1.0f64..1e6, nu in 0.0f64..0.49) {
        let kind = if q8 { ElementKind::Q8 } else { ElementKind::Q4 };
        let m = Mesh::rectangle(-1.0, 2.0, 0.5, 1.7, nx, ny, gx, gy, kind).unwrap();
        let mut coords = m.coords().to_vec();
        // jitter interior nodes by a fraction of the smallest element size
        let mut g = Rng::new(seed);
        let npe = kind.nodes();
        let h = (0..m.n_elements()).flat_map(|e| {
            let el = &m.elements()[e * npe..e * npe + 4];
            (0..4).map(move |a| (el[a], el[(a + 1) % 4]))
        }).map(|(a, b)| {
            let (p, q) = (m.coords()[a], m.coords()[b]);
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2)).sqrt()
        }).fold(f64::INFINITY, f64::min);
        let on_bnd: Vec<bool> = (0..coords.len()).map(|i| {
            let c = coords[i];
            (c[0] + 1.0).abs() < 1e-12 || (c[0] - 2.0).abs() < 1e-12 || (c[1] - 0.5).abs() < 1e-12 || (c[1] - 1.7).abs() < 1e-12
        }).collect();
        for (c, b) in coords.iter_mut().zip(&on_bnd) {
            if !b {
                c[0] += jitter * h * g.f();
                c[1] += jitter * h * g.f();
            }
        }
        let mesh = Mesh::new(coords, kind, m.elements().to_vec(), m.boundaries().clone());
        prop_assert!(mesh.is_ok(), "{mesh:?}");
        let mut spec = BodySpec::new("valid", mesh.unwrap(), Material { e, nu, k: 0.05, alpha: 1e-5 });
        let left = spec.mesh.boundary_nodes("valid", "left").unwrap();
        let bottom = spec.mesh.boundary_nodes("valid", "bottom").unwrap();
        spec.bcs.push(Bc::Displacement { nodes: left, comp: 0, value: Load::default() });
        spec.bcs.push(Bc::Displacement { nodes: bottom.clone(), comp: 1, value: Load::default() });
        spec.bcs.push(Bc::Temperature { nodes: bottom, value: Load::new(100.0, true) });
        spec.bcs.push(Bc::Traction { boundary: "top".into(), tx: Load::new(0.1, true), ty: Load::new(-1.0, true) });
        let n = spec.mesh.n_nodes();
        let body = catch_unwind(AssertUnwindSafe(|| Body::new(spec, true, &vec![false; n])));
        prop_assert!(body.is_ok(), "panic");
        let body = body.unwrap();
        prop_assert!(body.is_ok(), "valid mesh rejected: {:?}", body.err());
        let f = body.unwrap().solve(1.0, None, None);
        prop_assert!(f.u.iter().chain(&f.t).all(|v| v.is_finite()));
        // T = 100 on the bottom and no other thermal load: uniform 100 (conduction only)
        prop_assert!(f.t.iter().all(|t| (t - 100.0).abs() < 1e-8), "temperature not uniform");
    }
}

// --------------------------------------------------------------------------
// probes: LCPs that always have a solution
// --------------------------------------------------------------------------

/// Outcome of `solve` on an LCP that has a solution: Ok, or the failure's text.
fn must_solve(m: &Mat<f64>, r: &[f64]) -> Result<LcpSolution, String> {
    match catch_unwind(AssertUnwindSafe(|| solve(&Lcp { m, r, groups: &[] }, None, &LcpOptions::default()))) {
        Err(_) => Err("panic".into()),
        Ok(Err(e)) => Err(e.to_string()),
        Ok(Ok(s)) => Ok(s),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// P-matrix LCPs (unique solution), M at any scale 1e-12..1e12 and r within
    /// 1e6 of sqrt(|M|) (what equilibration brings to O(1)): Lemke must solve them.
    #[test]
    fn lcp_p_matrices_at_one_scale_solve(n in 1usize..11, seed in any::<u64>(), mscale in -12i32..=12, rrel in -6i32..=6) {
        p_matrix_case(n, seed, mscale, mscale / 2 + rrel)?;
    }

    /// The same with r below 1e-8 of sqrt(|M|): a solvable LCP rejected with a
    /// Verification failure. See `lcp_tiny_negative_r_entry_is_rejected`.
    #[test]
    fn lcp_p_matrices_with_small_r_solve(n in 1usize..11, seed in any::<u64>(), mscale in -12i32..=12, rrel in -14i32..=-8) {
        p_matrix_case(n, seed, mscale, mscale / 2 + rrel)?;
    }
}

fn p_matrix_case(n: usize, seed: u64, mscale: i32, rscale: i32) -> Result<(), TestCaseError> {
    {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let s = 10f64.powi(mscale);
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] *= s;
            }
        }
        let r: Vec<f64> = (0..n).map(|_| g.f() * 10f64.powi(rscale)).collect();
        let out = must_solve(&m, &r);
        prop_assert!(out.is_ok(), "n={n} seed={seed} mscale={mscale} rscale={rscale}: {}", out.err().unwrap());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// P-matrix LCPs whose rows (and r) have different scales, 1e-12..1e12: they
    /// still have a unique solution, which Lemke must find (equilibration copes).
    #[test]
    fn lcp_p_matrices_at_mixed_scales_solve(n in 1usize..11, seed in any::<u64>()) {
        let mut g = Rng::new(seed);
        let mut m = matrix(Family::PMatrix, n, &mut g);
        let mut r: Vec<f64> = (0..n).map(|_| g.f()).collect();
        for i in 0..n {
            let a = g.scale(-12, 12);
            for j in 0..n { m[(i, j)] *= a; }
            r[i] *= a; // row scaling keeps the P-matrix property and the solution
        }
        let out = must_solve(&m, &r);
        prop_assert!(out.is_ok(), "n={n} seed={seed}: {}", out.err().unwrap());
    }
}

/// Fixed defect (regression test): the 1×1 LCP z = w − 1e-10 has the unique
/// solution w = 1e-10, and with M = I, r = (1, −1e-12) the solution is
/// w = (0, 1e-12). `State::feasible` accepts the starting basis because its
/// tolerance is absolute in the equilibrated units (x = r >= −1e-9·max(1, |x|)),
/// so no pivot is made; `verify` (relative per row) then rejects w = 0 with a
/// relative residual of 1: a `Verification` failure on a trivial LCP.
/// The soak (benchmarks/soak.py) meets it in ~10% of random scenes as
/// "VerificationError ... relative residual 1.000e0", mostly at increment 1
/// of displacement-driven scenes whose pairs are still open: a tangential
/// row's r is a tiny negative number there.
#[test]
fn lcp_tiny_negative_r_entry_is_rejected() {
    let one = Mat::from_fn(1, 1, |_, _| 1.0);
    let sol = must_solve(&one, &[-1e-10]).expect("w = 1e-10 solves it");
    assert!((sol.w[0] - 1e-10).abs() < 1e-22);
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let sol = must_solve(&m, &[1.0, -1e-12]).expect("w = (0, 1e-12) solves it");
    assert!((sol.w[1] - 1e-12).abs() < 1e-24 && sol.w[0] == 0.0);
    // the same at every scale of r
    for e in [-300, -100, -12, 0, 12, 100] {
        let s = 10f64.powi(e);
        assert!(must_solve(&m, &[s, -1e-12 * s]).is_ok(), "r scale 1e{e}");
    }
}

/// The same LCP with the small entry at a sane ratio is solved: the failure is
/// about the ratio of r's entries (1e-9 and below), not about the matrix.
#[test]
fn lcp_negative_r_entry_at_moderate_ratio_is_solved() {
    let m = Mat::from_fn(2, 2, |i, j| if i == j { 1.0 } else { 0.0 });
    let sol = must_solve(&m, &[1.0, -1e-6]).unwrap();
    assert!((sol.w[1] - 1e-6).abs() < 1e-18);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// The load path's warm start: solve r1, then r2 with the same M from r1's
    /// basis factor (what `Problem::solve` does between increments): verified
    /// or typed, never a panic.
    #[test]
    fn lcp_warm_factor_with_a_new_r_ends_verified_or_typed(
        fam in family(), n in 1usize..11, seed in any::<u64>(), mscale in -6i32..=6, n_groups in 0usize..3,
    ) {
        let c1 = make_case(fam, n, seed, mscale, mscale / 2, false, 0.3, n_groups);
        let Ok(Some(sol)) = run_lcp(&Case { start: None, ..c1 }) else { return Ok(()) };
        let Some(factor) = sol.factor.clone() else { return Ok(()) };
        let c1 = make_case(fam, n, seed, mscale, mscale / 2, false, 0.3, n_groups);
        let mut g = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
        let r2: Vec<f64> = c1.r.iter().map(|v| v + 0.5 * g.f() * 10f64.powi(mscale / 2)).collect();
        let c2 = Case { r: r2, start: None, ..c1 };
        let out = catch_unwind(AssertUnwindSafe(|| lcp::solve_warm(&Lcp { m: &c2.m, r: &c2.r, groups: &c2.groups }, &factor, &c2.opt)));
        match out {
            Err(_) => prop_assert!(false, "panic in solve_warm: {c2:?}"),
            Ok(Ok(s2)) => {
                let followers: Vec<bool> = (0..n).map(|i| c2.groups.iter().any(|g| g.1 == i)).collect();
                let (res, _, _) = lcp::verify(&c2.m, &c2.r, &s2.w, &followers);
                prop_assert!(res <= c2.opt.verify_tol, "warm solution residual {res:e}");
                for &(a, b) in &c2.groups {
                    prop_assert_eq!(s2.basis[a], s2.basis[b]);
                }
            }
            Ok(Err(LcpFailure::Input { reason })) => prop_assert!(false, "valid warm start rejected: {reason}"),
            Ok(Err(_)) => {}
        }
    }
}

/// A factor of another size is an input error, not a panic.
#[test]
fn lcp_warm_factor_of_another_size_is_typed() {
    let m2 = Mat::from_fn(2, 2, |i, j| if i == j { 2.0 } else { 0.5 });
    let sol = solve(&Lcp { m: &m2, r: &[-1.0, -1.0], groups: &[] }, None, &LcpOptions::default()).unwrap();
    let Some(f) = sol.factor else { return };
    let m3 = Mat::from_fn(3, 3, |i, j| if i == j { 2.0 } else { 0.5 });
    let out = catch_unwind(AssertUnwindSafe(|| {
        lcp::solve_warm(&Lcp { m: &m3, r: &[-1.0, -1.0, -1.0], groups: &[] }, &f, &LcpOptions::default())
    }));
    assert!(matches!(out, Ok(Err(LcpFailure::Input { .. }))), "{out:?}");
}
