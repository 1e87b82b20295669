//! Loads over a load history. Every load (a prescribed displacement or
//! temperature, a traction, a flux, a rigid body's temperature or motion, a
//! gap change) is a sum over amplitude channels,
//!
//! ```text
//!   value(t_k) = Σ_c v_c · a_c(t_k),
//! ```
//!
//! and the [`History`] gives every increment k its time t_k, its step and the
//! amplitudes a_c(t_k). Channel 0 is the constant 1 and channel 1 the ramp
//! (the load factor λ = k/N of a single-step history); further channels are
//! amplitude tables over time. The problem is linear in the loads once the
//! contact forces are known, so each body's response to the external loads is
//! the superposition of one solve per channel.

/// A load value: Σ_c v_c · a_c over the amplitude channels c.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Load {
    /// (channel, v_c) with distinct channels in increasing order.
    terms: Vec<(usize, f64)>,
}

impl Load {
    /// The channel of the constant amplitude 1.
    pub const CONSTANT: usize = 0;
    /// The channel of the ramp, the load factor λ.
    pub const RAMP: usize = 1;

    /// `value` on the ramp (`ramp`) or constant.
    pub fn new(value: f64, ramp: bool) -> Self {
        Load::on(if ramp { Load::RAMP } else { Load::CONSTANT }, value)
    }

    /// `value` on one channel.
    pub fn on(channel: usize, value: f64) -> Self {
        Load { terms: vec![(channel, value)] }
    }

    /// The sum with `value` on `channel`.
    pub fn plus(mut self, channel: usize, value: f64) -> Self {
        match self.terms.binary_search_by_key(&channel, |t| t.0) {
            Ok(i) => self.terms[i].1 += value,
            Err(i) => self.terms.insert(i, (channel, value)),
        }
        self
    }

    /// The value for the channel amplitudes `amps` (amps[0] = 1).
    pub fn at(&self, amps: &[f64]) -> f64 {
        self.terms.iter().map(|&(c, v)| v * amps.get(c).copied().unwrap_or(0.0)).fold(0.0, |a, x| a + x)
    }

    /// The coefficient of one channel.
    pub fn coefficient(&self, channel: usize) -> f64 {
        self.terms.iter().find(|t| t.0 == channel).map_or(0.0, |t| t.1)
    }

    /// (channel, coefficient) pairs.
    pub fn terms(&self) -> &[(usize, f64)] {
        &self.terms
    }

    /// The coefficients, for finiteness checks.
    pub fn values(&self) -> Vec<f64> {
        self.terms.iter().map(|t| t.1).collect()
    }

    /// Highest channel used (0 for a zero load).
    pub fn max_channel(&self) -> usize {
        self.terms.iter().map(|t| t.0).max().unwrap_or(0)
    }

    pub fn is_zero(&self) -> bool {
        self.terms.iter().all(|t| t.1 == 0.0)
    }
}

/// One increment of the load path.
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryPoint {
    /// Load time at the end of the increment.
    pub time: f64,
    /// 0-based step the increment belongs to.
    pub step: usize,
    /// Amplitude of every channel at `time` (amps[0] = 1).
    pub amps: Vec<f64>,
}

/// The load path: the increments in order.
#[derive(Debug, Clone, PartialEq)]
pub struct History {
    pub points: Vec<HistoryPoint>,
    /// Amplitudes at time 0, where the first increment starts (default: the
    /// constant 1, every other channel 0). Cut-back sub-increments interpolate
    /// between it and the increments' ends.
    pub initial: Option<Vec<f64>>,
}

impl History {
    /// One step of `n` equal increments: t_k = λ_k = k/n, the ramp's amplitude.
    pub fn ramp(n: usize) -> Self {
        History {
            points: (1..=n)
                .map(|k| {
                    let lam = k as f64 / n as f64;
                    HistoryPoint { time: lam, step: 0, amps: vec![1.0, lam] }
                })
                .collect(),
            initial: None,
        }
    }

    /// Number of increments.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Number of channels every point carries.
    pub fn channels(&self) -> usize {
        self.points.first().map_or(0, |p| p.amps.len())
    }

    /// The amplitudes at time 0.
    pub fn initial_amps(&self) -> Vec<f64> {
        self.initial.clone().unwrap_or_else(|| {
            let mut a = vec![0.0; self.channels()];
            if let Some(c) = a.first_mut() {
                *c = 1.0;
            }
            a
        })
    }

    /// The time of the last increment.
    pub fn end_time(&self) -> f64 {
        self.points.last().map_or(0.0, |p| p.time)
    }

    /// Checks that the history is usable: at least one increment, every point
    /// with the same channels, amps[0] = 1, finite values, times non-decreasing
    /// and steps non-decreasing. The message names the increment.
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.points.is_empty() {
            return Err("the load history has no increments".into());
        }
        let nc = self.channels();
        if nc == 0 {
            return Err("increment 1: no amplitudes (channel 0, the constant 1, is required)".into());
        }
        if let Some(a) = &self.initial {
            if a.len() != nc || a.first() != Some(&1.0) || a.iter().any(|x| !x.is_finite()) {
                return Err(format!("the initial amplitudes must be {nc} finite values with the constant channel at 1"));
            }
        }
        let mut prev: Option<&HistoryPoint> = None;
        for (k, p) in self.points.iter().enumerate() {
            let k = k + 1;
            if p.amps.len() != nc {
                return Err(format!("increment {k}: {} amplitudes, expected {nc}", p.amps.len()));
            }
            if p.amps[0] != 1.0 {
                return Err(format!("increment {k}: the constant channel's amplitude is {}, not 1", p.amps[0]));
            }
            if !p.time.is_finite() || p.amps.iter().any(|a| !a.is_finite()) {
                return Err(format!("increment {k}: non-finite time or amplitude"));
            }
            if let Some(q) = prev {
                if p.time < q.time {
                    return Err(format!("increment {k}: time {} is before the previous increment's {}", p.time, q.time));
                }
                if p.step < q.step {
                    return Err(format!("increment {k}: step {} after step {}", p.step, q.step));
                }
            }
            prev = Some(p);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_sum_their_channels() {
        let l = Load::new(20.0, false).plus(Load::RAMP, 80.0);
        assert_eq!(l.at(&[1.0, 0.5]), 60.0);
        assert_eq!(l.plus(Load::RAMP, -80.0).coefficient(Load::RAMP), 0.0);
        let t = Load::on(3, 2.0).plus(1, 1.0);
        assert_eq!(t.terms(), &[(1, 1.0), (3, 2.0)]);
        assert_eq!(t.at(&[1.0, 0.5]), 0.5, "a channel beyond the amplitudes counts as 0");
        assert_eq!(Load::new(5.0, true).at(&[1.0, 0.3]), 5.0 * 0.3);
    }

    #[test]
    fn a_ramp_history_is_the_load_factor() {
        let h = History::ramp(4);
        assert_eq!(h.len(), 4);
        assert_eq!(h.points[1].amps, vec![1.0, 0.5]);
        assert_eq!(h.end_time(), 1.0);
        assert!(h.check().is_ok());
        let mut bad = h.clone();
        bad.points[2].time = 0.1;
        assert!(bad.check().unwrap_err().contains("increment 3"));
    }
}
