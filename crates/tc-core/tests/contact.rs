//! Contact verification: Hertz, the long plate limit, and the invariants of
//! every increment of Examples 1 and 2 (complementarity, Coulomb, pairing,
//! equilibrium), plus what goes wrong without the pairing constraint.

mod common;

use tc_core::body::Case;
use tc_core::{ElementKind, Problem, SolveOptions};
use tc_core::{Solution, Status};

fn check_invariants(pb: &Problem, sol: &Solution, what: &str) {
    let mu = sol.mu;
    for (k, inc) in sol.increments.iter().enumerate() {
        let pmax = inc.contact.normal_force.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
        let umax = inc.fields.iter().flat_map(|f| f.u.iter()).fold(0.0f64, |a, v| a.max(v.abs()));
        let gscale = inc.contact.gap.iter().chain(pb.pairs.iter().map(|p| &p.gap0)).fold(umax, |a, v| a.max(v.abs()));
        assert!(inc.contact.stats.residual <= 1e-9, "{what} inc {k}: residual {}", inc.contact.stats.residual);
        for i in 0..inc.contact.normal_force.len() {
            let (p, g, s, sl) = (inc.contact.normal_force[i], inc.contact.gap[i], inc.contact.tangential_force[i], inc.contact.slip[i]);
            assert!(p >= -1e-9 * pmax && g >= -1e-9 * gscale, "{what} inc {k} pair {i}: P={p} g={g}");
            assert!((p / pmax * g / gscale).abs() <= 1e-9, "{what} inc {k} pair {i}: P·g");
            assert!(s.abs() <= mu * p * (1.0 + 1e-9) + 1e-12 * pmax, "{what} inc {k} pair {i}: |S|={} > μP={}", s.abs(), mu * p);
            match inc.contact.status[i] {
                Status::Stick => assert!(sl.abs() <= 1e-12 * gscale.max(1e-6), "{what} inc {k} pair {i}: stick with slip {sl}"),
                Status::Slip => {
                    assert!((s.abs() - mu * p).abs() <= 1e-9 * pmax, "{what} inc {k} pair {i}: slip with |S| != μP");
                    if mu > 0.0 {
                        assert!(s * sl <= 0.0, "{what} inc {k} pair {i}: slip {sl} along the friction force {s}");
                    }
                }
                Status::Open => {
                    assert!(
                        p.abs() <= 1e-9 * pmax && inc.contact.heat_flow[i] == 0.0,
                        "{what} inc {k} pair {i}: open with P={p}, Q={}",
                        inc.contact.heat_flow[i]
                    );
                }
            }
            if inc.contact.status[i] != Status::Open && pb.thermal {
                assert!(
                    (inc.t1[i] - inc.t2[i]).abs() <= 1e-8 * 200.0,
                    "{what} inc {k} pair {i}: closed, T1={} T2={}",
                    inc.t1[i],
                    inc.t2[i]
                );
                assert!(inc.contact.heat_flow[i] >= -1e-12, "{what} inc {k} pair {i}: Q={}", inc.contact.heat_flow[i]);
            }
        }
        // the contact forces balance the reactions: Σ over bodies of reactions + contact = 0 in y
        let sum_p: f64 = inc.contact.normal_force.iter().sum();
        let ry: f64 = inc.reactions.iter().map(|r| r[1]).sum();
        if pb.bodies.len() == 1 && pb.modes.is_empty() {
            // one body against a rigid one: the supports carry what the contact carries
            let n = pb.pairs[0].normal;
            assert!((ry - n[1] * sum_p).abs() <= 1e-8 * sum_p.abs().max(1.0), "{what} inc {k}: reaction {ry} vs contact {sum_p}");
        } else if pb.bodies.len() == 2 {
            assert!(ry.abs() <= 1e-8 * sum_p.abs().max(1.0), "{what} inc {k}: reactions {:?}", inc.reactions);
            let r1 = inc.reactions[0][1];
            assert!((r1 + sum_p).abs() <= 1e-8 * sum_p.abs().max(1.0), "{what} inc {k}: body 1 reaction {r1} vs contact {sum_p}");
        }
    }
}

#[test]
fn examples_1_and_2_satisfy_every_contact_condition() {
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    let e2 = common::example2();
    for mu in [0.0, 0.1, 0.3] {
        let s1 = e1.solve(mu, 10, &SolveOptions::default()).unwrap();
        check_invariants(&e1, &s1, &format!("example 1 mu={mu}"));
        let s2 = e2.solve(mu, 10, &SolveOptions::default()).unwrap();
        check_invariants(&e2, &s2, &format!("example 2 mu={mu}"));
        let first = s2.increments.iter().position(|inc| inc.contact.status.iter().any(|s| *s != Status::Open)).map(|k| k + 1);
        assert_eq!(first, Some(8), "example 2 mu={mu}: first contact");
    }
}

#[test]
fn example1_paper_statements() {
    let e1 = common::example1(10.0, 8, 7, ElementKind::Q8);
    let s = e1.solve(0.1, 10, &SolveOptions::default()).unwrap();
    let last = s.increments.last().unwrap();
    let x0 = e1.pairs.iter().position(|p| e1.bodies[0].spec.mesh.coords()[p.a.node][0] == 0.0).unwrap();
    for (i, st) in last.contact.status.iter().enumerate() {
        if i == x0 {
            assert_eq!(*st, Status::Stick);
        } else {
            assert_eq!(*st, Status::Slip, "mu=0.1: pair {i} should slip");
        }
    }
    let s3 = e1.solve(0.3, 10, &SolveOptions::default()).unwrap();
    let st = &s3.increments.last().unwrap().contact.status;
    assert!(st.iter().filter(|s| **s == Status::Stick).count() >= 2, "mu=0.3: stick zone at x=0 {st:?}");
}

#[test]
fn example1_long_reaches_the_plane_strain_limit() {
    let e = common::example1(100.0, 80, 7, ElementKind::Q8);
    let s = e.solve(0.0, 10, &SolveOptions::default()).unwrap();
    let inc = s.increments.last().unwrap();
    let x0 = e.pairs.iter().position(|p| e.bodies[0].spec.mesh.coords()[p.a.node][0] == 0.0).unwrap();
    let p0 = inc.pressure[x0];
    let exact = 206_000.0 * 1.7e-5 * 50.0 / 0.7;
    assert!((p0 - exact).abs() <= 0.01 * exact, "p(0) = {p0}, expected {exact}");
}

#[test]
fn hertz_half_width_and_peak_pressure() {
    let pb = common::hertz(48, 24, 1.09);
    let s = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let inc = &s.increments[0];
    let total: f64 = inc.contact.normal_force.iter().sum();
    assert!((total - 200.0).abs() <= 1e-8 * 200.0, "equilibrium of the floating block: {total}");
    assert!(inc.support_residual[0] <= 1e-8 * 200.0);
    let estar = 206_000.0 / (1.0 - 0.09);
    let a = (4.0 * 400.0 * 100.0 / (std::f64::consts::PI * estar)).sqrt();
    let p0 = 2.0 * 400.0 / (std::f64::consts::PI * a);
    let xs: Vec<f64> = pb.pairs.iter().map(|p| pb.bodies[0].spec.mesh.coords()[p.a.node][0]).collect();
    let peak = inc.pressure.iter().cloned().fold(f64::MIN, f64::max);
    // half-width: fit p² = p0²(1 − x²/a²) on the closed nodes away from the edge
    let closed: Vec<usize> = (0..xs.len()).filter(|&i| inc.contact.status[i] != Status::Open).collect();
    let xl = closed.iter().map(|&i| xs[i]).fold(0.0, f64::max);
    let pts: Vec<(f64, f64)> =
        closed.iter().filter(|&&i| xs[i] <= 0.8 * xl).map(|&i| (xs[i] * xs[i], inc.pressure[i] * inc.pressure[i])).collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1));
    let (sxx, sxy) = pts.iter().fold((0.0, 0.0), |s, p| (s.0 + p.0 * p.0, s.1 + p.0 * p.1));
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let icpt = (sy - slope * sx) / n;
    let a_fit = (-icpt / slope).sqrt();
    assert!((a_fit - a).abs() <= 0.03 * a, "half-width {a_fit} vs {a}");
    assert!((peak - p0).abs() <= 0.03 * p0, "peak pressure {peak} vs {p0}");
}

#[test]
fn warm_starts_save_pivots() {
    let e2 = common::example2();
    let warm = e2.solve(0.3, 10, &SolveOptions::default()).unwrap();
    let cold = e2.solve(0.3, 10, &SolveOptions { warm_start: false, ..Default::default() }).unwrap();
    let pw: usize = warm.increments.iter().map(|i| i.contact.stats.pivots).sum();
    let pc: usize = cold.increments.iter().map(|i| i.contact.stats.pivots).sum();
    assert!(pw < pc, "warm {pw} vs cold {pc}");
    for (a, b) in warm.increments.iter().zip(&cold.increments) {
        for i in 0..a.contact.normal_force.len() {
            assert!(
                (a.contact.normal_force[i] - b.contact.normal_force[i]).abs()
                    <= 1e-8 * a.contact.normal_force.iter().fold(1e-9f64, |m, v| m.max(*v))
            );
        }
    }
}

#[test]
fn without_pairing_example2_conducts_across_open_gaps_or_insulates_closed_pairs() {
    let e2 = common::example2();
    let opt = SolveOptions { pairing: false, ..Default::default() };
    let sol = e2.solve(0.0, 10, &opt);
    let paired = e2.solve(0.0, 10, &SolveOptions::default()).unwrap();
    // with the pairing: every closed pair has equal temperatures, every open one Q = 0
    for inc in &paired.increments {
        for i in 0..inc.contact.normal_force.len() {
            if inc.contact.status[i] == Status::Open {
                assert_eq!(inc.contact.heat_flow[i], 0.0);
            } else {
                assert!((inc.t1[i] - inc.t2[i]).abs() < 1e-8 * 200.0);
            }
        }
    }
    // without it: the thermal complementarity alone is satisfied by Q = 0 everywhere
    // with Θ > 0 (B_θθ is negative definite), so closed pairs stay insulated — a
    // wrong state, which the verification on the model refuses
    match sol.map_err(tc_core::Error::into_root) {
        Err(tc_core::Error::Verification { increment: 8, detail }) => {
            assert!(detail.contains("closed in perfect thermal contact but T1 - T2"), "{detail}")
        }
        other => panic!("without pairing the insulated closed pairs must be refused: {:?}", other.map(|_| ())),
    }
}

#[test]
fn multi_rhs_solves_equal_one_solve_per_case() {
    // Body::solve_many (the affine loads' one solve per body for every channel)
    // must give each case the fields of its own solve: here the cases are the
    // increments' contact loads, whose single solves are the recovered fields
    // (the third problem has supernodal factors)
    for pb in [common::example1(10.0, 8, 7, ElementKind::Q8), common::example2(), common::example1(10.0, 64, 40, ElementKind::Q8)] {
        assert!(pb.modes.is_empty(), "the recovered fields carry no rigid-mode part here");
        let sol = pb.solve(0.3, 10, &SolveOptions::default()).unwrap();
        for (kb, b) in pb.bodies.iter().enumerate() {
            let nn = b.n_nodes();
            let loads: Vec<(Vec<f64>, Vec<f64>)> = sol
                .increments
                .iter()
                .map(|inc| {
                    let (mut fx, mut qx) = (vec![0.0; 2 * nn], vec![0.0; nn]);
                    for (i, pr) in pb.pairs.iter().enumerate() {
                        let (nv, tv) = (pr.normal, pr.tangent());
                        for (sd, sg) in pr.sides().filter(|(sd, _)| sd.body == kb) {
                            for x in 0..2 {
                                fx[2 * sd.node + x] +=
                                    sg * (-inc.contact.normal_force[i] * nv[x] + inc.contact.tangential_force[i] * tv[x]);
                            }
                            qx[sd.node] += -sg * inc.contact.heat_flow[i];
                        }
                    }
                    (fx, qx)
                })
                .collect();
            let cases: Vec<Case<'_>> = sol
                .history
                .points
                .iter()
                .zip(&loads)
                .map(|(at, (fx, qx))| Case { amps: &at.amps, f_extra: Some(fx), q_extra: Some(qx) })
                .collect();
            let many = b.solve_many(&cases);
            for (k, (inc, m)) in sol.increments.iter().zip(&many).enumerate() {
                let one = &inc.fields[kb];
                let scale = |v: &[f64]| v.iter().fold(1e-300f64, |a, x| a.max(x.abs()));
                let du = one.u.iter().zip(&m.u).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                let dt = one.t.iter().zip(&m.t).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                // bitwise for the simplicial factors of the paper meshes; faer's multi-column
                // supernodal kernels may round the last bit differently
                assert!(du <= 1e-14 * scale(&one.u) && dt <= 1e-14 * scale(&one.t), "increment {}: Δu {du:e}, Δθ {dt:e}", k + 1);
                if !b.mech.factor.is_supernodal() {
                    assert!(du == 0.0 && dt == 0.0, "increment {}: Δu {du:e}, Δθ {dt:e}", k + 1);
                }
            }
        }
    }
}

#[test]
fn memory_limit_is_checked_before_each_large_allocation() {
    // raising the limit step by step, set-up fails first at the dense matrices
    // (reserved before anything else), then at a factor (after its symbolic phase,
    // before its values), then at the condensation's work space (its dense
    // trailing blocks: a long strip with many contact nodes), then succeeds
    let build = |limit_mb: f64| {
        let mesh = tc_core::Mesh::rectangle(0.0, 40.0, 0.0, 1.0, 160, 2, 1.0, 1.0, ElementKind::Q8).unwrap();
        let mut s = tc_core::BodySpec::new("plate", mesh, common::STEEL);
        common::fix(&mut s, "left", 0);
        common::fix(&mut s, "bottom", 1);
        common::temp(&mut s, "bottom", tc_core::Load::new(100.0, true));
        let pairs = common::nodes(&s.mesh, "top")
            .iter()
            .map(|&v| tc_core::Pair::rigid(tc_core::NodeRef { body: 0, node: v }, [0.0, 1.0], 0.0, Some(tc_core::Load::new(0.0, false))))
            .collect();
        Problem::new(vec![s], pairs, limit_mb)
    };
    let mut seen: Vec<&str> = Vec::new();
    let mut limit = 0.5;
    let ok = loop {
        match build(limit) {
            Ok(pb) => break pb,
            Err(tc_core::Error::MemoryLimit { what, needed_mb, limit_mb }) => {
                assert!(needed_mb > limit_mb && limit_mb == limit, "{what}: {needed_mb} MB against {limit_mb}");
                let kind = if what.contains("dense condensed") {
                    "dense"
                } else if what.contains("Cholesky factor of K_uu") || what.contains("Cholesky factor of K_θθ") {
                    "factor"
                } else if what.contains("condensation") {
                    "condensation"
                } else {
                    panic!("unexpected: {what}")
                };
                if seen.last() != Some(&kind) {
                    seen.push(kind);
                }
            }
            Err(e) => panic!("{e}"),
        }
        limit *= 1.1;
    };
    assert_eq!(seen, ["dense", "factor", "condensation"]);
    // the solve checks its results against what the set-up holds
    let e = ok.solve(0.3, 100_000, &SolveOptions::default()).err().unwrap();
    assert!(matches!(e, tc_core::Error::MemoryLimit { ref what, .. } if what.contains("results of 100000 increments")), "{e}");
}
