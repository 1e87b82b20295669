//! Thermal contact laws: how heat crosses a pair.
//!
//! ```text
//!   perfect:      closed ⇒ Θ = 0 (T1 = T2),            open ⇒ Q = 0
//!   insulated:    Q = 0 always
//!   conductance:  closed ⇒ Q = h(p)·A·Θ,                open ⇒ Q = h_g(g)·A·Θ (or 0)
//! ```
//!
//! Θ = θ¹ − θ² is the pair's temperature jump, Q the heat from body 1 into
//! body 2 (either sign), A the pair's tributary area (the ∫N ds of its slave
//! node, the same share of the boundary that the lumped pressure p = P/A
//! uses), h in W/(mm²·°C). A constant h keeps the problem one LCP (the
//! follower row Θ − Q/(hA) = 0 of a closed pair); a pressure- or
//! gap-dependent law needs an outer iteration on the conductances.

/// A conductance as a function of one variable x ≥ 0 (the pressure p in MPa,
/// or the gap g in mm).
#[derive(Debug, Clone, PartialEq)]
pub enum Conductance {
    /// h(x) = h.
    Constant(f64),
    /// h(x) = h0·(x/x0)^m (m > 0 vanishes at x = 0).
    Power { h0: f64, x0: f64, m: f64 },
    /// h(x) = k_gas/(x + x0): conduction through a gas layer of thickness x.
    Gas { k_gas: f64, x0: f64 },
    /// Linear interpolation in a table (x, h), x increasing; constant beyond its ends.
    Table(Vec<(f64, f64)>),
}

impl Conductance {
    /// h(x) for x ≥ 0 (negative x are read as 0).
    pub fn at(&self, x: f64) -> f64 {
        let x = x.max(0.0);
        match self {
            Conductance::Constant(h) => *h,
            Conductance::Power { h0, x0, m } => h0 * (x / x0).powf(*m),
            Conductance::Gas { k_gas, x0 } => k_gas / (x + x0),
            Conductance::Table(t) => {
                let i = t.partition_point(|p| p.0 <= x);
                if i == 0 {
                    t[0].1
                } else if i == t.len() {
                    t[t.len() - 1].1
                } else {
                    let ((x1, h1), (x2, h2)) = (t[i - 1], t[i]);
                    h1 + (h2 - h1) * (x - x1) / (x2 - x1)
                }
            }
        }
    }

    /// A value of x at which the law conducts, as a scale: x0 of a power
    /// law, the first x of a table with h > 0 (the table's last x if none),
    /// 1 for the others (whose h does not vanish).
    pub fn nominal(&self) -> f64 {
        match self {
            Conductance::Power { x0, .. } => *x0,
            Conductance::Table(t) => t.iter().find(|r| r.1 > 0.0).or(t.last()).map_or(1.0, |r| r.0.max(f64::MIN_POSITIVE)),
            Conductance::Constant(_) | Conductance::Gas { .. } => 1.0,
        }
    }

    /// True for a constant law.
    pub fn is_constant(&self) -> bool {
        matches!(self, Conductance::Constant(_))
    }

    /// Checks the parameters; `what` names the law in the message.
    pub fn check(&self, what: &str) -> std::result::Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{what}: {name} = {v} must be finite and > 0"))
            }
        };
        match self {
            Conductance::Constant(h) => pos("h", *h),
            Conductance::Power { h0, x0, m } => {
                pos("h0", *h0)?;
                pos("p0", *x0)?;
                pos("m", *m)
            }
            Conductance::Gas { k_gas, x0 } => {
                pos("k_gas", *k_gas)?;
                pos("g0", *x0)
            }
            Conductance::Table(t) => {
                if t.is_empty() {
                    return Err(format!("{what}: the table is empty"));
                }
                for (i, &(x, h)) in t.iter().enumerate() {
                    if !x.is_finite() || !h.is_finite() || x < 0.0 || h < 0.0 {
                        return Err(format!("{what}: table row {i} ({x}, {h}) must be finite and >= 0"));
                    }
                    if i > 0 && x <= t[i - 1].0 {
                        return Err(format!("{what}: table row {i}: x = {x} is not increasing"));
                    }
                }
                Ok(())
            }
        }
    }
}

/// The thermal law of a pair.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum ThermalLaw {
    /// A closed pair conducts perfectly, an open one is insulated (the paper's).
    #[default]
    Perfect,
    /// No heat crosses the pair.
    Insulated,
    /// Conductance h(p) of a closed pair, and optionally h_g(g) across an open gap.
    Conductance { closed: Conductance, open: Option<Conductance> },
}

impl ThermalLaw {
    /// True when the law is linear in (Q, Θ) for a fixed status: the problem
    /// stays one LCP.
    pub fn is_linear(&self) -> bool {
        match self {
            ThermalLaw::Perfect | ThermalLaw::Insulated => true,
            ThermalLaw::Conductance { closed, open } => closed.is_constant() && open.is_none(),
        }
    }

    /// Whether heat can cross the pair at all (a thermal row is needed).
    pub fn conducts(&self) -> bool {
        !matches!(self, ThermalLaw::Insulated)
    }

    /// The pair's conductance H = h·A (W/°C per unit thickness) for a closed
    /// pair at pressure p, or an open one at gap g.
    pub fn conductance(&self, closed: bool, pressure: f64, gap: f64, area: f64) -> f64 {
        match self {
            ThermalLaw::Perfect => {
                if closed {
                    f64::INFINITY
                } else {
                    0.0
                }
            }
            ThermalLaw::Insulated => 0.0,
            ThermalLaw::Conductance { closed: hc, open } => {
                if closed {
                    hc.at(pressure) * area
                } else {
                    open.as_ref().map_or(0.0, |h| h.at(gap) * area)
                }
            }
        }
    }

    pub fn check(&self, what: &str) -> std::result::Result<(), String> {
        match self {
            ThermalLaw::Conductance { closed, open } => {
                closed.check(&format!("{what}: conductance"))?;
                if let Some(o) = open {
                    o.check(&format!("{what}: gap conductance"))?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn laws_evaluate_as_stated() {
        assert_eq!(Conductance::Constant(0.01).at(5.0), 0.01);
        let pw = Conductance::Power { h0: 0.02, x0: 100.0, m: 0.5 };
        assert!((pw.at(25.0) - 0.01).abs() < 1e-15);
        assert_eq!(pw.at(0.0), 0.0);
        let gas = Conductance::Gas { k_gas: 2.6e-5, x0: 1e-3 };
        assert!((gas.at(1e-3) - 0.013).abs() < 1e-15);
        let t = Conductance::Table(vec![(0.0, 0.0), (10.0, 1.0), (20.0, 3.0)]);
        assert_eq!(t.at(5.0), 0.5);
        assert_eq!(t.at(15.0), 2.0);
        assert_eq!(t.at(50.0), 3.0);
        assert!(Conductance::Table(vec![(1.0, 0.0), (1.0, 2.0)]).check("t").is_err());
        assert!(Conductance::Constant(0.0).check("h").is_err());
    }
}
