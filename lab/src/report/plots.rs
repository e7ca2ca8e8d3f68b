//! The report's figures, one function each.

use std::path::Path;

use anyhow::anyhow;
use plotters::prelude::*;
use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Config;
use swarm_common::run::record::Record;
use swarm_common::run::sim::model_behaviours;
use swarm_common::run::summary::RunSummary;

use super::Tracks;
use crate::figures::{
    Sample, behaviour_color, circle, color, dashed_sample, extent_of, legend, legend_beside,
    reference_color, square, square_at,
};

pub(super) fn trajectories(path: &Path, t: &Tracks) -> anyhow::Result<()> {
    let all: Vec<(f64, f64)> = t
        .tracks
        .values()
        .iter()
        .flatten()
        .flatten()
        .copied()
        .collect();
    let (cx, cy) = if all.is_empty() {
        (0.0, 0.0)
    } else {
        (
            all.iter().map(|p| p.0).sum::<f64>() / all.len() as f64,
            all.iter().map(|p| p.1).sum::<f64>() / all.len() as f64,
        )
    };
    let shifted: Vec<(f64, f64)> = all.iter().map(|(x, y)| (x - cx, y - cy)).collect();
    let e = extent_of(shifted.iter(), 1.0);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square_at(&root, "Trajectories in the inertial frame", (cx, cy), e)?;
    for (id, track) in t.tracks.iter() {
        let pts: Vec<(f64, f64)> = track.iter().flatten().copied().collect();
        let (first, last) = (pts.first().copied(), pts.last().copied());
        chart
            .draw_series(LineSeries::new(pts, color(id)))
            .map_err(|e| anyhow!("{e}"))?
            .label(format!("robot {id}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color(id)));
        // Where each robot started (an open circle) and ended (a filled triangle).
        chart
            .draw_series(first.map(|p| Circle::new(p, 6, color(id).stroke_width(2))))
            .map_err(|e| anyhow!("{e}"))?;
        chart
            .draw_series(last.map(|p| TriangleMarker::new(p, 7, color(id).filled())))
            .map_err(|e| anyhow!("{e}"))?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
        .map_err(|e| anyhow!("{e}"))?
        .label("start ○, end ▲")
        .legend(|(x, y)| Circle::new((x + 9, y), 4, BLACK.stroke_width(1)));
    if t.tracks.len() <= 16 {
        legend(&mut chart)?;
    }
    root.present().map_err(|e| anyhow!("{e}"))
}

fn centres(t: &Tracks) -> Vec<Option<(f64, f64)>> {
    (0..t.steps.len())
        .map(|s| {
            let present: Vec<(f64, f64)> =
                t.tracks.values().iter().filter_map(|tr| tr[s]).collect();
            (!present.is_empty()).then(|| {
                let n = present.len() as f64;
                (
                    present.iter().map(|p| p.0).sum::<f64>() / n,
                    present.iter().map(|p| p.1).sum::<f64>() / n,
                )
            })
        })
        .collect()
}

pub(super) fn relative_to_centre(path: &Path, t: &Tracks, r_conv: f64) -> anyhow::Result<()> {
    let c = centres(t);
    let rel: Vec<(RobotId, Vec<(f64, f64)>)> = t
        .tracks
        .iter()
        .map(|(id, tr)| {
            let pts = tr
                .iter()
                .zip(&c)
                .filter_map(|(p, c)| {
                    Some((p.as_ref()?.0 - c.as_ref()?.0, p.as_ref()?.1 - c.as_ref()?.1))
                })
                .collect();
            (id, pts)
        })
        .collect();
    let e = extent_of(rel.iter().flat_map(|(_, v)| v.iter()), r_conv);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square(&root, "All robots relative to the swarm centre", e)?;
    for (id, pts) in rel {
        chart
            .draw_series(LineSeries::new(pts, color(id).mix(0.7)))
            .map_err(|e| anyhow!("{e}"))?;
    }
    chart
        .draw_series(DashedLineSeries::new(
            circle(r_conv),
            8,
            5,
            reference_color().stroke_width(2),
        ))
        .map_err(|e| anyhow!("{e}"))?
        .label(format!("r_conv = {r_conv:.2} m"))
        .legend(|(x, y)| dashed_sample((x, y), 8, 5, reference_color().stroke_width(2)));
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

pub(super) fn relative_to_robot(
    path: &Path,
    t: &Tracks,
    me: RobotId,
    (inner, outer): (f64, f64),
    names: (&str, &str),
) -> anyhow::Result<()> {
    let rel: Vec<(RobotId, Vec<(f64, f64)>)> = t
        .tracks
        .iter()
        .filter(|(id, _)| *id != me)
        .map(|(i, tr)| {
            let pts = tr
                .iter()
                .zip(&t.tracks[me])
                .filter_map(|(p, o)| {
                    Some((p.as_ref()?.0 - o.as_ref()?.0, p.as_ref()?.1 - o.as_ref()?.1))
                })
                .collect();
            (i, pts)
        })
        .collect();
    let e = extent_of(rel.iter().flat_map(|(_, v)| v.iter()), outer);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square(&root, &format!("Robots relative to robot {me}"), e)?;
    for (i, pts) in rel {
        chart
            .draw_series(LineSeries::new(pts, color(i).mix(0.7)))
            .map_err(|e| anyhow!("{e}"))?;
    }
    // Both bands grey, told apart by their dashes and their labels, never by a robot's colour.
    for (r, name, dash) in [(inner, names.0, 4), (outer, names.1, 12)] {
        let c = reference_color();
        chart
            .draw_series(DashedLineSeries::new(circle(r), dash, 5, c.stroke_width(2)))
            .map_err(|e| anyhow!("{e}"))?
            .label(format!("{name} = {r:.2} m"))
            .legend(move |(x, y)| dashed_sample((x, y), dash, 5, c.stroke_width(2)));
    }
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

pub(super) fn centre_path(path: &Path, t: &Tracks) -> anyhow::Result<()> {
    let c: Vec<(f64, f64)> = centres(t).into_iter().flatten().collect();
    let (x0, y0) = c.first().copied().unwrap_or((0.0, 0.0));
    let shifted: Vec<(f64, f64)> = c.iter().map(|(x, y)| (x - x0, y - y0)).collect();
    let e = extent_of(shifted.iter(), 0.5);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square_at(&root, "Path of the swarm centre", (x0, y0), e)?;
    let (first, last) = (c.first().copied(), c.last().copied());
    chart
        .draw_series(LineSeries::new(c, BLACK))
        .map_err(|e| anyhow!("{e}"))?
        .label("swarm centre (start ○, end ▲)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    chart
        .draw_series(first.map(|p| Circle::new(p, 6, BLACK.stroke_width(2))))
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(last.map(|p| TriangleMarker::new(p, 7, BLACK.filled())))
        .map_err(|e| anyhow!("{e}"))?;
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

pub(super) fn bsrt_bars(path: &Path, s: &RunSummary, cfg: &Config) -> anyhow::Result<()> {
    let behaviours = model_behaviours(cfg.model);
    let n = s.per_robot.len();
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    // The legend beside the bars, so that a bar at 100% is never under it.
    let (bars_area, legend_area) = root.split_horizontally(840);
    let mut chart = ChartBuilder::on(&bars_area)
        .caption("Behavioural state residency time", ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..100.0)
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("robot")
        .y_desc("time in state (%)")
        .x_labels(n.min(20))
        .x_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-6 {
                format!("{:.0}", v.round() + 1.0)
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    let width = 0.8 / behaviours.len() as f64;
    let mut entries = Vec::new();
    for (j, b) in behaviours.iter().enumerate() {
        let c = behaviour_color(*b);
        let bars = s.per_robot.iter().enumerate().map(|(i, r)| {
            let p = &r.bsrt_percent;
            let v = match b {
                Behaviour::Repulsion => p.repulsion,
                Behaviour::Attraction => p.attraction,
                Behaviour::Convergence => p.convergence,
                Behaviour::Free => p.free,
            }
            .unwrap_or(0.0);
            let x = i as f64 - 0.4 + j as f64 * width;
            Rectangle::new([(x, 0.0), (x + width * 0.95, v)], c.filled())
        });
        chart.draw_series(bars).map_err(|e| anyhow!("{e}"))?;
        entries.push((b.name().to_owned(), Sample::Fill(c)));
    }
    legend_beside(&legend_area, &entries)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

/// Article 2's star diagram: every start's ideal point (dashed) and actual robot (solid).
pub(super) fn star(path: &Path, rec: &Record, t: &Tracks) -> anyhow::Result<()> {
    let n = t.tracks.len();
    let mut ideal: IdVec<Vec<(f64, f64)>> = IdVec::filled(n, Vec::new());
    for (_, points) in rec.ideals() {
        for (track, p) in ideal.values_mut().iter_mut().zip(points) {
            track.push(*p);
        }
    }
    let actual: IdVec<Vec<(f64, f64)>> =
        IdVec::from_fn(n, |id| t.tracks[id].iter().flatten().copied().collect());
    let e = extent_of(
        actual
            .values()
            .iter()
            .flatten()
            .chain(ideal.values().iter().flatten()),
        0.1,
    );
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square(&root, "Ideal (dashed) and actual (solid) trajectories", e)?;
    for (id, pts) in ideal.iter() {
        chart
            .draw_series(DashedLineSeries::new(
                pts.clone(),
                6,
                5,
                color(id).stroke_width(1),
            ))
            .map_err(|e| anyhow!("{e}"))?;
    }
    for (id, pts) in actual.iter() {
        chart
            .draw_series(LineSeries::new(pts.clone(), color(id).stroke_width(2)))
            .map_err(|e| anyhow!("{e}"))?
            .label(format!("start {id}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color(id)));
    }
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

/// Code B.3: `f3(r) = −K3 (1/r0 − 1/r) / r³` for `r` from 1 to `r0` in steps of 0.01.
pub(super) fn f3_curve(path: &Path, k3: f64, r0: f64) -> anyhow::Result<()> {
    let pts: Vec<(f64, f64)> = (0..100_000)
        .map(|i| 1.0 + 0.01 * f64::from(i))
        .take_while(|r| *r <= r0)
        .map(|r| (r, swarm_common::model::apf::f3_curve(k3, r0, r)))
        .collect();
    let top = pts.iter().map(|p| p.1).fold(0.0f64, f64::max) * 1.1;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("f3(r), K3 = {k3}, r0 = r_rep = {r0} m"),
            ("sans-serif", 22),
        )
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(0.0..r0 * 1.2, (-0.05 * top)..top.max(0.1))
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("r (m)")
        .y_desc("f3")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .draw_series(LineSeries::new(pts, BLACK.stroke_width(2)))
        .map_err(|e| anyhow!("{e}"))?
        .label("f3(r), code B.3")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}
