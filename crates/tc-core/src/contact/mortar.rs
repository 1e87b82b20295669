//! Dual mortar stencils for non-matching meshes (docs/formulation.md §8):
//! segment-to-segment integration, small sliding, reference configuration
//! (Popp, Gee & Wall 2009, 2-D), with the dual basis of a partly covered slave
//! edge made biorthogonal on its covered part (Cichosz & Bischoff 2011; Popp
//! et al. 2013). Pure geometry and integration: nothing here touches the LCP.
//!
//! # The weighted gap
//!
//! Slave boundary Γ_s (body 1, shape functions N_j, nodes x_j), master
//! boundary Γ_m (shape functions N^m_l, nodes x_l), w = 1 (planar) or w = r = x
//! (axisymmetric). Ω ⊂ Γ_s is the part of the slave boundary whose normal line
//! meets Γ_m. For slave node j
//!
//! ```text
//!   g̃_j  = n_jᵀ ( Σ_l M_jl x_l − D_jj x_j )
//!   D_jj = ∫_{Γ_s∩Ω} N_j w ds,      M_jl = ∫_{Γ_s∩Ω} φ_j N^m_l(η(ξ)) w ds
//! ```
//!
//! φ_j is the dual basis of slave edge e: φ = A N with
//!
//! ```text
//!   A = D_e M_e⁻¹,   D_e = diag ∫_{e∩Ω} N w ds,   M_e = ∫_{e∩Ω} N Nᵀ w ds,
//!   so that ∫_{e∩Ω} φ_j N_k w ds = δ_jk ∫_{e∩Ω} N_k w ds             (biorthogonality)
//! ```
//!
//! for 2-node (linear) and 3-node (quadratic) edges alike. On a fully covered
//! edge e∩Ω = e and this is the usual dual basis (Q4: φ = (2N_1 − N_2, 2N_2 − N_1);
//! Q8: φ_corner = 3/2 N_corner − 1/4 N_mid + 1/2 N_other, φ_mid = −N_1 + 3/2 N_mid − N_3).
//! On a partly covered edge the basis is made biorthogonal on the covered part,
//! so that the two identities below hold at the ends of the contact zone too:
//!
//! * Σ_l M_jl = ∫ φ_j w ds = D_jj (the master shape functions sum to one):
//!   the weights sum to one, the forces P_j on slave node j and w_jl P_j on
//!   the master nodes balance, and the gap is invariant under translations;
//! * for f linear along a flat interface, Σ_l M_jl f(x_l) = ∫ φ_j f(x_s) w ds =
//!   D_jj f(x_j): constant pressures and linear fields are transmitted exactly
//!   (the contact patch test).
//!
//! On matching meshes N^m_l(η(ξ)) = N_l(ξ), so M_jl = δ_jl D_jj: node-to-node
//! is the exact special case. The stencil of node j is the normalised row:
//!
//! ```text
//!   w_jl = M_jl / D_jj  (Σ_l w_jl = 1),   g0_j = g̃_j / D_jj = n_j·Σ_l w_jl (x_l − x_j),   area_j = D_jj
//! ```
//!
//! area_j is in mm (per unit thickness), or ∫ N_j r ds in mm² per radian when
//! axisymmetric (2π·area_j is the ring's area), so P_j stays a force and
//! P_j / D_jj is the (lumped) pressure.
//!
//! # Normal, projection and clipping
//!
//! n_j is the slave's outward unit normal at node j: the normalised sum of the
//! outward unit normals at node j of the slave edges meeting there, each from
//! the edge's tangent dx/dξ (exact for curved quadratic edges, where chords
//! are not), or the given constant normal. Edge orientation is taken from the
//! element owning each edge (its counter-clockwise local edge order), so a
//! boundary's edges may run either way. Inside a slave edge the normal is
//! interpolated, n(ξ) = Σ_a N_a(ξ) n_a.
//!
//! * **Gauss points**: slave point x_s(ξ) is projected onto a master edge
//!   along n(ξ): solve (x_m(η) − x_s(ξ)) × n(ξ) = 0 for η (Newton; exact in one
//!   step for a 2-node master edge); the pointwise gap is (x_m − x_s)·n̂.
//! * **Clipping**: the ends of the overlap of a master edge within slave edge e
//!   are the slave points whose normal line passes through the master edge's
//!   end nodes: solve (x_l − x_s(ξ)) × n(ξ) = 0 for ξ (Newton on ξ, a
//!   polynomial of degree ≤ 4 for quadratic edges). This is the same ray map as
//!   at the Gauss points, so the clipped pieces are exactly where η(ξ) ∈ [−1, 1].
//!   Only roots inside [−1, 1] are used, so neither edge is ever extrapolated far
//!   (a coarse master against a fine slave, or the reverse, is safe).
//! * **Pieces**: slave edge e's parameter interval is cut at those points; each
//!   piece is integrated against the master edge met by the normal line at its
//!   midpoint, the nearest one (smallest |pointwise gap|) when several are (a
//!   curved or closed master). A piece that meets no master edge is uncovered.
//!   Pieces shorter than 1e-10 in ξ (round-off: a master end on a slave node)
//!   are not integrated.
//!
//! # Quadrature
//!
//! Gauss–Legendre with `quadrature` points per piece (default 5, exact to
//! degree 9). Each piece lies inside one slave and one master edge, so its
//! integrands are smooth. On a flat interface with straight, affinely
//! parametrised edges (mid nodes centred; constant normal) η(ξ) is affine and
//! the integrands are polynomials in ξ: L_i L_k w of degree 2p_s + 1 and
//! L_i N^m_l w of degree p_s + p_m + 1, ≤ 5 for quadratic edges in
//! axisymmetry (2p + 1), which three points integrate exactly. The default
//! five points are what the worst straight case needs: an off-centre slave mid
//! node makes x(ξ) and η(ξ) quadratic and |dx/dξ| linear, so L_i N^m_l r |dx/dξ|
//! has degree 2 + 4 + 2 + 1 = 9. An off-centre master mid node or a curved edge
//! makes η(ξ) irrational; there the quadrature is an approximation (on Q8 arcs
//! 3, 5 or 10 points give the same gaps to three digits: the arcs' geometry,
//! not the quadrature, limits them). The patch-test identities above hold to
//! round-off whatever the quadrature, because D_e, M_e and M_jl are integrated
//! with the same points (the biorthogonality is discrete) and Σ_l N^m_l x_l is
//! the master point itself.
//!
//! # Numerics
//!
//! M_e⁻¹ is never formed in the N basis (ill-conditioned when only a small
//! part of e is covered): with L the Lagrange basis of the covered interval
//! [a, b] ⊂ [−1, 1] (nodes at its ends and midpoint), N = T L and
//! M_e⁻¹ R = T⁻ᵀ (G⁻¹ R_L), G = ∫ L Lᵀ w ds, R_L = ∫ L N^mᵀ w ds, where
//! T⁻ᵀ_ai = L_i(t_a) is the local basis evaluated at slave node a — an
//! evaluation, not an inversion.
//!
//! # What is left out
//!
//! Large sliding (the stencils are computed once, in the reference
//! configuration), normals updated with the deformation, and nodes whose
//! support is covered less than `min_coverage` (their rows would extrapolate).

use std::collections::{BTreeMap, HashMap, HashSet};

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::fe::element::edge_shape;
use crate::fe::mesh::Mesh;

/// Largest number of Gauss points per piece accepted by [`MortarOptions::quadrature`].
pub const MAX_QUADRATURE: usize = 20;
/// Pieces of a slave edge shorter than this in ξ ∈ [−1, 1] are round-off slivers.
const SLIVER: f64 = 1e-10;
/// Tolerance on a parameter (ξ or η) falling inside [−1, 1].
const ON_EDGE: f64 = 1e-9;
/// Stencil weights at or below this magnitude are round-off and dropped.
const PRUNE: f64 = 1e-14;
/// Gauss points for arc lengths and tributary areas.
const ARC_POINTS: usize = 20;

/// Options of [`mortar_stencils`].
#[derive(Debug, Clone, PartialEq)]
pub struct MortarOptions {
    /// A constant normal (normalised here; must point out of the slave body).
    /// `None`: the slave's averaged outward nodal normals.
    pub normal: Option<[f64; 2]>,
    /// Weight w = r = x (axisymmetric, x the radial coordinate) instead of 1.
    pub axisymmetric: bool,
    /// Largest admissible |normal distance| between a slave point and its
    /// projection on the master (mm). `None`: max(5 % of the slave boundary's
    /// length, its longest edge).
    pub search_distance: Option<f64>,
    /// Gauss points per integration piece, 1..=[`MAX_QUADRATURE`] (default 5).
    pub quadrature: usize,
    /// Slave nodes whose support is covered less than this fraction (by
    /// length) are left out and reported in [`MortarStencils::partial`]
    /// (default 0.5). Below one half a partly covered node's row extrapolates
    /// the gap from the covered part, and for quadratic edges its covered
    /// ∫ N_j w ds may be negative.
    pub min_coverage: f64,
}

impl Default for MortarOptions {
    fn default() -> Self {
        MortarOptions { normal: None, axisymmetric: false, search_distance: None, quadrature: 5, min_coverage: 0.5 }
    }
}

/// One slave node's normalised mortar row: the pair "stencil".
#[derive(Debug, Clone, PartialEq)]
pub struct Stencil {
    /// Slave node j (weight 1).
    pub slave: usize,
    /// Master nodes l and their weights w_jl = M_jl / D_jj (sorted by node; Σ w_jl = 1).
    pub masters: Vec<(usize, f64)>,
    /// n_j, the slave's outward unit normal at the node (or the constant normal).
    pub normal: [f64; 2],
    /// Initial (weighted) gap g0_j = g̃_j / D_jj (mm).
    pub gap0: f64,
    /// Tributary "area" D_jj = ∫ N_j w ds over the covered support: mm per unit
    /// thickness (planar); mm² per radian (axisymmetric, w = r).
    pub area: f64,
    /// Fraction of node j's support (by length) that has a master, in (0, 1].
    pub coverage: f64,
}

/// The stencils of a pair set and what was left out.
#[derive(Debug, Clone, PartialEq)]
pub struct MortarStencils {
    /// Stencils of the covered slave nodes, in the order of the slave chain.
    pub stencils: Vec<Stencil>,
    /// Slave nodes whose support no master edge overlaps.
    pub uncovered: Vec<usize>,
    /// Slave nodes partly covered but left out, with their coverage: below
    /// `min_coverage`, or with a non-positive covered ∫ N_j w ds.
    pub partial: Vec<(usize, f64)>,
    /// The search distance used (mm).
    pub search_distance: f64,
    /// The largest |pointwise normal distance| met at a Gauss point (mm).
    pub max_distance: f64,
}

/// Gauss–Legendre points and weights on [−1, 1] with `n` points (exact to
/// degree 2n − 1), by Newton on P_n.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0); n];
    let legendre = |x: f64| {
        let (mut p0, mut p1) = (1.0, x);
        for k in 2..=n {
            let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
            p0 = p1;
            p1 = p2;
        }
        let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
        (p1, dp)
    };
    for i in 0..n.div_ceil(2) {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (p, dp) = legendre(x);
            let dx = p / dp;
            x -= dx;
            if dx.abs() <= 1e-16 {
                break;
            }
        }
        let (_, dp) = legendre(x);
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        out[i] = (-x, w);
        out[n - 1 - i] = (x, w);
    }
    if n % 2 == 1 {
        out[n / 2].0 = 0.0;
    }
    out
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn norm(a: [f64; 2]) -> f64 {
    a[0].hypot(a[1])
}
fn unit(a: [f64; 2]) -> [f64; 2] {
    let l = norm(a);
    [a[0] / l, a[1] / l]
}

/// A boundary edge in its stored node order `[start, (mid,) end]`.
#[derive(Debug, Clone)]
struct Edge {
    nodes: [usize; 3],
    k: usize,
    x: [[f64; 2]; 3],
    /// +1 when the outward normal is dx/dξ turned clockwise, (x_ξ_y, −x_ξ_x); −1 otherwise.
    out: f64,
}

impl Edge {
    fn xi_of(&self, a: usize) -> f64 {
        if self.k == 2 {
            [-1.0, 1.0][a]
        } else {
            [-1.0, 0.0, 1.0][a]
        }
    }
    fn first(&self) -> usize {
        self.nodes[0]
    }
    fn last(&self) -> usize {
        self.nodes[self.k - 1]
    }
    /// Position, dx/dξ and shape values at ξ.
    fn at(&self, xi: f64) -> ([f64; 2], [f64; 2], [f64; 3]) {
        let (n, dn) = edge_shape(self.k, xi);
        let (mut p, mut d) = ([0.0; 2], [0.0; 2]);
        for a in 0..self.k {
            for c in 0..2 {
                p[c] += n[a] * self.x[a][c];
                d[c] += dn[a] * self.x[a][c];
            }
        }
        (p, d, n)
    }
    /// Outward unit normal at ξ.
    fn normal(&self, xi: f64) -> [f64; 2] {
        let (_, d, _) = self.at(xi);
        unit([self.out * d[1], -self.out * d[0]])
    }
    /// Arc length between parameters a ≤ b.
    fn arc(&self, a: f64, b: f64, g: &[(f64, f64)]) -> f64 {
        let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
        g.iter().map(|&(t, w)| w * h * norm(self.at(c + h * t).1)).sum()
    }
    /// Bounding box [min, max] of the edge's curve: of its nodes and, for a
    /// quadratic edge, its Bézier control point 2x_mid − (x_start + x_end)/2
    /// (the curve lies in the control points' convex hull).
    fn bbox(&self) -> [[f64; 2]; 2] {
        let mut pts = vec![self.x[0], self.x[self.k - 1]];
        if self.k == 3 {
            pts.push([2.0 * self.x[1][0] - 0.5 * (self.x[0][0] + self.x[2][0]), 2.0 * self.x[1][1] - 0.5 * (self.x[0][1] + self.x[2][1])]);
        }
        let mut b = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        for p in pts {
            for c in 0..2 {
                b[0][c] = b[0][c].min(p[c]);
                b[1][c] = b[1][c].max(p[c]);
            }
        }
        b
    }
    fn nearest_node(&self, xi: f64) -> usize {
        (0..self.k).min_by(|&a, &b| (self.xi_of(a) - xi).abs().total_cmp(&(self.xi_of(b) - xi).abs())).map(|a| self.nodes[a]).unwrap()
    }
}

/// A boundary as one chain of edges (open, or closed into a loop): edges in
/// chain order, whether each runs along the chain, and the nodes in chain
/// order, from the end node named first in the edge list as
/// `Mesh::boundary_nodes` does (a loop: from its first edge's start).
struct Chain {
    edges: Vec<Edge>,
    forward: Vec<bool>,
    nodes: Vec<usize>,
}

fn edge_key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

/// The chain of a named boundary; `role` ("slave", "master", "mesh") and `set`
/// name it in errors; a slave's errors carry the node.
fn chain(mesh: &Mesh, role: &str, name: &str, set: &str) -> Result<Chain> {
    let flat = mesh.boundary(role, name)?;
    let kind = mesh.kind();
    let k = kind.edge_nodes();
    let slave = role == "slave";
    let err = |node: usize, reason: String| Error::Mortar {
        pair_set: set.to_string(),
        node: if slave { Some(node) } else { None },
        reason: format!("{role} boundary '{name}': {reason}"),
    };
    let ne = flat.len() / k;
    let mut keys: HashMap<(usize, usize), usize> = HashMap::with_capacity(ne);
    for (j, ed) in flat.chunks(k).enumerate() {
        if let Some(i) = keys.insert(edge_key(ed[0], ed[k - 1]), j) {
            return Err(err(ed[0], format!("edges {i} and {j} are the same edge {ed:?}")));
        }
    }
    let mut owners: Vec<Vec<(usize, usize)>> = vec![Vec::new(); ne];
    for e in 0..mesh.n_elements() {
        let el = mesh.element(e);
        for le in 0..4 {
            let loc = kind.local_edge(le);
            if let Some(&j) = keys.get(&edge_key(el[loc[0]], el[loc[k - 1]])) {
                owners[j].push((e, le));
            }
        }
    }
    let coords = mesh.coords();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &n in flat {
        for c in 0..2 {
            lo[c] = lo[c].min(coords[n][c]);
            hi[c] = hi[c].max(coords[n][c]);
        }
    }
    let scale = norm(sub(hi, lo)).max(f64::MIN_POSITIVE);
    let mut edges = Vec::with_capacity(ne);
    for (j, ed) in flat.chunks(k).enumerate() {
        let (el, le) = match owners[j].as_slice() {
            [o] => *o,
            [] => return Err(err(ed[0], format!("edge {j} {ed:?} belongs to no element"))),
            many => {
                return Err(err(
                    ed[0],
                    format!("edge {j} {ed:?} is shared by elements {} and {}: an interior edge, not a boundary", many[0].0, many[1].0),
                ))
            }
        };
        let loc = kind.local_edge(le);
        let out = if mesh.element(el)[loc[0]] == ed[0] { 1.0 } else { -1.0 };
        let mut e = Edge { nodes: [0; 3], k, x: [[0.0; 2]; 3], out };
        for a in 0..k {
            e.nodes[a] = ed[a];
            e.x[a] = coords[ed[a]];
        }
        let chord = sub(e.x[k - 1], e.x[0]);
        let l = norm(chord);
        if l <= 1e-12 * scale {
            return Err(err(ed[0], format!("edge {j} {ed:?} has zero length")));
        }
        for xi in [-1.0, 1.0] {
            if dot(e.at(xi).1, chord) <= 1e-12 * l * l {
                return Err(err(
                    ed[0],
                    format!(
                        "edge {j} {ed:?} folds back (dx/dξ reverses along it: its mid node lies outside the middle half of the edge, or it turns by 180° or more)"
                    ),
                ));
            }
        }
        edges.push(e);
    }
    let mut adj: HashMap<usize, Vec<usize>> = HashMap::new();
    for (j, e) in edges.iter().enumerate() {
        adj.entry(e.first()).or_default().push(j);
        adj.entry(e.last()).or_default().push(j);
    }
    for e in &edges {
        for end in [e.first(), e.last()] {
            let d = adj[&end].len();
            if d > 2 {
                return Err(err(end, format!("node {end} ends {d} of its edges: the boundary branches (it must be one chain of edges)")));
            }
        }
    }
    let ends: Vec<usize> = edges.iter().flat_map(|e| [e.first(), e.last()]).filter(|n| adj[n].len() == 1).collect();
    if !(ends.is_empty() || ends.len() == 2) {
        return Err(err(ends[0], format!("{} loose ends (nodes {ends:?}): the boundary is not one connected chain of edges", ends.len())));
    }
    let start = ends.first().copied().unwrap_or(edges[0].first());
    let mut used = vec![false; ne];
    let (mut order, mut forward, mut nodes) = (Vec::with_capacity(ne), Vec::with_capacity(ne), vec![start]);
    let mut cur = start;
    while let Some(&j) = adj[&cur].iter().find(|&&j| !used[j]) {
        used[j] = true;
        let e = &edges[j];
        let fwd = e.first() == cur;
        let seq: Vec<usize> = if fwd { e.nodes[1..k].to_vec() } else { e.nodes[..k - 1].iter().rev().copied().collect() };
        nodes.extend_from_slice(&seq);
        cur = *nodes.last().unwrap();
        order.push(j);
        forward.push(fwd);
    }
    if order.len() != ne {
        return Err(err(
            start,
            format!("only {} of its {ne} edges form a chain from node {start}: the boundary is not connected", order.len()),
        ));
    }
    if ends.is_empty() {
        nodes.pop(); // a closed chain returns to its start
    }
    let edges = order.iter().map(|&j| edges[j].clone()).collect();
    Ok(Chain { edges, forward, nodes })
}

/// ξ ∈ [−1, 1] of slave edge `e` whose normal line, along n(ξ) = Σ N_a(ξ) nn_a,
/// passes through `x`; `None` when there is no such root in the edge.
fn project_onto_slave(x: [f64; 2], e: &Edge, nn: &[[f64; 2]; 3]) -> Option<f64> {
    let c = sub(e.x[e.k - 1], e.x[0]);
    let mut xi = (2.0 * dot(sub(x, e.x[0]), c) / dot(c, c) - 1.0).clamp(-1.0, 1.0);
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        let (p, d, _) = e.at(xi);
        let (nsh, dnsh) = edge_shape(e.k, xi);
        let (mut nv, mut dnv) = ([0.0; 2], [0.0; 2]);
        for a in 0..e.k {
            for q in 0..2 {
                nv[q] += nsh[a] * nn[a][q];
                dnv[q] += dnsh[a] * nn[a][q];
            }
        }
        let r = sub(x, p);
        let f = cross(r, nv);
        let df = -cross(d, nv) + cross(r, dnv);
        if df == 0.0 || !df.is_finite() {
            return None;
        }
        let step = (f / df).clamp(-0.5, 0.5);
        xi -= step;
        last = step.abs();
        if last <= 1e-15 || xi.abs() > 3.0 {
            break;
        }
    }
    (last <= 1e-10 && xi.abs() <= 1.0 + ON_EDGE).then_some(xi.clamp(-1.0, 1.0))
}

/// η ∈ [−1, 1] where the line through `xs` along the unit normal `ns` meets
/// edge `e`, and the signed distance (x_m(η) − xs)·ns; `None` when it misses.
fn project_onto_master(xs: [f64; 2], ns: [f64; 2], e: &Edge) -> Option<(f64, f64)> {
    let c = sub(e.x[e.k - 1], e.x[0]);
    let den = cross(c, ns);
    if den.abs() <= 1e-12 * norm(c) {
        return None; // the edge runs along the normal
    }
    let mut eta = (2.0 * cross(sub(xs, e.x[0]), ns) / den - 1.0).clamp(-2.0, 2.0);
    let mut last = f64::INFINITY;
    for _ in 0..60 {
        let (p, d, _) = e.at(eta);
        let h = cross(sub(p, xs), ns);
        let dh = cross(d, ns);
        if dh == 0.0 || !dh.is_finite() {
            return None;
        }
        let step = (h / dh).clamp(-0.5, 0.5);
        eta -= step;
        last = step.abs();
        if last <= 1e-15 || eta.abs() > 3.0 {
            break;
        }
    }
    if last > 1e-10 || eta.abs() > 1.0 + ON_EDGE {
        return None;
    }
    let eta = eta.clamp(-1.0, 1.0);
    Some((eta, dot(sub(e.at(eta).0, xs), ns)))
}

/// The dual mortar stencils of the slave boundary `slave_boundary` of `slave`
/// against the master boundary `master_boundary` of `master` (module docs).
///
/// Errors ([`Error::Mortar`], naming both boundaries and the slave node when
/// there is one): invalid options; a boundary that is not one chain of edges
/// or has a degenerate edge; a slave point whose projection on the master lies
/// farther than the search distance; no slave node covered at all.
pub fn mortar_stencils(
    slave: &Mesh,
    slave_boundary: &str,
    master: &Mesh,
    master_boundary: &str,
    opt: &MortarOptions,
) -> Result<MortarStencils> {
    let set = format!("slave '{slave_boundary}' against master '{master_boundary}'");
    let err = |node: Option<usize>, reason: String| Error::Mortar { pair_set: set.clone(), node, reason };
    if opt.quadrature == 0 || opt.quadrature > MAX_QUADRATURE {
        return Err(err(None, format!("quadrature = {} (expected 1..={MAX_QUADRATURE} Gauss points)", opt.quadrature)));
    }
    if let Some(d) = opt.search_distance {
        if !(d.is_finite() && d > 0.0) {
            return Err(err(None, format!("search_distance = {d} (expected a positive length, mm)")));
        }
    }
    if !(0.0..=1.0).contains(&opt.min_coverage) {
        return Err(err(None, format!("min_coverage = {} (expected a fraction in [0, 1])", opt.min_coverage)));
    }
    let s = chain(slave, "slave", slave_boundary, &set)?;
    let m = chain(master, "master", master_boundary, &set)?;
    let garc = gauss_legendre(ARC_POINTS);
    let lengths: Vec<f64> = s.edges.iter().map(|e| e.arc(-1.0, 1.0, &garc)).collect();
    let total: f64 = lengths.iter().sum();

    // nodal normals
    let mut normals: HashMap<usize, [f64; 2]> = HashMap::new();
    match opt.normal {
        Some(n) => {
            let l = norm(n);
            if !(l.is_finite() && l > 0.0) {
                return Err(err(None, format!("normal = {n:?} (expected a finite non-zero vector)")));
            }
            let n = [n[0] / l, n[1] / l];
            let mean = s.edges.iter().zip(&lengths).fold([0.0; 2], |a, (e, &len)| {
                let ne = e.normal(0.0);
                [a[0] + len * ne[0], a[1] + len * ne[1]]
            });
            if dot(n, mean) <= 0.0 {
                let u = unit(mean);
                return Err(err(
                    None,
                    format!(
                        "the given normal ({:.4}, {:.4}) points into the slave body (its outward normal is about ({:.4}, {:.4}))",
                        n[0], n[1], u[0], u[1]
                    ),
                ));
            }
            for &v in &s.nodes {
                normals.insert(v, n);
            }
        }
        None => {
            for e in &s.edges {
                for a in 0..e.k {
                    let ne = e.normal(e.xi_of(a));
                    let acc = normals.entry(e.nodes[a]).or_insert([0.0; 2]);
                    acc[0] += ne[0];
                    acc[1] += ne[1];
                }
            }
            for (&v, n) in normals.iter_mut() {
                if norm(*n) <= 1e-8 {
                    return Err(err(
                        Some(v),
                        "the outward normals of the slave edges meeting here cancel (the boundary turns back on itself)".into(),
                    ));
                }
                *n = unit(*n);
            }
        }
    }

    let search = opt.search_distance.unwrap_or((0.05 * total).max(lengths.iter().fold(0.0, |a: f64, &b| a.max(b))));
    let far = |node: usize, xs: [f64; 2], d: f64| {
        err(
            Some(node),
            format!(
                "the point ({:.6}, {:.6}) near it projects onto the master at normal distance {:.6e} mm, beyond the search distance {:.6e} mm (check the boundaries and the normal, or raise search_distance)",
                xs[0],
                xs[1],
                d.abs(),
                search
            ),
        )
    };
    let gq = gauss_legendre(opt.quadrature);
    let pos: HashMap<usize, usize> = s.nodes.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let ns_ = s.nodes.len();
    let (mut dj, mut cov, mut supp) = (vec![0.0; ns_], vec![0.0; ns_], vec![0.0; ns_]);
    let mut mj: Vec<BTreeMap<usize, f64>> = vec![BTreeMap::new(); ns_];
    let mut max_distance = 0.0f64;
    let mboxes: Vec<[[f64; 2]; 2]> = m.edges.iter().map(Edge::bbox).collect();
    let xmax = s.nodes.iter().fold(0.0f64, |a, &v| a.max(slave.coords()[v][0].abs()));

    for (ie, e) in s.edges.iter().enumerate() {
        let k = e.k;
        let mut nn = [[0.0; 2]; 3];
        for a in 0..k {
            nn[a] = normals[&e.nodes[a]];
            supp[pos[&e.nodes[a]]] += lengths[ie];
        }
        let normal_at = |nsh: &[f64; 3]| unit((0..k).fold([0.0; 2], |acc, a| [acc[0] + nsh[a] * nn[a][0], acc[1] + nsh[a] * nn[a][1]]));
        // master edges that can be met within the search distance: their curve's
        // box meets the slave curve's box grown by the search distance
        let sb = e.bbox();
        let grow = search * (1.0 + 1e-9) + 1e-12 * total;
        let near: Vec<usize> = (0..m.edges.len())
            .filter(|&im| (0..2).all(|c| mboxes[im][0][c] <= sb[1][c] + grow && mboxes[im][1][c] >= sb[0][c] - grow))
            .collect();
        // cut the edge where the normal lines pass through their end nodes
        let mut seen = HashSet::new();
        let mut bp = vec![-1.0, 1.0];
        for &im in &near {
            for v in [m.edges[im].first(), m.edges[im].last()] {
                if seen.insert(v) {
                    bp.extend(project_onto_slave(master.coords()[v], e, &nn).filter(|xi| xi.abs() < 1.0));
                }
            }
        }
        bp.sort_by(f64::total_cmp);
        let nearest = |xs: [f64; 2], ns: [f64; 2], set: &mut dyn Iterator<Item = usize>| {
            set.filter_map(|im| project_onto_master(xs, ns, &m.edges[im]).map(|(_, d)| (im, d)))
                .min_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        };
        let mut pieces: Vec<(f64, f64, usize)> = Vec::new();
        for w in bp.windows(2) {
            let (a, b) = (w[0], w[1]);
            if b - a <= SLIVER {
                continue;
            }
            let xi = 0.5 * (a + b);
            let (xs, _, nsh) = e.at(xi);
            let ns = normal_at(&nsh);
            if let Some((im, _)) = nearest(xs, ns, &mut near.iter().copied()) {
                pieces.push((a, b, im));
            } else if let Some((_, d)) = nearest(xs, ns, &mut (0..m.edges.len())) {
                return Err(far(e.nearest_node(xi), xs, d));
            }
        }
        if pieces.is_empty() {
            continue;
        }
        // integrate in the Lagrange basis L of the covered interval [lo, hi]
        let (lo, hi) = (pieces[0].0, pieces[pieces.len() - 1].1);
        let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        let mut ds = [0.0; 3];
        let mut g = [[0.0; 3]; 3];
        let mut cols: Vec<usize> = Vec::new();
        let mut rl: Vec<[f64; 3]> = Vec::new();
        for &(a, b, im) in &pieces {
            let me = &m.edges[im];
            let (pc, ph) = (0.5 * (a + b), 0.5 * (b - a));
            for &(t, wq) in &gq {
                let xi = pc + ph * t;
                let (xs, d, nsh) = e.at(xi);
                let r = if opt.axisymmetric { xs[0] } else { 1.0 };
                if r < -1e-12 * xmax.max(total) {
                    return Err(err(
                        Some(e.nearest_node(xi)),
                        format!("axisymmetric, but slave edge {ie} reaches x = {:.6e} < 0 (x is the radius)", xs[0]),
                    ));
                }
                let ns = normal_at(&nsh);
                let Some((eta, dist)) = project_onto_master(xs, ns, me) else {
                    return Err(err(
                        Some(e.nearest_node(xi)),
                        format!("the normal line of the point ({:.6}, {:.6}) of slave edge {ie} misses the master edge it was clipped against (a master edge that turns along the normal?)", xs[0], xs[1]),
                    ));
                };
                if dist.abs() > search {
                    return Err(far(e.nearest_node(xi), xs, dist));
                }
                max_distance = max_distance.max(dist.abs());
                let dw = wq * ph * norm(d) * r;
                let (ls, _) = edge_shape(k, (xi - c) / h);
                let (nm, _) = edge_shape(me.k, eta);
                for i in 0..k {
                    ds[i] += nsh[i] * dw;
                    for j in 0..k {
                        g[i][j] += ls[i] * ls[j] * dw;
                    }
                }
                for (l, &node) in me.nodes[..me.k].iter().enumerate() {
                    let col = match cols.iter().position(|&v| v == node) {
                        Some(col) => col,
                        None => {
                            cols.push(node);
                            rl.push([0.0; 3]);
                            cols.len() - 1
                        }
                    };
                    for i in 0..k {
                        rl[col][i] += ls[i] * nm[l] * dw;
                    }
                }
            }
        }
        let tiles = lo <= -1.0 + SLIVER && hi >= 1.0 - SLIVER && pieces.windows(2).all(|p| p[1].0 - p[0].1 <= SLIVER);
        let covered = if tiles { lengths[ie] } else { pieces.iter().map(|&(a, b, _)| e.arc(a, b, &garc)).sum() };
        let gm = DMatrix::from_fn(k, k, |i, j| g[i][j]);
        let Some(chol) = gm.cholesky() else {
            return Err(err(
                Some(e.nodes[0]),
                format!("the covered part of slave edge {ie} {:?} has no weighted length (axisymmetric on the axis r = 0?)", &e.nodes[..k]),
            ));
        };
        let y = chol.solve(&DMatrix::from_fn(k, cols.len(), |i, col| rl[col][i]));
        for a in 0..k {
            let (la, _) = edge_shape(k, (e.xi_of(a) - c) / h);
            let j = pos[&e.nodes[a]];
            dj[j] += ds[a];
            cov[j] += covered;
            for (col, &v) in cols.iter().enumerate() {
                let x: f64 = (0..k).map(|i| la[i] * y[(i, col)]).sum();
                *mj[j].entry(v).or_insert(0.0) += ds[a] * x;
            }
        }
    }

    let mut out =
        MortarStencils { stencils: Vec::new(), uncovered: Vec::new(), partial: Vec::new(), search_distance: search, max_distance };
    let wscale = if opt.axisymmetric { xmax.max(f64::MIN_POSITIVE) } else { 1.0 };
    for (j, &v) in s.nodes.iter().enumerate() {
        if cov[j] <= 0.0 {
            out.uncovered.push(v);
            continue;
        }
        let coverage = (cov[j] / supp[j]).min(1.0);
        if coverage < opt.min_coverage - 1e-12 || dj[j] <= 1e-12 * supp[j] * wscale {
            out.partial.push((v, coverage));
            continue;
        }
        let n = normals[&v];
        let xj = slave.coords()[v];
        let masters: Vec<(usize, f64)> = mj[j].iter().map(|(&l, &mv)| (l, mv / dj[j])).filter(|&(_, w)| w.abs() > PRUNE).collect();
        let gap0 = masters.iter().map(|&(l, w)| w * dot(n, sub(master.coords()[l], xj))).sum();
        out.stencils.push(Stencil { slave: v, masters, normal: n, gap0, area: dj[j], coverage });
    }
    if out.stencils.is_empty() {
        return Err(err(
            None,
            format!(
                "no slave node has a master: the normal lines of {} of the {} slave nodes' supports meet no master edge{}",
                out.uncovered.len(),
                ns_,
                if out.partial.is_empty() {
                    String::new()
                } else {
                    format!(", {} are covered less than min_coverage = {}", out.partial.len(), opt.min_coverage)
                }
            ),
        ));
    }
    Ok(out)
}

/// ∫ N_j w ds over the edges of `boundary` for each of `nodes` (w = 1, or r = x
/// when `axisymmetric`): the tributary "areas" of node-to-node pairs, mm (or
/// mm² per radian). Q8: L/6 at a corner and 2L/3 at the mid node per edge.
pub fn tributary_areas(mesh: &Mesh, boundary: &str, nodes: &[usize], axisymmetric: bool) -> Result<Vec<f64>> {
    let flat = mesh.boundary("mesh", boundary)?;
    let k = mesh.kind().edge_nodes();
    let g = gauss_legendre(ARC_POINTS);
    let mut acc: HashMap<usize, f64> = HashMap::new();
    for ed in flat.chunks(k) {
        let mut e = Edge { nodes: [0; 3], k, x: [[0.0; 2]; 3], out: 1.0 };
        for (a, &v) in ed.iter().enumerate() {
            e.nodes[a] = v;
            e.x[a] = mesh.coords()[v];
        }
        for &(t, w) in &g {
            let (p, d, n) = e.at(t);
            let dw = w * norm(d) * if axisymmetric { p[0] } else { 1.0 };
            for a in 0..k {
                *acc.entry(ed[a]).or_insert(0.0) += n[a] * dw;
            }
        }
    }
    nodes
        .iter()
        .map(|v| {
            acc.get(v).copied().ok_or_else(|| Error::Input { what: format!("tributary_areas: node {v} is not on boundary '{boundary}'") })
        })
        .collect()
}

/// The position s (mm) of each of `nodes` along `boundary`, measured along the
/// curve from the chain's first node (the first node of `Mesh::boundary_nodes`;
/// for a closed boundary, the first edge's start). The boundary must be one
/// chain of edges.
pub fn arc_length(mesh: &Mesh, boundary: &str, nodes: &[usize]) -> Result<Vec<f64>> {
    let ch = chain(mesh, "mesh", boundary, &format!("arc length along '{boundary}'"))?;
    let g = gauss_legendre(ARC_POINTS);
    let mut s_of: HashMap<usize, f64> = HashMap::new();
    let mut s0 = 0.0;
    for (e, &fwd) in ch.edges.iter().zip(&ch.forward) {
        for a in 0..e.k {
            let xa = e.xi_of(a);
            let sa = s0 + if fwd { e.arc(-1.0, xa, &g) } else { e.arc(xa, 1.0, &g) };
            s_of.entry(e.nodes[a]).or_insert(sa);
        }
        s0 += e.arc(-1.0, 1.0, &g);
    }
    nodes
        .iter()
        .map(|v| s_of.get(v).copied().ok_or_else(|| Error::Input { what: format!("arc_length: node {v} is not on boundary '{boundary}'") }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fe::element::gauss_1d;

    #[test]
    fn gauss_legendre_matches_the_fixed_rules_and_integrates_monomials() {
        for n in 1..=4 {
            for (a, b) in gauss_legendre(n).iter().zip(gauss_1d(n)) {
                assert!((a.0 - b.0).abs() < 1e-15 && (a.1 - b.1).abs() < 1e-15, "n = {n}");
            }
        }
        for n in 1..=MAX_QUADRATURE {
            let g = gauss_legendre(n);
            for p in 0..2 * n {
                let q: f64 = g.iter().map(|&(x, w)| w * x.powi(p as i32)).sum();
                let exact = if p % 2 == 1 { 0.0 } else { 2.0 / (p as f64 + 1.0) };
                assert!((q - exact).abs() < 1e-14, "n = {n}, x^{p}: {q} vs {exact}");
            }
        }
    }
}
