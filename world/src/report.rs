//! `swarm-world report RECORD --out DIR` (and `run --report DIR`): a Markdown report with the
//! dissertation's tables, in the layout of its output file C.3, and PNG figures: trajectories in
//! the inertial frame, all robots relative to the swarm centre with the `r_conv` circle
//! (Fig. 4.3), the others relative to robot 1 with `r_rep` and `r_att` (Fig. 4.2), the
//! swarm-centre path (Fig. 2.6) and BSRT bars. Drawing uses an embedded font, so it needs no
//! system library.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context as _, anyhow};
use plotters::prelude::*;
use swarm_common::config::{Config, Model};
use swarm_common::metrics::{Observation, SwarmMetrics};
use swarm_common::potential::Separation;
use swarm_common::record::{Frame, Record, RobotRecord};
use swarm_common::sim::model_behaviours;
use swarm_common::state::{Behaviour, Pose};

use swarm_common::id::{IdVec, RobotId};
use swarm_common::summary::RunSummary;

/// The `DejaVu Sans` font, embedded so drawing needs no system font.
pub static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Per robot, its positions at every recorded step (`None` while absent).
struct Tracks {
    steps: Vec<u64>,
    /// `tracks[id][s]`: robot `id` at the s-th recorded step.
    tracks: IdVec<Vec<Option<(f64, f64)>>>,
}

fn tracks(rec: &Record, n: usize) -> Tracks {
    let mut t = Tracks {
        steps: Vec::new(),
        tracks: IdVec::filled(n, Vec::new()),
    };
    for (step, robots) in rec.steps() {
        t.steps.push(step);
        for track in t.tracks.values_mut() {
            track.push(None);
        }
        for r in robots {
            if let Some(track) = t.tracks.get_mut(r.id) {
                *track.last_mut().expect("pushed above") = Some((r.x, r.y));
            }
        }
    }
    t
}

/// The metrics of a recorded run, recomputed from its poses exactly as a run computes them.
pub fn metrics(rec: &Record, cfg: &Config) -> SwarmMetrics {
    let n = cfg.robots.len();
    let mut m = SwarmMetrics::new(n, cfg.r_conv());
    let steps: Vec<(u64, &[RobotRecord])> = rec.steps().collect();
    for w in steps.windows(2) {
        let ((k, now), (_, next)) = (w[0], w[1]);
        let at = |robots: &[RobotRecord], id: RobotId| robots.iter().find(|r| r.id == id).copied();
        let obs = IdVec::from_fn(n, |id| {
            let (me, moved) = (at(now, id)?, at(next, id)?);
            let separation = cfg.model.is_interacting().then(|| {
                Separation::scan(
                    (me.x, me.y),
                    now.iter().filter(|p| p.id != id).map(|p| (p.x, p.y)),
                )
            });
            Some(Observation {
                pose: Pose {
                    x: me.x,
                    y: me.y,
                    theta: me.theta,
                },
                separation: separation.flatten(),
                behaviour: Behaviour::from_index(moved.behaviour).unwrap_or(Behaviour::Free),
            })
        });
        m.observe_partial(k, &obs);
    }
    m
}

/// Writes `report.md` and the figures into `dir`.
pub fn write(rec: &Record, dir: &Path) -> anyhow::Result<Vec<String>> {
    let cfg = Config::from_toml(
        rec.config_toml()
            .ok_or_else(|| anyhow!("the record has no header"))?,
        "record",
    )
    .map_err(|e| anyhow!("the record's configuration does not parse: {e}"))?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| anyhow!("the embedded font is invalid"))?;
    let n = cfg.robots.len();
    let t = tracks(rec, n);
    let m = metrics(rec, &cfg);
    let steps = t.steps.last().copied().unwrap_or(0);
    let summary = RunSummary::from_metrics(&cfg, steps, rec.digest(), &m, "record", 0.0);
    let mut files = vec!["report.md".to_owned()];
    let mut figures = Vec::new();
    let mut fig = |name: &str,
                   title: &str,
                   draw: &dyn Fn(&Path) -> anyhow::Result<()>|
     -> anyhow::Result<()> {
        draw(&dir.join(name)).with_context(|| format!("cannot draw {name}"))?;
        figures.push((name.to_owned(), title.to_owned()));
        Ok(())
    };
    fig(
        "trajectories.png",
        "Trajectories in the inertial frame",
        &|p| trajectories(p, &t),
    )?;
    if cfg.model.is_interacting() {
        fig(
            "centre.png",
            "All robots relative to the swarm centre (Fig. 4.3)",
            &|p| relative_to_centre(p, &t, cfg.r_conv()),
        )?;
        let (inner, outer) = bands(&cfg);
        fig(
            "robot1.png",
            "The other robots relative to robot 1 (Fig. 4.2)",
            &|p| relative_to_robot(p, &t, RobotId::FIRST, inner, outer),
        )?;
        fig(
            "centre_path.png",
            "Path of the swarm centre (Fig. 2.6)",
            &|p| centre_path(p, &t),
        )?;
    }
    if !cfg.model.is_interacting() {
        let title = "Ideal (dashed) against actual (solid) paths from every start (Fig. 3.2/3.4)";
        fig("star.png", title, &|p| star(p, rec, &t))?;
        if cfg.model == Model::ApfRepulse {
            let title = "The repulsive function f3 (Fig. 3.3, code B.3)";
            fig("f3.png", title, &|p| f3_curve(p, cfg.k3, cfg.r_rep))?;
        }
    }
    fig(
        "bsrt.png",
        "Behavioural state residency time per robot",
        &|p| bsrt_bars(p, &summary, &cfg),
    )?;
    let md = markdown(rec, &cfg, &summary, &figures);
    std::fs::write(dir.join("report.md"), md)
        .with_context(|| format!("cannot write {}", dir.join("report.md").display()))?;
    files.extend(figures.into_iter().map(|(f, _)| f));
    Ok(files)
}

fn bands(cfg: &Config) -> (f64, f64) {
    if cfg.model == Model::Pair {
        (cfg.r_desired - cfg.epsilon, cfg.r_desired + cfg.epsilon)
    } else {
        (cfg.r_rep, cfg.r_att)
    }
}

// One document, written top to bottom in the order a reader reads it.
#[allow(clippy::too_many_lines)]
fn markdown(rec: &Record, cfg: &Config, s: &RunSummary, figures: &[(String, String)]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Swarm run report: {} ({})\n",
        cfg.preset,
        cfg.model.name()
    );
    let _ = writeln!(
        md,
        "{} robots, {} steps of {} s, seed {}, rng {}, centre {}. Trajectory digest `{}`. Record: {}.\n",
        s.robots,
        s.steps,
        cfg.dt_s,
        cfg.seed,
        cfg.rng.name(),
        cfg.center.name(),
        s.trajectory_digest,
        rec.ending()
    );
    let _ = writeln!(
        md,
        "Gains K1 = {}, K2 = {}, K3 = {}, K_random = {}; r_rep = {}, r_att = {}.\n",
        cfg.k1, cfg.k2, cfg.k3, cfg.k_random, cfg.r_rep, cfg.r_att
    );
    let names: Vec<&str> = model_behaviours(cfg.model)
        .iter()
        .map(|b| b.name())
        .collect();
    let _ = writeln!(md, "## State Time ({}), per cent\n", names.join("—"));
    let _ = writeln!(md, "| robot | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---:|".repeat(names.len()));
    let pick = |b: &swarm_common::metrics::BsrtPercent, name: &str| match name {
        "repulsion" => b.repulsion,
        "attraction" => b.attraction,
        "convergence" => b.convergence,
        _ => b.free,
    };
    let pickc = |b: &swarm_common::metrics::BsrtCounts, name: &str| match name {
        "repulsion" => b.repulsion,
        "attraction" => b.attraction,
        "convergence" => b.convergence,
        _ => b.free,
    };
    for r in &s.per_robot {
        let cells: Vec<String> = names
            .iter()
            .map(|n| format!("{:.4}", pick(&r.bsrt_percent, n).unwrap_or(0.0)))
            .collect();
        let _ = writeln!(md, "| {} | {} |", r.id, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## State Count ({})\n", names.join("—"));
    let _ = writeln!(md, "| robot | {} | switches |", names.join(" | "));
    let _ = writeln!(md, "|---|{}---:|", "---:|".repeat(names.len()));
    for r in &s.per_robot {
        let cells: Vec<String> = names
            .iter()
            .map(|n| pickc(&r.bsrt_counts, n).unwrap_or(0).to_string())
            .collect();
        let _ = writeln!(md, "| {} | {} | {} |", r.id, cells.join(" | "), r.switches);
    }
    if cfg.model.is_interacting() {
        let f = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |x| format!("{x:.4}"));
        let _ = writeln!(md, "\n## r_ik (min, delay_min, delay_max, max), metres\n");
        let _ = writeln!(
            md,
            "Ratt = {:.2}, Rrep = {:.2}. The delay window is C.1's: from the last robot's first free action.\n",
            cfg.r_att, cfg.r_rep
        );
        let _ = writeln!(
            md,
            "| robot | min | delay min | delay max | max | min after own first free | max after own first free |"
        );
        let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|");
        for r in &s.per_robot {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {} |",
                r.id,
                f(r.r_min),
                f(r.r_min_post),
                f(r.r_max_post),
                f(r.r_max),
                f(r.r_min_own_post),
                f(r.r_max_own_post)
            );
        }
        if let Some(c) = &s.cohesion {
            let _ = writeln!(
                md,
                "\nSwarm radius: max {:.3} m, mean {:.3} m, final {:.3} m against r_conv = {:.3} m; all robots within r_conv on {:.1}% of the steps.",
                c.max_radius,
                c.mean_radius,
                c.final_radius,
                c.r_conv,
                100.0 * c.fraction_within_r_conv
            );
        }
    }
    let events: Vec<&Frame> = rec
        .frames
        .iter()
        .filter(|f| matches!(f, Frame::Event { kind, .. } if kind != "joined"))
        .collect();
    if !events.is_empty() {
        let _ = writeln!(
            md,
            "\n## Events\n\n| tick | robot | kind | detail |\n|---:|---:|---|---|"
        );
        for e in events {
            if let Frame::Event {
                tick,
                id,
                kind,
                detail,
            } = e
            {
                let _ = writeln!(md, "| {tick} | {id} | {kind} | {detail} |");
            }
        }
    }
    let _ = writeln!(md, "\n## Figures\n");
    for (file, title) in figures {
        let _ = writeln!(md, "### {title}\n\n![{title}]({file})\n");
    }
    md
}

const COLORS: [RGBColor; 8] = [
    RED,
    BLUE,
    GREEN,
    CYAN,
    MAGENTA,
    RGBColor(230, 140, 0),
    RGBColor(120, 60, 20),
    BLACK,
];

fn color(id: RobotId) -> RGBColor {
    COLORS[id.index() % COLORS.len()]
}

/// A square plot of `extent` metres around the origin, axes in metres.
fn square<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    extent: f64,
) -> anyhow::Result<Chart<'a, 'b>> {
    square_at(root, title, (0.0, 0.0), extent)
}

/// A square plot of `extent` metres around `centre`, axes in metres.
fn square_at<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    centre: (f64, f64),
    extent: f64,
) -> anyhow::Result<
    ChartContext<
        'a,
        BitMapBackend<'b>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
> {
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(
            centre.0 - extent..centre.0 + extent,
            centre.1 - extent..centre.1 + extent,
        )
        .map_err(|e| anyhow!("{e}"))?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    Ok(chart)
}

pub(crate) type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The series legend, in the upper right corner.
pub(crate) fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))
}

fn circle(r: f64) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|d| f64::from(d).to_radians())
        .map(|a| (r * a.cos(), r * a.sin()))
        .collect()
}

fn extent_of<'a>(points: impl Iterator<Item = &'a (f64, f64)>, at_least: f64) -> f64 {
    points.fold(at_least, |e, &(x, y)| e.max(x.abs()).max(y.abs())) * 1.08
}

fn trajectories(path: &Path, t: &Tracks) -> anyhow::Result<()> {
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
        chart
            .draw_series(LineSeries::new(pts, color(id)))
            .map_err(|e| anyhow!("{e}"))?
            .label(format!("robot {id}"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], color(id)));
    }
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

fn relative_to_centre(path: &Path, t: &Tracks, r_conv: f64) -> anyhow::Result<()> {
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
        .draw_series(LineSeries::new(circle(r_conv), BLACK.stroke_width(2)))
        .map_err(|e| anyhow!("{e}"))?
        .label(format!("r_conv = {r_conv:.2} m"))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK));
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

fn relative_to_robot(
    path: &Path,
    t: &Tracks,
    me: RobotId,
    inner: f64,
    outer: f64,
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
    for (r, name, c) in [(inner, "r_rep", RED), (outer, "r_att", BLUE)] {
        chart
            .draw_series(LineSeries::new(circle(r), c.stroke_width(2)))
            .map_err(|e| anyhow!("{e}"))?
            .label(format!("{name} = {r:.2} m"))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c));
    }
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

fn centre_path(path: &Path, t: &Tracks) -> anyhow::Result<()> {
    let c: Vec<(f64, f64)> = centres(t).into_iter().flatten().collect();
    let (x0, y0) = c.first().copied().unwrap_or((0.0, 0.0));
    let shifted: Vec<(f64, f64)> = c.iter().map(|(x, y)| (x - x0, y - y0)).collect();
    let e = extent_of(shifted.iter(), 0.5);
    let root = BitMapBackend::new(path, (900, 900)).into_drawing_area();
    let mut chart = square_at(&root, "Path of the swarm centre", (x0, y0), e)?;
    chart
        .draw_series(LineSeries::new(c, BLACK))
        .map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))
}

fn bsrt_bars(path: &Path, s: &RunSummary, cfg: &Config) -> anyhow::Result<()> {
    let behaviours = model_behaviours(cfg.model);
    let n = s.per_robot.len();
    let root = BitMapBackend::new(path, (1000, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Behavioural state residency time", ("sans-serif", 22))
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(56)
        .build_cartesian_2d(-0.5..n as f64 - 0.5, 0.0..112.0)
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
    for (j, b) in behaviours.iter().enumerate() {
        let c = match b {
            Behaviour::Repulsion => RED,
            Behaviour::Attraction => BLUE,
            Behaviour::Free => GREEN,
            Behaviour::Convergence => RGBColor(220, 160, 0),
        };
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
        chart
            .draw_series(bars)
            .map_err(|e| anyhow!("{e}"))?
            .label(b.name())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], c.filled()));
    }
    legend(&mut chart)?;
    root.present().map_err(|e| anyhow!("{e}"))
}

/// Article 2's star diagram: every start's ideal point (dashed) and actual robot (solid).
fn star(path: &Path, rec: &Record, t: &Tracks) -> anyhow::Result<()> {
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
            .map_err(|e| anyhow!("{e}"))?;
    }
    root.present().map_err(|e| anyhow!("{e}"))
}

/// Code B.3: `f3(r) = −K3 (1/r0 − 1/r) / r³` for `r` from 1 to `r0` in steps of 0.01.
fn f3_curve(path: &Path, k3: f64, r0: f64) -> anyhow::Result<()> {
    let pts: Vec<(f64, f64)> = (0..100_000)
        .map(|i| 1.0 + 0.01 * f64::from(i))
        .take_while(|r| *r <= r0)
        .map(|r| (r, swarm_common::apf::f3_curve(k3, r0, r)))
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
        .map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))
}
