//! Body formulations (plane stress, axisymmetric) and the stress-free
//! temperature T_ref, each against an analytic answer: patch tests, free
//! thermal expansion, reactions as totals over the thickness or the
//! circumference, Lamé's thick tube, radial conduction, contact pressure
//! recovery, and the errors that name the body and node.

mod common;

use common::{fix, nodes, temp, STEEL};
use tc_core::body::{Bc, Body, BodySpec, Load};
use tc_core::contact::{NodeRef, Pair};
use tc_core::fe::formulation::c_plane_stress;
use tc_core::{ElementKind, Error, Formulation, Material, Mesh, Problem, RigidMode, SolveOptions};

const AXI: Formulation = Formulation::Axisymmetric;

/// Structured Q8/Q4 mesh of [x0,x1]×[y0,y1] with its interior nodes moved
/// (straight boundaries kept), so that no test relies on a regular grid.
fn distorted(x0: f64, x1: f64, y0: f64, y1: f64, n: usize, kind: ElementKind) -> Mesh {
    let m = Mesh::rectangle(x0, x1, y0, y1, n, n, 1.0, 1.0, kind).unwrap();
    let (hx, hy) = ((x1 - x0) / n as f64, (y1 - y0) / n as f64);
    let eps = 1e-9 * (x1 - x0);
    let mut c = m.coords().to_vec();
    for p in c.iter_mut() {
        let (x, y) = (p[0], p[1]);
        if x > x0 + eps && x < x1 - eps && y > y0 + eps && y < y1 - eps {
            p[0] += 0.12 * hx * (3.1 * x + 1.7 * y).sin();
            p[1] += 0.10 * hy * (2.3 * x - 1.3 * y).cos();
        }
    }
    Mesh::new(c, kind, m.elements().to_vec(), m.boundaries().clone()).unwrap()
}

fn spec(name: &str, mesh: Mesh, mat: Material, form: Formulation) -> BodySpec {
    let mut s = BodySpec::new(name, mesh, mat);
    s.formulation = form;
    s
}

fn all_boundary(mesh: &Mesh) -> Vec<usize> {
    let mut v: Vec<usize> = ["bottom", "right", "top", "left"].iter().flat_map(|b| nodes(mesh, b)).collect();
    v.sort_unstable();
    v.dedup();
    v
}

fn corner(mesh: &Mesh, x: f64, y: f64) -> usize {
    (0..mesh.n_nodes()).find(|&v| (mesh.coords()[v][0] - x).abs() < 1e-12 && (mesh.coords()[v][1] - y).abs() < 1e-12).unwrap()
}

fn amax(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

#[test]
fn plane_stress_patch_test_linear_displacement_gives_constant_stress() {
    for kind in [ElementKind::Q8, ElementKind::Q4] {
        let mesh = distorted(0.0, 2.0, 0.0, 1.5, 3, kind);
        let mat = Material { alpha: 0.0, ..STEEL };
        let ux = |p: [f64; 2]| 1e-3 * (1.0 + 2.0 * p[0] - 0.5 * p[1]);
        let uy = |p: [f64; 2]| 1e-3 * (-0.3 + 0.7 * p[0] + 1.5 * p[1]);
        let mut s = spec("patch", mesh.clone(), mat, Formulation::PlaneStress { thickness: 2.5 });
        for v in all_boundary(&mesh) {
            let p = mesh.coords()[v];
            s.bcs.push(Bc::Displacement { nodes: vec![v], comp: 0, value: Load::new(ux(p), false) });
            s.bcs.push(Bc::Displacement { nodes: vec![v], comp: 1, value: Load::new(uy(p), false) });
        }
        let b = Body::new(s, false, &[]).unwrap();
        let f = b.solve(&[1.0, 1.0], None, None);
        let sig = c_plane_stress(&mat) * nalgebra::Vector3::new(2e-3, 1.5e-3, -0.5e-3 + 0.7e-3);
        let st = b.recover(&f).stress;
        let (mut eu, mut es) = (0.0f64, 0.0f64);
        for (v, p) in mesh.coords().iter().enumerate() {
            eu = eu.max((f.u[2 * v] - ux(*p)).abs()).max((f.u[2 * v + 1] - uy(*p)).abs());
            for i in 0..3 {
                es = es.max((st[v][i] - sig[i]).abs());
            }
            assert_eq!(st[v][3], 0.0, "s_out = 0 in plane stress");
        }
        eprintln!("plane stress patch {kind:?}: max |u − u*| = {eu:.2e}, max |σ − σ*| / |σ*| = {:.2e}", es / sig.amax());
        assert!(eu < 1e-10 * 1e-3 && es < 1e-10 * sig.amax());
    }
}

#[test]
fn plane_stress_free_thermal_expansion() {
    let mesh = distorted(0.0, 2.0, 0.0, 1.5, 2, ElementKind::Q8);
    let dt = 75.0;
    let mut s = spec("plate", mesh.clone(), STEEL, Formulation::PlaneStress { thickness: 0.7 });
    let (o, r) = (corner(&mesh, 0.0, 0.0), corner(&mesh, 2.0, 0.0));
    s.bcs.push(Bc::Displacement { nodes: vec![o], comp: 0, value: Load::default() });
    s.bcs.push(Bc::Displacement { nodes: vec![o, r], comp: 1, value: Load::default() });
    s.bcs.push(Bc::Temperature { nodes: (0..mesh.n_nodes()).collect(), value: Load::new(dt, true) });
    let b = Body::new(s, true, &[]).unwrap();
    let f = b.solve(&[1.0, 1.0], None, None);
    let e = STEEL.alpha * dt; // not (1+ν)αΔT: σ_zz = 0 lets the plate expand freely in z
    let st = b.recover(&f).stress;
    let (mut eu, mut es) = (0.0f64, 0.0f64);
    for (v, p) in mesh.coords().iter().enumerate() {
        eu = eu.max((f.u[2 * v] - e * p[0]).abs()).max((f.u[2 * v + 1] - e * p[1]).abs());
        es = es.max(amax(&st[v]));
    }
    eprintln!(
        "plane stress free expansion: max |u − αΔT x| / (αΔT L) = {:.2e}, max |σ| / (EαΔT) = {:.2e}",
        eu / (2.0 * e),
        es / (STEEL.e * e)
    );
    assert!(eu < 1e-10 * 2.0 * e && es < 1e-10 * STEEL.e * e);
    let (rx, _) = b.reactions(&f, &[1.0, 1.0], None);
    assert!(rx[0].abs() < 1e-8 && rx[1].abs() < 1e-8);
}

#[test]
fn plane_stress_forces_and_stiffness_scale_with_the_thickness() {
    // a bar fixed at x = 0 (and y = 0), tension tx on x = L: reaction −tx·H·t
    let (l, h, tx) = (4.0, 1.5, 12.0);
    let mesh = Mesh::rectangle(0.0, l, 0.0, h, 4, 2, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut out = Vec::new();
    for t in [1.0, 2.5] {
        let mut s = spec("bar", mesh.clone(), STEEL, Formulation::PlaneStress { thickness: t });
        fix(&mut s, "left", 0);
        fix(&mut s, "bottom", 1);
        s.bcs.push(Bc::Traction { boundary: "right".into(), tx: Load::new(tx, true), ty: Load::default() });
        let k = Body::free_stiffness(s.clone()).unwrap();
        let st = Body::solve_standalone(s, 1.0).unwrap();
        let rel = (st.reaction[0] + tx * h * t).abs() / (tx * h * t);
        eprintln!("plane stress t = {t}: reaction {:.10} (−tx H t = {}), rel. error {rel:.2e}", st.reaction[0], -tx * h * t);
        assert!(rel < 1e-12 && st.reaction[1].abs() < 1e-9 * tx * h * t);
        // uniaxial stress: u_x = tx x / E, u_y = −ν tx y / E, independent of t
        for (v, p) in mesh.coords().iter().enumerate() {
            assert!((st.fields.u[2 * v] - tx * p[0] / STEEL.e).abs() < 1e-12 * tx * l / STEEL.e);
            assert!((st.fields.u[2 * v + 1] + STEEL.nu * tx * p[1] / STEEL.e).abs() < 1e-12 * tx * l / STEEL.e);
        }
        out.push((t, k));
    }
    let (k1, k2) = (&out[0].1, &out[1].1);
    let diff = k1.val().iter().zip(k2.val()).map(|(a, b)| (2.5 * a - b).abs()).fold(0.0, f64::max);
    assert!(diff <= 1e-14 * amax(k2.val()), "K(t) = t K(1): {diff:e}");
}

#[test]
fn axisymmetric_free_solid_cylinder_under_uniform_temperature_rise() {
    let (rr, hh, dt) = (3.0, 5.0, 60.0);
    for kind in [ElementKind::Q8, ElementKind::Q4] {
        let mesh = distorted(0.0, rr, 0.0, hh, 3, kind);
        let mut s = spec("cyl", mesh.clone(), STEEL, AXI);
        // only the axial translation is rigid: one u_z support; the axis nodes' u_r is left free
        s.bcs.push(Bc::Displacement { nodes: vec![corner(&mesh, 0.0, 0.0)], comp: 1, value: Load::default() });
        s.bcs.push(Bc::Temperature { nodes: (0..mesh.n_nodes()).collect(), value: Load::new(dt, true) });
        let b = Body::new(s, true, &[]).unwrap();
        let f = b.solve(&[1.0, 1.0], None, None);
        let e = STEEL.alpha * dt;
        let st = b.recover(&f).stress;
        let (mut eu, mut es, mut es_axis, mut n_axis) = (0.0f64, 0.0f64, 0.0f64, 0);
        for (v, p) in mesh.coords().iter().enumerate() {
            eu = eu.max((f.u[2 * v] - e * p[0]).abs()).max((f.u[2 * v + 1] - e * p[1]).abs());
            es = es.max(amax(&st[v]));
            if p[0] == 0.0 {
                es_axis = es_axis.max(amax(&st[v]));
                n_axis += 1;
            }
        }
        let s0 = STEEL.e * e;
        eprintln!(
            "axisymmetric free cylinder {kind:?}: max |u − αΔT x| / (αΔT H) = {:.2e}, max |σ| / (EαΔT) = {:.2e} ({:.2e} on the {n_axis} axis nodes)",
            eu / (e * hh),
            es / s0,
            es_axis / s0
        );
        assert!(n_axis > 0 && eu < 1e-10 * e * hh && es < 1e-10 * s0);
        let (r, _) = b.reactions(&f, &[1.0, 1.0], None);
        assert!(r[0].abs() < 1e-6 && r[1].abs() < 1e-6, "reactions {r:?}");
    }
}

#[test]
fn axisymmetric_axial_tension_reaction_is_the_total_over_the_circumference() {
    // solid cylinder (axis included) and a tube: σ_zz = σ, u_z = σ z/E, u_r = −ν σ r/E
    let (hh, sig) = (4.0, 30.0);
    for (a, b) in [(0.0, 3.0), (2.0, 3.0)] {
        let mesh = distorted(a, b, 0.0, hh, 3, ElementKind::Q8);
        let mut s = spec("cyl", mesh.clone(), STEEL, AXI);
        fix(&mut s, "bottom", 1);
        s.bcs.push(Bc::Traction { boundary: "top".into(), tx: Load::default(), ty: Load::new(sig, true) });
        let st = Body::solve_standalone(s, 1.0).unwrap();
        let total = sig * std::f64::consts::PI * (b * b - a * a);
        let rel = (st.reaction[1] + total).abs() / total;
        let (mut eu, mut es) = (0.0f64, 0.0f64);
        for (v, p) in mesh.coords().iter().enumerate() {
            eu = eu
                .max((st.fields.u[2 * v] + STEEL.nu * sig * p[0] / STEEL.e).abs())
                .max((st.fields.u[2 * v + 1] - sig * p[1] / STEEL.e).abs());
            let s4 = st.recovered.stress[v];
            es = es.max(s4[0].abs()).max((s4[1] - sig).abs()).max(s4[2].abs()).max(s4[3].abs());
        }
        eprintln!(
            "axisymmetric tension r ∈ [{a}, {b}]: reaction {:.10} vs −σπ(b²−a²) = {:.10} (rel {rel:.2e}); max |u − u*| / (σH/E) = {:.2e}; max |σ − σ*| / σ = {:.2e}",
            st.reaction[1],
            -total,
            eu / (sig * hh / STEEL.e),
            es / sig
        );
        assert!(rel < 1e-12 && eu < 1e-10 * sig * hh / STEEL.e && es < 1e-10 * sig);
    }
}

/// Lamé, plane-strain ends (u_z = 0 on z = 0 and z = H): nodal u_r and σ_θθ errors.
fn lame(nx: usize) -> (f64, f64, f64) {
    let (a, b, p, hh) = (10.0, 20.0, 50.0, 2.0);
    let mesh = Mesh::rectangle(a, b, 0.0, hh, nx, 1, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s = spec("tube", mesh.clone(), STEEL, AXI);
    fix(&mut s, "bottom", 1);
    fix(&mut s, "top", 1);
    s.bcs.push(Bc::Pressure { boundary: "left".into(), p: Load::new(p, true) });
    let st = Body::solve_standalone(s, 1.0).unwrap();
    let (e, nu) = (STEEL.e, STEEL.nu);
    let ca = p * a * a / (b * b - a * a);
    let cb = p * a * a * b * b / (b * b - a * a);
    let ur = |r: f64| (1.0 + nu) / e * ((1.0 - 2.0 * nu) * ca * r + cb / r);
    let stt = |r: f64| ca + cb / (r * r);
    let (mut eu, mut es, mut ez) = (0.0f64, 0.0f64, 0.0f64);
    for (v, q) in mesh.coords().iter().enumerate() {
        eu = eu.max((st.fields.u[2 * v] - ur(q[0])).abs());
        ez = ez.max(st.fields.u[2 * v + 1].abs());
        es = es.max((st.recovered.stress[v][3] - stt(q[0])).abs());
    }
    // σ_rr = −p at r = a: the pressure is applied per unit area of the ring
    let inner: Vec<usize> = nodes(&mesh, "left");
    let srr = inner.iter().map(|&v| (st.recovered.stress[v][0] + p).abs()).fold(0.0, f64::max);
    assert!(ez < 1e-12 * ur(a), "u_z = 0");
    (eu / ur(a), es / stt(a), srr / p)
}

#[test]
fn axisymmetric_thick_tube_under_internal_pressure_matches_lame() {
    let res: Vec<(usize, (f64, f64, f64))> = [2usize, 4, 8].iter().map(|&n| (n, lame(n))).collect();
    for (n, (eu, es, er)) in &res {
        eprintln!("Lamé tube, {n}×1 Q8: max |u_r − u_r*| / u_r*(a) = {eu:.2e}, max |σ_θθ − σ_θθ*| / σ_θθ*(a) = {es:.2e}, |σ_rr(a) + p| / p = {er:.2e}");
    }
    let rate = |f: fn(&(f64, f64, f64)) -> f64| res.windows(2).map(|w| (f(&w[0].1) / f(&w[1].1)).log2()).collect::<Vec<f64>>();
    let (ru, rs, rr) = (rate(|e| e.0), rate(|e| e.1), rate(|e| e.2));
    eprintln!("Lamé tube: rates u_r {ru:?}, nodal σ_θθ {rs:?}, σ_rr(a) {rr:?}");
    // nodal displacements converge at O(h⁴) (superconvergent), nodal stresses at O(h²)
    assert!(res[1].1 .0 <= 1e-4 && res[2].1 .0 <= 1e-5, "u_r: {res:?}");
    assert!(ru.iter().all(|&r| r >= 3.5), "u_r rates {ru:?}");
    assert!(res[2].1 .1 <= 5e-3 && rs.iter().chain(&rr).all(|&r| r >= 1.5), "stress rates {rs:?} {rr:?}");
}

#[test]
fn axisymmetric_radial_conduction_in_a_tube() {
    let (a, b, ta, tb, k): (f64, f64, f64, f64, f64) = (10.0, 20.0, 150.0, 20.0, STEEL.k);
    let mesh = Mesh::rectangle(a, b, 0.0, 3.0, 6, 1, 1.0, 1.0, ElementKind::Q8).unwrap();
    let solve = |bcs: Vec<Bc>| {
        let mut s = spec("tube", mesh.clone(), STEEL, AXI);
        fix(&mut s, "bottom", 1);
        s.bcs.extend(bcs);
        Body::solve_standalone(s, 1.0).unwrap()
    };
    let temps = |b: &str, v: f64| Bc::Temperature { nodes: nodes(&mesh, b), value: Load::new(v, true) };
    let err = |t: &[f64], exact: &dyn Fn(f64) -> f64| {
        mesh.coords().iter().enumerate().map(|(v, p)| (t[v] - exact(p[0])).abs()).fold(0.0, f64::max) / (ta - tb).abs()
    };
    // T(a) = T_a, T(b) = T_b: T = T_a + (T_b − T_a) ln(r/a)/ln(b/a)
    let st = solve(vec![temps("left", ta), temps("right", tb)]);
    let e1 = err(&st.fields.t, &|r| ta + (tb - ta) * (r / a).ln() / (b / a).ln());
    // heat flux q0 into the bore, T(b) = T_b: T = T_b + q0 a/k ln(b/r) (weights the flux by 2πa)
    let q0 = (ta - tb) * k / (a * (b / a).ln());
    let st = solve(vec![Bc::HeatFlux { boundary: "left".into(), q: Load::new(q0, true) }, temps("right", tb)]);
    let e2 = err(&st.fields.t, &|r| tb + q0 * a / k * (b / r).ln());
    // T(a) = T_a, convection h to T∞ on r = b: T = T_a + C ln(r/a), C = −h(T_a − T∞)/(k/b + h ln(b/a))
    let (h, tinf) = (0.004, 20.0);
    let c = -h * (ta - tinf) / (k / b + h * (b / a).ln());
    let st = solve(vec![temps("left", ta), Bc::Convection { boundary: "right".into(), h, t_inf: Load::new(tinf, true) }]);
    let e3 = err(&st.fields.t, &|r| ta + c * (r / a).ln());
    eprintln!(
        "axisymmetric conduction, 6×1 Q8: max |T − T*| / |T_a − T_b| = {e1:.2e} (Dirichlet), {e2:.2e} (bore flux), {e3:.2e} (convection)"
    );
    assert!(e1 <= 1e-4 && e2 <= 1e-4 && e3 <= 1e-4);
}

#[test]
fn axisymmetric_stiffness_has_only_the_axial_translation_as_kernel() {
    for a in [0.0, 2.0] {
        let mesh = distorted(a, 3.0, 0.0, 2.0, 2, ElementKind::Q8);
        let g = tc_core::fe::assembly::assemble("b", &mesh, &STEEL, &AXI, 3).unwrap();
        let n = mesh.n_nodes();
        let mut k = nalgebra::DMatrix::<f64>::zeros(2 * n, 2 * n);
        tc_core::fe::sparse::for_each(&g.kuu, |r, c, v| k[(r, c)] += v);
        assert!((&k - k.transpose()).amax() < 1e-12 * k.amax());
        let ev = k.clone().symmetric_eigenvalues();
        assert!(ev.iter().all(|&l| l > -1e-9 * k.amax()));
        assert_eq!(ev.iter().filter(|&&l| l.abs() < 1e-8 * k.amax()).count(), 1, "r ∈ [{a}, 3]");
        let tz = nalgebra::DVector::from_fn(2 * n, |d, _| if d % 2 == 1 { 1.0 } else { 0.0 });
        assert!((&k * tz).amax() < 1e-9 * k.amax());
    }
    // the supports check knows it: u_z held on one node is enough, tx/rz need not be declared
    let mesh = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 1, 1, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s = spec("b", mesh.clone(), STEEL, AXI);
    s.bcs.push(Bc::Displacement { nodes: vec![0], comp: 1, value: Load::default() });
    assert!(Body::new(s, false, &[]).is_ok());
    let e = Body::new(spec("free", mesh, STEEL, AXI), false, &[]).err().unwrap();
    assert!(matches!(e, Error::FreeRigidModes { ref body, ref modes } if body == "free" && modes == "ty"), "{e}");
}

/// A block on a rigid floor pressed by a pressure p on its top, frictionless,
/// held by its contact alone (free mode ty): the recovered contact pressure is p.
fn pressed(form: Formulation, x0: f64, x1: f64) -> (f64, f64, f64) {
    let (hh, p) = (2.0, 8.0);
    let mesh = Mesh::rectangle(x0, x1, 0.0, hh, 4, 2, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s = spec("block", mesh.clone(), STEEL, form);
    if !form.is_axisymmetric() {
        // u_x = 0 on x = 0 (two nodes: no tx, no rz); an axisymmetric body has neither mode
        s.bcs.push(Bc::Displacement { nodes: vec![corner(&mesh, x0, 0.0), corner(&mesh, x0, hh)], comp: 0, value: Load::default() });
    }
    s.free_modes = vec![RigidMode::Ty];
    s.bcs.push(Bc::Pressure { boundary: "top".into(), p: Load::new(p, true) });
    let pairs = nodes(&mesh, "bottom").iter().map(|&v| Pair::rigid(NodeRef { body: 0, node: v }, [0.0, -1.0], 0.0, None)).collect();
    let pb = Problem::new(vec![s], pairs, 1024.0).unwrap();
    let sol = pb.solve(0.0, 1, &SolveOptions::default()).unwrap();
    let inc = sol.increments.last().unwrap();
    let total: f64 = inc.contact.normal_force.iter().sum();
    let ep = inc.pressure.iter().map(|q| (q - p).abs()).fold(0.0, f64::max) / p;
    let area = match form {
        Formulation::Axisymmetric => std::f64::consts::PI * (x1 * x1 - x0 * x0),
        Formulation::PlaneStress { thickness } => (x1 - x0) * thickness,
        Formulation::PlaneStrain => x1 - x0,
    };
    (total, p * area, ep)
}

#[test]
fn contact_forces_are_totals_and_the_recovered_pressure_is_per_unit_area() {
    for (form, x0, x1) in
        [(Formulation::PlaneStrain, 0.0, 3.0), (Formulation::PlaneStress { thickness: 1.7 }, 0.0, 3.0), (AXI, 0.0, 3.0), (AXI, 1.0, 3.0)]
    {
        let (total, expected, ep) = pressed(form, x0, x1);
        eprintln!("{}, x ∈ [{x0}, {x1}]: ΣP = {total:.9} (p·area = {expected:.9}), max |p_contact − p| / p = {ep:.2e}", form.name());
        assert!((total - expected).abs() < 1e-8 * expected && ep < 1e-8, "{form:?}");
    }
}

#[test]
fn t_ref_uniform_reference_temperature_is_stress_free_and_only_the_excess_counts() {
    let forms = [Formulation::PlaneStrain, Formulation::PlaneStress { thickness: 2.0 }, AXI];
    for form in forms {
        let (x0, x1) = if form.is_axisymmetric() { (2.0, 5.0) } else { (0.0, 3.0) };
        let mesh = distorted(x0, x1, 0.0, 2.0, 2, ElementKind::Q8);
        // over-constrained (x held on both sides, y at the bottom) and loaded by a traction
        // θ prescribed on every node (exactly uniform), or on the left with convection to θ on the right
        let build = |t_ref: f64, theta: f64, tx: f64, everywhere: bool| {
            let mut s = spec("b", mesh.clone(), STEEL, form);
            s.t_ref = t_ref;
            fix(&mut s, "left", 0);
            fix(&mut s, "right", 0);
            fix(&mut s, "bottom", 1);
            if everywhere {
                s.bcs.push(Bc::Temperature { nodes: (0..mesh.n_nodes()).collect(), value: Load::new(theta, false) });
            } else {
                temp(&mut s, "left", Load::new(theta, false));
                s.bcs.push(Bc::Convection { boundary: "right".into(), h: 1.0, t_inf: Load::new(theta, false) });
            }
            s.bcs.push(Bc::Traction { boundary: "top".into(), tx: Load::new(tx, false), ty: Load::new(-3.0 * tx, false) });
            Body::solve_standalone(s, 1.0).unwrap()
        };
        // θ ≡ T_ref: no thermal load at all, u, σ and the reactions vanish exactly
        let st = build(120.0, 120.0, 0.0, true);
        assert!(st.fields.t.iter().all(|&t| t == 120.0), "uniform θ");
        assert!(amax(&st.fields.u) == 0.0, "{}: u = 0", form.name());
        assert!(st.recovered.stress.iter().all(|s| amax(s) == 0.0), "{}: σ = 0", form.name());
        assert!(st.reaction == [0.0, 0.0]);
        // θ = T_ref + ΔT behaves as θ = ΔT with T_ref = 0
        let (a, b) = (build(50.0, 150.0, 4.0, false), build(0.0, 100.0, 4.0, false));
        let du = a.fields.u.iter().zip(&b.fields.u).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / amax(&b.fields.u);
        let sa: Vec<f64> = a.recovered.stress.iter().flatten().copied().collect();
        let sb: Vec<f64> = b.recovered.stress.iter().flatten().copied().collect();
        let ds = sa.iter().zip(&sb).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / amax(&sb);
        let dr = (0..2).map(|c| (a.reaction[c] - b.reaction[c]).abs()).fold(0.0, f64::max) / amax(&b.reaction);
        eprintln!(
            "{}: T_ref = 50, θ = 150 vs T_ref = 0, θ = 100: rel. differences u {du:.1e}, σ {ds:.1e}, reactions {dr:.1e}",
            form.name()
        );
        assert!(du < 1e-12 && ds < 1e-12 && dr < 1e-12, "{}: {du:e} {ds:e} {dr:e}", form.name());
    }
    // no thermal load: θ ≡ 0, so T_ref = 20 acts as a uniform ΔT = −20 (free plane-strain plate shrinks)
    let mesh = Mesh::rectangle(0.0, 2.0, 0.0, 1.0, 2, 1, 1.0, 1.0, ElementKind::Q8).unwrap();
    let mut s = BodySpec::new("cold", mesh.clone(), STEEL);
    s.t_ref = 20.0;
    s.bcs.push(Bc::Displacement { nodes: vec![corner(&mesh, 0.0, 0.0)], comp: 0, value: Load::default() });
    s.bcs.push(Bc::Displacement { nodes: vec![corner(&mesh, 0.0, 0.0), corner(&mesh, 2.0, 0.0)], comp: 1, value: Load::default() });
    assert!(!s.has_thermal_load());
    let st = Body::solve_standalone(s, 1.0).unwrap();
    let e = -(1.0 + STEEL.nu) * STEEL.alpha * 20.0;
    for (v, p) in mesh.coords().iter().enumerate() {
        assert!((st.fields.u[2 * v] - e * p[0]).abs() < 1e-10 * 2.0 * e.abs());
        assert!(
            (st.recovered.stress[v][3] - STEEL.e * STEEL.alpha * 20.0).abs() < 1e-9 * STEEL.e * STEEL.alpha * 20.0,
            "σ_zz = −Eα(0 − T_ref)"
        );
    }
}

#[test]
fn bad_formulation_input_is_named() {
    let mesh = Mesh::rectangle(-1.0, 1.0, 0.0, 1.0, 2, 1, 1.0, 1.0, ElementKind::Q4).unwrap();
    for t in [0.0, -2.0, f64::NAN] {
        let e = Body::new(spec("plate", mesh.clone(), STEEL, Formulation::PlaneStress { thickness: t }), false, &[]).err().unwrap();
        assert!(matches!(e, Error::Input { ref what } if what.contains("body 'plate'") && what.contains("thickness")), "{e}");
    }
    let e = Body::new(spec("ring", mesh.clone(), STEEL, AXI), false, &[]).err().unwrap();
    assert!(matches!(e, Error::NegativeRadius { ref body, node: 0, r } if body == "ring" && r == -1.0), "{e}");
    assert!(e.to_string().contains("body 'ring': node 0 has r = -1"), "{e}");
    let half = Mesh::rectangle(0.0, 1.0, 0.0, 1.0, 1, 1, 1.0, 1.0, ElementKind::Q4).unwrap();
    let mut s = spec("ring", half.clone(), STEEL, AXI);
    s.free_modes = vec![RigidMode::Ty, RigidMode::Rz];
    let e = Body::new(s, false, &[]).err().unwrap();
    assert!(e.to_string().contains("'rz'") && e.to_string().contains("body 'ring'"), "{e}");
    let mut s = BodySpec::new("hot", half.clone(), STEEL);
    s.t_ref = f64::INFINITY;
    assert!(matches!(Body::new(s, false, &[]), Err(Error::NonFinite { .. })));
    // a pair between bodies of different formulations
    let mk = |name: &str, y0: f64, form: Formulation| {
        let m = Mesh::rectangle(0.0, 1.0, y0, y0 + 1.0, 1, 1, 1.0, 1.0, ElementKind::Q4).unwrap();
        let mut s = spec(name, m, STEEL, form);
        fix(&mut s, "left", 0);
        fix(&mut s, if y0 < 0.0 { "bottom" } else { "top" }, 1);
        s
    };
    let b1 = mk("up", 0.0, AXI);
    let b2 = mk("down", -1.0, Formulation::PlaneStress { thickness: 2.0 });
    let (top, bot) = (nodes(&b2.mesh, "top"), nodes(&b1.mesh, "bottom"));
    let pairs = bot
        .iter()
        .zip(&top)
        .map(|(&v, &w)| Pair::node_to_node(NodeRef { body: 0, node: v }, NodeRef { body: 1, node: w }, [0.0, -1.0], 0.0))
        .collect();
    let e = Problem::new(vec![b1, b2], pairs, 64.0).err().unwrap();
    assert!(matches!(e, Error::Pair { pair: 0, .. }), "{e}");
    assert!(e.to_string().contains("'up' is axisymmetric and 'down' is plane_stress (thickness 2)"), "{e}");
}
