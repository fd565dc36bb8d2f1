//! What a guiding projection gives the denoiser back ([`sampler::Projection::given_back`]).
//!
//! A projection before the last sampling step only guides the later denoising steps (Algorithm 2:
//! `x_s` is drawn around `x^`). Two parts of the motion it gives back are the wiring's, not the
//! simulation's: the planar root velocity that the legs' carry ([`sim::carry`]) took off the
//! denoiser's `x~` before it was simulated, and the contact labels, which [`sim::codec::encode`]
//! reads off the simulated kinematics with the data set's thresholds (a foot the simulation holds
//! still reads as standing longer than the model's own labels say). Given back as they were, every
//! projection made the denoiser step shorter: a sampled walk lost 2-4 % of its speed at each of
//! `end4space1`'s projections. So a guide is given back in the denoiser's own terms:
//!
//! `x^_v <- x^_v + (x~_v - carried(x~)_v)` on the planar root velocity (features 1 and 2) and
//! `x^_c <- x~_c` on the contact labels; every other number is the simulation's. The result (the
//! last step's projection) is the simulated motion as it is, and so is every step's record (the
//! viewer and the film show what was simulated). docs/decisions.md, "Guides in the denoiser's
//! terms".

use sampler::Sample;

/// How a guiding projection differs from the result's, besides its substeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuideFeedback {
    /// The swing clearance (m) of the guides' foot planting, in place of
    /// [`sim::physics::planting::PlantSettings::clearance`], and no take-off lift: a guide's
    /// swing feet may brush the ground (the result's projection lifts them), and each lift given
    /// back bends the denoiser's knees further.
    pub clearance: f32,
    /// Whether the guide is given back in the denoiser's own terms (the module docs).
    pub own_terms: bool,
}

impl Default for GuideFeedback {
    /// 4 cm, in the denoiser's terms (docs/decisions.md, "Guides in the denoiser's terms").
    fn default() -> Self {
        Self {
            clearance: DEFAULT_GUIDE_CLEARANCE,
            own_terms: true,
        }
    }
}

/// The guides' swing clearance by default (m).
pub const DEFAULT_GUIDE_CLEARANCE: f32 = 0.04;

/// `projected` in the denoiser's terms (the module docs), with `raw` the denoiser's `x~` and `x`
/// the corrected one that was projected: what the correction took off the planar root velocity
/// (`raw - x`, features 1 and 2; nothing where it changed nothing) added back, and its last
/// `contacts` numbers a frame (the contact labels; 0 for a model without them) `x`'s.
pub(crate) fn in_own_terms(projected: &mut Sample, raw: &Sample, x: &Sample, contacts: usize) {
    let dim = projected.dim;
    let rows = projected
        .data
        .chunks_mut(dim)
        .zip(raw.data.chunks(raw.dim).zip(x.data.chunks(x.dim)));
    for (row, (raw, own)) in rows {
        row[1] += raw[1] - own[1];
        row[2] += raw[2] - own[2];
        if contacts > 0 && contacts <= dim && own.len() == dim {
            row[dim - contacts..].copy_from_slice(&own[dim - contacts..]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(rows: &[[f32; 5]]) -> Sample {
        Sample {
            frames: rows.len(),
            dim: 5,
            data: rows.iter().flatten().copied().collect(),
        }
    }

    #[test]
    fn the_guide_gets_back_the_glide_and_the_labels_and_keeps_the_rest() {
        let model = sample(&[[0.9, 1.5, 0.2, 0.3, 1.0], [0.9, 1.4, 0.1, 0.3, 0.0]]);
        let carried = sample(&[[0.9, 1.2, 0.1, 0.3, 1.0], [0.9, 1.0, 0.1, 0.3, 0.0]]);
        let mut projected = sample(&[[0.8, 1.1, 0.0, 0.2, 0.0], [0.7, 1.0, 0.1, 0.2, 1.0]]);
        in_own_terms(&mut projected, &model, &carried, 1);
        let want = [[0.8, 1.4, 0.1, 0.2, 1.0], [0.7, 1.4, 0.1, 0.2, 0.0]];
        for (got, want) in projected.data.iter().zip(want.iter().flatten()) {
            assert!((got - want).abs() < 1e-6, "{:?}", projected.data);
        }
    }

    #[test]
    fn without_a_carry_or_labels_the_guide_is_the_simulation() {
        let model = sample(&[[0.9, 1.5, 0.2, 0.3, 1.0]]);
        let mut projected = sample(&[[0.8, 1.1, 0.0, 0.2, 0.0]]);
        let before = projected.clone();
        in_own_terms(&mut projected, &model, &model, 0);
        assert_eq!(projected, before);
    }
}
