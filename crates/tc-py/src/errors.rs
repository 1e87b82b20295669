//! The exception hierarchy, declared once: each row of [`exceptions!`] makes
//! the Python class and registers it; [`to_py`] maps every core error to one.

use std::panic::{catch_unwind, AssertUnwindSafe};

use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::{create_exception, PyTypeInfo};

use tc_core::lcp::LcpFailure;
use tc_core::Error;

macro_rules! exceptions {
    ($( $name:ident($base:ty): $doc:literal ),* $(,)?) => {
        $( create_exception!(_core, $name, $base, $doc); )*
        /// Adds every exception class to the module.
        pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
            $( m.add(stringify!($name), $name::type_object(m.py()))?; )*
            // what an error of the solve names, None elsewhere
            let base = ThermocontactError::type_object(m.py());
            base.setattr("increment", m.py().None())?;
            base.setattr("mu", m.py().None())?;
            Ok(())
        }
        /// The names of the exception classes, in declaration order.
        pub const NAMES: &[&str] = &[$( stringify!($name) ),*];
    };
}

exceptions! {
    ThermocontactError(PyException): "Base class of every thermocontact error.",
    InputError(ThermocontactError): "Invalid input (names the body, node, element, pair or option).",
    MaterialError(InputError): "A material constant out of range.",
    MeshError(InputError): "Invalid mesh: indices, degenerate or inverted elements, coincident nodes.",
    BoundaryError(InputError): "Unknown boundary, or boundary conditions that leave a field undetermined.",
    ContactError(InputError): "Invalid contact pair.",
    RigidBodyError(InputError): "Rigid-body motions left free but undeclared, or declared but constrained.",
    MemoryLimitError(InputError): "The problem would exceed the memory limit (checked before allocating).",
    SolverError(ThermocontactError): "The solve failed; the message names the increment and pairs.",
    FactorizationError(SolverError): "A sparse Cholesky factorisation failed.",
    LcpRayTermination(SolverError): "Lemke's method ended on a secondary ray: no solution found.",
    PivotLimit(SolverError): "Lemke's method reached its pivot limit.",
    CyclingError(SolverError): "Restarts after pairing swaps repeated a basis or exceeded their limit.",
    NoEquilibrium(SolverError): "No equilibrium exists for a body with free rigid-body motion.",
    VerificationError(SolverError): "A computed solution failed its verification.",
    StatusOscillation(SolverError): "The staggered method's contact status cycles.",
    NewtonDivergence(SolverError): "The penalty method's Newton iteration did not converge.",
    PenetrationError(SolverError): "The penalty method's penetration exceeds its tolerance.",
    ConductanceDivergence(SolverError): "The outer iteration on pressure- or gap-dependent thermal conductances did not settle.",
    ActiveSetDivergence(SolverError): "The active-set method's sets did not settle (they cycle, or the iteration limit was reached).",
    NoContactState(SolverError): "The enumeration of the contact statuses found no consistent state (the message says whether that is proven).",
}

/// The Python exception of a core error, with the core's message (an
/// unsolved increment is raised as its chosen method's error class).
pub fn to_py(e: Error) -> PyErr {
    let msg = e.to_string();
    let increment = e.increment();
    let mu = match &e {
        Error::Unsolved { mu, .. } => Some(*mu),
        _ => None,
    };
    let err = class_of(e, msg);
    if increment.is_some() || mu.is_some() {
        Python::attach(|py| {
            let v = err.value(py);
            // attributes of the instance; the classes default them to None
            let _ = v.setattr("increment", increment);
            let _ = v.setattr("mu", mu);
        });
    }
    err
}

fn class_of(e: Error, msg: String) -> PyErr {
    let e = match e {
        Error::Unsolved { primary, .. } => *primary,
        e => e,
    };
    match e {
        Error::Unsolved { .. } => SolverError::new_err(msg),
        Error::Material { .. } => MaterialError::new_err(msg),
        Error::Mesh { .. } | Error::BadElement { .. } | Error::NegativeRadius { .. } => MeshError::new_err(msg),
        Error::UnknownBoundary { .. } | Error::FreeTemperature { .. } => BoundaryError::new_err(msg),
        Error::FreeRigidModes { .. } | Error::ConstrainedRigidMode { .. } => RigidBodyError::new_err(msg),
        Error::Pair { .. } | Error::Mortar { .. } => ContactError::new_err(msg),
        Error::MemoryLimit { .. } => MemoryLimitError::new_err(msg),
        Error::NonFinite { .. } | Error::Input { .. } | Error::Option { .. } => InputError::new_err(msg),
        Error::Factorization { .. } => FactorizationError::new_err(msg),
        Error::NoEquilibrium { .. } | Error::HeatTrapped { .. } => NoEquilibrium::new_err(msg),
        Error::Unsupported { .. } => SolverError::new_err(msg),
        Error::Verification { .. } => VerificationError::new_err(msg),
        Error::StatusOscillation { .. } => StatusOscillation::new_err(msg),
        Error::NewtonDivergence { .. } => NewtonDivergence::new_err(msg),
        Error::Penetration { .. } => PenetrationError::new_err(msg),
        Error::ConductanceIteration { .. } => ConductanceDivergence::new_err(msg),
        Error::ActiveSet { .. } => ActiveSetDivergence::new_err(msg),
        Error::Stopped { .. } => ThermocontactError::new_err(msg),
        Error::NoState { .. } => NoContactState::new_err(msg),
        Error::Lcp { failure, .. } => match failure {
            LcpFailure::RayTermination { .. } => LcpRayTermination::new_err(msg),
            LcpFailure::PivotLimit { .. } => PivotLimit::new_err(msg),
            LcpFailure::Cycling { .. } | LcpFailure::RestartLimit { .. } => CyclingError::new_err(msg),
            LcpFailure::Verification { .. } => VerificationError::new_err(msg),
            LcpFailure::SingularSwap { .. } | LcpFailure::Input { .. } => SolverError::new_err(msg),
        },
    }
}

/// Runs core work without the GIL; a panic becomes a ThermocontactError.
pub fn guarded<T: Send>(py: Python<'_>, f: impl FnOnce() -> tc_core::Result<T> + Send) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(r) => r.map_err(to_py),
        Err(p) => {
            let what = p.downcast_ref::<String>().cloned().or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
            Err(ThermocontactError::new_err(format!("internal error (please report): {what}")))
        }
    }
}

/// An [`InputError`] with a message.
pub fn input(what: impl Into<String>) -> PyErr {
    InputError::new_err(what.into())
}
