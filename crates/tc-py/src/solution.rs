//! A solution as the dict ``Problem.solve`` returns (keys documented in
//! python/thermocontact/results.py and docs/output.md).

use numpy::ndarray::{Array1, Array2, Array3};
use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use tc_core::lcp::StartKind;
use tc_core::{Increment, Problem as CoreProblem, Solution, Status};

pub fn solution_dict<'py>(py: Python<'py>, pb: &CoreProblem, sol: &Solution) -> PyResult<Bound<'py, PyDict>> {
    let k = sol.increments.len();
    let p = pb.pairs.len();
    let d = PyDict::new(py);
    d.set_item("mu", sol.mu)?;
    d.set_item("method", sol.method.name())?;
    d.set_item("increments", k)?;
    let end = sol.history.end_time();
    let end = if end > 0.0 { end } else { 1.0 };
    d.set_item("load_factor", Array1::from_iter(sol.increments.iter().map(|i| i.time / end)).into_pyarray(py))?;
    d.set_item("time", Array1::from_iter(sol.increments.iter().map(|i| i.time)).into_pyarray(py))?;
    d.set_item("step", Array1::from_iter(sol.increments.iter().map(|i| i.step as i64 + 1)).into_pyarray(py))?;
    let xy: Vec<[f64; 2]> = pb.pairs.iter().map(|q| pb.bodies[q.a.body].spec.mesh.coords()[q.a.node]).collect();
    d.set_item("pair_x", Array1::from_iter(xy.iter().map(|c| c[0])).into_pyarray(py))?;
    d.set_item("pair_y", Array1::from_iter(xy.iter().map(|c| c[1])).into_pyarray(py))?;
    let grid = |f: &dyn Fn(&Increment) -> &Vec<f64>| Array2::from_shape_fn((k, p), |(a, b)| f(&sol.increments[a])[b]);
    d.set_item("P", grid(&|i| &i.contact.normal_force).into_pyarray(py))?;
    d.set_item("S_T", grid(&|i| &i.contact.tangential_force).into_pyarray(py))?;
    d.set_item("Q", grid(&|i| &i.contact.heat_flow).into_pyarray(py))?;
    d.set_item("gap", grid(&|i| &i.contact.gap).into_pyarray(py))?;
    d.set_item("slip", grid(&|i| &i.contact.slip).into_pyarray(py))?;
    d.set_item("pressure", grid(&|i| &i.pressure).into_pyarray(py))?;
    d.set_item("shear", grid(&|i| &i.shear).into_pyarray(py))?;
    d.set_item("T1", grid(&|i| &i.t1).into_pyarray(py))?;
    d.set_item("T2", grid(&|i| &i.t2).into_pyarray(py))?;
    d.set_item("conductance", grid(&|i| &i.conductance).into_pyarray(py))?;
    d.set_item("area", Array1::from_iter(pb.areas.iter().copied()).into_pyarray(py))?;
    d.set_item("method_used", sol.increments.iter().map(|i| i.contact.stats.method).collect::<Vec<_>>())?;
    d.set_item("sub_increments", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.sub_increments as i64)).into_pyarray(py))?;
    d.set_item("thermal_change", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.thermal_change)).into_pyarray(py))?;
    let code = |s: Status| s as i8;
    d.set_item("status", Array2::from_shape_fn((k, p), |(a, b)| code(sol.increments[a].contact.status[b])).into_pyarray(py))?;
    d.set_item("pivots", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.pivots as i64)).into_pyarray(py))?;
    d.set_item("lcp_seconds", Array1::from_iter(sol.increments.iter().map(|i| i.lcp_seconds)).into_pyarray(py))?;
    d.set_item("iterations", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.iterations as i64)).into_pyarray(py))?;
    d.set_item("penetration", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.penetration)).into_pyarray(py))?;
    d.set_item("elastic_slip", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.elastic_slip)).into_pyarray(py))?;
    d.set_item("restarts", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.restarts as i64)).into_pyarray(py))?;
    d.set_item("warm", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.start != StartKind::Cold)).into_pyarray(py))?;
    d.set_item("residual", Array1::from_iter(sol.increments.iter().map(|i| i.contact.stats.residual)).into_pyarray(py))?;
    d.set_item(
        "thermal_violations",
        Array1::from_iter(sol.increments.iter().map(|i| i.contact.heat_reversed.len() as i64)).into_pyarray(py),
    )?;
    d.set_item(
        "support_residual",
        Array1::from_iter(sol.increments.iter().map(|i| i.support_residual.iter().cloned().fold(0.0, f64::max))).into_pyarray(py),
    )?;
    let nm = pb.modes.len();
    d.set_item("rigid", Array2::from_shape_fn((k, nm), |(a, b)| sol.increments[a].contact.phi[b]).into_pyarray(py))?;
    // the thermal modes' levels c (°C): each such body's uniform temperature
    // above its artificial support (formulation.md §9.1); 0 columns without
    let names = pb.thermal_mode_bodies();
    let level = |a: usize, b: usize| sol.increments[a].contact.thermal_modes.get(b).copied().unwrap_or(0.0);
    d.set_item("thermal_modes", Array2::from_shape_fn((k, names.len()), |(a, b)| level(a, b)).into_pyarray(py))?;
    d.set_item("thermal_mode_bodies", names.to_vec())?;
    let support = |n: &String| pb.bodies.iter().find(|b| b.name() == n).and_then(|b| b.thermal_mode.as_ref()).map(|m| m.support as i64);
    d.set_item("thermal_mode_nodes", names.iter().map(|n| support(n).unwrap_or(-1)).collect::<Vec<_>>())?;
    d.set_item("lcp_size", sol.lcp_size)?;
    d.set_item("friction_rows", sol.friction_rows)?;
    d.set_item("thermal_rows", sol.thermal_rows)?;
    let bodies = PyList::empty(py);
    for (b, body) in pb.bodies.iter().enumerate() {
        let n = body.n_nodes();
        let bd = PyDict::new(py);
        bd.set_item("name", body.name())?;
        bd.set_item("u", Array3::from_shape_fn((k, n, 2), |(a, i, j)| sol.increments[a].fields[b].u[2 * i + j]).into_pyarray(py))?;
        bd.set_item("T", Array2::from_shape_fn((k, n), |(a, i)| sol.increments[a].fields[b].t[i]).into_pyarray(py))?;
        let mut st = Array3::<f64>::zeros((k, n, 4));
        let mut fl = Array3::<f64>::zeros((k, n, 2));
        for (a, inc) in sol.increments.iter().enumerate() {
            let rec = body.recover(&inc.fields[b]);
            let (s, q) = (rec.stress, rec.flux);
            for i in 0..n {
                for j in 0..4 {
                    st[(a, i, j)] = s[i][j];
                }
                fl[(a, i, 0)] = q[i][0];
                fl[(a, i, 1)] = q[i][1];
            }
        }
        bd.set_item("stress", st.into_pyarray(py))?;
        bd.set_item("flux", fl.into_pyarray(py))?;
        bd.set_item("reaction", Array2::from_shape_fn((k, 2), |(a, j)| sol.increments[a].reactions[b][j]).into_pyarray(py))?;
        bodies.append(bd)?;
    }
    d.set_item("bodies", bodies)?;
    let t = &sol.timings;
    let td = PyDict::new(py);
    for (name, v) in [
        ("assembly", t.assembly),
        ("factorization", t.factorization),
        ("condensation", t.condensation),
        ("lcp_build", t.lcp_build),
        ("lcp", t.lcp),
        ("recovery", t.recovery),
    ] {
        td.set_item(name, v)?;
    }
    d.set_item("timings", td)?;
    Ok(d)
}
