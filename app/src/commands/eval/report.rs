//! The report of `physdiff eval`: `report.md` (Table 2 and 4 analogues, the data of Figures 5 and
//! 6, every method, what the numbers say, per class), `results.json` and the figures.

use std::path::Path;

use anyhow::Result;
use physdiff::evaluation::{
    AttributionRow, EvalSettings, FIGURE5_COUNTS, FIGURE6_COUNTS, Method, Outcome, Row, end_method,
    table4_methods,
};

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn table_row(r: &Row) -> String {
    format!(
        "| {} | {:.2} | {:.2} | {:.2} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1} | {:.2} | {} |",
        r.method,
        r.fid,
        r.diversity,
        r.multimodality,
        pct(r.accuracy),
        r.style_accuracy.map_or("-".to_string(), pct),
        r.metrics.penetrate_mm,
        r.metrics.float_mm,
        r.metrics.skate_mm,
        r.metrics.phys_err_mm,
        r.projections,
        r.resets,
        if r.projections > 0.0 {
            format!(
                "{:.2} / {:.3} / {}",
                r.residual_mg,
                r.residual_mgm,
                pct(r.residual_share)
            )
        } else {
            "-".into()
        }
    )
}

/// One held-out real window as the per-content table sees it.
pub(super) struct RealWindow {
    /// Its content.
    pub class: usize,
    /// Its physics metrics.
    pub metrics: sim::physics::PhysicsMetrics,
    /// Whether the evaluator recognised its content.
    pub recognised: bool,
    /// Whether it recognised it after one projection (`None`: not projected, `--quick`).
    pub recognised_projected: Option<bool>,
}

#[allow(clippy::too_many_arguments)]
pub(super) fn write_report(
    out: &Path,
    s: &EvalSettings,
    classes: &[String],
    styles: &[String],
    heldout: f64,
    held_windows: usize,
    real: &Row,
    real_projected: Option<&Row>,
    rows: &[Row],
    attributed: &[AttributionRow],
    outcomes: &[Outcome],
    real_by_class: &[RealWindow],
) -> Result<()> {
    let mut md = intro_md(s, outcomes, heldout, held_windows);
    md.push_str(&tables_md(real, real_projected, rows));
    md.push_str(&stability_md(rows));
    md.push_str(&super::attribution::attribution_md(attributed));
    // The restored embeddings stay in the cache: results.json keeps their FIDs (`attribution`),
    // not eleven more embeddings per outcome.
    let outcomes: Vec<Outcome> = outcomes
        .iter()
        .map(|o| Outcome {
            restored: Vec::new(),
            ..o.clone()
        })
        .collect();
    let outcomes = outcomes.as_slice();
    let results = serde_json::json!({
        "settings": s,
        "classes": classes,
        "styles": styles,
        "heldout_accuracy": heldout,
        "real": real,
        "real_projected": real_projected,
        "rows": rows,
        "attribution": attributed,
        "outcomes": outcomes,
    });
    md.push_str(&findings(rows, real, real_projected));
    md.push_str(&per_class(classes, outcomes, real_by_class));
    md.push_str(&per_style(styles, outcomes));
    let font = std::fs::read(physdiff::assets::assets_dir()?.join("fonts/DejaVuSans.ttf"))?;
    for (name, charts) in figures(rows) {
        let path = out.join(name);
        crate::plot::save_png(&charts, 560, 420, &font, &path)?;
        md.push_str(&format!("\n![{name}]({name})\n"));
    }
    let md_path = out.join("report.md");
    let json_path = out.join("results.json");
    sim::formats::write_atomic(
        &json_path,
        serde_json::to_string_pretty(&results)?.as_bytes(),
    )?;
    sim::formats::write_atomic(&md_path, md.as_bytes())?;
    print!("{md}");
    println!("\nwrote {} and {}", md_path.display(), json_path.display());
    Ok(())
}

/// The report's title and what was run.
fn intro_md(s: &EvalSettings, outcomes: &[Outcome], heldout: f64, held_windows: usize) -> String {
    let mut md = String::new();
    md.push_str("# physdiff eval\n\n");
    md.push_str(&format!(
        "{} seeds per content x {} contents (each seed asks for the next of the content's styles, each content starting where the one before left off), {} frames, {} steps, guidance {}, eta {}, residual budget {}, {} physics steps per frame ({} in the projections before the last sampling step, which only guide, with a swing clearance of {} m{}){}, {}.\n",
        s.seeds,
        outcomes
            .iter()
            .map(|o| o.class)
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        s.sampling.frames,
        s.sampling.steps,
        s.sampling.guidance,
        s.sampling.eta,
        s.projection.residual_budget,
        s.projection.substeps,
        s.projection.guide_substeps,
        s.projection.guide_clearance,
        if s.projection.guide_own_terms {
            ", given back in the denoiser's terms"
        } else {
            ", given back as simulated"
        },
        match (s.projection.foot_planting, s.projection.root_follow.follows(true)) {
            (false, _) => ", no foot planting",
            (true, true) => ", the root following the planted feet",
            (true, false) => ", the root not following the planted feet (`--root-follow never`)",
        },
        if s.sampling.carry_root {
            "the root carried by the legs in the results and the projected steps (`sim::carry`)"
        } else {
            "the model's own root velocity (`--model-root`)"
        }
    ));
    md.push_str(&format!(
        "Evaluator held-out content accuracy: {} % ({held_windows} windows of held-out takes). FID reference: {} windows per content of the training takes; the real row: as many of the held-out takes.\n\n",
        pct(heldout),
        s.reference_per_class
    ));
    md
}

/// The paper's tables (Table 2: the real data, MDM = none, PhysDiff = end4space1; Table 4: the
/// schedules; the data of Figures 5 and 6), then every row.
fn tables_md(real: &Row, real_projected: Option<&Row>, rows: &[Row]) -> String {
    let mut md = String::new();
    let header = "| method | FID | diversity | multimodality | content accuracy % | style accuracy % | penetrate | float | skate | phys-err | projections | resets | residual mg / m g m / share % |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    let names = |ms: Vec<Method>| -> Vec<String> { ms.into_iter().map(|m| m.name).collect() };
    let mut table2 = vec!["real".to_string()];
    table2.extend(real_projected.map(|r| r.method.clone()));
    table2.extend(names(vec![end_method(0), end_method(4)]));
    let figure6: Vec<String> = FIGURE6_COUNTS
        .iter()
        .flat_map(|&n| [end_method(n).name, format!("post{n}")])
        .collect();
    let groups: [(&str, Vec<String>); 4] = [
        (
            "Table 2 analogue: real data, the kinematic model (MDM) and PhysDiff",
            table2,
        ),
        (
            "Table 4 analogue: projection schedules (4 projections each)",
            names(table4_methods()),
        ),
        (
            "Figure 5 data: projections at the end of sampling",
            names(FIGURE5_COUNTS.map(end_method).to_vec()),
        ),
        ("Figure 6 data: post-processing vs inside the loop", figure6),
    ];
    for (title, names) in &groups {
        let found: Vec<&Row> = names
            .iter()
            .filter_map(|n| {
                if *n == "real" {
                    Some(real)
                } else if real_projected.is_some_and(|r| r.method == *n) {
                    real_projected
                } else {
                    find(rows, n)
                }
            })
            .collect();
        if found.len() < 2 {
            continue;
        }
        md.push_str(&format!("### {title}\n\n{header}"));
        for r in found {
            md.push_str(&table_row(r));
            md.push('\n');
        }
        md.push('\n');
    }
    md.push_str(&format!("### Every method\n\n{header}"));
    for r in std::iter::once(real).chain(real_projected).chain(rows) {
        md.push_str(&table_row(r));
        md.push('\n');
    }
    md
}

/// The phys-err and accuracy of the even and odd seeds, per method.
fn stability_md(rows: &[Row]) -> String {
    let mut md = String::new();
    md.push_str("\nPhysics metrics in mm (skate: mm per frame at 30 fps). Stability: phys-err of the even / odd seeds:\n\n");
    for r in rows {
        md.push_str(&format!(
            "- {}: {:.2} / {:.2} mm, accuracy {} / {} %\n",
            r.method,
            r.phys_err_halves[0],
            r.phys_err_halves[1],
            pct(r.accuracy_halves[0]),
            pct(r.accuracy_halves[1])
        ));
    }
    md
}

fn find<'a>(rows: &'a [Row], name: &str) -> Option<&'a Row> {
    rows.iter().find(|r| r.method == name)
}

/// Figure 5 (projections at the end, 0..50) and Figure 6 (inside vs after sampling) analogues,
/// where the rows for them were run.
fn figures(rows: &[Row]) -> Vec<(&'static str, Vec<crate::plot::Chart>)> {
    use crate::plot::{Chart, Series};
    let mut out = Vec::new();
    let counts: Vec<(f64, &Row)> = FIGURE5_COUNTS
        .iter()
        .filter_map(|&n| find(rows, &end_method(n).name).map(|r| (n as f64, r)))
        .collect();
    let blue = [40, 90, 180];
    let red = [200, 60, 50];
    if counts.len() >= 3 {
        let chart = |title: &str, y: &str, f: &dyn Fn(&Row) -> f64| Chart {
            title: title.into(),
            x_label: "projection steps (at the end of sampling)".into(),
            y_label: y.into(),
            series: vec![Series {
                label: "PhysDiff".into(),
                points: counts.iter().map(|(n, r)| (*n, f(r))).collect(),
                color: blue,
            }],
            log1p_x: true,
        };
        out.push((
            "figure5.png",
            vec![
                chart("Phys-Err vs projections", "phys-err (mm)", &|r| {
                    f64::from(r.metrics.phys_err_mm)
                }),
                chart("FID vs projections", "FID", &|r| r.fid),
                chart("Accuracy vs projections", "accuracy (%)", &|r| {
                    100.0 * r.accuracy
                }),
            ],
        ));
    }
    let inside: Vec<(f64, &Row)> = FIGURE6_COUNTS
        .iter()
        .filter_map(|&n| find(rows, &end_method(n).name).map(|r| (n as f64, r)))
        .collect();
    let post: Vec<(f64, &Row)> = FIGURE6_COUNTS
        .iter()
        .filter_map(|&n| find(rows, &format!("post{n}")).map(|r| (n as f64, r)))
        .collect();
    if !inside.is_empty() && !post.is_empty() {
        let chart = |title: &str, y: &str, f: &dyn Fn(&Row) -> f64| Chart {
            title: title.into(),
            x_label: "projection steps".into(),
            y_label: y.into(),
            series: vec![
                Series {
                    label: "inside (endNspace1)".into(),
                    points: inside.iter().map(|(n, r)| (*n, f(r))).collect(),
                    color: blue,
                },
                Series {
                    label: "after (postN)".into(),
                    points: post.iter().map(|(n, r)| (*n, f(r))).collect(),
                    color: red,
                },
            ],
            log1p_x: false,
        };
        out.push((
            "figure6.png",
            vec![
                chart(
                    "Phys-Err: inside vs post-processing",
                    "phys-err (mm)",
                    &|r| f64::from(r.metrics.phys_err_mm),
                ),
                chart("FID: inside vs post-processing", "FID", &|r| r.fid),
            ],
        ));
    }
    out
}

/// The paper's claims, checked against this run's own numbers.
fn findings(rows: &[Row], real: &Row, real_projected: Option<&Row>) -> String {
    let mut md = String::from("\n## What these numbers say\n\n");
    if let Some(rp) = real_projected {
        md.push_str(&format!(
            "- The projection on real motion: the held-out takes projected once have FID {:.2} (unprojected {:.2}) and content accuracy {} % ({} %): what projection costs the generated motions below is what it corrects in them, not what the tracker loses of a motion that is already physical.\n",
            rp.fid,
            real.fid,
            pct(rp.accuracy),
            pct(real.accuracy)
        ));
    }
    let (Some(none), Some(pd)) = (find(rows, "none"), find(rows, "end4space1")) else {
        md.push_str("(needs the rows none and end4space1)\n");
        return md;
    };
    let reduction = 100.0
        * (1.0 - f64::from(pd.metrics.phys_err_mm) / f64::from(none.metrics.phys_err_mm).max(1e-9));
    md.push_str(&format!(
        "- Phys-err: end4space1 {:.2} mm vs none {:.2} mm: {:.0} % {} (paper: 78-94 % lower).\n",
        pd.metrics.phys_err_mm,
        none.metrics.phys_err_mm,
        reduction.abs(),
        if reduction >= 0.0 { "lower" } else { "higher" }
    ));
    md.push_str(&format!(
        "- FID: {:.2} -> {:.2} ({}); accuracy {} % -> {} % (paper: FID equal or better).\n",
        none.fid,
        pd.fid,
        if pd.fid <= none.fid {
            "better"
        } else {
            "worse"
        },
        pct(none.accuracy),
        pct(pd.accuracy)
    ));
    let table4 = table4_methods();
    let mut t4: Vec<&Row> = table4.iter().filter_map(|m| find(rows, &m.name)).collect();
    if t4.len() == table4.len() {
        t4.sort_by(|a, b| a.metrics.phys_err_mm.total_cmp(&b.metrics.phys_err_mm));
        let order: Vec<&str> = t4.iter().map(|r| r.method.as_str()).collect();
        md.push_str(&format!(
            "- Table 4, by phys-err (best first): {}. The paper's best is end4space1 on both phys-err and FID; here it ranks {} of 6 on phys-err and {} of 6 on FID.\n",
            order.join(", "),
            order.iter().position(|n| *n == "end4space1").map_or(0, |p| p + 1),
            {
                let mut f: Vec<&Row> = t4.clone();
                f.sort_by(|a, b| a.fid.total_cmp(&b.fid));
                f.iter().position(|r| r.method == "end4space1").map_or(0, |p| p + 1)
            }
        ));
    }
    let pairs: Vec<(f32, f32, f64, f64)> = FIGURE6_COUNTS
        .iter()
        .filter_map(|&n| {
            let i = find(rows, &end_method(n).name)?;
            let p = find(rows, &format!("post{n}"))?;
            Some((i.metrics.phys_err_mm, p.metrics.phys_err_mm, i.fid, p.fid))
        })
        .collect();
    if !pairs.is_empty() {
        let worse = pairs.iter().filter(|(i, p, _, _)| p > i).count();
        let worse_fid = pairs.iter().filter(|(_, _, i, p)| p > i).count();
        md.push_str(&format!(
            "- Post-processing vs inside, for 1..{} projections: post-processing has the higher phys-err in {worse} of {} and the higher FID in {worse_fid} of {} (paper: post-processing is worse).\n",
            pairs.len(),
            pairs.len(),
            pairs.len()
        ));
    }
    let counts: Vec<&Row> = [
        "none",
        "end1space1",
        "end2space1",
        "end4space1",
        "end8space1",
        "end25space1",
        "all",
    ]
    .iter()
    .filter_map(|n| find(rows, n))
    .collect();
    if counts.len() >= 4 {
        let monotone = counts
            .windows(2)
            .all(|w| w[1].metrics.phys_err_mm <= w[0].metrics.phys_err_mm + 0.05);
        md.push_str(&format!(
            "- More projections {} lower phys-err ({}).\n",
            if monotone { "always" } else { "do not always" },
            counts
                .iter()
                .map(|r| format!("{} {:.2}", r.method, r.metrics.phys_err_mm))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    md
}

/// Per class: the content accuracy of the real windows before and after one projection, of `none`
/// and of `end4space1`, the real data's float (airborne frames count as float), and phys-err of
/// `none` and `end4space1`; then the reduction over the classes whose real motion stays on the ground.
fn per_class(classes: &[String], outcomes: &[Outcome], real: &[RealWindow]) -> String {
    use physdiff::evaluation::mean_metrics;
    let of = |method: &str, c: usize| {
        let v: Vec<_> = outcomes
            .iter()
            .filter(|o| o.method == method && o.class == c)
            .map(|o| o.metrics)
            .collect();
        let mine = || {
            outcomes
                .iter()
                .filter(move |o| o.method == method && o.class == c)
        };
        let n = v.len().max(1) as f64;
        let resets = mine().map(|o| o.resets as f64).sum::<f64>() / n;
        let tracking = mine().map(|o| o.tracking_mm as f64).sum::<f64>() / n;
        let residual = mine().map(|o| o.residual_mg as f64).sum::<f64>() / n;
        let moment = mine().map(|o| o.residual_mgm as f64).sum::<f64>() / n;
        let share = mine().map(|o| o.residual_share as f64).sum::<f64>() / n;
        (
            mean_metrics(&v),
            (resets, tracking, residual, moment, share),
            !v.is_empty(),
        )
    };
    let accuracy = |method: &str, c: usize| {
        let v: Vec<_> = outcomes
            .iter()
            .filter(|o| o.method == method && o.class == c)
            .collect();
        v.iter().filter(|o| o.predicted == c).count() as f64 / v.len().max(1) as f64
    };
    let mut md = String::from(
        "\n## Per content: none vs end4space1\n\n| content | accuracy % real / real projected / none / end4space1 | real float | none: penetrate / float / skate = phys-err | end4space1: penetrate / float / skate = phys-err | change | resets per sample | tracking error (mm) | residual mg / m g m / share % |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let (mut g_none, mut g_pd) = (Vec::new(), Vec::new());
    let mut ground = Vec::new();
    // Contents evaluated without a held-out real window (their held-out takes are not in the data).
    let mut unseen = Vec::new();
    for (c, name) in classes.iter().enumerate() {
        let (n, _, ok_n) = of("none", c);
        let (p, (resets, tracking, residual, moment, share), ok_p) = of("end4space1", c);
        if !ok_n || !ok_p {
            continue;
        }
        let mine: Vec<_> = real.iter().filter(|r| r.class == c).collect();
        let rf: Vec<_> = mine.iter().map(|r| r.metrics).collect();
        let real_float = (!mine.is_empty()).then(|| mean_metrics(&rf).float_mm);
        let n_real = mine.len().max(1) as f64;
        let real_accuracy = if mine.is_empty() {
            "-".to_string()
        } else {
            pct(mine.iter().filter(|r| r.recognised).count() as f64 / n_real)
        };
        if mine.is_empty() {
            unseen.push(name.as_str());
        }
        let projected: Option<Vec<bool>> = mine.iter().map(|r| r.recognised_projected).collect();
        let projected_accuracy = projected
            .filter(|v| !v.is_empty())
            .map_or("-".to_string(), |v| {
                pct(v.iter().filter(|&&b| b).count() as f64 / n_real)
            });
        let change = 100.0 * (p.phys_err_mm / n.phys_err_mm.max(1e-6) - 1.0);
        md.push_str(&format!(
            "| {name} | {} / {} / {} / {} | {} | {:.1} / {:.1} / {:.1} = {:.1} | {:.1} / {:.1} / {:.1} = {:.1} | {change:+.0} % | {resets:.1} | {tracking:.0} | {residual:.2} / {moment:.3} / {} |\n",
            real_accuracy,
            projected_accuracy,
            pct(accuracy("none", c)),
            pct(accuracy("end4space1", c)),
            real_float.map_or("-".to_string(), |f| format!("{f:.1}")),
            n.penetrate_mm, n.float_mm, n.skate_mm, n.phys_err_mm,
            p.penetrate_mm, p.float_mm, p.skate_mm, p.phys_err_mm,
            pct(share)
        ));
        if real_float.is_some_and(|f| f < 15.0) {
            g_none.push(n);
            g_pd.push(p);
            ground.push(name.as_str());
        }
    }
    if !unseen.is_empty() {
        md.push_str(&format!(
            "\nNo held-out real window of {} (`-`): their held-out takes are not in this data (the Bandai-Namco ones: `--bandai-namco`), so they have no real row and are left out of the ground classes below.\n",
            unseen.join(", ")
        ));
    }
    if !ground.is_empty() {
        let (n, p) = (mean_metrics(&g_none), mean_metrics(&g_pd));
        md.push_str(&format!(
            "\nClasses whose real motion stays on the ground (real float under 15 mm: {}): phys-err {:.2} -> {:.2} mm, {:.0} % lower. Flight (jumps, flips) counts as float in PhysDiff's metric, so the classes with flight keep a float that is no artifact.\n",
            ground.join(", "),
            n.phys_err_mm,
            p.phys_err_mm,
            100.0 * (1.0 - p.phys_err_mm / n.phys_err_mm.max(1e-6))
        ));
    }
    md
}

/// Per requested style: how often the evaluator's style head names it, and phys-err and resets
/// of `none` and `end4space1`.
fn per_style(styles: &[String], outcomes: &[Outcome]) -> String {
    use physdiff::evaluation::mean_metrics;
    // No table without a sample that asked for a style (the DeepMimic contents have none).
    if styles.is_empty() || outcomes.iter().all(|o| o.style.is_none()) {
        return String::new();
    }
    let mut md = String::from(
        "\n## Per style: none vs end4space1\n\n| style | samples | style accuracy % none / end4space1 | content accuracy % none / end4space1 | phys-err none -> end4space1 (mm) | resets per sample |\n|---|---|---|---|---|---|\n",
    );
    for (t, name) in styles.iter().enumerate() {
        let of = |method: &str| -> Vec<&Outcome> {
            outcomes
                .iter()
                .filter(|o| o.method == method && o.style == Some(t))
                .collect()
        };
        let (n, p) = (of("none"), of("end4space1"));
        if n.is_empty() {
            continue;
        }
        let frac = |v: &[&Outcome], f: &dyn Fn(&Outcome) -> bool| {
            v.iter().filter(|o| f(o)).count() as f64 / v.len().max(1) as f64
        };
        let style_ok = |o: &Outcome| o.predicted_style == Some(t);
        let content_ok = |o: &Outcome| o.predicted == o.class;
        let err = |v: &[&Outcome]| {
            mean_metrics(&v.iter().map(|o| o.metrics).collect::<Vec<_>>()).phys_err_mm
        };
        let resets = p.iter().map(|o| o.resets as f64).sum::<f64>() / p.len().max(1) as f64;
        let pd = if p.is_empty() {
            "-".to_string()
        } else {
            format!("{:.1}", err(&p))
        };
        md.push_str(&format!(
            "| {name} | {} | {} / {} | {} / {} | {:.1} -> {pd} | {resets:.1} |\n",
            n.len(),
            pct(frac(&n, &style_ok)),
            pct(frac(&p, &style_ok)),
            pct(frac(&n, &content_ok)),
            pct(frac(&p, &content_ok)),
            err(&n),
        ));
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::physics::PhysicsMetrics;

    fn outcome(method: &str, class: usize, phys_err_mm: f32) -> Outcome {
        Outcome {
            method: method.into(),
            class,
            style: None,
            seed: 0,
            predicted: class,
            predicted_style: None,
            embed: Vec::new(),
            metrics: PhysicsMetrics {
                phys_err_mm,
                skate_mm: phys_err_mm,
                ..Default::default()
            },
            projections: 0,
            resets: 0,
            tracking_mm: 0.0,
            residual_mg: 0.0,
            residual_mgm: 0.0,
            residual_share: 0.0,
            restored: Vec::new(),
        }
    }

    /// A content without a held-out real window reads `-` in the real columns and is left out of
    /// the ground classes, rather than reading 0 % recognised and 0 mm of float.
    #[test]
    fn a_content_without_real_windows_has_no_real_figures() {
        let classes = ["walk".to_string(), "kick".to_string()];
        let outcomes: Vec<Outcome> = (0..2)
            .flat_map(|c| [outcome("none", c, 40.0), outcome("end4space1", c, 10.0)])
            .collect();
        let real = [RealWindow {
            class: 1,
            metrics: PhysicsMetrics::default(),
            recognised: true,
            recognised_projected: None,
        }];
        let md = per_class(&classes, &outcomes, &real);
        assert!(md.contains("| walk | - / - / 100.0 / 100.0 | - |"), "{md}");
        assert!(
            md.contains("| kick | 100.0 / - / 100.0 / 100.0 | 0.0 |"),
            "{md}"
        );
        assert!(md.contains("No held-out real window of walk (`-`)"), "{md}");
        assert!(md.contains("real float under 15 mm: kick)"), "{md}");
        assert!(per_style(&["tired".to_string()], &outcomes).is_empty());
    }
}
