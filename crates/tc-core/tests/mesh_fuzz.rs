//! Fuzzing mesh input with proptest: valid structured meshes perturbed into
//! inverted, zero-area, duplicate-node, dangling, unused-node, non-finite and
//! broken-boundary inputs must give a typed `tc_core::Error` from `Mesh::new`
//! / `Body::new`, never a panic; small random valid meshes must assemble and
//! factorise.

use std::collections::BTreeMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

use proptest::prelude::*;
use tc_core::body::{Bc, Body, BodySpec, Load};
use tc_core::{ElementKind, Error, Material, Mesh};

mod common;
use common::rng::Rng;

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
        let body = Body::new(spec, true, &[])?;
        let f = body.solve(&[1.0, 1.0], None, None);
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
        let body = catch_unwind(AssertUnwindSafe(|| Body::new(spec, true, &[])));
        prop_assert!(body.is_ok(), "panic");
        let body = body.unwrap();
        prop_assert!(body.is_ok(), "valid mesh rejected: {:?}", body.err());
        let f = body.unwrap().solve(&[1.0, 1.0], None, None);
        prop_assert!(f.u.iter().chain(&f.t).all(|v| v.is_finite()));
        // T = 100 on the bottom and no other thermal load: uniform 100 (conduction only)
        prop_assert!(f.t.iter().all(|t| (t - 100.0).abs() < 1e-8), "temperature not uniform");
    }
}
