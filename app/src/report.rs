//! What several subcommands print alike.

/// The physics metrics on one line: penetrate, float, skate and phys-err in mm.
pub fn metrics_line(m: &sim::physics::PhysicsMetrics) -> String {
    format!(
        "penetrate {:7.2}  float {:7.2}  skate {:6.2}  phys-err {:7.2} mm",
        m.penetrate_mm, m.float_mm, m.skate_mm, m.phys_err_mm
    )
}
