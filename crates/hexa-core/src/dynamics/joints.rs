//! The joint model a dynamics call is asked for, and what friction in the joints reports.

use crate::math::types::{PerStrut3, Vector6};

/// Whether the spherical joints have Coulomb friction (section 10) or none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointModel {
    /// Frictionless joints (sections 7–9).
    #[default]
    Frictionless,
    /// Coulomb friction in every spherical joint, from the machine's `[friction]` table.
    Coulomb,
}

/// The joint friction at one state (section 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionSolution {
    /// Friction torque on strut i at its platform ball `a_i`, N·m (zero at a U joint).
    pub torque_platform: PerStrut3,
    /// Friction torque on strut i at its base ball `b_i`, N·m (zero at a U joint).
    pub torque_base: PerStrut3,
    /// Angular velocity of strut i relative to the platform at `a_i`, `ω_i − ω`, rad/s.
    pub slip_platform: PerStrut3,
    /// Angular velocity of strut i relative to the base at `b_i`, `ω_i`, rad/s.
    pub slip_base: PerStrut3,
    /// `n_i · (τ_ai + τ_bi)` of an S–S strut, N·m: the axial friction moment eq. 61 cannot
    /// carry (see the module doc); zero for struts with a U joint, which carries it.
    pub axial_residual: Vector6,
    /// Fixed-point iterations done.
    pub iterations: usize,
    /// The last relative change of the reactions (below the tolerance).
    pub change: f64,
}

impl FrictionSolution {
    /// Friction power `Σ τ · ω_r` over the twelve joints, W (never positive).
    pub fn power(&self) -> f64 {
        let platform = self.torque_platform.iter().zip(&self.slip_platform);
        let base = self.torque_base.iter().zip(&self.slip_base);
        platform
            .zip(base)
            .map(|((tp, sp), (tb, sb))| tp.dot(sp) + tb.dot(sb))
            .sum()
    }
}
