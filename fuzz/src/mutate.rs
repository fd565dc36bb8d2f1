//! The mutations: a seeded random number generator and the ways one input becomes the next
//! (bit flips, interesting bytes, truncation, splices of two files, huge and tiny numbers, deep
//! nesting, long lines, repeated and deleted chunks and lines).

/// SplitMix64 (Steele, Lea and Flood 2014): `z = (s += 0x9E37..) ; z ^= z >> 30; z *= ..; ...`.
/// Deterministic for a seed, so a run is reproducible from its seed.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// The generator of `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (0 when `n` is 0).
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u64() % n as u64) as usize
        }
    }

    /// One element of `items` (which must not be empty).
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
}

/// Numbers that break readers: overflow of f32 and f64, subnormals, NaN and infinity spelt the
/// ways parsers accept or refuse, integers past u32, u64 and i64, negative zero and counts.
pub const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "2",
    "1e39",
    "-1e39",
    "3.4028236e38",
    "1e-45",
    "1e-300",
    "1e308",
    "-1e308",
    "1e1000",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "Infinity",
    "1e9",
    "-1e9",
    "1000000000000",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "0.000000001",
    "123456789012345678901234567890",
    "0x10",
    "1.",
    ".5",
    "-",
    "1e",
];

/// Bytes that matter to the syntaxes read here (JSON, RON, BVH, DeepMimic, XML) and a few that
/// matter to none.
const BYTES: &[u8] = b"\0\xff\x80\"{}[](),:;-+.eE9\n\r\t #'\\/<>=";

/// What opens one level of nesting in each syntax.
const OPENERS: &[&str] = &["[", "{\"a\":", "(", "{\n", "JOINT j\n{\n", "<a>", "Some("];

/// Inputs never grow past this (16 MiB): a mutation that would is skipped (checked before it
/// allocates).
pub const MAX_INPUT: usize = 16 << 20;

/// One mutation of `input`, drawn by `rng`; `pool` gives the other halves of splices and the
/// lines that replace lines.
pub fn mutate(rng: &mut Rng, input: &[u8], pool: &[Vec<u8>]) -> Vec<u8> {
    let mut v = input.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        mutate_once(rng, &mut v, pool);
    }
    v
}

fn mutate_once(rng: &mut Rng, v: &mut Vec<u8>, pool: &[Vec<u8>]) {
    let len = v.len();
    // Whether `n` more bytes keep the input within MAX_INPUT (checked before allocating them).
    let fits = |n: usize| len.saturating_add(n) <= MAX_INPUT;
    match rng.below(12) {
        // Bit flips.
        0 if len > 0 => {
            for _ in 0..1 + rng.below(8) {
                let i = rng.below(len);
                v[i] ^= 1 << rng.below(8);
            }
        }
        // Interesting bytes, overwritten or inserted.
        1 if len > 0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(len);
                let b = *rng.pick(BYTES);
                if rng.below(2) == 0 {
                    v[i] = b;
                } else {
                    v.insert(i, b);
                }
            }
        }
        // Truncation.
        2 => v.truncate(rng.below(len + 1)),
        // Splice: this file's head, another's tail.
        3 if !pool.is_empty() => {
            let other = rng.pick(pool);
            let a = rng.below(len + 1);
            let b = rng.below(other.len() + 1);
            if a + (other.len() - b) > MAX_INPUT {
                return;
            }
            v.truncate(a);
            v.extend_from_slice(&other[b..]);
        }
        // A number replaced by a huge, tiny or odd one.
        4 | 5 => {
            if let Some((a, b)) = number_at(v, rng.below(len + 1)) {
                let n = rng.pick(NUMBERS).as_bytes();
                v.splice(a..b, n.iter().copied());
            }
        }
        // Deep nesting.
        6 => {
            let opener = rng.pick(OPENERS).as_bytes();
            let n = *rng.pick(&[10usize, 200, 5_000, 100_000]);
            if !fits(opener.len() * n) {
                return;
            }
            let at = rng.below(len + 1);
            let run: Vec<u8> = opener
                .iter()
                .copied()
                .cycle()
                .take(opener.len() * n)
                .collect();
            v.splice(at..at, run);
        }
        // A long line.
        7 => {
            let b = *rng.pick(b"a9 -\"[");
            let n = *rng.pick(&[1_000usize, 100_000, 1_000_000]);
            if !fits(n) {
                return;
            }
            let at = rng.below(len + 1);
            v.splice(at..at, std::iter::repeat_n(b, n));
        }
        // A chunk repeated.
        8 if len > 0 => {
            let a = rng.below(len);
            let b = (a + 1 + rng.below(64 << 10)).min(len);
            let chunk = v[a..b].to_vec();
            let at = rng.below(len + 1);
            let times = 1 + rng.below(16);
            if !fits(chunk.len() * times) {
                return;
            }
            for _ in 0..times {
                v.splice(at..at, chunk.iter().copied());
            }
        }
        // A chunk deleted.
        9 if len > 0 => {
            let a = rng.below(len);
            let b = (a + 1 + rng.below(4096)).min(len);
            v.drain(a..b);
        }
        // A line repeated many times (frame counts that disagree with the frames).
        10 => {
            let lines = line_ranges(v);
            if !lines.is_empty() {
                let (a, b) = *rng.pick(&lines);
                let line = v[a..b].to_vec();
                let n = *rng.pick(&[2usize, 100, 10_000]);
                if !fits(line.len().saturating_mul(n)) {
                    return;
                }
                let mut run = Vec::with_capacity(line.len() * n);
                for _ in 0..n {
                    run.extend_from_slice(&line);
                }
                v.splice(b..b, run);
            }
        }
        // A line replaced by a line of another file.
        _ => {
            let lines = line_ranges(v);
            if let (false, false) = (lines.is_empty(), pool.is_empty()) {
                let other = rng.pick(pool);
                let theirs = line_ranges(other);
                if !theirs.is_empty() {
                    let (a, b) = *rng.pick(&lines);
                    let (c, d) = *rng.pick(&theirs);
                    v.splice(a..b, other[c..d].iter().copied());
                }
            }
        }
    }
}

/// The byte range of the first number (digits with `-+.eE`) at or after `from`.
fn number_at(v: &[u8], from: usize) -> Option<(usize, usize)> {
    let start = (from..v.len()).find(|&i| v[i].is_ascii_digit())?;
    let is_num = |b: u8| b.is_ascii_digit() || b"-+.eE".contains(&b);
    let mut a = start;
    while a > 0 && is_num(v[a - 1]) {
        a -= 1;
    }
    let mut b = start;
    while b < v.len() && is_num(v[b]) {
        b += 1;
    }
    Some((a, b))
}

/// The byte ranges of the lines of `v`, each with its newline.
fn line_ranges(v: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut a = 0;
    for (i, &b) in v.iter().enumerate() {
        if b == b'\n' {
            out.push((a, i + 1));
            a = i + 1;
        }
    }
    if a < v.len() {
        out.push((a, v.len()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_gives_the_same_mutations() {
        let input = b"{\"fps\": 30.0, \"frames\": [[1, 2.5e3, -4]]}\nline two 7\n".to_vec();
        let pool = vec![input.clone(), b"HIERARCHY\nROOT a\n{\n}\n".to_vec()];
        let run = |seed| {
            let mut rng = Rng::new(seed);
            (0..200)
                .map(|_| mutate(&mut rng, &input, &pool))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        // The mutations change the input (nearly always) and stay within the size bound.
        let outs = run(5);
        assert!(outs.iter().filter(|o| **o != input).count() > 180);
        assert!(outs.iter().all(|o| o.len() <= MAX_INPUT));
    }

    #[test]
    fn numbers_and_lines_are_found() {
        let v = b"ab 12.5e3, x\nline\n";
        assert_eq!(number_at(v, 0), Some((3, 9)));
        assert_eq!(number_at(v, 10), None);
        assert_eq!(line_ranges(v), vec![(0, 13), (13, 18)]);
    }
}
