//! Methods that solve one increment's contact conditions, behind one trait
//! (docs/methods.md): the paper's paired LCP by Lemke's method ([`lemke`]),
//! the staggered thermal/mechanical iteration ([`staggered`]) and the
//! penalty method ([`penalty`]), the exact active sets ([`active_set`]) —
//! also from the penalty's statuses ([`seeded`]) — and the status
//! enumeration ([`enumeration`]). Each is built once per friction coefficient
//! (from a [`Formulation`]) and then called once per increment; whatever it
//! carries between increments (an LCP basis, say) stays inside it.

pub mod active_set;
pub mod conductance;
pub mod dense;
pub mod enumeration;
pub mod lemke;
pub mod mechanical;
pub mod penalty;
pub mod seeded;
pub mod staggered;

use crate::contact::{ContactState, LoadTerms};
use crate::error::{Error, Result};

pub use crate::contact::Formulation;

/// One increment's data, the same for every method.
pub struct Step<'a> {
    /// 1-based increment number (for error messages).
    pub increment: usize,
    pub lt: &'a LoadTerms,
    /// r of eq 61 for this increment.
    pub r: &'a [f64],
    /// δ_t at the end of the previous increment.
    pub dt_prev: &'a [f64],
    /// The previous increment's state; `None` at the first increment.
    pub prev: Option<&'a ContactState>,
}

/// A solution method of the contact conditions.
pub trait ContactMethod {
    /// The contact state of one increment.
    fn solve(&mut self, step: &Step<'_>) -> Result<ContactState>;
}

/// The error of a method that cannot solve a scene with a body whose
/// temperature only its contacts fix (`body::thermal_mode`), if it has one:
/// a method failure, so the fallback chain goes on to the methods that can.
pub fn thermal_mode_unsupported(form: &Formulation<'_>, increment: usize, method: &'static str) -> Option<Error> {
    let name = form.ops.thermal_mode_names.first()?;
    Some(Error::Unsupported {
        increment,
        method,
        reason: format!(
            "it does not support a body whose temperature is fixed only through its contacts (body '{name}'); \
             the staggered and active-set methods do"
        ),
    })
}
