//! Gravity, one value for the simulation and every controller that weighs the body against it.

/// Gravity's magnitude (m/s^2); the simulated world pulls along -y.
pub const GRAVITY: f32 = 9.81;
