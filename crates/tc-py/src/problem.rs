//! `Problem`: bodies plus contact pairs. Set up once (assembly, factorisation,
//! condensation) and solved per friction coefficient. The bodies are held by
//! reference: a body changed after it joined sets the problem up again.
//! Safe to share between threads: set-up is serialised by a lock taken
//! without the GIL, solves of a set-up problem run concurrently.

use std::sync::{Arc, Mutex, MutexGuard};

use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::body::{BodySpec, Load};
use tc_core::contact::{NodeRef, Pair, Partner, RigidMotion};
use tc_core::{History, HistoryPoint, Problem as CoreProblem};

use crate::body::Body;
use crate::convert;
use crate::errors::{guarded, input, ContactError};
use crate::options;
use crate::solution::solution_dict;

fn contact_err(s: String) -> PyErr {
    ContactError::new_err(format!("add_pairs: {s}"))
}

/// What the lock guards: the pairs and the set-up problem with the body
/// revisions it was built from.
struct State {
    pairs: Vec<Pair>,
    built: Option<(Arc<CoreProblem>, Vec<u64>)>,
}

/// Bodies plus node-to-node contact pairs; ``setup`` factorises and condenses
/// once, ``solve`` runs the load increments for one friction coefficient.
#[pyclass(module = "thermocontact._core", frozen, subclass)]
pub struct Problem {
    bodies: Vec<Py<Body>>,
    memory_limit_mb: f64,
    state: Mutex<State>,
}

impl Problem {
    fn lock(&self) -> MutexGuard<'_, State> {
        // a panic inside the core is caught and reported; the state stays usable
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The current specs and revisions of the bodies (needs the GIL).
    fn snapshot(&self, py: Python<'_>) -> (Vec<BodySpec>, Vec<u64>) {
        self.bodies
            .iter()
            .map(|b| {
                let b = b.borrow(py);
                (b.spec.clone(), b.revision)
            })
            .unzip()
    }

    /// The set-up problem, built anew when a pair was added or a body changed.
    fn built(&self, py: Python<'_>) -> PyResult<Arc<CoreProblem>> {
        let (specs, revisions) = self.snapshot(py);
        let lim = self.memory_limit_mb;
        guarded(py, move || {
            let mut st = self.lock();
            if let Some((pb, rev)) = &st.built {
                if *rev == revisions {
                    return Ok(pb.clone());
                }
            }
            let pb = Arc::new(CoreProblem::new(specs, st.pairs.clone(), lim)?);
            st.built = Some((pb.clone(), revisions));
            Ok(pb)
        })
    }
}

/// What ``on_increment`` is told about an increment.
fn increment_info<'py>(py: Python<'py>, inc: &tc_core::Increment) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let st = &inc.contact.stats;
    d.set_item("time", inc.time)?;
    d.set_item("step", inc.step + 1)?;
    d.set_item("pivots", st.pivots)?;
    d.set_item("restarts", st.restarts)?;
    d.set_item("residual", st.residual)?;
    d.set_item("method", st.method)?;
    d.set_item("sub_increments", st.sub_increments)?;
    d.set_item("lcp_seconds", inc.lcp_seconds)?;
    let count = |s: tc_core::Status| inc.contact.status.iter().filter(|x| **x == s).count();
    d.set_item("open", count(tc_core::Status::Open))?;
    d.set_item("stick", count(tc_core::Status::Stick))?;
    d.set_item("slip", count(tc_core::Status::Slip))?;
    Ok(d)
}

/// A load history from its dict: ``time`` (K,), ``amplitudes`` (K, C) with
/// column 0 the constant 1, optional ``step`` (K,) 1-based.
fn history_of(d: &Bound<'_, PyDict>) -> PyResult<History> {
    let get = |k: &str| d.get_item(k).ok().flatten();
    let time = get("time").ok_or_else(|| input("history: missing 'time'"))?;
    let amps = get("amplitudes").ok_or_else(|| input("history: missing 'amplitudes'"))?;
    let times: Vec<f64> = time.extract().map_err(|e| input(format!("history.time: {e}")))?;
    let amps: Vec<Vec<f64>> = amps.extract().map_err(|e| input(format!("history.amplitudes: {e}")))?;
    let steps: Vec<usize> = match get("step") {
        Some(s) => s.extract().map_err(|e| input(format!("history.step: {e}")))?,
        None => vec![1; times.len()],
    };
    if amps.len() != times.len() || steps.len() != times.len() {
        return Err(input("history: time, step and amplitudes must have one entry per increment"));
    }
    if steps.contains(&0) {
        return Err(input("history.step: steps are numbered from 1"));
    }
    let initial: Option<Vec<f64>> = match get("initial") {
        Some(a) => Some(a.extract().map_err(|e| input(format!("history.initial: {e}")))?),
        None => None,
    };
    let h = History {
        points: times.into_iter().zip(steps).zip(amps).map(|((time, step), amps)| HistoryPoint { time, step: step - 1, amps }).collect(),
        initial,
    };
    h.check().map_err(|e| input(format!("history: {e}")))?;
    Ok(h)
}

/// A rigid obstacle's motion from its dict.
fn motion_of(d: &Bound<'_, PyDict>) -> PyResult<RigidMotion> {
    let mut m = RigidMotion::default();
    for (k, v) in d.iter() {
        let k: String = k.extract()?;
        match k.as_str() {
            "ux" => m.ux = convert::load(&v, "rigid_motion.ux", contact_err)?,
            "uy" => m.uy = convert::load(&v, "rigid_motion.uy", contact_err)?,
            "rotation" => m.rotation = convert::load(&v, "rigid_motion.rotation", contact_err)?,
            "center" => {
                let c: [f64; 2] = v.extract().map_err(|e| contact_err(format!("rigid_motion.center: {e}")))?;
                m.center = c;
            }
            other => return Err(contact_err(format!("rigid_motion: unknown key '{other}' (ux, uy, rotation, center)"))),
        }
    }
    Ok(m)
}

#[pymethods]
impl Problem {
    #[new]
    #[pyo3(signature = (bodies, memory_limit_mb=2048.0))]
    fn new(bodies: Vec<Py<Body>>, memory_limit_mb: f64) -> PyResult<Self> {
        if !(memory_limit_mb > 0.0) {
            return Err(input(format!("memory_limit_mb = {memory_limit_mb} must be > 0")));
        }
        Ok(Problem { bodies, memory_limit_mb, state: Mutex::new(State { pairs: Vec::new(), built: None }) })
    }

    /// Pairs between body1's nodes and body2's (or a rigid fixed body when
    /// body2 is None). normals (p,2) or one (2,) for all: outward unit normal of
    /// body1 at each pair; gaps (p,) or one value, mm. Array-likes are accepted.
    /// Q is the heat flowing from body 1 into body 2 (either sign). ``thermal``:
    /// the thermal contact law as a dict (``{"law": "perfect"}``, the default;
    /// ``"insulated"``; ``{"law": "conductance", "h": ...}`` or ``h0, p0, m``
    /// or ``table``, optionally with ``"gap": {...}``); ``areas``: each pair's
    /// tributary area (mm; default ∫N ds of its node over body 1's contact edges).
    /// Loads over the history are a number (constant) or a list of ``[channel,
    /// value]`` pairs: ``rigid_temperature`` may be one (then its ramp flag is
    /// ignored); ``rigid_motion`` = ``{"ux": .., "uy": .., "rotation": ..,
    /// "center": [x, y]}`` moves the rigid obstacle (small rotation about
    /// center, rad); ``gap_change`` is added to every pair's gap (an
    /// interference ramped over a step: ``[[channel, -delta]]``).
    #[pyo3(signature = (body1, nodes1, body2, nodes2, normals, gaps, rigid_temperature=None, rigid_temperature_ramp=false, *,
        thermal=None, areas=None, rigid_motion=None, gap_change=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_pairs(
        &self,
        py: Python<'_>,
        body1: usize,
        nodes1: &Bound<'_, PyAny>,
        body2: Option<usize>,
        nodes2: Option<&Bound<'_, PyAny>>,
        normals: &Bound<'_, PyAny>,
        gaps: &Bound<'_, PyAny>,
        rigid_temperature: Option<&Bound<'_, PyAny>>,
        rigid_temperature_ramp: bool,
        thermal: Option<&Bound<'_, PyDict>>,
        areas: Option<&Bound<'_, PyAny>>,
        rigid_motion: Option<&Bound<'_, PyDict>>,
        gap_change: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let law = crate::thermal::law(thermal)?;
        let rigid_temperature: Option<Load> = match rigid_temperature {
            Some(t) => Some(match t.extract::<f64>() {
                Ok(v) => Load::new(v, rigid_temperature_ramp),
                Err(_) => convert::load(t, "rigid_temperature", contact_err)?,
            }),
            None => None,
        };
        let gap_load = gap_change.map(|g| convert::load(g, "gap_change", contact_err)).transpose()?.unwrap_or_default();
        let motion = rigid_motion.map(motion_of).transpose()?;
        if body2.is_some() && motion.is_some() {
            return Err(contact_err("rigid_motion applies to a rigid body (body2=None) only".into()));
        }
        let n1 = convert::indices(nodes1, "nodes1", contact_err)?;
        let p = n1.len();
        // a single normal or gap is broadcast to every pair
        let nrv = convert::floats(normals, &[p, 2], "normals", contact_err)?;
        let g = convert::floats(gaps, &[p], "gaps", contact_err)?;
        let n2: Option<Vec<usize>> = nodes2.map(|a| convert::indices(a, "nodes2", contact_err)).transpose()?;
        if body2.is_some() != n2.is_some() || n2.as_ref().is_some_and(|v| v.len() != p) {
            return Err(contact_err("body2 and nodes2 must be given together, with one node per pair".into()));
        }
        if body2.is_some() && rigid_temperature.is_some() {
            return Err(contact_err("rigid_temperature applies to a rigid body (body2=None) only".into()));
        }
        let area: Option<Vec<f64>> = areas.map(|a| convert::floats(a, &[p], "areas", contact_err)).transpose()?;
        let new: Vec<Pair> = (0..p)
            .map(|i| {
                let (a, normal) = (NodeRef { body: body1, node: n1[i] }, [nrv[2 * i], nrv[2 * i + 1]]);
                let mut pair = match (&body2, &n2) {
                    (Some(b), Some(v)) => Pair::node_to_node(a, NodeRef { body: *b, node: v[i] }, normal, g[i]),
                    _ => {
                        let mut q = Pair::rigid(a, normal, g[i], rigid_temperature.clone());
                        q.partner = Partner::Rigid { temperature: rigid_temperature.clone(), motion: motion.clone() };
                        q
                    }
                };
                pair.thermal = law.clone();
                pair.gap_load = gap_load.clone();
                pair.area = area.as_ref().map(|v| v[i]);
                pair
            })
            .collect();
        py.detach(|| {
            let mut st = self.lock();
            st.pairs.extend(new);
            st.built = None;
        });
        Ok(())
    }

    /// Pairs of a non-matching interface by dual mortar (docs: formulation §8):
    /// one pair per slave node of ``slave_boundary`` whose support the master
    /// boundary covers, its partner the master nodes with their mortar weights.
    /// ``normal``: a constant normal (default: the slave boundary's nodal
    /// normals); ``search_distance``: the largest normal distance to the master
    /// (mm). Returns a report: ``pairs`` (added), ``uncovered`` and ``partial``
    /// (slave nodes left out), ``max_distance`` and ``search_distance`` (mm),
    /// and per added pair its ``slave_nodes``, ``normals`` and initial ``gaps``.
    #[pyo3(signature = (slave, slave_boundary, master, master_boundary, *, normal=None, search_distance=None, thermal=None, gap_change=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_mortar<'py>(
        &self,
        py: Python<'py>,
        slave: usize,
        slave_boundary: &str,
        master: usize,
        master_boundary: &str,
        normal: Option<[f64; 2]>,
        search_distance: Option<f64>,
        thermal: Option<&Bound<'py, PyDict>>,
        gap_change: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let law = crate::thermal::law(thermal)?;
        let gap_load = gap_change.map(|g| convert::load(g, "gap_change", contact_err)).transpose()?.unwrap_or_default();
        let (specs, _) = self.snapshot(py);
        for (what, b) in [("slave", slave), ("master", master)] {
            if b >= specs.len() {
                return Err(contact_err(format!("add_mortar: {what} body index {b} out of range ({} bodies)", specs.len())));
            }
        }
        if slave == master {
            return Err(contact_err("add_mortar: the slave and the master are the same body".into()));
        }
        let (sb, mb) = (slave_boundary.to_string(), master_boundary.to_string());
        let (mut pairs, st) = guarded(py, move || {
            tc_core::contact::mortar_pairs::mortar_pairs(&specs, slave, &sb, master, &mb, normal, search_distance, &law)
        })?;
        pairs.iter_mut().for_each(|p| p.gap_load = gap_load.clone());
        let d = PyDict::new(py);
        d.set_item("pairs", pairs.len())?;
        d.set_item("uncovered", st.uncovered.clone())?;
        d.set_item("partial", st.partial.clone())?;
        d.set_item("max_distance", st.max_distance)?;
        d.set_item("search_distance", st.search_distance)?;
        // each added pair's slave node, normal and initial (weighted) gap, in the order added
        d.set_item("slave_nodes", pairs.iter().map(|p| p.a.node).collect::<Vec<usize>>())?;
        d.set_item("normals", pairs.iter().map(|p| p.normal.to_vec()).collect::<Vec<Vec<f64>>>())?;
        d.set_item("gaps", pairs.iter().map(|p| p.gap0).collect::<Vec<f64>>())?;
        py.detach(|| {
            let mut s = self.lock();
            s.pairs.extend(pairs);
            s.built = None;
        });
        Ok(d)
    }

    /// Number of contact pairs.
    #[getter]
    fn n_pairs(&self, py: Python<'_>) -> usize {
        py.detach(|| self.lock().pairs.len())
    }

    /// Whether the problem solves for temperature (sets the problem up).
    #[getter]
    fn thermal(&self, py: Python<'_>) -> PyResult<bool> {
        Ok(self.built(py)?.thermal)
    }

    /// Assemble, factorise, condense (again only if something changed);
    /// returns the stage timings in seconds (assembly, factorization, condensation).
    fn setup<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let pb = self.built(py)?;
        let t = &pb.setup_timings;
        let d = PyDict::new(py);
        d.set_item("assembly", t.assembly)?;
        d.set_item("factorization", t.factorization)?;
        d.set_item("condensation", t.condensation)?;
        Ok(d)
    }

    /// Solve the load increments k = 1..increments (load factor k/increments)
    /// for friction coefficient ``mu``.
    ///
    /// Options, as keywords or in the ``options`` dict: method ("lemke" |
    /// "staggered" | "penalty"), max_pivots (int), max_restarts (int),
    /// warm_start (bool, True), pairing (bool, True), verify_tol (float, 1e-9),
    /// max_iterations (int, 50: staggered/penalty), penalty_factor (float,
    /// 1e4), kn, kt, hc (explicit penalty stiffnesses), penetration_tol (mm),
    /// thermal_tol (1e-10) and max_thermal_iterations (200): the outer
    /// iteration of pressure- or gap-dependent thermal conductances; fallback
    /// (True: when the method fails or its state is refused, Lemke from a cold
    /// start, the active-set method and the staggered method try, then the
    /// increment is halved), max_cutbacks (4 halvings at most),
    /// fallback_seconds (300: their time per increment once the method failed)
    /// and active_set_pairs (500: from this many pairs the default chain
    /// starts with the active-set method, Lemke next).
    /// Unknown or invalid options raise InputError naming the option.
    /// Returns a dict: see thermocontact.results for the keys.
    #[pyo3(signature = (mu, increments, options=None, *, method=None, max_pivots=None, max_restarts=None, warm_start=None,
        pairing=None, verify_tol=None, max_iterations=None, penalty_factor=None, kn=None, kt=None, hc=None, penetration_tol=None,
        thermal_tol=None, max_thermal_iterations=None, fallback=None, max_cutbacks=None, fallback_seconds=None, active_set_pairs=None, history=None, on_increment=None))]
    #[allow(clippy::too_many_arguments)]
    fn solve<'py>(
        &self,
        py: Python<'py>,
        mu: f64,
        increments: i64,
        options: Option<&Bound<'py, PyDict>>,
        method: Option<Bound<'py, PyAny>>,
        max_pivots: Option<Bound<'py, PyAny>>,
        max_restarts: Option<Bound<'py, PyAny>>,
        warm_start: Option<Bound<'py, PyAny>>,
        pairing: Option<Bound<'py, PyAny>>,
        verify_tol: Option<Bound<'py, PyAny>>,
        max_iterations: Option<Bound<'py, PyAny>>,
        penalty_factor: Option<Bound<'py, PyAny>>,
        kn: Option<Bound<'py, PyAny>>,
        kt: Option<Bound<'py, PyAny>>,
        hc: Option<Bound<'py, PyAny>>,
        penetration_tol: Option<Bound<'py, PyAny>>,
        thermal_tol: Option<Bound<'py, PyAny>>,
        max_thermal_iterations: Option<Bound<'py, PyAny>>,
        fallback: Option<Bound<'py, PyAny>>,
        max_cutbacks: Option<Bound<'py, PyAny>>,
        fallback_seconds: Option<Bound<'py, PyAny>>,
        active_set_pairs: Option<Bound<'py, PyAny>>,
        history: Option<&Bound<'py, PyDict>>,
        on_increment: Option<Py<PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        if increments < 1 {
            return Err(input(format!("increments = {increments} must be >= 1")));
        }
        let history = history.map(history_of).transpose()?;
        if let Some(h) = &history {
            if h.len() as i64 != increments {
                return Err(input(format!("increments = {increments} but the history has {} points", h.len())));
            }
        }
        let kwargs = [
            ("method", method),
            ("max_pivots", max_pivots),
            ("max_restarts", max_restarts),
            ("warm_start", warm_start),
            ("pairing", pairing),
            ("verify_tol", verify_tol),
            ("max_iterations", max_iterations),
            ("penalty_factor", penalty_factor),
            ("kn", kn),
            ("kt", kt),
            ("hc", hc),
            ("penetration_tol", penetration_tol),
            ("thermal_tol", thermal_tol),
            ("max_thermal_iterations", max_thermal_iterations),
            ("fallback", fallback),
            ("max_cutbacks", max_cutbacks),
            ("fallback_seconds", fallback_seconds),
            ("active_set_pairs", active_set_pairs),
        ];
        let opt = options::parse(options, &kwargs)?;
        let pb = self.built(py)?;
        let pb2 = pb.clone();
        let history = match history {
            Some(h) => h,
            None => {
                pb.check_result_memory(increments as usize).map_err(crate::errors::to_py)?;
                History::ramp(increments as usize)
            }
        };
        // the callback runs with the GIL, after each increment; a signal
        // (Ctrl-C) or an exception it raises stops the solve and is raised here
        let raised: Mutex<Option<PyErr>> = Mutex::new(None);
        let n = history.len();
        let out = guarded(py, || {
            pb2.solve_reporting(mu, &history, &opt, &mut |k, inc| {
                let Some(cb) = &on_increment else { return true };
                Python::attach(|py| {
                    let call = py.check_signals().and_then(|_| {
                        let info = increment_info(py, inc)?;
                        cb.call1(py, (k, n, info)).map(|_| ())
                    });
                    match call {
                        Ok(()) => true,
                        Err(e) => {
                            *raised.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                            false
                        }
                    }
                })
            })
        });
        if let Some(e) = raised.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        solution_dict(py, &pb, &out?)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Problem({} bodies, {} pairs)", self.bodies.len(), self.n_pairs(py))
    }
}
