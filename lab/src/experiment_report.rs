//! `experiment … --report DIR`: a reproduced table as Markdown and as a figure.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, anyhow};
use plotters::prelude::*;

/// The behaviour a table row measures, for its colour (the shared code of every figure).
fn row_colour(name: &str) -> RGBColor {
    use swarm_common::model::state::Behaviour;
    let b = if name.starts_with("repulsion") {
        Behaviour::Repulsion
    } else if name.starts_with("attraction") {
        Behaviour::Attraction
    } else if name.starts_with("convergence") {
        Behaviour::Convergence
    } else {
        Behaviour::Free
    };
    crate::figures::behaviour_color(b)
}

/// `experiment … --report DIR`: the reproduced table in Markdown, and robot 1's mean BSRT per
/// simulation beside the published values as a figure.
// One document and one figure, top to bottom.
#[allow(
    clippy::too_many_lines,
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss
)]
pub fn write(result: &crate::experiment::TableResult, dir: &Path) -> anyhow::Result<()> {
    swarm_common::usage::check_output_dir(dir, "report")?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    crate::figures::register_font()?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Experiment {}: robot 1 over {} runs (seeds {}..{})
",
        result.table,
        result.runs,
        result.seed0,
        result.seed0 + result.runs - 1
    );
    let _ = writeln!(
        md,
        "rng {}, centre {}, backend {}, {:.3} s wall.
",
        result.rng, result.center, result.backend, result.wall_seconds
    );
    let _ = writeln!(
        md,
        "| quantity | {} |",
        result
            .columns
            .iter()
            .map(|c| format!("{} published | {} mean [min..max] (sd)", c.sim, c.sim))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(md, "|---|{}", "---:|---:|".repeat(result.columns.len()));
    for (row, name) in result.columns[0].stats.iter().map(|s| s.name).enumerate() {
        let cells: Vec<String> = result
            .columns
            .iter()
            .map(|c| {
                let s = &c.stats[row];
                format!(
                    "{:.2} | {:.2} [{:.2}..{:.2}] ({:.2})",
                    s.published, s.mean, s.min, s.max, s.sd
                )
            })
            .collect();
        let _ = writeln!(md, "| {name} | {} |", cells.join(" | "));
    }
    let _ = writeln!(
        md,
        "
![robot 1's BSRT against the published values](experiment.png)"
    );
    std::fs::write(dir.join("experiment.md"), md)
        .with_context(|| format!("cannot write {}", dir.join("experiment.md").display()))?;
    // The percentage rows are the ones whose name ends in '%'.
    let rows: Vec<usize> = result.columns[0]
        .stats
        .iter()
        .enumerate()
        .filter(|(_, s)| s.name.ends_with('%'))
        .map(|(i, _)| i)
        .collect();
    let n = result.columns.len();
    let png = dir.join("experiment.png");
    let root = BitMapBackend::new(&png, (1100, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    // The legend beside the bars, so that a bar at 100% is never under it.
    let (bars_area, legend_area) = root.split_horizontally(820);
    let mut chart = ChartBuilder::on(&bars_area)
        .caption(
            format!(
                "{}: robot 1, ours (solid) and published (outlined)",
                result.table
            ),
            ("sans-serif", 20),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..100.0)
        .map_err(|e| anyhow!("{e}"))?;
    let sims: Vec<&str> = result.columns.iter().map(|c| c.sim).collect();
    chart
        .configure_mesh()
        .x_desc("simulation")
        .y_desc("time in state (%)")
        .x_labels(n)
        .x_label_formatter(&|v| {
            sims.get(v.round().max(0.0) as usize)
                .map_or(String::new(), |s| (*s).to_owned())
        })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let width = 0.8 / rows.len().max(1) as f64;
    let mut entries = Vec::new();
    for (j, &row) in rows.iter().enumerate() {
        let name = result.columns[0].stats[row].name;
        let c = row_colour(name);
        let ours = result.columns.iter().enumerate().map(|(i, col)| {
            let x = i as f64 - 0.4 + j as f64 * width;
            Rectangle::new(
                [(x, 0.0), (x + width * 0.9, col.stats[row].mean)],
                c.filled(),
            )
        });
        chart.draw_series(ours).map_err(|e| anyhow!("{e}"))?;
        entries.push((name.to_owned(), crate::figures::Sample::Fill(c)));
        let published = result.columns.iter().enumerate().map(|(i, col)| {
            let x = i as f64 - 0.4 + j as f64 * width;
            Rectangle::new(
                [(x, 0.0), (x + width * 0.9, col.stats[row].published)],
                BLACK.stroke_width(2),
            )
        });
        chart.draw_series(published).map_err(|e| anyhow!("{e}"))?;
        // The spread over the runs: a bar from the smallest run to the largest, with caps.
        let spread = result.columns.iter().enumerate().flat_map(|(i, col)| {
            let st = &col.stats[row];
            let x = i as f64 - 0.4 + j as f64 * width + width * 0.45;
            let cap = width * 0.2;
            [
                PathElement::new(vec![(x, st.min), (x, st.max)], BLACK.stroke_width(1)),
                PathElement::new(vec![(x - cap, st.min), (x + cap, st.min)], BLACK),
                PathElement::new(vec![(x - cap, st.max), (x + cap, st.max)], BLACK),
            ]
        });
        chart.draw_series(spread).map_err(|e| anyhow!("{e}"))?;
    }
    entries.push((
        "published".to_owned(),
        crate::figures::Sample::Outline(BLACK),
    ));
    entries.push((
        "whisker: min–max of the runs".to_owned(),
        crate::figures::Sample::Whisker(BLACK),
    ));
    crate::figures::legend_beside(&legend_area, &entries)?;
    root.present().map_err(|e| anyhow!("{e}"))
}
