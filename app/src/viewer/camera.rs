//! The views' cameras: with *follow* on, each view framed on its own bodies at the shown frame
//! ([`crate::render::framing`]); the kinematic and the physics view share one distance (the
//! larger), so that they compare at one scale, and the x_t view has its own (its noisy body is
//! larger). The user's orbit sets the angle for all; scrolling out draws every view back by the
//! same factor (in, no closer than the fit). With *follow* off, every view has the user's camera.

use sim::Humanoid;
use sim::motion::Motion;

use super::panels::view3d::View;
use super::settings::Settings;
use super::views::Views;
use crate::render::Camera;
use crate::render::framing::{distance, framed, pose_at, reach, shared, target};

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
        View::Noisy => fit(View::Noisy).unwrap_or(settings.camera.distance),
        _ => shared(
            [fit(View::Kinematic), fit(View::Physics)]
                .into_iter()
                .flatten(),
        ),
    };
    let zoom = (settings.camera.distance / Camera::default().distance).max(1.0);
    let own = bodies(views, view, settings.ghost);
    let poses: Vec<_> = own.iter().filter_map(|m| pose_at(m, frame)).collect();
    match target(&poses) {
        Some(t) => framed(&settings.camera, t, d * zoom),
        None => settings.camera,
    }
}
