//! Dual mortar stencils (contact::mortar, docs/formulation.md §8): the
//! node-to-node special case on matching meshes, the patch-test identities on
//! non-matching and distorted flat interfaces, partial coverage, concentric
//! arcs, the axisymmetric weight, arc lengths, and the errors.

mod common;

use std::collections::BTreeMap;

use common::rng::Rng;
use tc_core::contact::mortar::{arc_length, mortar_stencils, tributary_areas, MortarOptions, MortarStencils, Stencil};
use tc_core::{ElementKind, Error, Mesh};

const KINDS: [ElementKind; 2] = [ElementKind::Q8, ElementKind::Q4];

/// One row of elements between y0 and y1 with the given x breaks; `mid` moves
/// the mid nodes of the bottom and top lines along them (fraction of the edge
/// from its start, 0.5 = centred; Q8 only). Boundaries `bottom`, `top` along
/// +x, and `u` (bottom, right side, top).
fn strip(xs: &[f64], y0: f64, y1: f64, kind: ElementKind, mid: &dyn Fn(usize) -> f64) -> Mesh {
    let ne = xs.len() - 1;
    let q8 = kind == ElementKind::Q8;
    let mut c = Vec::new();
    let (mut bot, mut top) = (Vec::new(), Vec::new());
    for &x in xs {
        bot.push(c.len());
        c.push([x, y0]);
        top.push(c.len());
        c.push([x, y1]);
    }
    let (mut mb, mut mt, mut mv) = (Vec::new(), Vec::new(), Vec::new());
    if q8 {
        for i in 0..ne {
            let f = mid(i);
            let x = xs[i] + f * (xs[i + 1] - xs[i]);
            mb.push(c.len());
            c.push([x, y0]);
            mt.push(c.len());
            c.push([x, y1]);
        }
        for &x in xs {
            mv.push(c.len());
            c.push([x, 0.5 * (y0 + y1)]);
        }
    }
    let mut el = Vec::new();
    let (mut b, mut t) = (Vec::new(), Vec::new());
    for i in 0..ne {
        el.extend_from_slice(&[bot[i], bot[i + 1], top[i + 1], top[i]]);
        if q8 {
            el.extend_from_slice(&[mb[i], mv[i + 1], mt[i], mv[i]]);
            b.extend_from_slice(&[bot[i], mb[i], bot[i + 1]]);
            t.extend_from_slice(&[top[i], mt[i], top[i + 1]]);
        } else {
            b.extend_from_slice(&[bot[i], bot[i + 1]]);
            t.extend_from_slice(&[top[i], top[i + 1]]);
        }
    }
    let mut bd = BTreeMap::new();
    // a U: the bottom, the right side and the top (a chain of mixed orientation)
    let mut u = b.clone();
    u.extend_from_slice(&if q8 { vec![bot[ne], mv[ne], top[ne]] } else { vec![bot[ne], top[ne]] });
    u.extend_from_slice(&t);
    bd.insert("u".to_string(), u);
    bd.insert("bottom".to_string(), b);
    bd.insert("top".to_string(), t);
    Mesh::new(c, kind, el, bd).unwrap()
}

fn uniform(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

/// Breaks on [a, b] with interior nodes moved at random by up to ±35 % of the spacing.
fn random_breaks(a: f64, b: f64, n: usize, rng: &mut Rng) -> Vec<f64> {
    let h = (b - a) / n as f64;
    (0..=n).map(|i| if i == 0 || i == n { a + h * i as f64 } else { a + h * (i as f64 + 0.35 * rng.f()) }).collect()
}

type Boundaries = BTreeMap<String, Vec<usize>>;

/// The same mesh with its coordinates mapped by `f` and its boundaries edited by `b`.
fn remap(m: &Mesh, f: &dyn Fn([f64; 2]) -> [f64; 2], b: &dyn Fn(&mut Boundaries)) -> Mesh {
    let coords = m.coords().iter().map(|&x| f(x)).collect();
    let mut bd = m.boundaries().clone();
    b(&mut bd);
    Mesh::new(coords, m.kind(), m.elements().to_vec(), bd).unwrap()
}

fn run(slave: &Mesh, sb: &str, master: &Mesh, mb: &str, opt: &MortarOptions) -> MortarStencils {
    mortar_stencils(slave, sb, master, mb, opt).unwrap()
}

fn weight_sum(s: &Stencil) -> f64 {
    s.masters.iter().map(|&(_, w)| w).sum()
}

/// |Σ_l w_jl f(x_l) − f(x_j)| for a linear f.
fn reproduction(s: &Stencil, slave: &Mesh, master: &Mesh, f: &dyn Fn([f64; 2]) -> f64) -> f64 {
    let v: f64 = s.masters.iter().map(|&(l, w)| w * f(master.coords()[l])).sum();
    (v - f(slave.coords()[s.slave])).abs()
}

#[test]
fn matching_meshes_reduce_to_node_to_node() {
    for kind in KINDS {
        let (l, g) = (10.0 / 8.0, 0.05);
        let slave = Mesh::rectangle(0.0, 10.0, -5.0, 0.0, 8, 2, 1.0, 1.0, kind).unwrap();
        let master = Mesh::rectangle(0.0, 10.0, g, 5.0, 8, 2, 1.0, 1.0, kind).unwrap();
        let r = run(&slave, "top", &master, "bottom", &MortarOptions::default());
        let nodes = slave.boundary_nodes("s", "top").unwrap();
        assert_eq!(r.stencils.len(), nodes.len());
        assert!(r.uncovered.is_empty() && r.partial.is_empty());
        let trib = tributary_areas(&slave, "top", &nodes, false).unwrap();
        let mut worst = 0.0f64;
        for (i, s) in r.stencils.iter().enumerate() {
            assert_eq!(s.slave, nodes[i]);
            assert_eq!(s.masters.len(), 1, "{kind:?} node {}: {:?}", s.slave, s.masters);
            let (mnode, w) = s.masters[0];
            let (xs, xm) = (slave.coords()[s.slave], master.coords()[mnode]);
            assert!((xs[0] - xm[0]).abs() < 1e-12);
            worst = worst.max((w - 1.0).abs()).max((s.gap0 - g).abs());
            assert!((w - 1.0).abs() < 1e-13 && (s.gap0 - g).abs() < 1e-13);
            assert!((s.normal[0]).abs() < 1e-15 && (s.normal[1] - 1.0).abs() < 1e-15);
            assert_eq!(s.coverage, 1.0);
            let end = i == 0 || i == nodes.len() - 1;
            let exact = match kind {
                ElementKind::Q8 if i % 2 == 1 => 2.0 * l / 3.0,
                ElementKind::Q8 => l / 6.0 * if end { 1.0 } else { 2.0 },
                ElementKind::Q4 => l / 2.0 * if end { 1.0 } else { 2.0 },
            };
            assert!((s.area - exact).abs() < 1e-13, "{kind:?} node {i}: area {} vs {exact}", s.area);
            assert!((trib[i] - exact).abs() < 1e-13);
        }
        eprintln!("matching {kind:?}: max |w - 1|, |gap0 - g| = {worst:.1e}");
        // the same with the slave's edges listed backwards and every other master edge reversed
        let k = kind.edge_nodes();
        let slave2 = remap(&slave, &|x| x, &|b| {
            let e: Vec<usize> = b["top"].chunks(k).rev().flatten().copied().collect();
            b.insert("top".into(), e);
        });
        let master2 = remap(&master, &|x| x, &|b| {
            let e: Vec<usize> = b["bottom"]
                .chunks(k)
                .enumerate()
                .flat_map(|(j, ed)| if j % 2 == 0 { ed.iter().rev().copied().collect::<Vec<_>>() } else { ed.to_vec() })
                .collect();
            b.insert("bottom".into(), e);
        });
        let r2 = run(&slave2, "top", &master2, "bottom", &MortarOptions::default());
        let mut a: Vec<_> = r.stencils.iter().map(|s| (s.slave, s.masters[0].0)).collect();
        let mut b: Vec<_> = r2.stencils.iter().map(|s| (s.slave, s.masters[0].0)).collect();
        assert_eq!(r2.stencils.first().unwrap().slave, *nodes.last().unwrap()); // chain order follows the edge list
        a.sort();
        b.sort();
        assert_eq!(a, b);
        for s in &r2.stencils {
            assert!((weight_sum(s) - 1.0).abs() < 1e-13 && (s.gap0 - g).abs() < 1e-13 && (s.normal[1] - 1.0).abs() < 1e-15);
        }
    }
}

/// Checks the patch-test identities of fully covered stencils on a flat
/// interface at y = 0 (slave) / y = g (master), x ∈ [a, b]; returns the worst
/// deviations (Σw − 1, reproduction, gap0 − g, Σ area − ∫w ds).
fn check_flat(slave: &Mesh, master: &Mesh, r: &MortarStencils, g: f64, a: f64, b: f64, axi: bool) -> [f64; 4] {
    let f = |x: [f64; 2]| 3.0 + 0.7 * x[0];
    let mut d = [0.0f64; 4];
    for s in &r.stencils {
        assert_eq!(s.coverage, 1.0);
        d[0] = d[0].max((weight_sum(s) - 1.0).abs());
        d[1] = d[1].max(reproduction(s, slave, master, &f));
        d[2] = d[2].max((s.gap0 - g).abs());
        assert!(s.area > 0.0 && s.normal == [0.0, 1.0]);
    }
    let total: f64 = r.stencils.iter().map(|s| s.area).sum();
    let exact = if axi { 0.5 * (b * b - a * a) } else { b - a };
    d[3] = (total - exact).abs() / exact;
    assert!(d[0] < 1e-13, "Σw - 1 = {:.2e}", d[0]);
    assert!(d[1] < 1e-12, "reproduction {:.2e}", d[1]);
    assert!(d[2] < 1e-13, "gap0 {:.2e}", d[2]);
    assert!(d[3] < 1e-13, "area {:.2e}", d[3]);
    d
}

#[test]
fn non_matching_flat_interfaces_pass_the_patch_identities() {
    let g = 0.05;
    let mut rng = Rng::new(7);
    for ks in KINDS {
        for km in KINDS {
            for (ns, nm) in [(7, 11), (11, 7)] {
                for distorted in [false, true] {
                    for axi in [false, true] {
                        let (a, b) = if axi { (2.0, 12.0) } else { (0.0, 10.0) };
                        let slave = strip(&uniform(a, b, ns), -3.0, 0.0, ks, &|_| 0.5);
                        let xs = if distorted { random_breaks(a, b, nm, &mut rng) } else { uniform(a, b, nm) };
                        let mids: Vec<f64> = (0..nm).map(|_| if distorted { 0.5 + 0.2 * rng.f() } else { 0.5 }).collect();
                        let master = strip(&xs, g, 3.0, km, &|i| mids[i]);
                        let opt = MortarOptions { axisymmetric: axi, ..Default::default() };
                        let r = run(&slave, "top", &master, "bottom", &opt);
                        assert!(r.uncovered.is_empty() && r.partial.is_empty());
                        assert_eq!(r.stencils.len(), slave.boundary_nodes("s", "top").unwrap().len());
                        let d = check_flat(&slave, &master, &r, g, a, b, axi);
                        eprintln!("flat {ks:?}({ns}) vs {km:?}({nm}) distorted={distorted} axi={axi}: Σw-1 {:.1e}, linear f {:.1e}, gap0 {:.1e}, area {:.1e}", d[0], d[1], d[2], d[3]);
                    }
                }
            }
        }
    }
}

#[test]
fn a_distorted_slave_and_a_constant_normal_keep_the_identities() {
    let mut rng = Rng::new(11);
    for kind in KINDS {
        let xs = random_breaks(0.0, 10.0, 9, &mut rng);
        let mids: Vec<f64> = (0..9).map(|_| 0.5 + 0.2 * rng.f()).collect();
        let slave = strip(&xs, -3.0, 0.0, kind, &|i| mids[i]);
        let master = strip(&random_breaks(0.0, 10.0, 13, &mut rng), 0.02, 3.0, kind, &|_| 0.5);
        let opt = MortarOptions { normal: Some([0.0, 2.0]), ..Default::default() };
        let r = run(&slave, "top", &master, "bottom", &opt);
        check_flat(&slave, &master, &r, 0.02, 0.0, 10.0, false);
    }
}

#[test]
fn a_shorter_master_leaves_nodes_out_and_reports_them() {
    for kind in KINDS {
        let slave = Mesh::rectangle(0.0, 10.0, -3.0, 0.0, 10, 2, 1.0, 1.0, kind).unwrap();
        let master = strip(&uniform(2.3, 7.9, 6), 0.05, 3.0, kind, &|_| 0.5);
        let all = slave.boundary_nodes("s", "top").unwrap();
        let x = |v: usize| slave.coords()[v][0];
        for min_coverage in [0.5, 0.0] {
            let r = run(&slave, "top", &master, "bottom", &MortarOptions { min_coverage, ..Default::default() });
            let mut seen: Vec<usize> =
                r.stencils.iter().map(|s| s.slave).chain(r.uncovered.iter().copied()).chain(r.partial.iter().map(|p| p.0)).collect();
            seen.sort();
            let mut sorted = all.clone();
            sorted.sort();
            assert_eq!(seen, sorted, "every slave node is kept or reported");
            // supports: Q4 [x-1, x+1]; Q8 corners the same, mid nodes their edge
            for &v in &r.uncovered {
                let half = if kind == ElementKind::Q8 && (x(v) - x(v).round()).abs() > 0.1 { 0.5 } else { 1.0 };
                assert!(x(v) + half <= 2.3 + 1e-12 || x(v) - half >= 7.9 - 1e-12, "node at x = {} is uncovered", x(v));
            }
            assert!(!r.uncovered.is_empty());
            let f = |p: [f64; 2]| 1.0 - 0.3 * p[0];
            let mut edge = 0;
            for s in &r.stencils {
                assert!(s.coverage > 0.0 && s.coverage <= 1.0 && s.coverage >= min_coverage - 1e-12);
                assert!((weight_sum(s) - 1.0).abs() < 1e-13, "Σw = {}", weight_sum(s));
                assert!(reproduction(s, &slave, &master, &f) < 1e-12, "partial nodes reproduce linear fields too");
                assert!((s.gap0 - 0.05).abs() < 1e-13);
                if s.coverage < 1.0 {
                    edge += 1;
                    assert!(x(s.slave) < 3.3 || x(s.slave) > 6.9, "partial coverage only at the ends");
                }
            }
            assert!(edge >= 2, "a partly covered node at each end");
            if min_coverage == 0.5 {
                assert!(!r.partial.is_empty() && r.partial.iter().all(|p| p.1 > 0.0 && p.1 < 0.5));
            }
            eprintln!(
                "partial {kind:?} min_coverage={min_coverage}: {} stencils, uncovered {}, partial {:?}, edge coverages {:?}",
                r.stencils.len(),
                r.uncovered.len(),
                r.partial.iter().map(|p| (x(p.0), (p.1 * 1e4).round() / 1e4)).collect::<Vec<_>>(),
                r.stencils.iter().filter(|s| s.coverage < 1.0).map(|s| (x(s.slave), (s.coverage * 1e4).round() / 1e4)).collect::<Vec<_>>()
            );
        }
    }
}

/// Sector r ∈ [r0, r1], θ ∈ [0, θ1] with n elements around (Q8 nodes on the arcs).
/// Boundaries: `outer` (r = r1) and `inner` (r = r0).
fn sector(r0: f64, r1: f64, theta1: f64, n: usize, kind: ElementKind) -> Mesh {
    let m = Mesh::rectangle(0.0, theta1, r0, r1, n, 2, 1.0, 1.0, kind).unwrap();
    remap(&m, &|p| [p[1] * p[0].cos(), p[1] * p[0].sin()], &|b| {
        let (top, bottom) = (b["top"].clone(), b["bottom"].clone());
        b.insert("outer".into(), top);
        b.insert("inner".into(), bottom);
    })
}

/// Largest radial deviation from the circle of the parabola through three
/// points of an arc of radius r and angle `angle` (a Q8 edge on the arc).
fn arc_deviation(r: f64, angle: f64) -> f64 {
    let a = 0.5 * angle;
    (0..=2000)
        .map(|i| {
            let x = -1.0 + i as f64 / 1000.0;
            ((r + r * (a.cos() - 1.0) * x * x).hypot(r * a.sin() * x) - r).abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn concentric_arcs_give_the_radial_gap() {
    let (rr, g, th) = (10.0, 0.1, std::f64::consts::FRAC_PI_2);
    for (ns, nm) in [(12, 17), (17, 12), (24, 31), (40, 3), (3, 40)] {
        let slave = sector(rr - 3.0, rr, th, ns, ElementKind::Q8);
        let master = sector(rr + g, rr + g + 3.0, th, nm, ElementKind::Q8);
        let nodes = slave.boundary_nodes("s", "outer").unwrap();
        let mut line = format!("arcs Q8 {ns} vs {nm}:");
        for q in [3, 5, 10] {
            let r = run(&slave, "outer", &master, "inner", &MortarOptions { quadrature: q, ..Default::default() });
            let (mut dg, mut dn, mut dend, mut dw) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
            let ends = [*nodes.first().unwrap(), *nodes.last().unwrap()];
            for s in &r.stencils {
                let x = slave.coords()[s.slave];
                let radial = [x[0] / rr, x[1] / rr];
                let d = (s.normal[0] - radial[0]).abs().max((s.normal[1] - radial[1]).abs());
                if ends.contains(&s.slave) {
                    dend = dend.max(d);
                } else {
                    dn = dn.max(d);
                    assert_eq!(s.coverage, 1.0);
                }
                dg = dg.max((s.gap0 - g).abs());
                dw = dw.max((weight_sum(s) - 1.0).abs());
            }
            assert!(dw < 1e-12, "Σw - 1 = {dw:.1e}");
            assert!(dn < 1e-12, "normals radial to {dn:.1e}");
            // the Q8 edges are parabolas through three points of each arc: the
            // weighted gap is as good as that geometry (quadrature does not matter)
            let bound = 1.05 * (arc_deviation(rr, th / ns as f64) + arc_deviation(rr + g, th / nm as f64));
            assert!(dg < bound, "gap0 off by {dg:.2e} (> {bound:.2e})");
            assert!(r.stencils.len() + r.partial.len() == nodes.len());
            line +=
                &format!(" q={q}: |gap0-g|/g {:.2e} (arcs' bound {:.2e}; normals {dn:.0e}, at the ends {dend:.1e});", dg / g, bound / g);
        }
        eprintln!("{line}");
    }
}

#[test]
fn axisymmetric_areas_are_the_r_weighted_tributaries() {
    for kind in KINDS {
        let (a, b, n) = (2.0, 12.0, 5);
        let h = (b - a) / n as f64;
        let slave = strip(&uniform(a, b, n), -3.0, 0.0, kind, &|_| 0.5);
        let master = strip(&uniform(a, b, n), 0.05, 3.0, kind, &|_| 0.5);
        let opt = MortarOptions { axisymmetric: true, ..Default::default() };
        let r = run(&slave, "top", &master, "bottom", &opt);
        let nodes = slave.boundary_nodes("s", "top").unwrap();
        let trib = tributary_areas(&slave, "top", &nodes, true).unwrap();
        for (i, s) in r.stencils.iter().enumerate() {
            let x = slave.coords()[s.slave][0];
            // per edge [x0, x1]: Q4 h(2x0 + x1)/6 at x0; Q8 h·x0/6 at a corner, 2h·x_mid/3 at the mid node
            let exact = match kind {
                ElementKind::Q4 => {
                    let mut v = 0.0;
                    if x > a + 1e-9 {
                        v += h * (2.0 * x + (x - h)) / 6.0;
                    }
                    if x < b - 1e-9 {
                        v += h * (2.0 * x + (x + h)) / 6.0;
                    }
                    v
                }
                ElementKind::Q8 if i % 2 == 1 => 2.0 * h * x / 3.0,
                ElementKind::Q8 => h * x / 6.0 * if i == 0 || i == nodes.len() - 1 { 1.0 } else { 2.0 },
            };
            assert!((s.area - exact).abs() < 1e-12 * exact, "{kind:?} node {i}: {} vs {exact}", s.area);
            assert!((trib[i] - exact).abs() < 1e-12 * exact);
            assert_eq!(s.masters.len(), 1);
            assert!((s.masters[0].1 - 1.0).abs() < 1e-13);
        }
        let planar = run(&slave, "top", &master, "bottom", &MortarOptions::default());
        assert!(planar.stencils.iter().zip(&r.stencils).all(|(p, q)| p.area < q.area));
        // r > 1 throughout
    }
}

#[test]
fn arc_length_follows_the_chain() {
    for kind in KINDS {
        let m = Mesh::rectangle(1.0, 11.0, 0.0, 2.0, 6, 1, 1.7, 1.0, kind).unwrap();
        let nodes = m.boundary_nodes("m", "top").unwrap();
        let s = arc_length(&m, "top", &nodes).unwrap();
        for (v, sv) in nodes.iter().zip(&s) {
            assert!((sv - (m.coords()[*v][0] - 1.0)).abs() < 1e-12);
        }
        let k = kind.edge_nodes();
        let rev = remap(&m, &|x| x, &|b| {
            let e: Vec<usize> = b["top"].chunks(k).rev().flat_map(|ed| ed.iter().rev().copied().collect::<Vec<_>>()).collect();
            b.insert("top".into(), e);
        });
        let nodes2 = rev.boundary_nodes("m", "top").unwrap();
        let s2 = arc_length(&rev, "top", &nodes2).unwrap();
        assert_eq!(s2[0], 0.0);
        for (v, sv) in nodes2.iter().zip(&s2) {
            assert!((sv - (11.0 - m.coords()[*v][0])).abs() < 1e-12);
        }
    }
    let (rr, th) = (10.0, std::f64::consts::FRAC_PI_2);
    let m = sector(7.0, rr, th, 12, ElementKind::Q8);
    let nodes = m.boundary_nodes("m", "outer").unwrap();
    let s = arc_length(&m, "outer", &nodes).unwrap();
    let worst = nodes.iter().zip(&s).map(|(v, sv)| (sv - rr * m.coords()[*v][1].atan2(m.coords()[*v][0])).abs()).fold(0.0, f64::max);
    eprintln!("arc length along a Q8 quarter circle (12 edges): max |s - Rθ| = {worst:.2e} mm");
    assert!(worst < 1e-4);
}

#[test]
fn a_u_shaped_master_is_met_on_its_near_side() {
    for kind in KINDS {
        let slave = Mesh::rectangle(0.0, 10.0, -3.0, 0.0, 7, 2, 1.0, 1.0, kind).unwrap();
        let master = strip(&uniform(0.0, 10.0, 11), 0.05, 1.05, kind, &|_| 0.5);
        let near = run(&slave, "top", &master, "bottom", &MortarOptions::default());
        let u = run(&slave, "top", &master, "u", &MortarOptions::default());
        assert_eq!(near.stencils.len(), u.stencils.len());
        for (a, b) in near.stencils.iter().zip(&u.stencils) {
            assert_eq!(a.masters.len(), b.masters.len());
            for (p, q) in a.masters.iter().zip(&b.masters) {
                assert!(p.0 == q.0 && (p.1 - q.1).abs() < 1e-14);
            }
            assert!((a.gap0 - b.gap0).abs() < 1e-14 && (a.area - b.area).abs() < 1e-14);
        }
    }
}

fn mortar_err(e: Error) -> (Option<usize>, String) {
    let msg = e.to_string();
    match e {
        Error::Mortar { node, .. } => (node, msg),
        other => panic!("expected Error::Mortar, got {other:?}"),
    }
}

#[test]
fn errors_name_the_boundaries_and_the_node() {
    let kind = ElementKind::Q8;
    let slave = Mesh::rectangle(0.0, 10.0, -3.0, 0.0, 7, 2, 1.0, 1.0, kind).unwrap();
    let opt = MortarOptions::default();
    // no overlap at all
    let away = strip(&uniform(20.0, 30.0, 5), 0.05, 3.0, kind, &|_| 0.5);
    let (node, msg) = mortar_err(mortar_stencils(&slave, "top", &away, "bottom", &opt).unwrap_err());
    assert!(node.is_none() && msg.contains("'top'") && msg.contains("'bottom'") && msg.contains("no slave node"), "{msg}");
    // a master farther than the (default) search distance: max(5 % of 10, 10/7)
    let far = strip(&uniform(0.0, 10.0, 5), 2.0, 5.0, kind, &|_| 0.5);
    let (node, msg) = mortar_err(mortar_stencils(&slave, "top", &far, "bottom", &opt).unwrap_err());
    assert!(node.is_some() && msg.contains("search distance") && msg.contains("2.000000e0"), "{msg}");
    eprintln!("{msg}");
    let near = strip(&uniform(0.0, 10.0, 5), 0.05, 3.0, kind, &|_| 0.5);
    let tight = MortarOptions { search_distance: Some(0.01), ..Default::default() };
    let (node, _) = mortar_err(mortar_stencils(&slave, "top", &near, "bottom", &tight).unwrap_err());
    assert!(node.is_some());
    assert!((run(&slave, "top", &near, "bottom", &opt).search_distance - 10.0 / 7.0).abs() < 1e-12);
    assert!((run(&slave, "top", &near, "bottom", &opt).max_distance - 0.05).abs() < 1e-13);
    // a boundary of two pieces
    let k = kind.edge_nodes();
    let split = remap(&slave, &|x| x, &|b| {
        let t = b["top"].clone();
        let e: Vec<usize> = t[..2 * k].iter().chain(&t[5 * k..]).copied().collect();
        b.insert("top".into(), e);
    });
    let (_, msg) = mortar_err(mortar_stencils(&split, "top", &near, "bottom", &opt).unwrap_err());
    assert!(msg.contains("not one connected chain") && msg.contains("'top'"), "{msg}");
    // an edge listed twice
    let twice = remap(&slave, &|x| x, &|b| {
        let mut t = b["top"].clone();
        let first: Vec<usize> = t[..k].iter().rev().copied().collect();
        t.extend(first);
        b.insert("top".into(), t);
    });
    let (_, msg) = mortar_err(mortar_stencils(&twice, "top", &near, "bottom", &opt).unwrap_err());
    assert!(msg.contains("same edge"), "{msg}");
    // a folded Q8 edge: its mid node at 90 % of the edge
    let mut c = slave.coords().to_vec();
    let ed = slave.boundary("s", "top").unwrap()[..3].to_vec();
    c[ed[1]][0] = c[ed[0]][0] + 0.9 * (c[ed[2]][0] - c[ed[0]][0]);
    let folded = Mesh::new(c, kind, slave.elements().to_vec(), slave.boundaries().clone()).unwrap();
    let (node, msg) = mortar_err(mortar_stencils(&folded, "top", &near, "bottom", &opt).unwrap_err());
    assert!(node == Some(ed[0]) && msg.contains("folds"), "{msg}");
    // an interior edge used as a boundary
    let m2 = Mesh::rectangle(0.0, 10.0, -3.0, 0.0, 7, 2, 1.0, 1.0, ElementKind::Q4).unwrap();
    let mid_line = remap(&m2, &|x| x, &|b| {
        let nodes: Vec<usize> = (0..m2.n_nodes()).filter(|&v| m2.coords()[v][1] == -1.5).collect();
        b.insert("middle".into(), vec![nodes[0], nodes[1]]);
    });
    let (_, msg) = mortar_err(mortar_stencils(&mid_line, "middle", &near, "bottom", &opt).unwrap_err());
    assert!(msg.contains("interior edge"), "{msg}");
    // options
    for bad in [
        MortarOptions { quadrature: 0, ..Default::default() },
        MortarOptions { min_coverage: 1.5, ..Default::default() },
        MortarOptions { search_distance: Some(-1.0), ..Default::default() },
        MortarOptions { normal: Some([0.0, -1.0]), ..Default::default() },
        MortarOptions { normal: Some([0.0, 0.0]), ..Default::default() },
    ] {
        let (node, msg) = mortar_err(mortar_stencils(&slave, "top", &near, "bottom", &bad).unwrap_err());
        assert!(node.is_none(), "{msg}");
    }
    // an unknown boundary keeps its own error
    assert!(matches!(mortar_stencils(&slave, "nope", &near, "bottom", &opt), Err(Error::UnknownBoundary { .. })));
}

/// The largest weight difference between the stencils of two runs.
fn weight_difference(a: &MortarStencils, b: &MortarStencils) -> f64 {
    let mut d = 0.0f64;
    for (p, q) in a.stencils.iter().zip(&b.stencils) {
        assert_eq!(p.slave, q.slave);
        let mut w: BTreeMap<usize, f64> = p.masters.iter().copied().collect();
        for &(l, v) in &q.masters {
            *w.entry(l).or_insert(0.0) -= v;
        }
        d = w.values().fold(d, |d, v| d.max(v.abs()));
    }
    d
}

#[test]
fn five_points_are_exact_on_straight_edges_with_off_centre_slave_mid_nodes() {
    let mut rng = Rng::new(5);
    let xs = random_breaks(2.0, 12.0, 7, &mut rng);
    let mids: Vec<f64> = (0..7).map(|_| 0.5 + 0.2 * rng.f()).collect();
    let slave = strip(&xs, -3.0, 0.0, ElementKind::Q8, &|i| mids[i]);
    let master = strip(&random_breaks(2.0, 12.0, 11, &mut rng), 0.05, 3.0, ElementKind::Q8, &|_| 0.5);
    let at = |q: usize| run(&slave, "top", &master, "bottom", &MortarOptions { axisymmetric: true, quadrature: q, ..Default::default() });
    let reference = at(20);
    let d: Vec<f64> = (3..=6).map(|q| weight_difference(&at(q), &reference)).collect();
    eprintln!("off-centre slave mid nodes, axisymmetric: max weight change against 20 points for 3..=6 points: {d:?}");
    assert!(d[2] < 1e-13 && d[3] < 1e-13, "5 and 6 points exact");
    assert!(d[0] > 1e-10, "3 points are not");
}
