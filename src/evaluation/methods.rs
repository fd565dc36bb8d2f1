//! The methods compared: projection schedules by name, as the paper's tables and figures have
//! them.

use sampler::ProjectionSchedule;

/// One method of the evaluation: a name and a projection schedule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Method {
    /// What the report calls it.
    pub name: String,
    /// The schedule (`none` = the kinematic model alone).
    pub schedule: ProjectionSchedule,
}

impl Method {
    /// The schedule's text as the method name.
    pub fn of(schedule: ProjectionSchedule) -> Self {
        Self {
            name: schedule.to_string(),
            schedule,
        }
    }
}

/// The paper's six Table 4 schedules (50 steps): uniform 4, start 3 end 1, start 2 end 2, end 4
/// space 3, end 4 space 2 and end 4 space 1 (the default).
pub fn table4_methods() -> Vec<Method> {
    use ProjectionSchedule as P;
    vec![
        Method::of(P::Uniform(4)),
        Method::of(P::StartEnd(3, 1)),
        Method::of(P::StartEnd(2, 2)),
        Method::of(P::EndSpace(4, 3)),
        Method::of(P::EndSpace(4, 2)),
        Method::of(P::EndSpace(4, 1)),
    ]
}

/// Figure 5's projection counts, placed at the end of sampling one step apart (0 = `none`, 50 =
/// every step of a 50-step run).
pub const FIGURE5_COUNTS: [usize; 10] = [0, 1, 2, 3, 4, 6, 8, 12, 25, 50];

/// Figure 6's post-processing counts (compared with as many projections inside the loop).
pub const FIGURE6_COUNTS: [usize; 3] = [1, 2, 3];

/// `n` projections at the end of a 50-step run: `none` for 0, `all` for 50, else `endNspace1`.
pub fn end_method(n: usize) -> Method {
    use ProjectionSchedule as P;
    Method::of(match n {
        0 => P::None,
        50 => P::All,
        n => P::EndSpace(n, 1),
    })
}

/// Every method of the full evaluation: `none`, Table 4, the Figure 5 counts
/// ([`FIGURE5_COUNTS`]) and Figure 6's post-processing ([`FIGURE6_COUNTS`]).
pub fn all_methods() -> Vec<Method> {
    let mut out = vec![end_method(0)];
    for m in table4_methods()
        .into_iter()
        .chain(FIGURE5_COUNTS.map(end_method))
    {
        if !out.iter().any(|o| o.schedule == m.schedule) {
            out.push(m);
        }
    }
    for n in FIGURE6_COUNTS {
        out.push(Method::of(ProjectionSchedule::Post(n)));
    }
    out
}
