//! Solver options from Python: keyword arguments or an ``options`` dict, each
//! key set by one arm of [`set`], every value then checked by the core's one
//! validator ([`SolveOptions::validate`]).

use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::problem::{Method, SolveOptions};

use crate::errors::{input, to_py};

/// The option names, as Python spells them.
pub const KEYS: [&str; 18] = [
    "method",
    "max_pivots",
    "max_restarts",
    "warm_start",
    "pairing",
    "verify_tol",
    "max_iterations",
    "penalty_factor",
    "kn",
    "kt",
    "hc",
    "penetration_tol",
    "thermal_tol",
    "max_thermal_iterations",
    "fallback",
    "max_cutbacks",
    "fallback_seconds",
    "active_set_pairs",
];

/// Extracts a value of type `$t`, naming the option in the error.
macro_rules! get {
    ($key:expr, $v:expr, $t:ty) => {
        $v.extract::<$t>().map_err(|e| input(format!("option '{}': {}", $key, e)))?
    };
}

/// Sets one option; `None` leaves the default.
pub fn set(opt: &mut SolveOptions, key: &str, v: &Bound<'_, PyAny>) -> PyResult<()> {
    if v.is_none() {
        return Ok(());
    }
    match key {
        "method" => opt.method = Method::parse(&get!(key, v, String)).map_err(to_py)?,
        "max_pivots" => opt.lcp.max_pivots = Some(get!(key, v, usize)),
        "max_restarts" => opt.lcp.max_restarts = Some(get!(key, v, usize)),
        "warm_start" => opt.warm_start = get!(key, v, bool),
        "pairing" => opt.pairing = get!(key, v, bool),
        "verify_tol" => opt.lcp.verify_tol = get!(key, v, f64),
        "max_iterations" => opt.max_iterations = get!(key, v, usize),
        "penalty_factor" => opt.penalty.factor = get!(key, v, f64),
        "kn" => opt.penalty.kn = Some(get!(key, v, f64)),
        "kt" => opt.penalty.kt = Some(get!(key, v, f64)),
        "hc" => opt.penalty.hc = Some(get!(key, v, f64)),
        "penetration_tol" => opt.penalty.penetration_tol = Some(get!(key, v, f64)),
        "thermal_tol" => opt.conductance.tol = get!(key, v, f64),
        "max_thermal_iterations" => opt.conductance.max_iterations = get!(key, v, usize),
        "fallback" => opt.fallback = get!(key, v, bool),
        "max_cutbacks" => opt.max_cutbacks = get!(key, v, usize),
        "fallback_seconds" => opt.fallback_seconds = get!(key, v, f64),
        "active_set_pairs" => opt.active_set_pairs = get!(key, v, usize),
        _ => return Err(input(format!("unknown solver option '{key}' (known: {})", KEYS.join(", ")))),
    }
    Ok(())
}

/// The options of a dict (may be None) and then of keyword arguments, validated.
pub fn parse(dict: Option<&Bound<'_, PyDict>>, kwargs: &[(&str, Option<Bound<'_, PyAny>>)]) -> PyResult<SolveOptions> {
    let mut opt = SolveOptions::default();
    if let Some(d) = dict {
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| input("solver option names must be strings"))?;
            set(&mut opt, &k, &v)?;
        }
    }
    for (k, v) in kwargs {
        if let Some(v) = v {
            set(&mut opt, k, v)?;
        }
    }
    opt.validate().map_err(to_py)?;
    Ok(opt)
}

/// Checks solver options without solving: raises InputError naming the first bad one.
#[pyfunction]
pub fn check_options(options: &Bound<'_, PyDict>) -> PyResult<()> {
    parse(Some(options), &[]).map(|_| ())
}
