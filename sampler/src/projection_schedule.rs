//! At which sampling steps the physics projection runs (paper Sec. 4.3).
//!
//! Steps are counted as the paper does, from the end: `t = 0` is the last sampling step (the one
//! that produces the clean motion), `t = S - 1` the first (from pure noise). In sampling order the
//! step index is `k = S - 1 - t`.
//!
//! | text | meaning (S sampling steps) |
//! |---|---|
//! | `none` | no projection: the kinematic model alone (the MDM baseline) |
//! | `all` | every step |
//! | `uniformN` | N steps spread evenly from the end, `t = i * floor(0.9 S / (N - 1))`: for 50 steps and N = 4 the paper's `t = 0, 15, 30, 45` |
//! | `startMendN` | the first M and the last N steps |
//! | `endNspaceK` | N steps at the end, K apart: `t = 0, K, 2K, ...` (the paper's default: `end4space1`) |
//! | `postN` | no projection while sampling; N projections of the final motion (post-processing) |
//! | `t1,t2,...` | exactly these steps (counted from the end) |

use std::collections::BTreeSet;
use std::fmt;
use std::str::FromStr;

/// A projection schedule (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ProjectionSchedule {
    /// No projection.
    None,
    /// Every step.
    All,
    /// N steps spread evenly.
    Uniform(usize),
    /// The first M and the last N steps.
    StartEnd(usize, usize),
    /// N steps at the end, `space` apart.
    EndSpace(usize, usize),
    /// N projections after sampling.
    Post(usize),
    /// These steps, counted from the end.
    Steps(BTreeSet<usize>),
}

/// A schedule text that does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown projection schedule {0:?} (expected none, all, uniformN, startMendN, endNspaceK, postN, or steps like 0,1,2)"
)]
pub struct ScheduleParseError(pub String);

fn number(s: &str) -> Option<usize> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        None
    } else {
        s.parse().ok()
    }
}

impl FromStr for ProjectionSchedule {
    type Err = ScheduleParseError;
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let s = text.trim().to_ascii_lowercase();
        let err = || ScheduleParseError(text.to_string());
        let parsed = match s.as_str() {
            "none" => Some(Self::None),
            "all" => Some(Self::All),
            _ => {
                if let Some(n) = s.strip_prefix("uniform") {
                    number(n).map(Self::Uniform)
                } else if let Some(rest) = s.strip_prefix("start") {
                    rest.split_once("end")
                        .and_then(|(m, n)| Some(Self::StartEnd(number(m)?, number(n)?)))
                } else if let Some(rest) = s.strip_prefix("end") {
                    rest.split_once("space")
                        .and_then(|(n, k)| Some(Self::EndSpace(number(n)?, number(k)?)))
                } else if let Some(n) = s.strip_prefix("post") {
                    number(n).map(Self::Post)
                } else {
                    s.split(',')
                        .map(|x| number(x.trim()))
                        .collect::<Option<BTreeSet<_>>>()
                        .map(Self::Steps)
                }
            }
        };
        match parsed {
            Some(Self::EndSpace(_, 0)) | None => Err(err()),
            Some(p) => Ok(p),
        }
    }
}

impl fmt::Display for ProjectionSchedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::None => write!(f, "none"),
            Self::All => write!(f, "all"),
            Self::Uniform(n) => write!(f, "uniform{n}"),
            Self::StartEnd(m, n) => write!(f, "start{m}end{n}"),
            Self::EndSpace(n, k) => write!(f, "end{n}space{k}"),
            Self::Post(n) => write!(f, "post{n}"),
            Self::Steps(s) => {
                let v: Vec<String> = s.iter().map(|x| x.to_string()).collect();
                write!(f, "{}", v.join(","))
            }
        }
    }
}

impl ProjectionSchedule {
    /// The paper's default, `end4space1`.
    pub fn paper_default() -> Self {
        Self::EndSpace(4, 1)
    }

    /// For `steps` sampling steps, whether each step (in sampling order, `k = 0` first) projects.
    pub fn mask(&self, steps: usize) -> Vec<bool> {
        let from_end: BTreeSet<usize> = match self {
            Self::None | Self::Post(_) => BTreeSet::new(),
            Self::All => (0..steps).collect(),
            Self::Uniform(n) => {
                let space = if *n > 1 {
                    (steps * 9 / 10) / (n - 1)
                } else {
                    0
                };
                (0..*n.min(&steps))
                    .map(|i| (i * space.max(1)).min(steps - 1))
                    .collect()
            }
            Self::StartEnd(m, n) => (0..*n)
                .chain((0..*m).map(|i| steps.saturating_sub(1 + i)))
                .collect(),
            Self::EndSpace(n, k) => (0..*n).map(|i| i * k).collect(),
            Self::Steps(s) => s.clone(),
        };
        (0..steps)
            .map(|k| from_end.contains(&(steps - 1 - k)))
            .collect()
    }

    /// Projections applied after sampling (post-processing).
    pub fn post(&self) -> usize {
        if let Self::Post(n) = self { *n } else { 0 }
    }

    /// The schedule with step `k` (sampling order) toggled, as an explicit step set.
    pub fn toggled(&self, steps: usize, k: usize) -> Self {
        let mut set: BTreeSet<usize> = self
            .mask(steps)
            .iter()
            .enumerate()
            .filter(|(_, p)| **p)
            .map(|(j, _)| steps - 1 - j)
            .collect();
        if k < steps {
            let t = steps - 1 - k;
            if !set.remove(&t) {
                set.insert(t);
            }
        }
        Self::Steps(set)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_end(s: &ProjectionSchedule, steps: usize) -> Vec<usize> {
        let m = s.mask(steps);
        let mut v: Vec<usize> = (0..steps)
            .filter(|&k| m[k])
            .map(|k| steps - 1 - k)
            .collect();
        v.sort();
        v
    }

    #[test]
    fn schedules_parse_print_and_place_steps_as_the_paper() {
        for text in [
            "none",
            "all",
            "uniform4",
            "start3end1",
            "end4space1",
            "end4space3",
            "post2",
            "0,1,7",
        ] {
            let s: ProjectionSchedule = text.parse().expect(text);
            assert_eq!(s.to_string(), text);
        }
        assert_eq!(
            from_end(&"end4space1".parse().expect("p"), 50),
            vec![0, 1, 2, 3]
        );
        assert_eq!(
            from_end(&"end4space3".parse().expect("p"), 50),
            vec![0, 3, 6, 9]
        );
        assert_eq!(
            from_end(&"start3end1".parse().expect("p"), 50),
            vec![0, 47, 48, 49]
        );
        assert_eq!(
            from_end(&"uniform4".parse().expect("p"), 50),
            vec![0, 15, 30, 45]
        );
        assert!(from_end(&"post2".parse().expect("p"), 50).is_empty());
        assert_eq!(ProjectionSchedule::Post(2).post(), 2);
        assert_eq!(from_end(&ProjectionSchedule::All, 5), vec![0, 1, 2, 3, 4]);
        for bad in ["", "uniform", "end4space0", "start3", "fast", "1,,2", "-1"] {
            assert!(bad.parse::<ProjectionSchedule>().is_err(), "{bad:?}");
        }
        let toggled = ProjectionSchedule::paper_default().toggled(50, 49);
        assert_eq!(from_end(&toggled, 50), vec![1, 2, 3]);
    }
}
