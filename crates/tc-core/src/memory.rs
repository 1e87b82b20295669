//! The memory ledger of a problem's set-up: what is held, what is reserved for
//! later, and the check made before each large allocation,
//!
//! ```text
//!   held + reserved + peak(next step) ≤ limit        (bytes; else Error::MemoryLimit)
//! ```
//!
//! `held` counts what the set-up has allocated and keeps (assembled matrices,
//! Cholesky factors); `reserved`, what it will keep later and can bound from the
//! start (the dense condensed and operator matrices); `peak` is the next step's own
//! allocation plus its transient work space (a numeric factorisation: the
//! factor's values, its input and faer's scratch; condensation: the dense
//! trailing blocks and the right-hand-side columns). The sizes are those of
//! the arrays allocated, not of the process: allocator slack and the
//! interpreter come on top.

use crate::error::{Error, Result};

/// Bytes per f64 / index entry.
pub const F64: f64 = 8.0;
pub const INDEX: f64 = std::mem::size_of::<usize>() as f64;

/// Held and reserved bytes against a limit (MB, 10⁶ bytes).
#[derive(Debug, Clone)]
pub struct Budget {
    limit_mb: f64,
    held: f64,
    reserved: f64,
}

impl Budget {
    pub fn new(limit_mb: f64) -> Self {
        Budget { limit_mb, held: 0.0, reserved: 0.0 }
    }

    /// No limit (a body set up alone, tests).
    pub fn unlimited() -> Self {
        Budget::new(f64::INFINITY)
    }

    pub fn limit_mb(&self) -> f64 {
        self.limit_mb
    }

    /// Bytes held so far.
    pub fn held(&self) -> f64 {
        self.held
    }

    /// Fails with [`Error::MemoryLimit`] when `peak` more bytes would exceed
    /// the limit; `what` names them (evaluated only on failure).
    pub fn check(&self, peak: f64, what: impl FnOnce() -> String) -> Result<()> {
        let needed = self.held + self.reserved + peak;
        if needed / 1e6 > self.limit_mb {
            let held = self.held + self.reserved;
            let what = if held > 0.0 { format!("{} (with {:.1} MB held or reserved)", what(), held / 1e6) } else { what() };
            return Err(Error::MemoryLimit { what, needed_mb: needed / 1e6, limit_mb: self.limit_mb });
        }
        Ok(())
    }

    /// Reserves `bytes` for matrices allocated later, after checking them.
    pub fn reserve(&mut self, bytes: f64, what: impl FnOnce() -> String) -> Result<()> {
        self.check(bytes, what)?;
        self.reserved += bytes;
        Ok(())
    }

    /// Records `bytes` as allocated and kept (already checked, or unavoidable).
    pub fn hold(&mut self, bytes: f64) {
        self.held += bytes;
    }

    /// Records `bytes` held before as freed.
    pub fn release(&mut self, bytes: f64) {
        self.held = (self.held - bytes).max(0.0);
    }
}

/// Bytes of a sparse CSC matrix with `nnz` entries and `ncols` columns.
pub fn sparse_bytes(nnz: usize, ncols: usize) -> f64 {
    nnz as f64 * (F64 + INDEX) + (ncols + 1) as f64 * INDEX
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_counts_held_reserved_and_peak() {
        let mut b = Budget::new(10.0);
        b.reserve(4e6, || "dense".into()).unwrap();
        b.hold(3e6);
        assert!(b.check(3e6, || "x".into()).is_ok());
        match b.check(3.5e6, || "the factor".into()) {
            Err(Error::MemoryLimit { what, needed_mb, limit_mb }) => {
                assert!(what.starts_with("the factor (with 7.0 MB held or reserved)"), "{what}");
                assert!((needed_mb - 10.5).abs() < 1e-12 && limit_mb == 10.0);
            }
            other => panic!("{other:?}"),
        }
        assert!(b.reserve(20e6, || "too much".into()).is_err());
        assert!(Budget::unlimited().check(1e30, || unreachable!()).is_ok());
    }
}
