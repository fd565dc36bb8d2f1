//! The character's physics settings and its joints' PD gains.

use crate::error::{Result, SimError};
use crate::humanoid::Humanoid;

/// Physics settings of the simulated character.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// Physics steps per control step (one control step per motion frame): 6, where the
    /// tracking error stops falling much while the cost grows linearly (docs/decisions.md,
    /// "Substeps").
    pub substeps: usize,
    /// Solver iterations per physics step.
    pub solver_iterations: usize,
    /// Ground and body friction coefficient.
    pub friction: f32,
    /// Scale applied to every joint's PD gains.
    pub gain_scale: f32,
    /// Solve each step's free accelerations with rapier's semi-implicit gyroscopic and Coriolis
    /// terms in the mass matrix (`true`) or with the plain augmented mass matrix
    /// `J^T M J + dt D + dt^2 K` and those forces explicit (`false`, the default; vendored
    /// rapier's `Multibody::set_implicit_coriolis`). rapier's energy guard throws the
    /// semi-implicit solve away in most steps, so `false` saves its second factorization
    /// (docs/decisions.md, "Plain mass matrix").
    pub implicit_coriolis: bool,
}

/// The most physics substeps per frame, and the most solver iterations per substep.
pub const MAX_SUBSTEPS: usize = 64;

impl SimSettings {
    /// An error (one line) unless the substeps and solver iterations are 1 to [`MAX_SUBSTEPS`],
    /// the friction 0 to 10 and the gain scale more than 0 and at most 100.
    pub fn validate(&self) -> Result<()> {
        let steps = 1..=MAX_SUBSTEPS;
        if !steps.contains(&self.substeps) || !steps.contains(&self.solver_iterations) {
            return Err(SimError::Invalid(format!(
                "substeps and solver iterations must be 1 to {MAX_SUBSTEPS}, got {} and {}",
                self.substeps, self.solver_iterations
            )));
        }
        if !(0.0..=10.0).contains(&self.friction) {
            return Err(SimError::Invalid(format!(
                "friction must be 0 to 10, got {}",
                self.friction
            )));
        }
        if !(self.gain_scale > 0.0 && self.gain_scale <= 100.0) {
            return Err(SimError::Invalid(format!(
                "the gain scale must be more than 0 and at most 100, got {}",
                self.gain_scale
            )));
        }
        Ok(())
    }
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            substeps: 6,
            solver_iterations: 1,
            friction: 0.9,
            gain_scale: 1.0,
            implicit_coriolis: false,
        }
    }
}

/// Proportional and derivative gain of one joint (N m / rad, N m s / rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Stiffness `k_p`.
    pub kp: f32,
    /// Damping `k_d`.
    pub kd: f32,
}

/// The PD gains of a joint, scaled to what it moves and carries: DeepMimic's gains for this
/// character (chest 1000/100, neck 100/10, hip 500/50, knee 500/50, ankle 400/40, shoulder
/// 400/40, elbow 300/30, `k_p`/`k_d`; its `humanoid3d` character file), which grow with the mass a
/// joint moves or supports, times [`LEG_GAIN`] for the legs (hip, knee, ankle) and
/// [`BODY_GAIN`] for the rest. Joints of other names get `k_p = 100 m_subtree`, `k_d = k_p / 10`
/// (before the factor). The springs are implicit, so stiffness costs no stability; the factors
/// are measured (docs/decisions.md, "PD gains" and "Softer legs, a shorter torque arm").
pub(crate) fn default_gains(h: &Humanoid, joint: usize) -> PdGains {
    let name = h.joints()[joint].name.as_str();
    let base = name
        .trim_start_matches("left_")
        .trim_start_matches("right_");
    let factor = match base {
        "hip" | "knee" | "ankle" => LEG_GAIN,
        _ => BODY_GAIN,
    };
    let kp = match base {
        "chest" => 1000.0,
        "neck" => 100.0,
        "hip" => 500.0,
        "knee" => 500.0,
        "ankle" => 400.0,
        "shoulder" => 400.0,
        "elbow" => 300.0,
        _ => 100.0 * subtree_mass(h, joint),
    };
    PdGains {
        kp: factor * kp,
        kd: factor * kp / 10.0,
    }
}

/// The legs' factor over DeepMimic's gains: legs that give a little at landing and push off
/// with the reference instead of bouncing the body off the ground as stiff springs.
const LEG_GAIN: f32 = 5.0;

/// The factor over DeepMimic's gains of the joints other than the legs'.
const BODY_GAIN: f32 = 10.0;

/// Mass (kg) of a joint's body and everything below it.
pub(crate) fn subtree_mass(h: &Humanoid, joint: usize) -> f32 {
    let mut total = 0.0;
    for (j, inside) in h.joints().iter().zip(h.subtree(joint)) {
        if inside {
            total += j.body.mass;
        }
    }
    total
}
