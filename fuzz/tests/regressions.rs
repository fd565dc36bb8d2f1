//! Every input the fuzzer found a fault with (`fuzz/regressions/<target>/NAME.<ext>`) is refused
//! now, with the message its `NAME.why` expects; and a short fuzzing run of every target (the CI
//! version of `physdiff-fuzz --seconds 600`) finds nothing.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use physdiff_fuzz::targets::{Ctx, target};
use physdiff_fuzz::{Verdict, quiet_panics, run_one};

#[test]
fn every_finding_is_refused_with_its_message() {
    quiet_panics();
    let ctx = Ctx::load().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let mut checked = 0;
    for dir in std::fs::read_dir(&root).unwrap() {
        let dir = dir.unwrap().path();
        let name = dir.file_name().unwrap().to_str().unwrap().to_string();
        let t = target(&name).unwrap_or_else(|| panic!("no target {name}"));
        for f in std::fs::read_dir(&dir).unwrap() {
            let f = f.unwrap().path();
            if f.extension().and_then(|e| e.to_str()) != Some(t.ext) {
                continue;
            }
            let why = std::fs::read_to_string(f.with_extension("why")).unwrap();
            let expect = why
                .lines()
                .find_map(|l| l.strip_prefix("expect: "))
                .unwrap_or_else(|| panic!("{}: no expect line", f.display()));
            match run_one(&ctx, &t, &f) {
                Verdict::Refused(m) => assert!(
                    m.contains(expect),
                    "{}: refused with {m:?}, expected {expect:?}",
                    f.display()
                ),
                other => panic!("{}: {other:?}, expected a refusal", f.display()),
            }
            checked += 1;
        }
    }
    assert!(checked >= 7, "{checked} regressions");
}

#[test]
fn a_short_run_of_every_target_finds_nothing() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-short");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_physdiff-fuzz"))
        .args(["--seconds", "4", "--jobs", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    for t in physdiff_fuzz::targets::targets() {
        let row = summary
            .lines()
            .find(|l| l.starts_with(&format!("| {} |", t.name)))
            .unwrap_or_else(|| panic!("no row for {}: {summary}", t.name));
        let inputs: u64 = row.split('|').nth(2).unwrap().trim().parse().unwrap();
        assert!(inputs > 20, "{}: {inputs} inputs", t.name);
    }
}
