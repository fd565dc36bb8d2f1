//! `physdiff eval` is crash-safe: killed with SIGKILL at ten moments and resumed, it writes a
//! report byte-identical to an uninterrupted run's; two runs on one cache folder at once agree
//! with it; on a full disk it stops with one line and leaves no partial report or cache entry.
//! (A damaged cache entry is recomputed: `tests/evaluation.rs` in the root crate.)

#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../../sim/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::Duration;

/// A small eval: 3 methods x 15 classes x 2 seeds of 30 frames and 10 steps (90 outcomes).
fn eval(cache: &Path, out: &Path) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_physdiff"));
    c.args([
        "eval", "--quick", "--seeds", "2", "--frames", "30", "--steps", "10",
    ])
    .arg("--cache")
    .arg(cache)
    .arg("--out")
    .arg(out)
    .env("PHYSDIFF_ASSETS", common::repo().join("assets"))
    .stdout(Stdio::null())
    .stderr(Stdio::piped());
    c
}

const OUTCOMES: usize = 90;

/// The cache entries (`*.json`, not the temporary files of writes in flight) under `dir`.
fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let Ok(rd) = std::fs::read_dir(dir) else {
        return out;
    };
    for e in rd.flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(entries(&p));
        } else if p.extension().is_some_and(|x| x == "json")
            && !p.file_name().unwrap().to_string_lossy().starts_with('.')
        {
            out.push(p);
        }
    }
    out
}

fn report(out: &Path) -> (Vec<u8>, Vec<u8>) {
    (
        std::fs::read(out.join("results.json")).unwrap(),
        std::fs::read(out.join("report.md")).unwrap(),
    )
}

fn finish(c: Child) -> Output {
    let o = c.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// SplitMix64, for the kill moments.
fn next(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[test]
fn killed_ten_times_resumed_and_run_twice_at_once_it_agrees() {
    let dir = common::temp_dir("eval-crash");
    let reference = dir.join("ref-out");
    finish(eval(&dir.join("ref-cache"), &reference).spawn().unwrap());
    let expected = report(&reference);
    assert_eq!(entries(&dir.join("ref-cache")).len(), OUTCOMES);

    // Ten kills: two while it starts (0-300 ms), eight once the cache holds a random number of
    // outcomes (so each lands in the middle of the sampling, wherever the machine's speed puts it).
    let cache = dir.join("cache");
    let out = dir.join("out");
    let mut rng = 7u64;
    let mut at_kill = Vec::new();
    for k in 0..10 {
        let mut child = eval(&cache, &out).spawn().unwrap();
        if k < 2 {
            std::thread::sleep(Duration::from_millis(next(&mut rng) % 300));
        } else {
            let have = entries(&cache).len();
            let want = (have + 1 + (next(&mut rng) as usize % 12)).min(OUTCOMES - 1);
            while entries(&cache).len() < want && child.try_wait().unwrap().is_none() {
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        let _ = child.kill();
        let _ = child.wait();
        at_kill.push(entries(&cache).len());
    }
    println!("cache entries at the ten kills: {at_kill:?} of {OUTCOMES}");
    assert!(
        at_kill.iter().any(|&n| n > 0 && n < OUTCOMES),
        "no kill landed during the sampling: {at_kill:?}"
    );
    let o = finish(eval(&cache, &out).spawn().unwrap());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("computed"), "{stderr}");
    assert!(report(&out) == expected, "resumed report differs");

    // Two at once on one fresh cache folder.
    let shared = dir.join("shared");
    let (a, b) = (dir.join("out-a"), dir.join("out-b"));
    let first = eval(&shared, &a).spawn().unwrap();
    let second = eval(&shared, &b).spawn().unwrap();
    finish(first);
    finish(second);
    assert!(report(&a) == expected, "first of two differs");
    assert!(report(&b) == expected, "second of two differs");
    for e in entries(&shared) {
        physdiff::evaluation::read_cache_entry(&e).unwrap();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A full disk (a 96 KiB tmpfs: room for a part of the cache): one line, exit 1, every cache
/// entry left whole, no report. Needs root (mount); says so and passes where it cannot mount.
#[test]
fn a_full_disk_is_one_line_and_leaves_nothing_partial() {
    let dir = common::temp_dir("eval-full-disk");
    let mnt = dir.join("small");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=96k", "tmpfs"])
        .arg(&mnt)
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !mounted {
        println!("skipped: cannot mount a tmpfs here (not root?)");
        return;
    }
    let o = eval(&mnt.join("cache"), &mnt.join("out"))
        .spawn()
        .unwrap()
        .wait_with_output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    let cached = entries(&mnt.join("cache"));
    let bad: Vec<String> = cached
        .iter()
        .filter_map(|e| physdiff::evaluation::read_cache_entry(e).err())
        .map(|e| e.to_string())
        .collect();
    let report_exists = mnt.join("out/report.md").exists() || mnt.join("out/results.json").exists();
    let _ = Command::new("umount").arg(&mnt).status();
    assert!(!o.status.success(), "succeeded on a full disk: {stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.contains("error")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(
        errors[0].starts_with("physdiff: error:") && errors[0].contains("No space left on device"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        !cached.is_empty() && cached.len() < OUTCOMES,
        "{} entries",
        cached.len()
    );
    assert!(bad.is_empty(), "partial entries: {bad:?}");
    assert!(!report_exists, "a report was written");
    let _ = std::fs::remove_dir_all(&dir);
}
