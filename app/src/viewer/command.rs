//! What the panels and the keys ask for: each frame they push [`Command`]s and read the state;
//! after the panels, [`crate::viewer::ViewerApp`] hands the run's to [`RunState::apply`], the one
//! place the run changes on a user's action (rerun's and egui's demo apps work the same way).

use std::path::PathBuf;

use super::pin::Pinned;
use super::run_state::RunState;
use super::settings::Settings;

/// One user action.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// A setting changed: a new run of the changed settings from scratch.
    Rerun,
    /// *Run*: a new run that shows its sample, even over a file or clip.
    RunFresh,
    /// *New seed*: the next seed, run as *Run* does.
    NewSeed,
    /// *Pause*: cancel the run in progress.
    Cancel,
    /// Show sampling step `k` (the Step button, the arrow keys).
    ShowStep(usize),
    /// Show sampling step `k` from the strip, leaving a shown clip or file.
    SelectStep(usize),
    /// Turn projection at step `k` on or off and recompute from there.
    ToggleStep(usize),
    /// Apply a schedule preset (its text, `end4space1`).
    Preset(&'static str),
    /// Show a bundled clip beside its projection.
    ShowClip(String),
    /// Open a motion file beside its projection.
    OpenFile(PathBuf),
    /// Back from a clip or file to the diffusion run.
    BackToDiffusion,
    /// Write the video of the views (`film`: the diffusion film).
    WriteVideo {
        /// The diffusion film rather than the views.
        film: bool,
    },
    /// Export the shown motion (`glb` or `bvh`).
    Export(&'static str),
    /// Run lecture example `i` of [`physdiff::lecture::EXAMPLES`] and say what it shows.
    Example(usize),
    /// Keep the views as they are below the next runs, for comparison.
    Pin,
    /// Drop the pinned run.
    Unpin,
    /// A warning for the message line.
    Warn(String),
    /// Dismiss the message line.
    Dismiss,
    /// A PNG of the views (the window's, not the run's).
    Screenshot,
    /// Open or close the help (the window's).
    ToggleHelp,
}

impl RunState {
    /// Carries out a run's command with the window's settings (the window's own, `Screenshot`
    /// and `ToggleHelp`, are the app's and ignored here).
    pub fn apply(&mut self, command: Command, settings: &mut Settings) {
        let s = &mut settings.session;
        match command {
            Command::Rerun => {
                if !self.busy() {
                    self.history = None;
                    self.start_run(s, None);
                }
            }
            Command::RunFresh => self.run_fresh(s),
            Command::NewSeed => {
                s.seed += 1;
                self.run_fresh(s);
            }
            Command::Cancel => self.cancel(),
            Command::ShowStep(k) => self.show_step(k, &s.projection),
            Command::SelectStep(k) => {
                self.clip = None;
                self.show_step(k, &s.projection);
            }
            Command::ToggleStep(k) => self.toggle_step(s, k),
            Command::Preset(text) => self.preset(s, text),
            Command::ShowClip(name) => self.show_clip(&name, &s.projection),
            Command::OpenFile(path) => self.open_file(&path, &s.projection),
            Command::BackToDiffusion => self.back_to_diffusion(&s.projection),
            Command::WriteVideo { film } => self.write_video(film, settings),
            Command::Export(ext) => self.export(ext, &settings.session, &settings.output_folder()),
            Command::Example(i) => {
                let Some(e) = physdiff::lecture::EXAMPLES.get(i) else {
                    return;
                };
                *s = e.settings(s);
                self.set_schedule(&s.schedule, s.sampling.steps);
                self.run_fresh(s);
                self.tell(format!(
                    "{}: {}. Pin it, then press the preset none: the same seed without physics",
                    e.title, e.point
                ));
            }
            Command::Pin => {
                let clip = self.clip.as_ref().map(|c| c.0.as_str());
                self.pinned = Some(Pinned::of(&self.views, s, clip));
            }
            Command::Unpin => self.pinned = None,
            Command::Warn(text) => self.warn(text),
            Command::Dismiss => self.message = None,
            Command::Screenshot | Command::ToggleHelp => {}
        }
    }
}
