//! Thermal contact laws against analytic answers: two slabs in series with a
//! contact conductance (constant and pressure-dependent), the perfect limit,
//! heat in either direction, and Barber's heated block, which has no steady
//! state with perfect contact but one with a conductance that vanishes with
//! the pressure.

use tc_core::body::{Bc, BodySpec, Load};
use tc_core::contact::{Conductance, NodeRef, Pair, ThermalLaw};
use tc_core::{ElementKind, Material, Mesh, Problem, RigidMode, SolveOptions, Status};

mod common;

const STEEL0: Material = Material { e: 206_000.0, nu: 0.3, k: 0.052, alpha: 0.0 };
const ALU0: Material = Material { e: 70_000.0, nu: 0.33, k: 0.237, alpha: 0.0 };

/// A steel slab (x 0–10, y 10–20) pressed on an aluminium one (y 0–10),
/// matching 10×5 Q8 meshes, α = 0: top at `t_top`, bottom at `t_bot`, lateral
/// edges insulated, frictionless. `press`: top pushed down 0.005 mm (else a
/// pressure traction of 10 MPa on the top, lateral edges free).
fn slabs(law: ThermalLaw, t_top: f64, t_bot: f64, press: bool) -> Problem {
    let m1 = Mesh::rectangle(0.0, 10.0, 10.0, 20.0, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let m2 = Mesh::rectangle(0.0, 10.0, 0.0, 10.0, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s1 = BodySpec::new("steel", m1, STEEL0);
    let mut s2 = BodySpec::new("alu", m2, ALU0);
    common::fix(&mut s1, "left", 0);
    common::fix(&mut s2, "left", 0);
    common::fix(&mut s2, "bottom", 1);
    if press {
        let top = common::nodes(&s1.mesh, "top");
        s1.bcs.push(Bc::Displacement { nodes: top, comp: 1, value: Load::new(-0.005, true) });
    } else {
        s1.bcs.push(Bc::Pressure { boundary: "top".into(), p: Load::new(10.0, true) });
        s1.free_modes = vec![RigidMode::Ty];
    }
    common::temp(&mut s1, "top", Load::new(t_top, false));
    common::temp(&mut s2, "bottom", Load::new(t_bot, false));
    let n1 = common::nodes(&s1.mesh, "bottom");
    let n2 = common::nodes(&s2.mesh, "top");
    let pairs = n1
        .iter()
        .zip(&n2)
        .map(|(&a, &b)| {
            let mut p = Pair::node_to_node(NodeRef { body: 0, node: a }, NodeRef { body: 1, node: b }, [0.0, -1.0], 0.0);
            p.thermal = law.clone();
            p
        })
        .collect();
    Problem::new(vec![s1, s2], pairs, 1024.0).unwrap()
}

/// Series resistance per unit area: 10/k_steel + 1/h + 10/k_alu.
fn series(h: f64) -> f64 {
    10.0 / STEEL0.k + 1.0 / h + 10.0 / ALU0.k
}

#[test]
fn two_slabs_with_a_constant_conductance_follow_the_series_resistance() {
    let h = 0.01;
    let pb = slabs(ThermalLaw::Conductance { closed: Conductance::Constant(h), open: None }, 100.0, 0.0, true);
    let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let inc = &sol.increments[0];
    let q: f64 = inc.contact.heat_flow.iter().sum();
    let q_exact = 100.0 / series(h) * 10.0;
    assert!((q - q_exact).abs() <= 1e-10 * q_exact, "heat {q} vs {q_exact}");
    assert!((q_exact - 2.9895).abs() < 1e-4, "the issue's number: {q_exact}");
    for i in 0..pb.pairs.len() {
        assert_ne!(inc.contact.status[i], Status::Open, "pair {i} closed");
        let jump = inc.t1[i] - inc.t2[i];
        let jump_exact = 100.0 / series(h) / h;
        assert!((jump - jump_exact).abs() <= 1e-9 * jump_exact, "pair {i}: jump {jump} vs {jump_exact}");
    }
    assert!((100.0 / series(h) / h - 29.90).abs() < 0.01);
}

#[test]
fn a_large_conductance_recovers_perfect_contact_and_heat_may_flow_upward() {
    let perfect = slabs(ThermalLaw::Perfect, 0.0, 100.0, true).solve(0.0, 1, &SolveOptions::default()).unwrap();
    let qp: f64 = perfect.increments[0].contact.heat_flow.iter().sum();
    let exact = -100.0 / (10.0 / STEEL0.k + 10.0 / ALU0.k) * 10.0;
    assert!((qp - exact).abs() <= 1e-9 * exact.abs(), "perfect, body 2 hot: {qp} vs {exact}");
    assert_eq!(perfect.increments[0].contact.heat_reversed.len(), pb_pairs(), "heat flows from body 2 into body 1");
    let big = slabs(ThermalLaw::Conductance { closed: Conductance::Constant(1e6), open: None }, 0.0, 100.0, true);
    let qb: f64 = big.solve(0.0, 1, &SolveOptions::default()).unwrap().increments[0].contact.heat_flow.iter().sum();
    assert!((qb - qp).abs() <= 1e-4 * qp.abs(), "h = 1e6: {qb} vs perfect {qp}");
}

fn pb_pairs() -> usize {
    21
}

#[test]
fn a_pressure_dependent_conductance_gives_the_jump_at_that_pressure() {
    // h(p) = h0 (p/p0)^m at the uniform pressure 10 MPa of the traction
    let (h0, p0, m) = (0.02, 100.0, 0.5);
    let law = ThermalLaw::Conductance { closed: Conductance::Power { h0, x0: p0, m }, open: None };
    let pb = slabs(law, 100.0, 0.0, false);
    let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let inc = &sol.increments[0];
    let h = h0 * (10.0f64 / p0).powf(m);
    let q_exact = 100.0 / series(h);
    for i in 0..pb.pairs.len() {
        let p = inc.contact.normal_force[i] / pb.areas[i];
        assert!((p - 10.0).abs() < 1e-8, "pair {i}: pressure {p}");
        let jump = inc.t1[i] - inc.t2[i];
        assert!((jump - q_exact / h).abs() <= 1e-8 * q_exact / h, "pair {i}: jump {jump} vs {}", q_exact / h);
    }
    assert!(inc.contact.stats.iterations >= 2, "an outer iteration");
    assert!(inc.contact.stats.thermal_change <= 1e-10);
}

/// The Barber block of tests/common with a conductance law on every pair.
fn barber_with(law: &ThermalLaw) -> Problem {
    let pb = common::barber_block();
    let specs: Vec<BodySpec> = pb.bodies.iter().map(|b| b.spec.clone()).collect();
    let pairs = pb
        .pairs
        .iter()
        .map(|p| {
            let mut p = p.clone();
            p.thermal = law.clone();
            p
        })
        .collect();
    Problem::new(specs, pairs, 1024.0).unwrap()
}

#[test]
fn barbers_block_has_a_steady_state_with_a_pressure_dependent_conductance() {
    // perfect contact: no consistent state (tests/test_thermal_existence.py)
    assert!(common::barber_block().solve(0.0, 1, &SolveOptions::default()).is_err());
    let law = ThermalLaw::Conductance { closed: Conductance::Power { h0: 0.01, x0: 5.0, m: 1.0 }, open: None };
    let pb = barber_with(&law);
    for mu in [0.0, 0.5, 1.0, 1.5] {
        let sol = pb.solve(mu, 1, &SolveOptions::default()).unwrap_or_else(|e| panic!("mu = {mu}: {e}"));
        let inc = &sol.increments[0];
        let c = &inc.contact;
        let total: f64 = c.normal_force.iter().sum();
        assert!((total - 50.0).abs() < 1e-8 * 50.0, "mu = {mu}: the pressure load 5 MPa × 10 mm is carried: {total}");
        for i in 0..pb.pairs.len() {
            let a = pb.areas[i];
            let h = law.conductance(c.status[i] != Status::Open, c.normal_force[i] / a, c.gap[i], a);
            let jump = inc.t1[i] - inc.t2[i];
            assert!(
                (c.heat_flow[i] - h * jump).abs() <= 1e-8 * c.heat_flow.iter().fold(1e-12f64, |m, q| m.max(q.abs())),
                "mu = {mu}, pair {i}"
            );
        }
        println!("mu = {mu}: {} iterations, statuses {:?}", c.stats.iterations, c.status);
    }
}
