//! In-plane rigid-body modes (eq 1): the motions a body's supports may leave
//! free. A leaf module: the error types and the body's support logic both
//! name modes.

use std::fmt;

/// In-plane rigid-body motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RigidMode {
    /// Translation along x.
    Tx,
    /// Translation along y.
    Ty,
    /// Rotation about z (scaled by the body size, so all modes are O(1)).
    Rz,
}

impl RigidMode {
    pub const ALL: [RigidMode; 3] = [RigidMode::Tx, RigidMode::Ty, RigidMode::Rz];

    pub fn name(self) -> &'static str {
        match self {
            RigidMode::Tx => "tx",
            RigidMode::Ty => "ty",
            RigidMode::Rz => "rz",
        }
    }

    /// `"tx"`, `"ty"` or `"rz"`; None otherwise.
    pub fn parse(s: &str) -> Option<Self> {
        RigidMode::ALL.into_iter().find(|m| m.name() == s)
    }

    /// Position in [`RigidMode::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for RigidMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}
