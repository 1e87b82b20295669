//! Random contact problems solved through `Problem` (the Rust side of
//! benchmarks/soak.py): a rectangle pushed by a prescribed displacement onto a
//! rigid plane, with friction, optionally heated. Such a problem always has a
//! solution when it is frictionless and not thermal (the LCP matrix is then a
//! P-matrix), so every typed solver failure there is a solver defect.
//!
//! `contact_fuzz_frictionless_always_solves` runs by default (200 seeds), as do
//! the frictional open-pair sweep and a solvable LCP on which Lemke alone stops
//! on a ray; the `#[ignore]` survey prints the failures of frictional and
//! thermal sweeps (run it with `cargo test -p tc-core --test contact_fuzz --
//! --ignored --nocapture`): for each failing seed, the failure and whether the
//! same LCP is solved once r's round-off entries (|r_i| <= 1e-12 max|r|) are
//! set to zero.

use faer::Mat;
use tc_core::body::{Bc, BodySpec, Load};
use tc_core::condensation::Flexibility;
use tc_core::contact::{lcp_matrix, lcp_rhs, load_terms, operators, ContactNodes, Layout, NodeRef, Pair};
use tc_core::error::Error;
use tc_core::lcp::{self, Lcp, LcpOptions};
use tc_core::{ElementKind, Material, Mesh, Problem, SolveOptions};

mod common;
use common::rng::Rng;

#[derive(Debug, Clone)]
struct Scene {
    kind: ElementKind,
    w: f64,
    h: f64,
    nx: usize,
    ny: usize,
    gap: f64,
    d: f64,
    top_x: bool,
    mu: f64,
    n: usize,
    thermal: bool,
    mat: Material,
}

fn scene(seed: u64, frictionless: bool, thermal: bool) -> Scene {
    let mut g = Rng::new(seed);
    Scene {
        kind: if g.u() < 0.5 { ElementKind::Q8 } else { ElementKind::Q4 },
        w: g.logu(1.0, 50.0),
        h: g.logu(1.0, 50.0),
        nx: g.int(1, 12),
        ny: g.int(1, 12),
        gap: if g.u() < 0.2 { 0.0 } else { 0.05 * g.u() },
        d: 0.1 * g.u(),
        top_x: g.u() < 0.5,
        mu: if frictionless { 0.0 } else { g.u() },
        n: g.int(1, 20),
        thermal,
        mat: Material { e: g.logu(1e3, 4e5), nu: 0.45 * g.u(), k: g.logu(0.01, 0.4), alpha: 1e-6 + 2.9e-5 * g.u() },
    }
}

fn problem(s: &Scene) -> Problem {
    let mesh = Mesh::rectangle(0.0, s.w, s.gap, s.gap + s.h, s.nx, s.ny, 1.0, 1.0, s.kind).unwrap();
    let mut spec = BodySpec::new("block", mesh, s.mat);
    let top = spec.mesh.boundary_nodes("", "top").unwrap();
    spec.bcs.push(Bc::Displacement { nodes: top.clone(), comp: 1, value: Load::new(-s.d, true) });
    let xs = if s.top_x { top.clone() } else { spec.mesh.boundary_nodes("", "left").unwrap() };
    spec.bcs.push(Bc::Displacement { nodes: xs, comp: 0, value: Load::default() });
    if s.thermal {
        spec.bcs.push(Bc::Temperature { nodes: top, value: Load::new(100.0, true) });
    }
    let bottom = spec.mesh.boundary_nodes("", "bottom").unwrap();
    let pairs = bottom
        .iter()
        .map(|&v| Pair::rigid(NodeRef { body: 0, node: v }, [0.0, -1.0], spec.mesh.coords()[v][1], s.thermal.then(Load::default)))
        .collect();
    Problem::new(vec![spec], pairs, 4096.0).unwrap()
}

/// M and r of increment 1 (no history), rebuilt from the public contact API.
fn first_lcp(pb: &Problem, s: &Scene) -> (Mat<f64>, Vec<f64>, Vec<(usize, usize)>) {
    let flex: Vec<Flexibility> = (0..pb.bodies.len()).map(|k| pb.flexibility(k).clone()).collect();
    let counts: Vec<usize> = pb.bodies.iter().map(|b| b.n_nodes()).collect();
    let mut contact = ContactNodes::new(&counts);
    for (k, f) in flex.iter().enumerate() {
        for &node in &f.nodes {
            contact.insert(NodeRef { body: k, node });
        }
    }
    let ops = operators(&pb.bodies, &flex, &contact, &pb.pairs, &pb.areas, pb.thermal);
    let lay = Layout::new(&ops, s.mu, pb.modes.len());
    let m = lcp_matrix(&ops, &lay, s.mu);
    let lam = 1.0 / s.n as f64;
    let amps = [1.0, lam];
    let ext: Vec<_> = pb.bodies.iter().map(|b| b.solve(&amps, None, None)).collect();
    let ubar: Vec<Vec<f64>> =
        ext.iter().zip(&flex).map(|(f, fl)| fl.nodes.iter().flat_map(|&v| [f.u[2 * v], f.u[2 * v + 1]]).collect()).collect();
    let tbar: Vec<Vec<f64>> = ext.iter().zip(&flex).map(|(f, fl)| fl.nodes.iter().map(|&v| f.t[v]).collect()).collect();
    let h: Vec<f64> = pb.bodies.iter().flat_map(|b| b.mode_loads(&amps)).collect();
    let lt = load_terms(&pb.pairs, &contact, &pb.positions, &ubar, &tbar, h, &amps);
    let r = lcp_rhs(&lay, &lt, &vec![0.0; pb.pairs.len()]);
    (m, r, lay.groups())
}

/// Runs `count` seeds; returns the failures as text (seed, failure, what a cleaned r gives).
fn sweep(first: u64, count: u64, frictionless: bool, thermal: bool) -> (usize, Vec<String>) {
    let mut bad = Vec::new();
    let mut solved = 0;
    for seed in first..first + count {
        let s = scene(seed, frictionless, thermal);
        let pb = problem(&s);
        match pb.solve(s.mu, s.n, &SolveOptions::default()) {
            Ok(_) => solved += 1,
            Err(e) => {
                let mut note = String::new();
                if let Error::Lcp { increment: 1, .. } = e.root() {
                    let (m, r, groups) = first_lcp(&pb, &s);
                    let rmax = r.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                    let tiny: Vec<usize> = (0..r.len()).filter(|&i| r[i] != 0.0 && r[i].abs() <= 1e-12 * rmax).collect();
                    let clean: Vec<f64> = r.iter().map(|&v| if v.abs() <= 1e-12 * rmax { 0.0 } else { v }).collect();
                    let again = lcp::solve(&Lcp { m: &m, r: &clean, groups: &groups }, None, &LcpOptions::default());
                    note = format!(
                        "; LCP n={}, {} round-off entries in r (max |r| {rmax:.3e}); with them zeroed: {}",
                        r.len(),
                        tiny.len(),
                        match again {
                            Ok(sol) => format!("solved ({} pivots)", sol.pivots),
                            Err(f) => format!("{f}"),
                        }
                    );
                }
                bad.push(format!("seed {seed} {s:?}: {e}{note}"));
            }
        }
    }
    (solved, bad)
}

/// Frictionless, non-thermal: the LCP is z = W_nn P + r with W_nn positive
/// definite, a P-matrix LCP, always solvable: every seed must solve.
#[test]
fn contact_fuzz_frictionless_always_solves() {
    let (solved, bad) = sweep(0, 200, true, false);
    assert!(bad.is_empty(), "{solved} solved, {} failed:\n{}", bad.len(), bad.join("\n"));
}

/// With friction, displacement-driven problems whose pairs are still open at
/// increment 1 have r's tangential rows at round-off (|r_i| ~ 1e-17 against
/// gaps ~ 1e-2); the starting basis is then feasible and must be verified as
/// such, not rejected (it once was: "relative residual 1.000e0" in about half
/// of these scenes).
#[test]
fn contact_fuzz_frictional_open_pairs_are_verified() {
    let (solved, bad) = sweep(0, 200, false, false);
    let verification: Vec<&String> = bad.iter().filter(|b| b.contains("failed verification")).collect();
    for b in &verification {
        println!("{b}");
    }
    assert!(verification.is_empty(), "{solved} solved; {} VerificationErrors (of {} failures)", verification.len(), bad.len());
}

/// Frictional and thermal problems: every failure, for the report (a ray
/// termination or a cycling of a frictional or paired LCP is not by itself
/// a proof of a defect: those LCPs need not have a solution).
#[test]
#[ignore = "survey: prints the solver failures on random frictional and thermal contact problems"]
fn contact_fuzz_frictional_and_thermal_survey() {
    for (fr, th) in [(false, false), (true, true), (false, true)] {
        let (solved, bad) = sweep(0, 200, fr, th);
        let mut kinds = std::collections::BTreeMap::new();
        for b in &bad {
            let k = ["failed verification", "ray termination", "cycling", "restart limit", "pivot limit", "pairing swap"]
                .iter()
                .find(|k| b.contains(*k))
                .copied()
                .unwrap_or("other");
            *kinds.entry(k).or_insert(0) += 1;
        }
        println!("frictionless={fr} thermal={th}: {solved} solved, {} failed {kinds:?}", bad.len());
        for b in &bad {
            println!("  {b}");
        }
    }
}

/// Writes the increment-1 LCP (M, r, groups) of the seeds in `TC_DUMP_SEEDS`
/// (comma-separated, frictional non-thermal scenes) to `TC_DUMP_DIR/lcp_<seed>.lcp`
/// (the corpus format of `tc_core::lcp::text`)
/// for an independent check (benchmarks/lcp_milp.py solves them as a MILP):
/// `TC_DUMP_SEEDS=6,22 cargo test -p tc-core --test contact_fuzz dump_lcps -- --ignored`.
#[test]
#[ignore = "tool: dumps LCPs for an independent solver"]
fn dump_lcps() {
    let dir = std::env::var("TC_DUMP_DIR").unwrap_or_else(|_| "/tmp".into());
    let thermal = std::env::var("TC_DUMP_THERMAL").is_ok_and(|v| v == "1");
    for seed in std::env::var("TC_DUMP_SEEDS").unwrap_or_default().split(',').filter(|s| !s.is_empty()) {
        let seed: u64 = seed.trim().parse().expect("a seed");
        let s = scene(seed, false, thermal);
        let pb = problem(&s);
        let (m, r, groups) = first_lcp(&pb, &s);
        let expect = match lcp::solve(&Lcp { m: &m, r: &r, groups: &groups }, None, &LcpOptions::default()) {
            Ok(_) => "solved".to_string(),
            Err(f) => format!("failure {}", failure_kind(&f)),
        };
        let what = format!("contact_fuzz scene seed {seed} ({}), increment-1 LCP", if thermal { "thermal" } else { "frictional" });
        let text = lcp::text::write(&m, &r, &groups, &expect, &[&what]);
        std::fs::write(format!("{dir}/lcp_{seed}.lcp"), text).unwrap();
    }
}

fn failure_kind(f: &lcp::LcpFailure) -> &'static str {
    use lcp::LcpFailure::*;
    match f {
        RayTermination { .. } => "ray",
        PivotLimit { .. } => "pivot-limit",
        Cycling { .. } => "cycling",
        RestartLimit { .. } => "restart-limit",
        SingularSwap { .. } => "singular-swap",
        Input { .. } => "input",
        Verification { .. } => "verification",
    }
}

/// All solutions of a small LCP by enumerating its 2^n complementary bases
/// (residual relative to the problem's scale): the independent check.
fn brute_force(m: &Mat<f64>, r: &[f64]) -> Vec<Vec<f64>> {
    let n = r.len();
    assert!(n <= 20, "2^{n} bases is too many");
    let scale = r.iter().fold(1e-300f64, |a, v| a.max(v.abs()));
    let mut out = Vec::new();
    for mask in 0u32..(1 << n) {
        let idx: Vec<usize> = (0..n).filter(|i| mask & (1 << i) != 0).collect();
        let mut w = vec![0.0; n];
        if !idx.is_empty() {
            let k = idx.len();
            let a = nalgebra::DMatrix::from_fn(k, k, |i, j| m[(idx[i], idx[j])]);
            let b = nalgebra::DVector::from_fn(k, |i, _| -r[idx[i]]);
            let Some(x) = a.lu().solve(&b) else { continue };
            for (i, &ii) in idx.iter().enumerate() {
                w[ii] = x[i];
            }
        }
        let ok = (0..n).all(|i| {
            let z: f64 = r[i] + (0..n).map(|j| m[(i, j)] * w[j]).sum::<f64>();
            w[i] >= -1e-10 * scale && z >= -1e-10 * scale && (w[i] * z).abs() <= 1e-10 * scale * scale
        });
        if ok {
            out.push(w);
        }
    }
    out
}

/// Lemke's method may stop on a ray for a frictional contact LCP that has a
/// solution: such LCPs are not copositive-plus. Seed 6 (Q4 mesh, friction, not
/// thermal, increment 1, 5 pairs, n = 15): enumerating the 2^15 complementary
/// bases finds exactly one solution, every pair closed and sticking; Lemke
/// alone ends on a ray there. The problem's default chain (a fallback method
/// after Lemke) must return that solution, verified, and never the ray.
#[test]
fn contact_fuzz_solvable_lcp_where_lemke_rays_is_solved_by_the_chain() {
    let s = scene(6, false, false);
    let pb = problem(&s);
    let (m, r, groups) = first_lcp(&pb, &s);
    let sols = brute_force(&m, &r);
    assert_eq!(sols.len(), 1, "brute force: one solution");
    let alone = lcp::solve(&Lcp { m: &m, r: &r, groups: &groups }, None, &LcpOptions::default());
    assert!(matches!(alone, Err(lcp::LcpFailure::RayTermination { .. })), "Lemke alone: {:?}", alone.err());
    let out = pb.solve(s.mu, s.n, &SolveOptions::default());
    assert!(out.is_ok(), "seed 6: {:?}", out.err());
}
