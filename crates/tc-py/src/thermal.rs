//! Thermal contact laws from a Python dict (the keys of a scene's
//! `[contact.pairs.thermal]` table):
//!
//! ```text
//!   {"law": "perfect"} | {"law": "insulated"}
//!   {"law": "conductance", "h": 0.01}                      constant h, W/(mm² degC)
//!   {"law": "conductance", "h0": .., "p0": .., "m": ..}    h = h0 (p/p0)^m
//!   {"law": "conductance", "table": [[p, h], ...]}         linear interpolation in p (MPa)
//!   ... and optionally "gap": {"h": ..} | {"k_gas": .., "g0": ..} | {"table": [[g, h], ...]}
//! ```

use pyo3::prelude::*;
use pyo3::types::PyDict;

use tc_core::contact::{Conductance, ThermalLaw};

use crate::errors::ContactError;

fn err(s: String) -> PyErr {
    ContactError::new_err(format!("thermal law: {s}"))
}

fn keys_of(d: &Bound<'_, PyDict>) -> PyResult<Vec<String>> {
    d.keys().iter().map(|k| k.extract::<String>()).collect()
}

fn number(d: &Bound<'_, PyDict>, key: &str) -> PyResult<f64> {
    match d.get_item(key)? {
        Some(v) => v.extract::<f64>().map_err(|e| err(format!("'{key}': {e}"))),
        None => Err(err(format!("missing '{key}'"))),
    }
}

/// A conductance from the keys of `d` other than `skip`; `x` names its variable.
fn conductance(d: &Bound<'_, PyDict>, x: &str, skip: &[&str]) -> PyResult<Conductance> {
    let keys: Vec<String> = keys_of(d)?.into_iter().filter(|k| !skip.contains(&k.as_str())).collect();
    let has = |k: &str| keys.iter().any(|s| s == k);
    let c = if has("table") {
        let rows: Vec<Vec<f64>> =
            d.get_item("table")?.expect("present").extract().map_err(|e| err(format!("'table' must be rows [{x}, h]: {e}")))?;
        if rows.iter().any(|r| r.len() != 2) {
            return Err(err(format!("'table' must be rows [{x}, h]")));
        }
        Conductance::Table(rows.into_iter().map(|r| (r[0], r[1])).collect())
    } else if has("h0") {
        Conductance::Power { h0: number(d, "h0")?, x0: number(d, &format!("{x}0"))?, m: number(d, "m")? }
    } else if has("k_gas") {
        Conductance::Gas { k_gas: number(d, "k_gas")?, x0: number(d, "g0")? }
    } else if has("h") {
        Conductance::Constant(number(d, "h")?)
    } else {
        return Err(err(format!("give h, h0/{x}0/m, k_gas/g0 or table (got keys {keys:?})")));
    };
    let allowed: &[&str] = match &c {
        Conductance::Table(_) => &["table"],
        Conductance::Power { .. } if x == "p" => &["h0", "p0", "m"],
        Conductance::Power { .. } => &["h0", "g0", "m"],
        Conductance::Gas { .. } => &["k_gas", "g0"],
        Conductance::Constant(_) => &["h"],
    };
    if let Some(k) = keys.iter().find(|k| !allowed.contains(&k.as_str())) {
        return Err(err(format!("unexpected key '{k}' (this law takes {})", allowed.join(", "))));
    }
    c.check("thermal law").map_err(err)?;
    Ok(c)
}

/// The law a dict describes; None is perfect contact.
pub fn law(d: Option<&Bound<'_, PyDict>>) -> PyResult<ThermalLaw> {
    let Some(d) = d else { return Ok(ThermalLaw::Perfect) };
    let name: String = match d.get_item("law")? {
        Some(v) => v.extract().map_err(|e| err(format!("'law': {e}")))?,
        None => "conductance".into(),
    };
    match name.as_str() {
        "perfect" | "insulated" => {
            if let Some(k) = keys_of(d)?.into_iter().find(|k| k != "law") {
                return Err(err(format!("'{name}' takes no '{k}'")));
            }
            Ok(if name == "perfect" { ThermalLaw::Perfect } else { ThermalLaw::Insulated })
        }
        "conductance" => {
            let open = match d.get_item("gap")? {
                Some(g) => {
                    let g = g.cast::<PyDict>().map_err(|_| err("'gap' must be a table".into()))?.clone();
                    Some(conductance(&g, "g", &[])?)
                }
                None => None,
            };
            Ok(ThermalLaw::Conductance { closed: conductance(d, "p", &["law", "gap"])?, open })
        }
        other => Err(err(format!("unknown law '{other}' (expected perfect, insulated or conductance)"))),
    }
}
