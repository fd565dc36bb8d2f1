//! What several subcommands print alike.

/// The glide of a motion ([`sim::physics::glide()`]), e.g. "glide 3.1 mm/frame over 88 moving
/// frame pairs".
pub fn glide_line(g: &sim::physics::Glide) -> String {
    match g.glide_mm {
        Some(mm) => format!(
            "glide {mm:.1} mm/frame over {} moving frame pairs",
            g.moving_pairs
        ),
        None => "glide - (the root never moves faster than 0.3 m/s)".to_string(),
    }
}

/// The physics metrics on one line: penetrate, float, skate and phys-err in mm.
pub fn metrics_line(m: &sim::physics::PhysicsMetrics) -> String {
    format!(
        "penetrate {:7.2}  float {:7.2}  skate {:6.2}  phys-err {:7.2} mm",
        m.penetrate_mm, m.float_mm, m.skate_mm, m.phys_err_mm
    )
}
