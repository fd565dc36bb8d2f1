//! `physdiff-fuzz`: runs the readers on mutated real files (see the crate docs in `lib.rs`).
//!
//! `physdiff-fuzz --seconds 600 --jobs 2` runs every target for 10 minutes, two at a time, and
//! writes `fuzz-out/summary.md` and any findings under `fuzz-out/findings/<target>/`; exit 1 if
//! there is one.

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::Parser;
use physdiff_fuzz::mutate::{Rng, mutate};
use physdiff_fuzz::targets::{Ctx, Target, target, targets};
use physdiff_fuzz::{Verdict, run_one};

/// Live heap bytes beyond which an allocation fails (the worker then aborts: a memory finding).
const HEAP_LIMIT: usize = 1 << 30;
/// One input running longer than this is a hang.
const HANG: Duration = Duration::from_secs(5);
/// Accepted inputs kept as the bases of further mutations, in all.
const POOL_BYTES: usize = 64 << 20;
/// Exit status of a worker that saw a hang.
const HANG_EXIT: i32 = 3;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

/// The system allocator, counting live bytes and refusing any allocation past [`HEAP_LIMIT`].
struct Counting;

impl Counting {
    fn reserve(size: usize) -> bool {
        let now = LIVE.fetch_add(size, Ordering::Relaxed) + size;
        if now > HEAP_LIMIT {
            LIVE.fetch_sub(size, Ordering::Relaxed);
            return false;
        }
        PEAK.fetch_max(now, Ordering::Relaxed);
        true
    }
}

#[allow(unsafe_code)]
// SAFETY: every call is forwarded to `System` with the same layout; only the counting is added,
// and a refused allocation returns null, which the caller handles as an allocation failure.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if !Self::reserve(l.size()) {
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc(l) };
        if p.is_null() {
            LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        if !Self::reserve(l.size()) {
            return std::ptr::null_mut();
        }
        let p = unsafe { System.alloc_zeroed(l) };
        if p.is_null() {
            LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        }
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) };
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new_size: usize) -> *mut u8 {
        let old = l.size();
        if new_size > old && !Self::reserve(new_size - old) {
            return std::ptr::null_mut();
        }
        let q = unsafe { System.realloc(p, l, new_size) };
        if q.is_null() {
            if new_size > old {
                LIVE.fetch_sub(new_size - old, Ordering::Relaxed);
            }
        } else if new_size < old {
            LIVE.fetch_sub(old - new_size, Ordering::Relaxed);
        }
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Fuzzes physdiff's readers with seeded mutations of real files.
#[derive(Debug, Parser)]
#[command(name = "physdiff-fuzz", version, about)]
struct Cli {
    /// Targets, comma-separated (default: all; `--list` names them).
    #[arg(long, value_delimiter = ',')]
    targets: Vec<String>,
    /// Seconds per target.
    #[arg(long, default_value_t = 600.0)]
    seconds: f64,
    /// Seed of the first worker of each target (the target's index is added).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Targets run at once, each in its own worker process.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Where the summary, the findings and the workers' scratch files go.
    #[arg(long, default_value = "fuzz-out")]
    out: PathBuf,
    /// Lists the targets and exits.
    #[arg(long)]
    list: bool,
    /// Replays the files of this folder (or this file) through the one target of `--targets`.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Internal: run as the worker of this target.
    #[arg(long, hide = true)]
    worker: Option<String>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = if let Some(name) = cli.worker.clone() {
        worker(&cli, &name)
    } else if cli.list {
        for t in targets() {
            println!("{:<20} .{:<5} {}", t.name, t.ext, t.about);
        }
        Ok(true)
    } else if let Some(path) = cli.replay.clone() {
        replay(&cli, &path)
    } else {
        supervise(&cli)
    };
    match r {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::FAILURE,
        Err(e) => {
            eprintln!("physdiff-fuzz: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn chosen(cli: &Cli) -> Result<Vec<Target>> {
    if cli.targets.is_empty() {
        return Ok(targets());
    }
    cli.targets
        .iter()
        .map(|n| {
            target(n).with_context(|| {
                let all: Vec<&str> = targets().iter().map(|t| t.name).collect();
                format!("unknown target {n:?}; valid: {}", all.join(", "))
            })
        })
        .collect()
}

/// Counts of one worker (or the sum over a target's workers).
#[derive(Debug, Default, Clone)]
struct Stats {
    inputs: u64,
    accepted: u64,
    refused: u64,
    panics: u64,
    slowest_ms: f64,
    peak_heap_mb: f64,
    seconds: f64,
}

impl Stats {
    fn line(&self) -> String {
        format!(
            "inputs={} accepted={} refused={} panics={} slowest_ms={:.1} peak_heap_mb={:.1} seconds={:.1}",
            self.inputs,
            self.accepted,
            self.refused,
            self.panics,
            self.slowest_ms,
            self.peak_heap_mb,
            self.seconds
        )
    }

    fn parse(line: &str) -> Option<Stats> {
        let mut s = Stats::default();
        for kv in line.split_whitespace() {
            let (k, v) = kv.split_once('=')?;
            match k {
                "inputs" => s.inputs = v.parse().ok()?,
                "accepted" => s.accepted = v.parse().ok()?,
                "refused" => s.refused = v.parse().ok()?,
                "panics" => s.panics = v.parse().ok()?,
                "slowest_ms" => s.slowest_ms = v.parse().ok()?,
                "peak_heap_mb" => s.peak_heap_mb = v.parse().ok()?,
                "seconds" => s.seconds = v.parse().ok()?,
                _ => return None,
            }
        }
        Some(s)
    }

    fn add(&mut self, o: &Stats) {
        self.inputs += o.inputs;
        self.accepted += o.accepted;
        self.refused += o.refused;
        self.panics += o.panics;
        self.slowest_ms = self.slowest_ms.max(o.slowest_ms);
        self.peak_heap_mb = self.peak_heap_mb.max(o.peak_heap_mb);
        self.seconds += o.seconds;
    }
}

/// A short stable name for an input: FNV-1a over its bytes, in hex.
fn input_id(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Saves a finding: the input and a text file saying what it did.
fn save_finding(out: &Path, t: &Target, kind: &str, input: &[u8], what: &str) -> Result<()> {
    let dir = out.join("findings").join(t.name);
    std::fs::create_dir_all(&dir)?;
    let stem = format!("{kind}-{}", input_id(input));
    std::fs::write(dir.join(format!("{stem}.{}", t.ext)), input)?;
    std::fs::write(dir.join(format!("{stem}.why")), format!("{kind}: {what}\n"))?;
    Ok(())
}

fn now_ms(t0: Instant) -> u64 {
    t0.elapsed().as_millis() as u64 + 1
}

/// The worker: mutates and runs inputs of one target until the time is up, then prints its
/// [`Stats`] line. A panic is saved and the run goes on; a hang exits with [`HANG_EXIT`] (the
/// input is in `work/<target>/current.<ext>`).
fn worker(cli: &Cli, name: &str) -> Result<bool> {
    let t = target(name).with_context(|| format!("unknown target {name:?}"))?;
    let ctx = Ctx::load()?;
    let work = cli.out.join("work").join(t.name);
    std::fs::create_dir_all(&work)?;
    let path = work.join(format!("current.{}", t.ext));
    let corpus = (t.corpus)(&ctx)?;
    let mut pool = corpus.clone();
    let mut pool_bytes: usize = pool.iter().map(Vec::len).sum();
    let stats_file = stats_path(cli, &t);
    let _ = std::fs::remove_file(&stats_file);
    let mut last_stats = Instant::now();
    let mut rng = Rng::new(cli.seed);
    physdiff_fuzz::quiet_panics();

    let t0 = Instant::now();
    let started = Arc::new(AtomicU64::new(0));
    {
        let started = started.clone();
        std::thread::spawn(move || {
            loop {
                std::thread::sleep(Duration::from_millis(50));
                let s = started.load(Ordering::SeqCst);
                if s != 0 && now_ms(t0).saturating_sub(s) > HANG.as_millis() as u64 {
                    eprintln!("hang: one input ran over {} s", HANG.as_secs());
                    std::process::exit(HANG_EXIT);
                }
            }
        });
    }

    let mut stats = Stats::default();
    let mut seen_panics: BTreeMap<String, u64> = BTreeMap::new();
    let deadline = Duration::from_secs_f64(cli.seconds.max(0.0));
    let mut i = 0usize;
    while t0.elapsed() < deadline {
        let input = if i < corpus.len() {
            corpus[i].clone()
        } else {
            let base = &pool[rng.below(pool.len())];
            mutate(&mut rng, base, &pool)
        };
        i += 1;
        std::fs::write(&path, &input).with_context(|| format!("{}", path.display()))?;
        let base_heap = LIVE.load(Ordering::Relaxed);
        PEAK.store(base_heap, Ordering::Relaxed);
        let start = Instant::now();
        started.store(now_ms(t0), Ordering::SeqCst);
        let verdict = run_one(&ctx, &t, &path);
        started.store(0, Ordering::SeqCst);
        stats.slowest_ms = stats.slowest_ms.max(start.elapsed().as_secs_f64() * 1e3);
        let peak = PEAK.load(Ordering::Relaxed).saturating_sub(base_heap);
        stats.peak_heap_mb = stats.peak_heap_mb.max(peak as f64 / (1 << 20) as f64);
        stats.inputs += 1;
        if last_stats.elapsed() > Duration::from_secs(1) {
            stats.seconds = t0.elapsed().as_secs_f64();
            std::fs::write(&stats_file, stats.line())?;
            last_stats = Instant::now();
        }
        match verdict {
            Verdict::Accepted => {
                stats.accepted += 1;
                if pool.len() < 512 && pool_bytes + input.len() < POOL_BYTES {
                    pool_bytes += input.len();
                    pool.push(input);
                }
            }
            Verdict::Refused(_) => stats.refused += 1,
            Verdict::Panicked(msg) => {
                stats.panics += 1;
                let n = seen_panics.entry(msg.clone()).or_default();
                *n += 1;
                if *n == 1 {
                    save_finding(&cli.out, &t, "panic", &input, &msg)?;
                }
            }
        }
    }
    stats.seconds = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&stats_file);
    println!("{}", stats.line());
    Ok(stats.panics == 0)
}

/// Where a worker keeps its running counts (read back when it dies).
fn stats_path(cli: &Cli, t: &Target) -> PathBuf {
    cli.out.join("work").join(t.name).join("stats")
}

/// What the supervisor found for one target.
#[derive(Debug, Default, Clone)]
struct Outcome {
    stats: Stats,
    hangs: u64,
    crashes: u64,
    notes: Vec<String>,
}

/// Runs one target's workers for `cli.seconds`, restarting after a hang or a crash.
fn run_target(cli: &Cli, t: &Target, seed: u64) -> Result<Outcome> {
    let exe = std::env::current_exe()?;
    let t0 = Instant::now();
    let mut out = Outcome::default();
    let mut restarts = 0u64;
    loop {
        let left = cli.seconds - t0.elapsed().as_secs_f64();
        if left <= 0.0 && restarts > 0 {
            break;
        }
        let child = Command::new(&exe)
            .arg("--worker")
            .arg(t.name)
            .arg("--seconds")
            .arg(format!("{:.3}", left.max(0.0)))
            .arg("--seed")
            .arg((seed + restarts * 7919).to_string())
            .arg("--out")
            .arg(&cli.out)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()?;
        let o = child.wait_with_output()?;
        let stdout = String::from_utf8_lossy(&o.stdout);
        if let Some(s) = stdout.lines().rev().find_map(Stats::parse) {
            out.stats.add(&s);
            break;
        }
        // The worker died: the input it was on is its current file.
        let stderr = String::from_utf8_lossy(&o.stderr);
        let tail: String = stderr
            .lines()
            .last()
            .unwrap_or("")
            .chars()
            .take(300)
            .collect();
        if let Some(s) = std::fs::read_to_string(stats_path(cli, t))
            .ok()
            .and_then(|l| Stats::parse(l.trim()))
        {
            out.stats.add(&s);
        }
        if restarts == 0 && stderr.contains("physdiff-fuzz: error:") {
            bail!("{}: the worker could not start: {tail}", t.name);
        }
        let current = cli
            .out
            .join("work")
            .join(t.name)
            .join(format!("current.{}", t.ext));
        let input = std::fs::read(&current).unwrap_or_default();
        let kind = if o.status.code() == Some(HANG_EXIT) {
            out.hangs += 1;
            "hang"
        } else if stderr.contains("memory allocation") {
            out.crashes += 1;
            "memory"
        } else {
            out.crashes += 1;
            "crash"
        };
        save_finding(&cli.out, t, kind, &input, &format!("{} ({tail})", o.status))?;
        out.notes.push(format!("{kind}: {tail}"));
        restarts += 1;
        if restarts > 50 {
            out.notes.push("stopped after 50 restarts".into());
            break;
        }
    }
    Ok(out)
}

/// Runs every chosen target (`cli.jobs` at a time) and writes the summary.
fn supervise(cli: &Cli) -> Result<bool> {
    let chosen = chosen(cli)?;
    std::fs::create_dir_all(&cli.out)?;
    let _ = std::fs::remove_dir_all(cli.out.join("findings"));
    let queue: Mutex<Vec<(usize, Target)>> =
        Mutex::new(chosen.iter().copied().enumerate().rev().collect());
    let results: Mutex<Vec<(usize, Target, Result<Outcome>)>> = Mutex::new(Vec::new());
    eprintln!(
        "physdiff-fuzz: {} targets x {:.0} s, {} at a time, into {}",
        chosen.len(),
        cli.seconds,
        cli.jobs.max(1),
        cli.out.display()
    );
    std::thread::scope(|s| {
        for _ in 0..cli.jobs.max(1) {
            s.spawn(|| {
                loop {
                    let next = queue.lock().ok().and_then(|mut q| q.pop());
                    let Some((i, t)) = next else { return };
                    let r = run_target(cli, &t, cli.seed + i as u64);
                    if let Ok(o) = &r {
                        eprintln!(
                            "  {:<20} {} hangs={} crashes={}",
                            t.name,
                            o.stats.line(),
                            o.hangs,
                            o.crashes
                        );
                    }
                    if let Ok(mut r2) = results.lock() {
                        r2.push((i, t, r));
                    }
                }
            });
        }
    });
    let mut results = results
        .into_inner()
        .map_err(|_| anyhow::anyhow!("a supervisor thread panicked"))?;
    results.sort_by_key(|r| r.0);
    let mut md = String::from(
        "| target | inputs | accepted | refused | panics | hangs (> 5 s) | memory/crashes | slowest input (ms) | peak heap (MB) | seconds |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut clean = true;
    for (_, t, r) in &results {
        let o = match r {
            Ok(o) => o,
            Err(e) => bail!("{e:#}"),
        };
        clean &= o.stats.panics == 0 && o.hangs == 0 && o.crashes == 0;
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.1} | {:.1} | {:.0} |\n",
            t.name,
            o.stats.inputs,
            o.stats.accepted,
            o.stats.refused,
            o.stats.panics,
            o.hangs,
            o.crashes,
            o.stats.slowest_ms,
            o.stats.peak_heap_mb,
            o.stats.seconds
        ));
    }
    let path = cli.out.join("summary.md");
    std::fs::File::create(&path)?.write_all(md.as_bytes())?;
    println!("{md}");
    if !clean {
        println!(
            "findings in {} (each input with a .why saying what it did)",
            cli.out.join("findings").display()
        );
    }
    Ok(clean)
}

/// Replays files through a target in this process and prints each verdict; false if one panics.
fn replay(cli: &Cli, path: &Path) -> Result<bool> {
    let chosen = chosen(cli)?;
    let [t] = chosen.as_slice() else {
        bail!("--replay needs exactly one target in --targets");
    };
    let ctx = Ctx::load()?;
    let files: Vec<PathBuf> = if path.is_dir() {
        let mut v: Vec<PathBuf> = std::fs::read_dir(path)?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().and_then(|e| e.to_str()) == Some(t.ext))
            .collect();
        v.sort();
        v
    } else {
        vec![path.to_path_buf()]
    };
    physdiff_fuzz::quiet_panics();
    let mut ok = true;
    for f in files {
        let start = Instant::now();
        let v = run_one(&ctx, t, &f);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        ok &= !matches!(v, Verdict::Panicked(_));
        println!("{} ({ms:.1} ms): {v:?}", f.display());
    }
    Ok(ok)
}
