//! `physdiff`: the viewer (no subcommand) and the command line, as a library so that the fuzz
//! harness (`fuzz/`) reaches the readers that live here ([`read_viewer_settings`]); the binary's
//! `main.rs` calls [`main`].
//!
//! Where things live: [`commands`] (one file per subcommand and the dispatcher), [`args`] (the
//! clap structs that several subcommands flatten), [`report`] (what several print alike),
//! [`render`] (the 3D renderer, its scenes and offscreen screenshots, shared by the viewer and
//! `screenshot`), [`plot`] (the eval's PNG charts) and [`viewer`] (the egui app).

mod args;
mod commands;
mod plot;
mod render;
mod report;
mod two_views;
mod video;
mod viewer;

pub use viewer::settings::read_viewer_settings;

use std::process::ExitCode;

use clap::Parser;

/// physdiff: human motion from a diffusion model, made physically plausible by a simulated
/// humanoid inside the diffusion loop (PhysDiff, ICCV 2023), on an ordinary CPU.
#[derive(Debug, Parser)]
#[command(name = "physdiff", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<commands::Command>,
}

/// The `physdiff` binary: parses the command line, runs the subcommand or the viewer, prints an
/// error on one line (exit 1); clap's own errors exit 2.
pub fn main() -> ExitCode {
    quiet_broken_pipe();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let result = match cli.command {
        Some(cmd) => commands::run(cmd),
        None => viewer::run(None),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("physdiff: error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// A closed standard output (`physdiff clips | head -1`) ends the program quietly with status 141
/// (128 + SIGPIPE), as a Unix tool does, instead of with `println!`'s panic and a backtrace.
fn quiet_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info);
    }));
}

/// The error and its causes on one line (`outer: inner: root cause`), without repeats.
fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string().replace('\n', " ");
        if !parts.iter().any(|p| p.contains(&s)) {
            parts.push(s);
        }
    }
    parts.join(": ")
}
