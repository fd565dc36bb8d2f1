//! The report's attribution table (`eval --attribute`): per projected method, its FID with each
//! group of features restored from what its last projection was given.

use physdiff::evaluation::AttributionRow;

/// The attribution section of report.md: one row per method, one column per group, each cell
/// the FID with that group restored (the change from the method's FID in brackets); empty
/// without attributed methods.
pub(super) fn attribution_md(rows: &[AttributionRow]) -> String {
    let Some(first) = rows.first() else {
        return String::new();
    };
    let groups: Vec<&str> = first.restored.iter().map(|(g, _)| g.as_str()).collect();
    let mut md = String::from(
        "\n### Where the projection moves the evaluator (`--attribute`)\n\n\
         FID of each method's results, and with one group of their features restored from the \
         motion the last projection was given (the last step's denoised motion, or the result \
         before post-processing), every other feature the simulation's. A group whose restoring \
         lowers the FID much is where the projection moves the motion away from what the \
         evaluator knows; the changes do not add up over groups.\n\n",
    );
    md.push_str(&format!("| method | FID | {} |\n", groups.join(" | ")));
    md.push_str(&format!("|---|---|{}\n", "---|".repeat(groups.len())));
    for r in rows {
        let cells: Vec<String> = r
            .restored
            .iter()
            .map(|(_, f)| format!("{f:.2} ({:+.2})", f - r.fid))
            .collect();
        md.push_str(&format!(
            "| {} | {:.2} | {} |\n",
            r.method,
            r.fid,
            cells.join(" | ")
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_per_method_and_a_column_per_group() {
        assert_eq!(attribution_md(&[]), "");
        let row = |method: &str, fid: f64| AttributionRow {
            method: method.into(),
            fid,
            restored: vec![("root tilt".into(), fid - 0.03), ("knee".into(), fid)],
        };
        let md = attribution_md(&[row("end4space1", 1.27), row("end1space1", 1.2)]);
        assert!(md.contains("| method | FID | root tilt | knee |"), "{md}");
        assert!(
            md.contains("| end4space1 | 1.27 | 1.24 (-0.03) | 1.27 (+0.00) |"),
            "{md}"
        );
        assert!(
            md.contains("| end1space1 | 1.20 | 1.17 (-0.03) | 1.20 (+0.00) |"),
            "{md}"
        );
    }
}
