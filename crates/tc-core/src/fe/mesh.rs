//! Meshes of 8-node serendipity (Q8) or 4-node bilinear (Q4) quadrilaterals,
//! with named boundaries made of element edges, and a structured rectangle mesher.

use std::collections::{BTreeMap, HashMap};

use crate::error::{check_finite, Error, Result};

/// Element family of a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ElementKind {
    /// 4-node bilinear quadrilateral, 2×2 Gauss.
    Q4,
    /// 8-node serendipity quadrilateral, 3×3 Gauss.
    Q8,
}

impl ElementKind {
    /// Nodes per element.
    pub fn nodes(self) -> usize {
        match self {
            ElementKind::Q4 => 4,
            ElementKind::Q8 => 8,
        }
    }
    /// Nodes per boundary edge (`[start, end]` or `[start, mid, end]`).
    pub fn edge_nodes(self) -> usize {
        match self {
            ElementKind::Q4 => 2,
            ElementKind::Q8 => 3,
        }
    }
    /// Default Gauss order per direction (full integration).
    pub fn default_gauss(self) -> usize {
        match self {
            ElementKind::Q4 => 2,
            ElementKind::Q8 => 3,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ElementKind::Q4 => "Q4",
            ElementKind::Q8 => "Q8",
        }
    }
    pub fn parse(s: &str) -> Result<Self> {
        match s.to_ascii_uppercase().as_str() {
            "Q4" => Ok(ElementKind::Q4),
            "Q8" => Ok(ElementKind::Q8),
            _ => Err(Error::Mesh { reason: format!("unknown element kind '{s}' (expected Q8 or Q4)") }),
        }
    }
    /// Local node indices of edge `e` (0..4) in `[start, (mid,) end]` order, counter-clockwise.
    pub fn local_edge(self, e: usize) -> &'static [usize] {
        const Q4: [[usize; 2]; 4] = [[0, 1], [1, 2], [2, 3], [3, 0]];
        const Q8: [[usize; 3]; 4] = [[0, 4, 1], [1, 5, 2], [2, 6, 3], [3, 7, 0]];
        match self {
            ElementKind::Q4 => &Q4[e],
            ElementKind::Q8 => &Q8[e],
        }
    }
}

/// A mesh: node coordinates, elements (flat, `kind.nodes()` per element,
/// corners counter-clockwise then mid-side nodes of edges 1-2, 2-3, 3-4, 4-1),
/// and named boundaries (flat edge lists, `kind.edge_nodes()` per edge).
#[derive(Debug, Clone)]
pub struct Mesh {
    coords: Vec<[f64; 2]>,
    kind: ElementKind,
    elements: Vec<usize>,
    boundaries: BTreeMap<String, Vec<usize>>,
}

impl Mesh {
    /// Builds and validates a mesh. Clockwise elements are re-oriented;
    /// out-of-range or repeated node indices, zero-area elements, unused nodes,
    /// coincident nodes and boundary edges that are no element edge are errors.
    pub fn new(
        coords: Vec<[f64; 2]>,
        kind: ElementKind,
        mut elements: Vec<usize>,
        boundaries: BTreeMap<String, Vec<usize>>,
    ) -> Result<Self> {
        let nn = coords.len();
        let npe = kind.nodes();
        for (i, c) in coords.iter().enumerate() {
            check_finite(&format!("mesh: coordinates of node {i}"), c)?;
        }
        if nn == 0 || elements.is_empty() {
            return Err(Error::Mesh { reason: "the mesh has no nodes or no elements".into() });
        }
        if elements.len() % npe != 0 {
            return Err(Error::Mesh {
                reason: format!("element array length {} is not a multiple of {npe} ({})", elements.len(), kind.name()),
            });
        }
        let ne = elements.len() / npe;
        let mut used = vec![false; nn];
        for e in 0..ne {
            let el = &mut elements[e * npe..(e + 1) * npe];
            for (a, &n) in el.iter().enumerate() {
                if n >= nn {
                    return Err(Error::Mesh { reason: format!("element {e}: node index {n} out of range (mesh has {nn} nodes)") });
                }
                if el[..a].contains(&n) {
                    return Err(Error::Mesh { reason: format!("element {e}: node {n} appears twice") });
                }
                used[n] = true;
            }
            let area = polygon_area(&coords, &el[..4]);
            let scale = bbox_diag(&coords, &el[..4]).powi(2);
            if area.abs() <= 1e-12 * scale {
                return Err(Error::Mesh { reason: format!("element {e}: zero area") });
            }
            if area < 0.0 {
                reorient(kind, el);
            }
        }
        if let Some(n) = used.iter().position(|u| !u) {
            return Err(Error::Mesh { reason: format!("node {n} belongs to no element") });
        }
        check_coincident(&coords)?;
        let mesh = Mesh { coords, kind, elements, boundaries: BTreeMap::new() };
        mesh.check_overlaps()?;
        let edge_map = mesh.edge_map();
        let mut checked = BTreeMap::new();
        for (name, edges) in boundaries {
            let k = kind.edge_nodes();
            if edges.len() % k != 0 || edges.is_empty() {
                return Err(Error::Mesh {
                    reason: format!("boundary '{name}': edge array length {} is not a positive multiple of {k}", edges.len()),
                });
            }
            for (j, ed) in edges.chunks(k).enumerate() {
                let key = edge_key(ed[0], ed[k - 1]);
                let ok = edge_map.get(&key).is_some_and(|&(el, le)| {
                    let loc = kind.local_edge(le);
                    let nodes = &mesh.elements[el * npe..(el + 1) * npe];
                    k == 2 || nodes[loc[1]] == ed[1]
                });
                if !ok {
                    return Err(Error::Mesh { reason: format!("boundary '{name}': edge {j} {ed:?} is not an element edge") });
                }
            }
            checked.insert(name, edges);
        }
        Ok(Mesh { boundaries: checked, ..mesh })
    }

    /// Structured mesh of the rectangle `[x0,x1]×[y0,y1]` with `nx × ny`
    /// elements. `gx`, `gy`: ratio of consecutive element sizes (geometric
    /// grading, 1 = uniform, > 1 grows along +x / +y). Boundaries: `bottom`,
    /// `right`, `top`, `left`, each ordered along +x or +y.
    #[allow(clippy::too_many_arguments)]
    pub fn rectangle(x0: f64, x1: f64, y0: f64, y1: f64, nx: usize, ny: usize, gx: f64, gy: f64, kind: ElementKind) -> Result<Self> {
        check_finite("rectangle", &[x0, x1, y0, y1, gx, gy])?;
        if nx == 0 || ny == 0 || x1 <= x0 || y1 <= y0 || gx <= 0.0 || gy <= 0.0 {
            return Err(Error::Mesh {
                reason: format!("rectangle: need x1 > x0, y1 > y0, nx, ny >= 1, grading > 0 (got x=[{x0},{x1}], y=[{y0},{y1}], nx={nx}, ny={ny}, grading=({gx},{gy}))"),
            });
        }
        let xs = graded(x0, x1, nx, gx);
        let ys = graded(y0, y1, ny, gy);
        let q8 = kind == ElementKind::Q8;
        let s = if q8 { 2 } else { 1 };
        let (gxn, gyn) = (s * nx + 1, s * ny + 1);
        // grid position -> coordinate; mid positions sit at element mid-points
        let pos = |v: &[f64], i: usize| if i % s == 0 { v[i / s] } else { 0.5 * (v[i / s] + v[i / s + 1]) };
        let mut id: Vec<Option<usize>> = vec![None; gxn * gyn];
        let mut coords = Vec::new();
        for j in 0..gyn {
            for i in 0..gxn {
                if q8 && i % 2 == 1 && j % 2 == 1 {
                    continue; // serendipity: no centre node
                }
                id[j * gxn + i] = Some(coords.len());
                coords.push([pos(&xs, i), pos(&ys, j)]);
            }
        }
        let g = |i: usize, j: usize| id[j * gxn + i].expect("a grid node");
        let mut elements = Vec::with_capacity(nx * ny * kind.nodes());
        for ej in 0..ny {
            for ei in 0..nx {
                let (i, j) = (s * ei, s * ej);
                elements.extend_from_slice(&[g(i, j), g(i + s, j), g(i + s, j + s), g(i, j + s)]);
                if q8 {
                    elements.extend_from_slice(&[g(i + 1, j), g(i + 2, j + 1), g(i + 1, j + 2), g(i, j + 1)]);
                }
            }
        }
        let line = |pts: Vec<usize>| -> Vec<usize> {
            // consecutive grid points -> edges [start, (mid,) end]
            let mut out = Vec::new();
            for w in pts.windows(s + 1).step_by(s) {
                out.extend_from_slice(w);
            }
            out
        };
        let mut b = BTreeMap::new();
        b.insert("bottom".to_string(), line((0..gxn).map(|i| g(i, 0)).collect()));
        b.insert("top".to_string(), line((0..gxn).map(|i| g(i, gyn - 1)).collect()));
        b.insert("left".to_string(), line((0..gyn).map(|j| g(0, j)).collect()));
        b.insert("right".to_string(), line((0..gyn).map(|j| g(gxn - 1, j)).collect()));
        Mesh::new(coords, kind, elements, b)
    }

    /// Bytes that [`Mesh::rectangle`] (with its validation) needs for `nx × ny`
    /// elements, estimated before anything is allocated.
    pub fn rectangle_bytes(nx: usize, ny: usize, kind: ElementKind) -> f64 {
        let s = if kind == ElementKind::Q8 { 2.0 } else { 1.0 };
        let grid = (s * nx as f64 + 1.0) * (s * ny as f64 + 1.0);
        let elements = nx as f64 * ny as f64;
        // grid ids; coordinates and validation copies per node; connectivity and
        // the edge map per element
        8.0 * grid + 40.0 * grid + elements * (8.0 * kind.nodes() as f64 + 4.0 * 48.0)
    }

    pub fn kind(&self) -> ElementKind {
        self.kind
    }
    pub fn n_nodes(&self) -> usize {
        self.coords.len()
    }
    pub fn n_elements(&self) -> usize {
        self.elements.len() / self.kind.nodes()
    }
    pub fn coords(&self) -> &[[f64; 2]] {
        &self.coords
    }
    /// Flat element connectivity, `kind.nodes()` per element.
    pub fn elements(&self) -> &[usize] {
        &self.elements
    }
    pub fn element(&self, e: usize) -> &[usize] {
        let n = self.kind.nodes();
        &self.elements[e * n..(e + 1) * n]
    }
    /// Named boundaries: flat edge lists.
    pub fn boundaries(&self) -> &BTreeMap<String, Vec<usize>> {
        &self.boundaries
    }
    pub fn boundary_names(&self) -> Vec<String> {
        self.boundaries.keys().cloned().collect()
    }
    /// Flat edge list of a boundary.
    pub fn boundary(&self, body: &str, name: &str) -> Result<&[usize]> {
        self.boundaries.get(name).map(|v| v.as_slice()).ok_or_else(|| Error::UnknownBoundary {
            body: body.to_string(),
            boundary: name.to_string(),
            known: self.boundary_names(),
        })
    }
    /// Unique nodes of a boundary, ordered along it when its edges form a chain.
    pub fn boundary_nodes(&self, body: &str, name: &str) -> Result<Vec<usize>> {
        let edges = self.boundary(body, name)?;
        Ok(chain_nodes(edges, self.kind.edge_nodes()))
    }
    /// Averaged outward unit normals at the nodes of `boundary_nodes`.
    pub fn boundary_normals(&self, body: &str, name: &str) -> Result<Vec<[f64; 2]>> {
        let edges = self.boundary(body, name)?;
        let nodes = chain_nodes(edges, self.kind.edge_nodes());
        let map = self.edge_map();
        let k = self.kind.edge_nodes();
        let mut acc: HashMap<usize, [f64; 2]> = HashMap::new();
        for ed in edges.chunks(k) {
            let (a, b) = (self.coords[ed[0]], self.coords[ed[k - 1]]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt();
            let mut n = [dy / len, -dx / len];
            if let Some(&(el, _)) = map.get(&edge_key(ed[0], ed[k - 1])) {
                let c = centroid(&self.coords, &self.element(el)[..4]);
                if (c[0] - a[0]) * n[0] + (c[1] - a[1]) * n[1] > 0.0 {
                    n = [-n[0], -n[1]];
                }
            }
            for &v in ed {
                let e = acc.entry(v).or_insert([0.0, 0.0]);
                e[0] += n[0];
                e[1] += n[1];
            }
        }
        Ok(nodes
            .iter()
            .map(|v| {
                let n = acc[v];
                let l = (n[0] * n[0] + n[1] * n[1]).sqrt();
                [n[0] / l, n[1] / l]
            })
            .collect())
    }

    /// Duplicate elements (the same nodes), edges shared by more than two
    /// elements, and elements whose areas sum to more than the region their
    /// outline bounds: each is an overlap, an error naming the elements.
    fn check_overlaps(&self) -> Result<()> {
        let ne = self.n_elements();
        let mut seen: HashMap<Vec<usize>, usize> = HashMap::with_capacity(ne);
        for e in 0..ne {
            let mut key = self.element(e).to_vec();
            key.sort_unstable();
            if let Some(&f) = seen.get(&key) {
                return Err(Error::Mesh { reason: format!("elements {f} and {e} have the same nodes (an element listed twice)") });
            }
            seen.insert(key, e);
        }
        let mut users: HashMap<(usize, usize), Vec<usize>> = HashMap::with_capacity(4 * ne);
        for e in 0..ne {
            let el = self.element(e);
            for le in 0..4 {
                let loc = self.kind.local_edge(le);
                users.entry(edge_key(el[loc[0]], el[*loc.last().expect("an edge has nodes")])).or_default().push(e);
            }
        }
        if let Some((k, v)) = users.iter().find(|(_, v)| v.len() > 2) {
            return Err(Error::Mesh {
                reason: format!("elements {v:?} share the edge of nodes {} and {}: overlapping elements", k.0, k.1),
            });
        }
        // elements that share no node but whose corner polygons cross: candidates
        // by their bounding boxes, then a segment/point test
        let corners = |e: usize| -> [[f64; 2]; 4] {
            let el = self.element(e);
            std::array::from_fn(|a| self.coords[el[a]])
        };
        let bbox = |q: &[[f64; 2]; 4]| {
            let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for p in q {
                for d in 0..2 {
                    lo[d] = lo[d].min(p[d]);
                    hi[d] = hi[d].max(p[d]);
                }
            }
            (lo, hi)
        };
        let boxes: Vec<([f64; 2], [f64; 2])> = (0..ne).map(|e| bbox(&corners(e))).collect();
        // a uniform grid of cells the size of a typical element: each element
        // goes into the cells its box touches, and only elements sharing a cell
        // are compared (O(n) for a mesh, whatever its shape)
        let mut sizes: Vec<f64> = boxes.iter().map(|(lo, hi)| (hi[0] - lo[0]).max(hi[1] - lo[1])).collect();
        let mid = sizes.len() / 2;
        let h = *sizes.select_nth_unstable_by(mid, f64::total_cmp).1;
        let (glo, ghi) = boxes.iter().fold(([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]), |(l, u), (lo, hi)| {
            ([l[0].min(lo[0]), l[1].min(lo[1])], [u[0].max(hi[0]), u[1].max(hi[1])])
        });
        let h = h.max(1e-12 * ((ghi[0] - glo[0]) + (ghi[1] - glo[1]))).max(f64::MIN_POSITIVE);
        let cell = |x: f64, d: usize| (((x - glo[d]) / h).floor().max(0.0) as u64).min(1 << 20);
        let mut grid: Vec<((u64, u64), usize)> = Vec::with_capacity(4 * ne);
        for (e, (lo, hi)) in boxes.iter().enumerate() {
            let (i0, i1, j0, j1) = (cell(lo[0], 0), cell(hi[0], 0), cell(lo[1], 1), cell(hi[1], 1));
            // an element spanning very many cells (a badly graded mesh) goes in its border cells
            let many = (i1 - i0 + 1) * (j1 - j0 + 1) > 64;
            for i in i0..=i1 {
                for j in j0..=j1 {
                    if !many || i == i0 || i == i1 || j == j0 || j == j1 {
                        grid.push(((i, j), e));
                    }
                }
            }
        }
        grid.sort_unstable();
        let groups = grid.chunk_by(|a, b| a.0 == b.0).map(|g| g.iter().map(|x| x.1).collect::<Vec<_>>());
        for members in groups {
            for (k, &e) in members.iter().enumerate() {
                let (lo, hi) = boxes[e];
                let tol = 1e-9 * ((hi[0] - lo[0]) + (hi[1] - lo[1]));
                for &f in &members[k + 1..] {
                    let (lo2, hi2) = boxes[f];
                    if lo2[0] >= hi[0] - tol || hi2[0] <= lo[0] + tol || lo2[1] >= hi[1] - tol || hi2[1] <= lo[1] + tol {
                        continue;
                    }
                    let (ea, fa) = (self.element(e), self.element(f));
                    if ea.iter().any(|v| fa.contains(v)) {
                        continue;
                    }
                    if quads_overlap(&corners(e), &corners(f)) {
                        return Err(Error::Mesh { reason: format!("elements {} and {} overlap", e.min(f), e.max(f)) });
                    }
                }
            }
        }
        Ok(())
    }

    /// The outward unit normal of the mesh's outline at each node (the mean of
    /// the outline edges meeting there); `None` for interior nodes.
    pub fn outline_normals(&self) -> Vec<Option<[f64; 2]>> {
        let mut count: HashMap<(usize, usize), usize> = HashMap::with_capacity(4 * self.n_elements());
        for e in 0..self.n_elements() {
            let el = self.element(e);
            for le in 0..4 {
                let loc = self.kind.local_edge(le);
                *count.entry(edge_key(el[loc[0]], el[*loc.last().expect("an edge has nodes")])).or_default() += 1;
            }
        }
        let mut acc: Vec<Option<[f64; 2]>> = vec![None; self.n_nodes()];
        for e in 0..self.n_elements() {
            let el = self.element(e);
            for le in 0..4 {
                let loc = self.kind.local_edge(le);
                let (a, b) = (el[loc[0]], el[*loc.last().expect("an edge has nodes")]);
                if count[&edge_key(a, b)] != 1 {
                    continue;
                }
                // counter-clockwise elements: the outward normal of edge a→b is (dy, −dx)
                let (p, q) = (self.coords[a], self.coords[b]);
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let l = (dx * dx + dy * dy).sqrt();
                for &v in loc {
                    let n = acc[el[v]].get_or_insert([0.0, 0.0]);
                    n[0] += dy / l;
                    n[1] -= dx / l;
                }
            }
        }
        acc.into_iter()
            .map(|n| {
                n.map(|n| {
                    let l = (n[0] * n[0] + n[1] * n[1]).sqrt().max(f64::MIN_POSITIVE);
                    [n[0] / l, n[1] / l]
                })
            })
            .collect()
    }

    /// Map from an edge's corner pair to (element, local edge).
    fn edge_map(&self) -> HashMap<(usize, usize), (usize, usize)> {
        let mut m = HashMap::with_capacity(4 * self.n_elements());
        for e in 0..self.n_elements() {
            let el = self.element(e);
            for le in 0..4 {
                let loc = self.kind.local_edge(le);
                m.insert(edge_key(el[loc[0]], el[*loc.last().unwrap()]), (e, le));
            }
        }
        m
    }
}

/// Whether two counter-clockwise quadrilaterals share interior points: an
/// edge of one properly crosses an edge of the other, or a corner, edge
/// midpoint or centroid of one lies strictly inside the other (touching along
/// edges or at corners is not overlap; the inside test is exact for convex
/// corner polygons, which every element with a positive Jacobian has).
fn quads_overlap(a: &[[f64; 2]; 4], b: &[[f64; 2]; 4]) -> bool {
    let cross = |o: [f64; 2], p: [f64; 2], q: [f64; 2]| (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0]);
    let scale = a.iter().chain(b.iter()).fold(0.0f64, |m, p| m.max(p[0].abs()).max(p[1].abs())).max(f64::MIN_POSITIVE);
    let eps = 1e-12 * scale * scale;
    for i in 0..4 {
        let (p1, p2) = (a[i], a[(i + 1) % 4]);
        for j in 0..4 {
            let (q1, q2) = (b[j], b[(j + 1) % 4]);
            let (d1, d2) = (cross(q1, q2, p1), cross(q1, q2, p2));
            let (d3, d4) = (cross(p1, p2, q1), cross(p1, p2, q2));
            if ((d1 > eps && d2 < -eps) || (d1 < -eps && d2 > eps)) && ((d3 > eps && d4 < -eps) || (d3 < -eps && d4 > eps)) {
                return true;
            }
        }
    }
    let inside = |p: [f64; 2], q: &[[f64; 2]; 4]| (0..4).all(|i| cross(q[i], q[(i + 1) % 4], p) > eps);
    // corners, edge midpoints and the centroid: elements aligned on common
    // lines overlap without any proper crossing
    let probes = |q: &[[f64; 2]; 4]| {
        let mut v: Vec<[f64; 2]> = q.to_vec();
        v.extend((0..4).map(|i| [0.5 * (q[i][0] + q[(i + 1) % 4][0]), 0.5 * (q[i][1] + q[(i + 1) % 4][1])]));
        v.push([q.iter().map(|p| p[0]).sum::<f64>() / 4.0, q.iter().map(|p| p[1]).sum::<f64>() / 4.0]);
        v
    };
    probes(a).into_iter().any(|p| inside(p, b)) || probes(b).into_iter().any(|p| inside(p, a))
}

fn edge_key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

fn graded(a: f64, b: f64, n: usize, r: f64) -> Vec<f64> {
    let w: Vec<f64> = (0..n).map(|i| r.powi(i as i32)).collect();
    let tot: f64 = w.iter().sum();
    let mut v = vec![a];
    let mut acc = 0.0;
    for wi in &w {
        acc += wi;
        v.push(a + (b - a) * acc / tot);
    }
    v[n] = b;
    v
}

fn polygon_area(c: &[[f64; 2]], n: &[usize]) -> f64 {
    let mut a = 0.0;
    for i in 0..n.len() {
        let (p, q) = (c[n[i]], c[n[(i + 1) % n.len()]]);
        a += p[0] * q[1] - q[0] * p[1];
    }
    0.5 * a
}

fn centroid(c: &[[f64; 2]], n: &[usize]) -> [f64; 2] {
    let k = n.len() as f64;
    let s = n.iter().fold([0.0, 0.0], |s, &i| [s[0] + c[i][0], s[1] + c[i][1]]);
    [s[0] / k, s[1] / k]
}

fn bbox_diag(c: &[[f64; 2]], n: &[usize]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for &i in n {
        for d in 0..2 {
            lo[d] = lo[d].min(c[i][d]);
            hi[d] = hi[d].max(c[i][d]);
        }
    }
    ((hi[0] - lo[0]).powi(2) + (hi[1] - lo[1]).powi(2)).sqrt()
}

/// Reverses a clockwise element in place, keeping mid-side nodes on their edges.
fn reorient(kind: ElementKind, el: &mut [usize]) {
    let o = el.to_vec();
    match kind {
        ElementKind::Q4 => el.copy_from_slice(&[o[0], o[3], o[2], o[1]]),
        ElementKind::Q8 => el.copy_from_slice(&[o[0], o[3], o[2], o[1], o[7], o[6], o[5], o[4]]),
    }
}

fn check_coincident(c: &[[f64; 2]]) -> Result<()> {
    let all: Vec<usize> = (0..c.len()).collect();
    let tol = 1e-10 * bbox_diag(c, &all).max(f64::MIN_POSITIVE);
    // columns of width tol, each sorted by y: two nodes within tol of each other
    // are in one column or in neighbouring ones, and close in y there
    let col = |i: usize| (c[i][0] / tol).floor() as i64;
    let mut idx = all;
    idx.sort_unstable_by(|&a, &b| col(a).cmp(&col(b)).then(c[a][1].total_cmp(&c[b][1])));
    let mut starts = vec![0usize];
    for k in 1..idx.len() {
        if col(idx[k]) != col(idx[k - 1]) {
            starts.push(k);
        }
    }
    starts.push(idx.len());
    let clash = |i: usize, j: usize| (c[j][0] - c[i][0]).abs() <= tol && (c[j][1] - c[i][1]).abs() <= tol;
    let report =
        |i: usize, j: usize| Error::Mesh { reason: format!("nodes {} and {} coincide at ({}, {})", i.min(j), i.max(j), c[i][0], c[i][1]) };
    for b in 0..starts.len() - 1 {
        let this = &idx[starts[b]..starts[b + 1]];
        let next =
            if b + 2 < starts.len() && col(idx[starts[b + 1]]) == col(this[0]) + 1 { &idx[starts[b + 1]..starts[b + 2]] } else { &[][..] };
        for (k, &i) in this.iter().enumerate() {
            // the following ones in this column, while close in y
            for &j in &this[k + 1..] {
                if c[j][1] - c[i][1] > tol {
                    break;
                }
                if clash(i, j) {
                    return Err(report(i, j));
                }
            }
            // the next column, from y − tol on
            let from = next.partition_point(|&j| c[j][1] < c[i][1] - tol);
            for &j in &next[from..] {
                if c[j][1] - c[i][1] > tol {
                    break;
                }
                if clash(i, j) {
                    return Err(report(i, j));
                }
            }
        }
    }
    Ok(())
}

/// Unique nodes of an edge list, walked as a chain from an end when possible.
fn chain_nodes(edges: &[usize], k: usize) -> Vec<usize> {
    let ne = edges.len() / k;
    let mut deg: HashMap<usize, usize> = HashMap::new();
    let mut adj: HashMap<usize, Vec<usize>> = HashMap::new();
    for (j, ed) in edges.chunks(k).enumerate() {
        for end in [ed[0], ed[k - 1]] {
            *deg.entry(end).or_default() += 1;
            adj.entry(end).or_default().push(j);
        }
    }
    let appearance = || {
        let mut seen = std::collections::HashSet::new();
        edges.iter().copied().filter(|n| seen.insert(*n)).collect::<Vec<_>>()
    };
    let ends: Vec<usize> = edges.chunks(k).flat_map(|ed| [ed[0], ed[k - 1]]).filter(|n| deg[n] == 1).collect();
    if ends.len() != 2 || deg.values().any(|&d| d > 2) {
        return appearance();
    }
    let mut start = ends[0];
    if edges[0] == ends[1] || edges[k - 1] == ends[1] {
        // keep the user's direction when the first edge touches an end
        if edges[0] == ends[1] {
            start = ends[1];
        }
    } else if edges[0] == ends[0] || edges[k - 1] == ends[0] {
        start = ends[0];
    }
    let mut out = vec![start];
    let mut used = vec![false; ne];
    let mut cur = start;
    for _ in 0..ne {
        let Some(&j) = adj[&cur].iter().find(|&&j| !used[j]) else { break };
        used[j] = true;
        let ed = &edges[j * k..(j + 1) * k];
        let forward = ed[0] == cur;
        let seq: Vec<usize> = if forward { ed[1..].to_vec() } else { ed[..k - 1].iter().rev().copied().collect() };
        out.extend(seq.iter().copied());
        cur = *out.last().unwrap();
    }
    if out.len() != ne * (k - 1) + 1 {
        return appearance();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example1_mesh_has_56_elements_199_nodes_17_top_nodes() {
        let m = Mesh::rectangle(0.0, 10.0, 0.0, 10.0, 8, 7, 1.0, 1.0, ElementKind::Q8).unwrap();
        assert_eq!(m.n_elements(), 56);
        assert_eq!(m.n_nodes(), 199);
        let top = m.boundary_nodes("b", "top").unwrap();
        assert_eq!(top.len(), 17);
        let xs: Vec<f64> = top.iter().map(|&n| m.coords()[n][0]).collect();
        assert!(xs.windows(2).all(|w| w[1] > w[0]));
        let n = m.boundary_normals("b", "top").unwrap();
        assert!(n.iter().all(|v| (v[1] - 1.0).abs() < 1e-14));
    }

    #[test]
    fn example2_meshes() {
        let b1 = Mesh::rectangle(0.0, 10.0, 0.05, 15.05, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
        let b2 = Mesh::rectangle(0.0, 15.0, -25.0, 0.0, 15, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
        assert_eq!((b1.n_elements(), b1.n_nodes()), (50, 181));
        assert_eq!((b2.n_elements(), b2.n_nodes()), (75, 266));
        assert_eq!(b1.boundary_nodes("1", "bottom").unwrap().len(), 21);
        assert_eq!(b2.boundary_nodes("2", "top").unwrap().len(), 31);
    }

    #[test]
    fn grading_and_q4() {
        let m = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 4, 2, 2.0, 1.0, ElementKind::Q4).unwrap();
        assert_eq!(m.n_nodes(), 15);
        let b = m.boundary_nodes("b", "bottom").unwrap();
        let xs: Vec<f64> = b.iter().map(|&n| m.coords()[n][0]).collect();
        assert!((xs[1] - 1.0 / 15.0).abs() < 1e-14 && (xs[4] - 1.0).abs() < 1e-14);
    }

    #[test]
    fn bad_meshes_are_rejected() {
        let c = vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let ok = Mesh::new(c.clone(), ElementKind::Q4, vec![0, 3, 2, 1], BTreeMap::new()).unwrap();
        assert_eq!(ok.element(0), &[0, 1, 2, 3]); // re-oriented counter-clockwise
        assert!(Mesh::new(c.clone(), ElementKind::Q4, vec![0, 1, 2, 7], BTreeMap::new()).is_err());
        assert!(Mesh::new(c.clone(), ElementKind::Q4, vec![0, 1, 1, 3], BTreeMap::new()).is_err());
        let flat = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]];
        assert!(Mesh::new(flat, ElementKind::Q4, vec![0, 1, 2, 3], BTreeMap::new()).is_err());
        let mut c5 = c.clone();
        c5.push([5.0, 5.0]);
        assert!(Mesh::new(c5, ElementKind::Q4, vec![0, 1, 2, 3], BTreeMap::new()).is_err());
        let mut dup = c.clone();
        dup.push([1.0, 1.0]);
        let e = Mesh::new(dup, ElementKind::Q4, vec![0, 1, 2, 3, 1, 4, 2, 0], BTreeMap::new());
        assert!(e.is_err());
        let mut b = BTreeMap::new();
        b.insert("diag".to_string(), vec![0, 2]);
        assert!(Mesh::new(c, ElementKind::Q4, vec![0, 1, 2, 3], b).is_err());
    }
}
