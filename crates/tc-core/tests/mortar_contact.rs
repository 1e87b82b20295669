//! Non-matching meshes in contact (dual mortar pairs): the contact patch test
//! (a uniform pressure crosses a 7-against-11 element interface exactly),
//! the thermal patch test (a uniform heat flux gives a linear temperature),
//! and matching meshes, where mortar is node-to-node.

use tc_core::body::{Bc, BodySpec, Load};
use tc_core::contact::mortar_pairs::mortar_pairs;
use tc_core::contact::{NodeRef, Pair, ThermalLaw};
use tc_core::{ElementKind, Mesh, Problem, RigidMode, SolveOptions};

mod common;

/// An upper block (x 0–10, y 10–20, `n_up` elements along x) on a lower one
/// (y 0–10, `n_lo` along x), steel, 100 MPa on the top, the bottom fixed in y,
/// x fixed on x = 0; the upper block held in y by the contact alone.
fn blocks(n_up: usize, n_lo: usize, kind: ElementKind) -> Vec<BodySpec> {
    let up = Mesh::rectangle(0.0, 10.0, 10.0, 20.0, n_up, 4, 1.0, 1.0, kind).unwrap();
    let lo = Mesh::rectangle(0.0, 10.0, 0.0, 10.0, n_lo, 4, 1.0, 1.0, kind).unwrap();
    let mut s1 = BodySpec::new("upper", up, common::STEEL);
    let mut s2 = BodySpec::new("lower", lo, common::STEEL);
    common::fix(&mut s1, "left", 0);
    s1.free_modes = vec![RigidMode::Ty];
    s1.bcs.push(Bc::Pressure { boundary: "top".into(), p: Load::new(100.0, true) });
    common::fix(&mut s2, "left", 0);
    common::fix(&mut s2, "bottom", 1);
    vec![s1, s2]
}

fn check_patch(n_up: usize, n_lo: usize, kind: ElementKind, slave: usize) {
    let specs = blocks(n_up, n_lo, kind);
    let (sb, mb) = if slave == 0 { ("bottom", "top") } else { ("top", "bottom") };
    let (pairs, st) = mortar_pairs(&specs, slave, sb, 1 - slave, mb, None, None, &ThermalLaw::Perfect).unwrap();
    assert!(st.uncovered.is_empty() && st.partial.is_empty());
    let pb = Problem::new(specs, pairs, 1024.0).unwrap();
    let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let inc = &sol.increments[0];
    for (i, pr) in pb.pairs.iter().enumerate() {
        let p = inc.contact.normal_force[i] / pb.areas[i];
        assert!((p - 100.0).abs() < 1e-8 * 100.0, "{kind:?} {n_up}/{n_lo} slave {slave}: pair {i} node {} pressure {p}", pr.a.node);
    }
    // homogeneous uniaxial stress: u_y linear in y in both bodies
    let (e, nu) = (common::STEEL.e, common::STEEL.nu);
    let eyy = -(1.0 - nu * nu) * 100.0 / e;
    for (b, body) in pb.bodies.iter().enumerate() {
        let u = &inc.fields[b].u;
        let x = body.spec.mesh.coords();
        for v in 0..x.len() {
            let exact = eyy * x[v][1];
            assert!((u[2 * v + 1] - exact).abs() < 1e-8 * eyy.abs() * 20.0, "body {b} node {v}: u_y {} vs {exact}", u[2 * v + 1]);
            let exx = nu * (1.0 + nu) * 100.0 / e;
            assert!((u[2 * v] - exx * x[v][0]).abs() < 1e-8 * exx * 10.0, "body {b} node {v}: u_x");
        }
    }
}

#[test]
fn a_uniform_pressure_crosses_a_non_matching_interface_exactly() {
    for kind in [ElementKind::Q8, ElementKind::Q4] {
        check_patch(7, 11, kind, 0);
        check_patch(7, 11, kind, 1);
    }
}

#[test]
fn on_matching_meshes_mortar_is_node_to_node() {
    let specs = blocks(5, 5, ElementKind::Q8);
    let (pairs, _) = mortar_pairs(&specs, 0, "bottom", 1, "top", None, None, &ThermalLaw::Perfect).unwrap();
    let n1 = common::nodes(&specs[0].mesh, "bottom");
    let n2 = common::nodes(&specs[1].mesh, "top");
    let node = n1
        .iter()
        .zip(&n2)
        .map(|(&a, &b)| Pair::node_to_node(NodeRef { body: 0, node: a }, NodeRef { body: 1, node: b }, [0.0, -1.0], 0.0))
        .collect::<Vec<_>>();
    let a = Problem::new(specs.clone(), pairs, 1024.0).unwrap().solve(0.0, 1, &SolveOptions::default()).unwrap();
    let b = Problem::new(specs, node, 1024.0).unwrap().solve(0.0, 1, &SolveOptions::default()).unwrap();
    let (pa, pb) = (&a.increments[0].contact.normal_force, &b.increments[0].contact.normal_force);
    assert_eq!(pa.len(), pb.len());
    for (x, y) in pa.iter().zip(pb) {
        assert!((x - y).abs() < 1e-10 * y.abs(), "{x} vs {y}");
    }
}

#[test]
fn a_uniform_heat_flux_crosses_a_non_matching_perfect_interface_exactly() {
    for kind in [ElementKind::Q8, ElementKind::Q4] {
        let mut specs = blocks(7, 11, kind);
        for s in &mut specs {
            s.material.alpha = 0.0;
        }
        common::temp(&mut specs[0], "top", Load::new(100.0, false));
        common::temp(&mut specs[1], "bottom", Load::new(0.0, false));
        let (pairs, _) = mortar_pairs(&specs, 1, "top", 0, "bottom", None, None, &ThermalLaw::Perfect).unwrap();
        let pb = Problem::new(specs, pairs, 1024.0).unwrap();
        let inc = pb.solve(0.0, 1, &SolveOptions::default()).unwrap().increments.remove(0);
        // one material, perfect contact: T = 100·y/20 through both blocks
        for (b, body) in pb.bodies.iter().enumerate() {
            for (v, x) in body.spec.mesh.coords().iter().enumerate() {
                let t = inc.fields[b].t[v];
                assert!((t - 5.0 * x[1]).abs() < 1e-8 * 100.0, "{kind:?} body {b} node {v}: T = {t}, expected {}", 5.0 * x[1]);
            }
        }
        // Q flows from the slave (the lower block) into the master: downward heat is negative
        let q: f64 = inc.contact.heat_flow.iter().sum();
        assert!((q + 10.0 * common::STEEL.k * 5.0).abs() < 1e-8 * q.abs(), "{kind:?}: heat {q}");
    }
}
