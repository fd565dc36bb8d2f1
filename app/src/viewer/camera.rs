//! The views' cameras: with *follow* on, each view framed on its own bodies at the shown frame
//! ([`crate::render::framing`]); the kinematic and the physics view share one distance (the
//! larger) while their fits are within [`SHARE_RATIO`] of each other, so that they compare at one
//! scale, and each has its own once the bodies diverge (a physics body and its ghost a metre
//! apart); the x_t view has its own (its noisy body is larger). The user's orbit sets the angle for all; scrolling out draws every view back by the
//! same factor (in, no closer than the fit). With *follow* off, every view has the user's camera.

use sim::Humanoid;
use sim::motion::Motion;

use super::settings::Settings;
use super::views::View;
use super::views::Views;
use crate::render::Camera;
use crate::render::framing::{distance, framed, pose_at, reach, shared, target};

/// The most the kinematic and the physics views' fitted distances may differ by and still be
/// shared.
pub const SHARE_RATIO: f32 = 1.5;

/// The bodies view `view` draws: its motion, and in the physics view the ghost of x~ when on.
fn bodies(views: &Views, view: View, ghost: bool) -> Vec<&Motion> {
    match view {
        View::Noisy => views.noisy.iter().collect(),
        View::Kinematic => views.kinematic.iter().collect(),
        View::Physics => views
            .physics
            .iter()
            .chain(views.kinematic.iter().filter(|_| ghost))
            .collect(),
    }
}

/// The camera of `view` at `frame` in a viewport of `aspect` (module docs).
pub fn view_camera(
    h: &Humanoid,
    views: &Views,
    settings: &Settings,
    view: View,
    frame: usize,
    aspect: f32,
) -> Camera {
    if !settings.follow {
        return settings.camera;
    }
    let fit = |v: View| {
        let b = bodies(views, v, settings.ghost);
        (!b.is_empty()).then(|| distance(reach(h, &b), aspect))
    };
    let d = match view {
        View::Noisy => fit(View::Noisy),
        _ => match [fit(View::Kinematic), fit(View::Physics)] {
            [Some(a), Some(b)] if a.max(b) <= SHARE_RATIO * a.min(b) => Some(shared([a, b])),
            _ => fit(view),
        },
    }
    .unwrap_or(settings.camera.distance);
    let zoom = (settings.camera.distance / Camera::default().distance).max(1.0);
    let own = bodies(views, view, settings.ghost);
    let poses: Vec<_> = own.iter().filter_map(|m| pose_at(m, frame)).collect();
    match target(&poses) {
        Some(t) => framed(&settings.camera, t, d * zoom),
        None => settings.camera,
    }
}
