//! Warm starts: from a previous solution's basis and inverse (same [`Setup`],
//! a new r), and the predictor that exchanges, in one block, the slacks the
//! new r made negative.

use super::api::{BasisFactor, Var};
use super::basis::State;
#[allow(unused_imports)]
use super::setup::Setup;

impl State<'_, '_> {
    /// Takes the basis and inverse of `f`; false when it holds z0 (not complementary).
    pub(super) fn load_factor(&mut self, f: &BasisFactor) -> bool {
        self.m.basic.clone_from(&f.mech);
        self.m.inv = f.mech_inv.clone();
        self.f.basic.clone_from(&f.fol);
        self.f.inv = f.fol_inv.clone();
        self.solve_x();
        self.m.basic.iter().all(|v| *v != Var::Z0)
    }

    /// Warm-start predictor: the slacks that the new r made negative (a gap
    /// that closes, a friction reserve used up) are exchanged for their
    /// complements in one block, pairing imposed — a principal pivot on those
    /// indices, O(k³ + n·k²) once instead of a pivot each along Lemke's path
    /// from the previous basis. Kept when that basis is non-singular; Lemke
    /// then starts from it (covering vector d = B·1), so a wrong guess costs
    /// pivots, not correctness.
    pub(super) fn predict(&mut self) -> bool {
        let b = self.abs_rhs();
        let flips: Vec<usize> = (0..self.m.x.len())
            .filter_map(|k| match self.m.basic[k] {
                Var::Z(i) if self.m.x[k] < 0.0 && self.below_roundoff(k, &b) => Some(i),
                _ => None,
            })
            .collect();
        if flips.is_empty() {
            return false;
        }
        let mut bits = self.basis_bits();
        for i in flips {
            bits[i] = true;
        }
        let saved = (self.m.basic.clone(), self.m.inv.clone(), self.f.basic.clone(), self.f.inv.clone());
        if self.set_basis(&bits) {
            return true;
        }
        (self.m.basic, self.m.inv, self.f.basic, self.f.inv) = saved;
        self.solve_x();
        false
    }
}
