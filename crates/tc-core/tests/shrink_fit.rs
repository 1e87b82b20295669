//! The shrink fit of Lamé: a steel ring (b to c) on a steel hub (bore a, to
//! b) with a radial interference δ, as an axisymmetric thin disk (axial
//! thickness ≤ b/10, free faces), in plane stress, and in plane strain (E/(1−ν²)
//! for E); then the ring heated until it comes loose.
//!
//! ```text
//!   p = E δ (c² − b²)(b² − a²) / (2 b³ (c² − a²))      (thin disk / plane stress)
//!   loose at ΔT = δ / (α b)   (the ring's bore grows by α ΔT b, the hub unheated)
//! ```

use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;
use tc_core::body::{Bc, BodySpec, Load};

use tc_core::contact::{NodeRef, Pair, ThermalLaw};
use tc_core::fe::formulation::Formulation;
use tc_core::{ElementKind, Mesh, Problem, SolveOptions, Status};

mod common;

const A: f64 = 10.0;
const B: f64 = 20.0;
const C: f64 = 40.0;
const DELTA: f64 = 0.02;
const H: f64 = 2.0;

fn lame(e: f64) -> f64 {
    e * DELTA * (C * C - B * B) * (B * B - A * A) / (2.0 * B.powi(3) * (C * C - A * A))
}

/// Hub and ring, `formulation` each; `ring_dt`: the ring's temperature rise
/// on the ramp (hub at 0 °C, T_ref 0 everywhere).
fn fit(formulation: Formulation, ring_dt: f64) -> Problem {
    let (nh, nr, nz) = (10, 20, 1);
    let hub = Mesh::rectangle(A, B, 0.0, H, nh, nz, 1.0, 1.0, ElementKind::Q8).unwrap();
    let ring = Mesh::rectangle(B, C, 0.0, H, nr, nz, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s1 = BodySpec::new("hub", hub, common::STEEL);
    let mut s2 = BodySpec::new("ring", ring, common::STEEL);
    for s in [&mut s1, &mut s2] {
        s.formulation = formulation.clone();
        // one node held axially (the bottom inner corner): the faces stay free
        let corner = common::nodes(&s.mesh, "bottom")[0];
        s.bcs.push(Bc::Displacement { nodes: vec![corner], comp: 1, value: Load::new(0.0, false) });
    }
    let thermal = ring_dt != 0.0;
    if thermal {
        for name in ["left", "right", "top", "bottom"] {
            common::temp(&mut s2, name, Load::new(ring_dt, true));
            common::temp(&mut s1, name, Load::new(0.0, false));
        }
    }
    let n1 = common::nodes(&s1.mesh, "right");
    let n2 = common::nodes(&s2.mesh, "left");
    let pairs = n1
        .iter()
        .zip(&n2)
        .map(|(&a, &b)| {
            let mut p = Pair::node_to_node(NodeRef { body: 0, node: a }, NodeRef { body: 1, node: b }, [1.0, 0.0], -DELTA);
            p.thermal = ThermalLaw::Insulated;
            p
        })
        .collect();
    Problem::new(vec![s1, s2], pairs, 1024.0).unwrap()
}

/// Mean lumped contact pressure P/A over the interface.
fn pressure(pb: &Problem, inc: &tc_core::Increment) -> f64 {
    let p: f64 = inc.contact.normal_force.iter().sum();
    let a: f64 = pb.areas.iter().sum();
    p / a
}

#[test]
fn the_axisymmetric_thin_disk_fit_gives_lames_pressure() {
    let pb = fit(Formulation::Axisymmetric, 0.0);
    let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let p = pressure(&pb, &sol.increments[0]);
    let exact = lame(common::STEEL.e);
    assert!((exact - 61.8).abs() < 0.05, "Lamé: {exact}");
    assert!((p - exact).abs() < 0.01 * exact, "axisymmetric: p = {p} vs Lamé {exact}");
}

/// A quarter annulus r ∈ [r0, r1], θ ∈ [0, π/2]: the rectangle's mesh mapped
/// to polar coordinates (mid-side nodes on the arcs); boundaries left (r0),
/// right (r1), bottom (θ = 0), top (θ = π/2).
fn annulus(r0: f64, r1: f64, nr: usize, nt: usize) -> Mesh {
    let m = Mesh::rectangle(r0, r1, 0.0, FRAC_PI_2, nr, nt, 1.0, 1.0, ElementKind::Q8).unwrap();
    let coords = m.coords().iter().map(|p| [p[0] * p[1].cos(), p[0] * p[1].sin()]).collect();
    let b: BTreeMap<String, Vec<usize>> = m.boundaries().clone();
    Mesh::new(coords, ElementKind::Q8, m.elements().to_vec(), b).unwrap()
}

/// Quarter hub and ring in the plane (plane stress or strain), symmetric on
/// both axes, radial node-to-node pairs along r = b with the interference δ.
fn plane_fit(formulation: Formulation) -> Problem {
    let nt = 16;
    let mut s1 = BodySpec::new("hub", annulus(A, B, 6, nt), common::STEEL);
    let mut s2 = BodySpec::new("ring", annulus(B, C, 12, nt), common::STEEL);
    for s in [&mut s1, &mut s2] {
        s.formulation = formulation.clone();
        common::fix(s, "bottom", 1); // θ = 0: u_y = 0
        common::fix(s, "top", 0); // θ = π/2: u_x = 0
    }
    let n1 = common::nodes(&s1.mesh, "right");
    let n2 = common::nodes(&s2.mesh, "left");
    let pairs = n1
        .iter()
        .zip(&n2)
        .map(|(&a, &b)| {
            let x = s1.mesh.coords()[a];
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            let mut p = Pair::node_to_node(NodeRef { body: 0, node: a }, NodeRef { body: 1, node: b }, [x[0] / r, x[1] / r], -DELTA);
            p.thermal = ThermalLaw::Insulated;
            p
        })
        .collect();
    Problem::new(vec![s1, s2], pairs, 1024.0).unwrap()
}

#[test]
fn the_plane_fits_give_lames_pressure() {
    let e = common::STEEL.e;
    let nu = common::STEEL.nu;
    for (f, e_eff) in [(Formulation::PlaneStress { thickness: 2.0 }, e), (Formulation::PlaneStrain, e / (1.0 - nu * nu))] {
        let pb = plane_fit(f.clone());
        let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
        let inc = &sol.increments[0];
        assert!(inc.contact.status.iter().all(|s| *s != Status::Open), "{f:?}: the fit is closed everywhere");
        let p = pressure(&pb, inc);
        let exact = lame(e_eff);
        assert!((p - exact).abs() < 0.01 * exact, "{f:?}: p = {p} vs Lamé {exact}");
    }
}

#[test]
fn a_heated_ring_comes_loose_at_the_lame_temperature() {
    let dt_loose = DELTA / (common::STEEL.alpha * B);
    // heat the ring to 1.5·ΔT* in 6 increments: ΔT = 0.25, 0.5, …, 1.5·ΔT*
    let pb = fit(Formulation::Axisymmetric, 1.5 * dt_loose);
    let sol = pb.solve(0.0, 6, &SolveOptions::default()).unwrap();
    let p0 = lame(common::STEEL.e);
    for (k, inc) in sol.increments.iter().enumerate() {
        let dt = 1.5 * dt_loose * (k + 1) as f64 / 6.0;
        let p = pressure(&pb, inc);
        if dt <= dt_loose * 1.001 {
            let expected = p0 * (1.0 - dt / dt_loose).max(0.0);
            assert!((p - expected).abs() < 0.015 * p0, "ΔT = {dt:.3}: p = {p}, Lamé {expected}");
        } else {
            assert!(inc.contact.status.iter().all(|s| *s == Status::Open), "ΔT = {dt:.3} ≥ {dt_loose:.3}: the ring is loose");
        }
    }
}
