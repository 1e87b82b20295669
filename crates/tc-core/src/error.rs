//! Error types. Every variant carries the offending index or name so that a
//! message can point at the body, element, node, pair or increment concerned.

use std::fmt;

use crate::lcp::LcpFailure;
use crate::mode::RigidMode;

/// Everything that can go wrong in the core.
#[derive(Debug, Clone, PartialEq)]
pub enum Error {
    /// A material constant is out of its admissible range.
    Material { body: String, field: &'static str, value: f64, expected: &'static str },
    /// A NaN or infinite value in an input array or parameter.
    NonFinite { what: String, index: usize },
    /// Inconsistent mesh input (shapes, node indices, duplicate nodes, ...).
    Mesh { reason: String },
    /// An element whose Jacobian is not positive at a Gauss point, after the
    /// element was oriented counter-clockwise.
    BadElement { body: String, element: usize, det_j: f64 },
    /// A node of an axisymmetric body left of the axis (r = x < 0).
    NegativeRadius { body: String, node: usize, r: f64 },
    /// A boundary name that the mesh does not define.
    UnknownBoundary { body: String, boundary: String, known: Vec<String> },
    /// Any other invalid argument.
    Input { what: String },
    /// A solver option out of its admissible range; `key` is its name.
    Option { key: &'static str, value: String, expected: &'static str },
    /// The supports leave rigid-body motions free that the body does not declare.
    FreeRigidModes { body: String, modes: String },
    /// A declared rigid-body motion is blocked by the supports.
    ConstrainedRigidMode { body: String, mode: RigidMode },
    /// The temperature field of a body is not determined: no boundary condition
    /// fixes it and no conducting contact pair can (body alone, or only
    /// insulated pairs and adiabatic rigid partners).
    FreeTemperature { body: String },
    /// The sparse Cholesky factorisation failed (matrix not positive definite).
    Factorization { body: String, matrix: &'static str, detail: String },
    /// A contact pair is invalid.
    Pair { pair: usize, reason: String },
    /// The dual mortar stencils of a pair set (`contact::mortar`) cannot be
    /// computed; `pair_set` names the slave and master boundaries, `node` the
    /// slave node concerned, if any.
    Mortar { pair_set: String, node: Option<usize>, reason: String },
    /// An allocation would take the problem above its memory limit; `what`
    /// names what needs the memory (checked before allocating it).
    MemoryLimit { what: String, needed_mb: f64, limit_mb: f64 },
    /// The LCP of an increment failed.
    Lcp { increment: usize, failure: LcpFailure, pairs: Vec<usize> },
    /// No equilibrium exists for a body whose rigid-body motion is free
    /// (e.g. a tangential load above the friction capacity).
    NoEquilibrium { increment: usize, body: String, pairs: Vec<usize>, detail: String },
    /// A solution failed its a-posteriori verification.
    Verification { increment: usize, detail: String },
    /// The staggered method's contact status cycles instead of converging.
    StatusOscillation { increment: usize, iterations: usize, pairs: Vec<usize> },
    /// The penalty method's Newton (active-set) iteration did not converge.
    NewtonDivergence { increment: usize, iterations: usize, detail: String },
    /// No method solved an increment: the chosen method's error, what the
    /// fallbacks ran into, and whether a solution exists (when it was checked).
    Unsolved { increment: usize, mu: f64, primary: Box<Error>, tried: Vec<String>, diagnosis: Option<String>, hint: String },
    /// The caller stopped the solve after an increment.
    Stopped { increment: usize },
    /// The enumeration of the contact statuses found no state; `verdict`
    /// says whether that is proven.
    NoState { increment: usize, verdict: String },
    /// The active-set method's sets did not settle.
    ActiveSet { increment: usize, iterations: usize, detail: String },
    /// The outer iteration on pressure- or gap-dependent conductances did not converge.
    ConductanceIteration { increment: usize, iterations: usize, change: f64 },
    /// A method cannot solve this scene (the chain goes on to the next one);
    /// `reason` says what it lacks and which methods have it.
    Unsupported { increment: usize, method: &'static str, reason: String },
    /// A body whose temperature only its contacts fix has no closed conducting
    /// pair at a state: its heat balance cannot hold (its heat has nowhere to go).
    HeatTrapped { increment: usize, body: String, heat_in: f64 },
    /// The penalty method's penetration exceeds the admissible one.
    Penetration { increment: usize, pair: usize, penetration: f64, tolerance: f64 },
}

pub type Result<T> = std::result::Result<T, Error>;

fn list(v: &[usize]) -> String {
    const MAX: usize = 12;
    let mut s: Vec<String> = v.iter().take(MAX).map(|i| i.to_string()).collect();
    if v.len() > MAX {
        s.push(format!("... ({} in all)", v.len()));
    }
    s.join(", ")
}

impl Error {
    /// The error itself, or for an unsolved increment the chosen method's.
    pub fn root(&self) -> &Error {
        match self {
            Error::Unsolved { primary, .. } => primary.root(),
            e => e,
        }
    }
    /// The increment an error of the solve belongs to (1-based).
    pub fn increment(&self) -> Option<usize> {
        match self {
            Error::Lcp { increment, .. }
            | Error::NoEquilibrium { increment, .. }
            | Error::Verification { increment, .. }
            | Error::StatusOscillation { increment, .. }
            | Error::NewtonDivergence { increment, .. }
            | Error::Unsolved { increment, .. }
            | Error::Stopped { increment }
            | Error::ActiveSet { increment, .. }
            | Error::ConductanceIteration { increment, .. }
            | Error::Penetration { increment, .. }
            | Error::Unsupported { increment, .. }
            | Error::HeatTrapped { increment, .. }
            | Error::NoState { increment, .. } => Some(*increment),
            _ => None,
        }
    }
    /// [`Error::root`] by value.
    pub fn into_root(self) -> Error {
        match self {
            Error::Unsolved { primary, .. } => primary.into_root(),
            e => e,
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Material { body, field, value, expected } => {
                if !body.is_empty() {
                    write!(f, "body '{body}': ")?;
                }
                write!(f, "material {field} = {value} is invalid (expected {expected})")
            }
            Error::NonFinite { what, index } => write!(f, "{what}: non-finite value at index {index}"),
            Error::Mesh { reason } => write!(f, "mesh: {reason}"),
            Error::BadElement { body, element, det_j } => {
                write!(f, "body '{body}': element {element} is degenerate or inverted (Jacobian {det_j:.3e} at a Gauss point)")
            }
            Error::NegativeRadius { body, node, r } => {
                write!(f, "body '{body}': node {node} has r = {r} < 0 (an axisymmetric body needs x = r >= 0 at every node)")
            }
            Error::UnknownBoundary { body, boundary, known } => {
                write!(f, "body '{body}': unknown boundary '{boundary}' (known: {})", known.join(", "))
            }
            Error::Input { what } => write!(f, "{what}"),
            Error::Option { key, value, expected } => write!(f, "solver option '{key}' = {value} is invalid (expected {expected})"),
            Error::FreeRigidModes { body, modes } => {
                write!(f, "body '{body}': the supports leave rigid-body motion free ({modes}); constrain it or declare it with free_modes")
            }
            Error::ConstrainedRigidMode { body, mode } => {
                write!(f, "body '{body}': rigid-body motion '{}' is declared free but the supports constrain it", mode.name())
            }
            Error::FreeTemperature { body } => {
                write!(
                    f,
                    "body '{body}': the temperature is not determined (no prescribed temperature or convection on any boundary, \
                     and no contact pair that conducts heat)"
                )
            }
            Error::Factorization { body, matrix, detail } => {
                write!(f, "body '{body}': Cholesky factorisation of {matrix} failed: {detail}")
            }
            Error::Pair { pair, reason } => write!(f, "contact pair {pair}: {reason}"),
            Error::Mortar { pair_set, node, reason } => match node {
                Some(n) => write!(f, "mortar {pair_set}: slave node {n}: {reason}"),
                None => write!(f, "mortar {pair_set}: {reason}"),
            },
            Error::MemoryLimit { what, needed_mb, limit_mb } => {
                write!(f, "{what} need {needed_mb:.1} MB, above the memory limit of {limit_mb:.1} MB")
            }
            Error::Lcp { increment, failure, pairs } => {
                write!(f, "increment {increment}: {failure}")?;
                if !pairs.is_empty() {
                    write!(f, " (pairs involved: {})", list(pairs))?;
                }
                Ok(())
            }
            Error::NoEquilibrium { increment, body, pairs, detail } => {
                write!(f, "increment {increment}: no equilibrium exists for body '{body}': {detail} (pairs: {})", list(pairs))
            }
            Error::Verification { increment, detail } => {
                write!(f, "increment {increment}: solution failed verification: {detail}")
            }
            Error::StatusOscillation { increment, iterations, pairs } => write!(
                f,
                "increment {increment}: staggered method: the contact status oscillates after {iterations} iterations (pairs changing: {})",
                list(pairs)
            ),
            Error::NewtonDivergence { increment, iterations, detail } => {
                write!(f, "increment {increment}: penalty method: Newton did not converge in {iterations} iterations: {detail}")
            }
            Error::Unsolved { increment, mu, primary, tried, diagnosis, hint } => {
                let head = primary.to_string();
                let body = head.strip_prefix(&format!("increment {increment}: ")).unwrap_or(&head);
                write!(f, "increment {increment} (mu = {mu}): {body}")?;
                if !tried.is_empty() {
                    write!(f, "; also tried, none verified: {}", tried.join("; "))?;
                }
                if let Some(d) = diagnosis {
                    write!(f, "; {d}")?;
                }
                write!(f, "; {hint}")
            }
            Error::Stopped { increment } => write!(f, "stopped after increment {increment}"),
            Error::NoState { increment, verdict } => write!(f, "increment {increment}: enumeration: no contact state found ({verdict})"),
            Error::ActiveSet { increment, iterations, detail } => {
                write!(f, "increment {increment}: active-set method: no converged active set after {iterations} iterations: {detail}")
            }
            Error::ConductanceIteration { increment, iterations, change } => write!(
                f,
                "increment {increment}: the thermal contact conductances did not settle in {iterations} iterations \
                 (last change {change:.3e} W/degC); try more increments, or a conductance law that varies less steeply"
            ),
            Error::Unsupported { increment, method, reason } => write!(f, "increment {increment}: the {method} method: {reason}"),
            Error::HeatTrapped { increment, body, heat_in } => write!(
                f,
                "increment {increment}: body '{body}' has its temperature fixed only through its contacts, and no closed \
                 conducting pair touches it: its heat ({heat_in:.4e} W/mm in) has nowhere to go (press it onto a body \
                 that carries the heat away, or give it a prescribed temperature or convection)"
            ),
            Error::Penetration { increment, pair, penetration, tolerance } => write!(
                f,
                "increment {increment}: penalty method: penetration {penetration:.3e} mm at pair {pair} exceeds the tolerance {tolerance:.3e} mm"
            ),
        }
    }
}

impl std::error::Error for Error {}

/// Checks that every value is finite; names the first offender.
pub fn check_finite(what: &str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(Error::NonFinite { what: what.to_string(), index }),
        None => Ok(()),
    }
}
