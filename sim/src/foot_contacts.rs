//! A motion's foot contact labels as data: which sole point stands in each frame. Computed by
//! [`crate::contact`], carried by [`crate::motion::MotionMeta`]; a leaf, so that a motion can hold
//! them without depending on how they are computed.

/// Contact points per leg: heel, toe.
pub const POINTS_PER_FOOT: usize = 2;

/// Which sole points stand, per frame, as a motion carries them (decoded from a model's
/// features, [`crate::codec::decode`]): `frames x points`, leg order, heel then toe.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FootContacts {
    /// Sole points per frame ([`crate::contact::sole_points`]).
    pub points: usize,
    /// `frames * points` flags.
    pub flags: Vec<bool>,
}

impl FootContacts {
    /// Frame `t`'s flags (empty past the end).
    pub fn frame(&self, t: usize) -> &[bool] {
        self.flags
            .get(t * self.points..(t + 1) * self.points)
            .unwrap_or(&[])
    }
}
