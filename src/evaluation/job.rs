//! What the evaluation samples: a job is a content, a style and a seed, and the jobs of a plan.

/// One sample to make: content, style, seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Job {
    /// Content class.
    pub class: usize,
    /// Style (`None`: any style).
    pub style: Option<usize>,
    /// Seed.
    pub seed: u64,
}

/// The jobs of an evaluation: `seeds` per content of `plan`, seed `i` of content `c` being
/// `base_seed + 1000 c + i`, asking for the content's `(i + seeds c) mod n`-th style of its `n`
/// (any style where it has none): each content starts where the one before left off, so that
/// with fewer seeds than styles the contents between them still ask for every style.
pub fn jobs(plan: &[(usize, Vec<usize>)], seeds: usize, base_seed: u64) -> Vec<Job> {
    plan.iter()
        .flat_map(|(c, styles)| {
            (0..seeds).map(move |i| Job {
                class: *c,
                style: (!styles.is_empty()).then(|| styles[(i + seeds * *c) % styles.len()]),
                seed: base_seed + 1000 * *c as u64 + i as u64,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With fewer seeds than styles the contents together still ask for every style, each seed
    /// keeps its number, and a content without styles asks for any style.
    #[test]
    fn jobs_cycle_the_styles_across_the_contents() {
        let styles: Vec<usize> = (10..15).collect();
        let plan = vec![
            (0, styles.clone()),
            (1, styles.clone()),
            (2, styles.clone()),
            (3, Vec::new()),
        ];
        let js = jobs(&plan, 2, 7);
        assert_eq!(js.len(), 8);
        let asked: std::collections::BTreeSet<usize> = js.iter().filter_map(|j| j.style).collect();
        assert_eq!(asked, styles.iter().copied().collect());
        assert_eq!(js[2].seed, 7 + 1000);
        assert_eq!(js[3].style, Some(13));
        assert!(js[6].style.is_none() && js[7].style.is_none());
    }
}
