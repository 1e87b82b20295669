//! The three methods on the same scenes: agreement where all work, and each
//! method's failure mode as its typed error.

mod common;

use tc_core::methods::penalty::PenaltyOptions;
use tc_core::Status;
use tc_core::{ElementKind, Error, Method, SolveOptions};

/// The method alone: no fallback to the others, no cutback.
fn opts(method: Method) -> SolveOptions {
    SolveOptions { method, fallback: false, ..Default::default() }
}

#[test]
fn methods_agree_on_example1_mu_03() {
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    let lemke = e1.solve(0.3, 10, &opts(Method::Lemke)).unwrap();
    for m in [Method::Staggered, Method::Penalty] {
        let s = e1.solve(0.3, 10, &opts(m)).unwrap();
        let (a, b) = (lemke.increments.last().unwrap(), s.increments.last().unwrap());
        let (fa, fb): (f64, f64) = (a.contact.normal_force.iter().sum(), b.contact.normal_force.iter().sum());
        assert!((fa - fb).abs() <= 0.01 * fa, "{m:?}: total normal force {fb} vs {fa}");
        let differ = a.contact.status.iter().zip(&b.contact.status).filter(|(x, y)| x != y).count();
        assert!(differ <= 1, "{m:?}: status {:?} vs {:?}", b.contact.status, a.contact.status);
    }
    let pen = e1.solve(0.3, 10, &opts(Method::Penalty)).unwrap();
    let inc = pen.increments.last().unwrap();
    assert!(inc.contact.stats.penetration > 0.0 && inc.contact.stats.penetration < 1e-6, "penetration {}", inc.contact.stats.penetration);
}

#[test]
fn methods_agree_on_example2() {
    let e2 = common::example2();
    let lemke = e2.solve(0.1, 10, &opts(Method::Lemke)).unwrap();
    let stag = e2.solve(0.1, 10, &opts(Method::Staggered)).unwrap();
    for (a, b) in lemke.increments.iter().zip(&stag.increments) {
        for i in 0..a.contact.normal_force.len() {
            assert!(
                (a.contact.normal_force[i] - b.contact.normal_force[i]).abs()
                    <= 1e-6 * a.contact.normal_force.iter().fold(1.0f64, |m, v| m.max(*v))
            );
        }
    }
    assert!(stag.increments.iter().any(|i| i.contact.stats.iterations > 1), "closing pairs need status iterations");
}

#[test]
fn each_method_fails_loudly_where_no_steady_state_exists() {
    let pb = common::barber_block();
    match pb.solve(0.0, 1, &opts(Method::Lemke)).map_err(Error::into_root) {
        Err(Error::Lcp { increment: 1, .. }) => {}
        other => panic!("lemke: {:?}", other.map(|_| ())),
    }
    match pb.solve(0.0, 1, &opts(Method::Staggered)).map_err(Error::into_root) {
        Err(Error::StatusOscillation { increment: 1, .. }) => {}
        other => panic!("staggered: {:?}", other.map(|_| ())),
    }
    match pb.solve(0.0, 1, &opts(Method::Penalty)).map_err(Error::into_root) {
        Err(Error::NewtonDivergence { increment: 1, .. }) => {}
        other => panic!("penalty: {:?}", other.map(|_| ())),
    }
}

#[test]
fn soft_penalty_penetration_is_reported_and_bounded() {
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    let soft =
        SolveOptions { method: Method::Penalty, penalty: PenaltyOptions { factor: 10.0, ..Default::default() }, ..Default::default() };
    let s = e1.solve(0.0, 10, &soft).unwrap();
    let pen = s.increments.last().unwrap().contact.stats.penetration;
    assert!(pen > 1e-5, "a soft penalty penetrates: {pen}");
    let strict = SolveOptions { penalty: PenaltyOptions { factor: 10.0, penetration_tol: Some(pen / 2.0), ..Default::default() }, ..soft };
    assert!(
        matches!(e1.solve(0.0, 10, &strict).map_err(Error::into_root), Err(Error::Penetration { increment: 5 | 6, .. })),
        "penetration grows with the load"
    );
    let stiff = e1.solve(0.0, 10, &opts(Method::Penalty)).unwrap();
    let lemke = e1.solve(0.0, 10, &opts(Method::Lemke)).unwrap();
    let (a, b) = (stiff.increments.last().unwrap(), lemke.increments.last().unwrap());
    assert!(a.contact.status.iter().zip(&b.contact.status).all(|(x, y)| x == y || *y == Status::Stick));
}

#[test]
fn the_active_set_method_agrees_with_lemke() {
    for (pb, mu) in [(common::example1(10.0, 8, 7, ElementKind::Q8), 0.3), (common::example2(), 0.0)] {
        let a = pb.solve(mu, 10, &opts(Method::ActiveSet)).unwrap();
        let b = pb.solve(mu, 10, &opts(Method::Lemke)).unwrap();
        for (x, y) in a.increments.iter().zip(&b.increments) {
            assert_eq!(x.contact.status, y.contact.status);
            let scale = y.contact.normal_force.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for i in 0..x.contact.normal_force.len() {
                assert!((x.contact.normal_force[i] - y.contact.normal_force[i]).abs() <= 1e-8 * scale);
                assert!((x.contact.tangential_force[i] - y.contact.tangential_force[i]).abs() <= 1e-8 * scale);
            }
        }
    }
    // at Example 2's first contact with friction the closing edge pair's heat reopens
    // it and back (a thermo-elastic feedback): the sets cycle, and it says so
    match common::example2().solve(0.3, 10, &opts(Method::ActiveSet)).map_err(Error::into_root) {
        Err(Error::ActiveSet { increment: 8, .. }) => {}
        other => panic!("{:?}", other.map(|_| ())),
    }
    // beyond Lemke's reach: Example 1 at mu = 2 in one increment sticks everywhere
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    let s = e1.solve(2.0, 1, &opts(Method::ActiveSet)).unwrap();
    assert!(s.increments[0].contact.status.iter().all(|x| *x == Status::Stick));
}

#[test]
fn the_enumeration_proves_barber_and_the_error_names_mu() {
    // 9 frictionless pairs: 2^9 assignments, none consistent
    let pb = common::barber_block();
    let e = pb.solve(0.0, 1, &SolveOptions::default()).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, Error::Unsolved { increment: 1, mu, .. } if mu == 0.0), "{msg}");
    assert!(msg.starts_with("increment 1 (mu = 0): "), "{msg}");
    assert!(msg.contains("proven: none of the 512 assignments"), "{msg}");
    match pb.solve(0.0, 1, &opts(Method::Enumeration)).map_err(Error::into_root) {
        Err(Error::NoState { increment: 1, verdict }) => assert!(verdict.starts_with("proven"), "{verdict}"),
        other => panic!("{:?}", other.map(|_| ())),
    }
}

#[test]
fn the_enumeration_agrees_with_lemke_on_a_small_example1() {
    // 3 x 2 Q8 plate: 7 pairs; with friction 4^7 assignments
    let e1 = common::example1(10.0, 3, 2, ElementKind::Q8);
    for mu in [0.0, 0.3] {
        let a = e1.solve(mu, 3, &opts(Method::Lemke)).unwrap();
        let b = e1.solve(mu, 3, &opts(Method::Enumeration)).unwrap();
        for (x, y) in a.increments.iter().zip(&b.increments) {
            assert_eq!(x.contact.status, y.contact.status);
            let scale = x.contact.normal_force.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
            for i in 0..x.contact.normal_force.len() {
                assert!((x.contact.normal_force[i] - y.contact.normal_force[i]).abs() <= 1e-9 * scale);
                assert!((x.contact.tangential_force[i] - y.contact.tangential_force[i]).abs() <= 1e-9 * scale);
            }
        }
    }
}
