//! Where each unknown sits in the LCP vectors w and z (docs/formulation.md §4).

use super::operators::Operators;

/// Layout of the LCP unknowns (docs/formulation.md §4):
/// w = [P (p) | T⁺ (f) | D_T⁻ (f) | φ⁺ (m) | φ⁻ (m) | Q (h)],
/// z = [D_n (p) | D_T⁺ (f) | T⁻ (f) | V⁺ (m) | V⁻ (m) | Θ (h)],
/// with f friction pairs, m free rigid modes, h thermal pairs.
#[derive(Debug, Clone)]
pub struct Layout {
    pub p: usize,
    /// Pair of each friction row.
    pub fric: Vec<usize>,
    pub n_modes: usize,
    /// Pair of each thermal row.
    pub therm: Vec<usize>,
}

impl Layout {
    pub fn new(ops: &Operators, mu: f64, n_modes: usize) -> Self {
        let p = ops.thermal.len();
        let fric = if mu > 0.0 { (0..p).filter(|&i| !ops.tangent_blocked[i]).collect() } else { Vec::new() };
        let therm = (0..p).filter(|&i| ops.thermal[i]).collect();
        Layout { p, fric, n_modes, therm }
    }
    pub fn n(&self) -> usize {
        self.p + 2 * self.fric.len() + 2 * self.n_modes + self.therm.len()
    }
    pub fn tplus(&self, j: usize) -> usize {
        self.p + j
    }
    pub fn sminus(&self, j: usize) -> usize {
        self.p + self.fric.len() + j
    }
    pub fn phi(&self, m: usize) -> usize {
        self.p + 2 * self.fric.len() + m
    }
    pub fn q(&self, j: usize) -> usize {
        self.p + 2 * self.fric.len() + 2 * self.n_modes + j
    }
    /// Pairing groups (P_i, Q_i): the paper's additional constraint below eq 62.
    pub fn groups(&self) -> Vec<(usize, usize)> {
        self.therm.iter().enumerate().map(|(j, &i)| (i, self.q(j))).collect()
    }
    /// Pairs that a variable index refers to (for error messages).
    pub fn pair_of(&self, v: usize) -> Option<usize> {
        let f = self.fric.len();
        if v < self.p {
            Some(v)
        } else if v < self.p + 2 * f {
            Some(self.fric[(v - self.p) % f])
        } else if v < self.p + 2 * f + 2 * self.n_modes {
            None
        } else {
            self.therm.get(v - self.p - 2 * f - 2 * self.n_modes).copied()
        }
    }
}
