//! `thermocontact._core`: thin PyO3 bindings over tc-core. The bindings only
//! convert and register: numpy arrays and array-likes in, numpy arrays out,
//! every core error raised as a specific Python exception ([`errors`]),
//! panics caught, the GIL released while the core computes. One file per
//! class: [`mesh`], [`material`], [`body`], [`problem`]; [`options`] parses
//! solver options, [`solution`] converts a solution, [`convert`] holds the
//! array conversions.

mod body;
mod convert;
mod errors;
mod material;
mod mesh;
mod options;
mod problem;
mod solution;
mod thermal;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<mesh::Mesh>()?;
    m.add_class::<material::Material>()?;
    m.add_class::<body::Body>()?;
    m.add_class::<problem::Problem>()?;
    m.add_function(wrap_pyfunction!(options::check_options, m)?)?;
    m.add("EXCEPTIONS", errors::NAMES.to_vec())?;
    m.add("OPTIONS", options::KEYS.to_vec())?;
    errors::register(m)
}
