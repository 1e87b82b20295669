//! A body heated only through its contacts: no prescribed temperature and no
//! convection on it, its temperature level fixed by the pairs (the thermal
//! mode of body/thermal_mode.rs, docs/formulation.md §9.1). A block heated
//! by a uniform flux on its top rests on a second block whose bottom is held
//! at 0 °C: with the interface closed the heat crosses it in full and the
//! temperatures are those of two slabs in series; with every pair open the
//! heat has nowhere to go.

use tc_core::body::{Bc, BodySpec, Load};
use tc_core::contact::{NodeRef, Pair};
use tc_core::{ElementKind, Error, Material, Mesh, Method, Problem, SolveOptions, Status};

mod common;

const STEEL: Material = Material { e: 206_000.0, nu: 0.3, k: 0.052, alpha: 1.7e-5 };
const ALU: Material = Material { e: 70_000.0, nu: 0.33, k: 0.237, alpha: 2.3e-5 };
/// Heat flux into the upper block's top, W/mm².
const FLUX: f64 = 0.1;
const WIDTH: f64 = 10.0;

/// The upper block (x 0–10, y 10–20, 10×5 Q8) heated by FLUX on its top and
/// pushed down by `press` there; the lower block (y 0–10) with its bottom at
/// 0 °C; perfect thermal contact across the initial gap `gap`, frictionless;
/// the upper block's expansion coefficient `alpha`.
fn blocks_with(press: f64, gap: f64, alpha: f64) -> Problem {
    let m1 = Mesh::rectangle(0.0, WIDTH, 10.0, 20.0, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let m2 = Mesh::rectangle(0.0, WIDTH, 0.0, 10.0, 10, 5, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s1 = BodySpec::new("upper", m1, Material { alpha, ..STEEL });
    let mut s2 = BodySpec::new("lower", m2, ALU);
    common::fix(&mut s1, "left", 0);
    common::fix(&mut s2, "left", 0);
    common::fix(&mut s2, "bottom", 1);
    let top = common::nodes(&s1.mesh, "top");
    s1.bcs.push(Bc::Displacement { nodes: top, comp: 1, value: Load::new(press, true) });
    s1.bcs.push(Bc::HeatFlux { boundary: "top".into(), q: Load::new(FLUX, true) });
    common::temp(&mut s2, "bottom", Load::new(0.0, false));
    let n1 = common::nodes(&s1.mesh, "bottom");
    let n2 = common::nodes(&s2.mesh, "top");
    let pairs = n1
        .iter()
        .zip(&n2)
        .map(|(&a, &b)| Pair::node_to_node(NodeRef { body: 0, node: a }, NodeRef { body: 1, node: b }, [0.0, -1.0], gap))
        .collect();
    Problem::new(vec![s1, s2], pairs, 1024.0).unwrap()
}

fn blocks(press: f64, gap: f64) -> Problem {
    blocks_with(press, gap, STEEL.alpha)
}

/// The 1-D answer of a fully closed flat interface at load factor `lam`:
/// T linear in y with slope q/k in each block, 0 at y = 0.
fn exact(y: f64, lam: f64) -> f64 {
    let q = lam * FLUX;
    if y <= 10.0 {
        q * y / ALU.k
    } else {
        q * 10.0 / ALU.k + q * (y - 10.0) / STEEL.k
    }
}

fn check_closed_state(pb: &Problem, sol: &tc_core::Solution) {
    let n = sol.increments.len();
    for (k, inc) in sol.increments.iter().enumerate() {
        let lam = (k + 1) as f64 / n as f64;
        let c = &inc.contact;
        assert!(c.status.iter().all(|s| *s != Status::Open), "increment {}: every pair closed: {:?}", k + 1, c.status);
        // heat balance: the whole input crosses the interface
        let q: f64 = c.heat_flow.iter().sum();
        let q_exact = lam * FLUX * WIDTH;
        assert!((q - q_exact).abs() <= 1e-10 * q_exact, "increment {}: contact heat {q} vs q × width {q_exact}", k + 1);
        let tmax = exact(20.0, lam);
        for i in 0..pb.pairs.len() {
            assert!((inc.t1[i] - inc.t2[i]).abs() <= 1e-10 * tmax, "pair {i}: T1 {} vs T2 {}", inc.t1[i], inc.t2[i]);
        }
        for (b, f) in pb.bodies.iter().zip(&inc.fields) {
            for (v, p) in b.spec.mesh.coords().iter().enumerate() {
                let e = exact(p[1], lam);
                assert!((f.t[v] - e).abs() <= 1e-8 * tmax, "body '{}' node {v} at y = {}: T = {} vs {e}", b.name(), p[1], f.t[v]);
            }
        }
        assert_eq!(c.thermal_modes.len(), 1, "one thermal mode (the upper block)");
    }
}

#[test]
fn a_block_heated_only_through_its_contact_matches_the_series_slabs() {
    let pb = blocks(-0.02, 0.0);
    assert!(pb.bodies[0].thermal_mode.is_some() && pb.bodies[1].thermal_mode.is_none());
    // the default chain: the paired LCP declines, the active-set method solves
    let sol = pb.solve(0.0, 2, &SolveOptions::default()).unwrap();
    check_closed_state(&pb, &sol);
    assert_eq!(sol.increments[1].contact.stats.method, "active set");
    let top = exact(20.0, 1.0);
    assert!((top - (0.1 * 10.0 / 0.237 + 0.1 * 10.0 / 0.052)).abs() < 1e-12, "{top}");
    // the same state from the active-set and staggered methods alone
    for method in [Method::ActiveSet, Method::Staggered] {
        let opt = SolveOptions { method, fallback: false, ..SolveOptions::default() };
        let s = pb.solve(0.0, 2, &opt).unwrap_or_else(|e| panic!("{method:?}: {e}"));
        check_closed_state(&pb, &s);
        for (a, b) in s.increments.iter().zip(&sol.increments) {
            for (fa, fb) in a.fields.iter().zip(&b.fields) {
                let umax = fb.u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                assert!(fa.u.iter().zip(&fb.u).all(|(x, y)| (x - y).abs() <= 1e-9 * umax), "{method:?}: displacements");
            }
        }
    }
}

#[test]
fn the_paired_lcp_declines_a_thermal_mode_without_ending_the_chain() {
    let pb = blocks(-0.02, 0.0);
    let opt = SolveOptions { fallback: false, ..SolveOptions::default() };
    let e = pb.solve(0.0, 1, &opt).unwrap_err();
    assert!(matches!(e.root(), Error::Unsupported { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("body 'upper'") && msg.contains("staggered and active-set"), "{msg}");
}

/// `pb` with the thermal law `law` on every pair.
fn with_law(pb: &Problem, law: &tc_core::contact::ThermalLaw) -> Problem {
    let specs: Vec<BodySpec> = pb.bodies.iter().map(|b| b.spec.clone()).collect();
    let pairs: Vec<Pair> = pb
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
fn a_body_heated_across_a_gap_its_expansion_closes_is_not_called_trapped() {
    // its top held, the block can only grow downward: its level rises until the
    // 0.1 mm gap closes (about 0.1 / (alpha · 10 mm) = 590 degC above its field).
    // Perfect contact: Barber's heated block again (a closing pair conducts and
    // cools the body, which opens it), so no heat-trapped verdict, whatever happens
    let pb = blocks(0.0, 0.1);
    if let Err(e) = pb.solve(0.0, 1, &SolveOptions::default()) {
        assert!(!matches!(e.root(), Error::HeatTrapped { .. }), "expansion can close the gap: {e}");
    }
    // nor with a conductance that vanishes with the pressure (which would have a
    // steady state, formulation.md §9: not found yet, see docs/methods.md)
    let law = tc_core::contact::ThermalLaw::Conductance {
        closed: tc_core::contact::Conductance::Power { h0: 0.01, x0: 100.0, m: 1.0 },
        open: None,
    };
    if let Err(e) = with_law(&pb, &law).solve(0.0, 1, &SolveOptions::default()) {
        assert!(!matches!(e.root(), Error::HeatTrapped { .. }), "expansion can close the gap: {e}");
    }
}

#[test]
fn every_pair_open_with_heat_in_names_the_body_whose_heat_has_nowhere_to_go() {
    // no expansion: no level closes the gap, the heat has no way out
    let pb = blocks_with(0.0, 0.1, 0.0);
    let e = pb.solve(0.0, 1, &SolveOptions::default()).unwrap_err();
    match e.root() {
        Error::HeatTrapped { increment, body, heat_in } => {
            assert_eq!((*increment, body.as_str()), (1, "upper"));
            assert!((heat_in - FLUX * WIDTH).abs() < 1e-12, "{heat_in}");
        }
        other => panic!("expected HeatTrapped, got {other}"),
    }
    assert!(e.to_string().contains("nowhere to go"), "{e}");
}

#[test]
fn a_body_no_pair_conducts_to_is_refused_at_set_up() {
    // insulated pairs: nothing can ever fix the upper block's temperature level
    let pb = blocks(-0.02, 0.0);
    let specs: Vec<BodySpec> = pb.bodies.iter().map(|b| b.spec.clone()).collect();
    let pairs: Vec<Pair> = pb
        .pairs
        .iter()
        .map(|p| {
            let mut p = p.clone();
            p.thermal = tc_core::contact::ThermalLaw::Insulated;
            p
        })
        .collect();
    let e = Problem::new(specs.clone(), pairs, 1024.0).err().expect("refused");
    assert!(matches!(&e, Error::FreeTemperature { body } if body == "upper"), "{e}");
    // and alone
    let e = tc_core::Body::solve_standalone(specs[0].clone(), 1.0).err().expect("refused");
    assert!(matches!(&e, Error::FreeTemperature { body } if body == "upper"), "{e}");
}

#[test]
fn a_pressure_dependent_conductance_carries_the_heat_of_a_body_heated_through_it() {
    use tc_core::contact::{Conductance, ThermalLaw};
    let law = ThermalLaw::Conductance { closed: Conductance::Power { h0: 0.01, x0: 100.0, m: 0.5 }, open: None };
    let pb = blocks(-0.02, 0.0);
    let specs: Vec<BodySpec> = pb.bodies.iter().map(|b| b.spec.clone()).collect();
    let pairs: Vec<Pair> = pb
        .pairs
        .iter()
        .map(|p| {
            let mut p = p.clone();
            p.thermal = law.clone();
            p
        })
        .collect();
    let pb = Problem::new(specs, pairs, 1024.0).unwrap();
    // the outer iteration (the chosen method for this law) and the active set alone
    for method in [Method::Lemke, Method::ActiveSet] {
        let opt = SolveOptions { method, fallback: false, ..SolveOptions::default() };
        let sol = pb.solve(0.0, 2, &opt).unwrap_or_else(|e| panic!("{method:?}: {e}"));
        let inc = sol.increments.last().unwrap();
        let c = &inc.contact;
        let q: f64 = c.heat_flow.iter().sum();
        assert!((q - FLUX * WIDTH).abs() <= 1e-9 * FLUX * WIDTH, "{method:?}: contact heat {q}");
        let qmax = c.heat_flow.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..pb.pairs.len() {
            let a = pb.areas[i];
            let h = law.conductance(c.status[i] != Status::Open, c.normal_force[i] / a, c.gap[i], a);
            assert!((c.heat_flow[i] - h * (inc.t1[i] - inc.t2[i])).abs() <= 1e-8 * qmax, "{method:?}: pair {i}");
        }
    }
}
