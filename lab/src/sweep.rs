//! `swarm-world sweep`: a grid over any parameters × seeds, run in parallel on all cores with a
//! progress bar; one CSV row per run and a heat map of free-action BSRT over the grid (the map of
//! where interstate chattering sets in, which chapter 4.14 only argues about), beside the
//! geometric feasibility of the free-action region.

use std::path::Path;

use anyhow::{Context as _, anyhow};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;
use swarm_common::model::gains::Gain;
use swarm_common::run::config::{Config, Model, NumericKey};
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;

use swarm_common::usage::UsageError;

use crate::pool;

/// One swept parameter and its values.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// The config key.
    pub name: String,
    /// Its values.
    pub values: Vec<f64>,
}

/// The key a sweep may set called `name`: the configuration's numeric keys are the sweep's.
fn setter(name: &str) -> Option<NumericKey> {
    NumericKey::named(name)
}

/// Parses `name=a:b:n` (n values from a to b) or `name=v1,v2,…`.
pub fn parse_axis(text: &str) -> Result<Axis, UsageError> {
    let bad = |why: &str| {
        UsageError(format!(
            "--param {text}: {why} (use NAME=FROM:TO:COUNT or NAME=V1,V2,…; NAME one of {})",
            NumericKey::all()
                .map(|k| format!("{} ({})", k.name(), k.unit()))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    };
    let (name, spec) = text.split_once('=').ok_or_else(|| bad("no '='"))?;
    if setter(name).is_none() {
        return Err(bad("not a sweepable parameter"));
    }
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let values = if let Some((a, rest)) = spec.split_once(':') {
        let (b, n) = rest
            .split_once(':')
            .ok_or_else(|| bad("a range needs FROM:TO:COUNT"))?;
        let (a, b) = (
            num(a).ok_or_else(|| bad("FROM is not a number"))?,
            num(b).ok_or_else(|| bad("TO is not a number"))?,
        );
        let n: usize = n
            .trim()
            .parse()
            .ok()
            .filter(|&n| (1..=1000).contains(&n))
            .ok_or_else(|| bad("COUNT must be 1 to 1000"))?;
        if n == 1 {
            vec![a]
        } else {
            (0..n)
                .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                .collect()
        }
    } else {
        spec.split(',')
            .map(|v| num(v).ok_or_else(|| bad("a value is not a number")))
            .collect::<Result<_, _>>()?
    };
    if name == "delay_steps" && values.iter().any(|v| *v < 0.0 || v.fract() != 0.0) {
        return Err(bad("delay_steps takes whole numbers of steps, 0 or more"));
    }
    Ok(Axis {
        name: name.to_owned(),
        values,
    })
}

/// The smallest ratio of diameter to minimum distance of `m` points in the plane
/// (Bateman–Erdős; known exactly for m ≤ 8). All pairwise distances fit in the open band
/// `(r_rep, r_att)` for some arrangement iff `r_att / r_rep` exceeds it.
pub fn min_diameter_ratio(m: usize) -> Option<f64> {
    match m {
        0..=3 => Some(1.0),
        4 => Some(std::f64::consts::SQRT_2),
        5 => Some(f64::midpoint(1.0, 5f64.sqrt())),
        6 => Some(2.0 * 72f64.to_radians().sin()),
        7 => Some(2.0),
        8 => Some(1.0 / (2.0 * (std::f64::consts::PI / 14.0).sin())),
        _ => None,
    }
}

/// Whether the free-action region is reachable by all `m` robots at once.
pub fn feasibility(m: usize, r_rep: f64, r_att: f64) -> &'static str {
    match min_diameter_ratio(m) {
        Some(d) if r_att / r_rep > d => "feasible",
        Some(_) => "infeasible",
        None => "unknown (more than 8 robots)",
    }
}

/// One run of the grid.
#[derive(Clone, Debug)]
struct Row {
    values: Vec<f64>,
    seed: u64,
    outcome: Result<RunStats, String>,
}

#[derive(Clone, Debug)]
struct RunStats {
    digest: String,
    free_mean: f64,
    free_robot1: f64,
    switches_mean: f64,
    r_min: f64,
    /// The fastest any robot was commanded and moved, m/s.
    speed_commanded_max: f64,
    speed_actual_max: f64,
    /// The flocking metrics (see `swarm_common::run::flocking`).
    collisions: u64,
    order_parameter_mean: f64,
    components_max: usize,
}

/// Most runs one sweep may have (grid points × seeds).
pub const MAX_RUNS: u64 = 100_000;

/// Runs the sweep and writes `sweep.csv` and (for two or more parameters) `free_bsrt.png`.
pub fn run(
    base: &str,
    axes: &[Axis],
    seeds: u64,
    steps: Option<u64>,
    out: &Path,
) -> anyhow::Result<String> {
    let base_cfg = preset::by_name(base).map_err(|e| UsageError(e.to_string()))?;
    if base_cfg.model != Model::Flock {
        return Err(UsageError(format!(
            "sweep runs the flock model; preset '{base}' is {}",
            base_cfg.model.name()
        ))
        .into());
    }
    // The grid's size is known before anything runs: refuse one too large to finish.
    let runs = axes
        .iter()
        .try_fold(seeds, |n, a| n.checked_mul(a.values.len() as u64))
        .filter(|&n| n <= MAX_RUNS);
    if runs.is_none() {
        let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
        return Err(UsageError(format!(
            "a grid of {} values × {seeds} seeds is more runs than a sweep takes (at most {MAX_RUNS}); sweep a coarser grid",
            sizes.join(" × ")
        ))
        .into());
    }
    // What every run shares is checked before anything is made: a step count no run can have
    // is the user's error, not a failed row per run.
    if let Some(steps) = steps {
        let mut cfg = base_cfg.clone();
        cfg.steps = steps;
        cfg.validate()
            .map_err(|e| UsageError(format!("sweep: {e}")))?;
    }
    swarm_common::usage::check_output_dir(out, "sweep")?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut points: Vec<Vec<f64>> = vec![Vec::new()];
    for a in axes {
        points = points
            .into_iter()
            .flat_map(|p| a.values.iter().map(move |&v| [p.clone(), vec![v]].concat()))
            .collect();
    }
    let jobs: Vec<(Vec<f64>, u64)> = points
        .iter()
        .flat_map(|p| (1..=seeds).map(move |s| (p.clone(), s)))
        .collect();
    let total = jobs.len();
    let bar = progress_bar(total);
    let workers = pool::workers_for(total);
    let threads = pool::threads_per_run(workers);
    let rows = pool::map(
        &jobs,
        workers,
        |(values, seed)| Row {
            values: values.clone(),
            seed: *seed,
            outcome: run_one(&base_cfg, axes, values, (*seed, threads), steps),
        },
        |done| bar.set_position(done as u64),
    );
    bar.finish_and_clear();
    let m = base_cfg.robots.len();
    let csv = write_csv(&rows, axes, m, &base_cfg, &out.join("sweep.csv"))?;
    let mut made = vec![csv];
    if axes.len() >= 2 {
        heat_map(&rows, axes, m, &base_cfg, &out.join("free_bsrt.png"))?;
        made.push("free_bsrt.png".to_owned());
    }
    Ok(format!(
        "{} runs ({} grid points × {seeds} seeds) written to {}: {}",
        total,
        points.len(),
        out.display(),
        made.join(", ")
    ))
}

/// A progress bar on stderr; drawn only when stderr is a terminal, so a log file gets none of
/// its updates.
fn progress_bar(total: usize) -> ProgressBar {
    let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("sweep [{bar:40}] {pos}/{len} runs, {eta} left")
    {
        bar.set_style(style.progress_chars("#>."));
    }
    bar
}

fn band_of(axes: &[Axis], values: &[f64], base: &Config) -> (f64, f64) {
    let get = |k: &str, d: f64| {
        axes.iter()
            .zip(values)
            .find(|(a, _)| a.name == k)
            .map_or(d, |(_, v)| *v)
    };
    let band = |g: Gain| get(g.key(), g.of(&base.gains));
    (band(Gain::RRep), band(Gain::RAtt))
}

fn write_csv(
    rows: &[Row],
    axes: &[Axis],
    m: usize,
    base: &Config,
    path: &Path,
) -> anyhow::Result<String> {
    let csv_err = |e: csv::Error| anyhow!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(csv_err)?;
    let mut header: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
    header.extend([
        "seed",
        "trajectory_digest",
        "free_pct_mean",
        "free_pct_robot1",
        "switches_mean",
        "r_min",
        "speed_commanded_max",
        "speed_actual_max",
        "collisions",
        "order_parameter_mean",
        "components_max",
        "free_region",
        "error",
    ]);
    w.write_record(&header).map_err(csv_err)?;
    for r in rows {
        let mut record: Vec<String> = r.values.iter().map(|v| format!("{v}")).collect();
        let (rep, att) = band_of(axes, &r.values, base);
        record.push(r.seed.to_string());
        match &r.outcome {
            Ok(st) => record.extend([
                st.digest.clone(),
                st.free_mean.to_string(),
                st.free_robot1.to_string(),
                st.switches_mean.to_string(),
                st.r_min.to_string(),
                st.speed_commanded_max.to_string(),
                st.speed_actual_max.to_string(),
                st.collisions.to_string(),
                st.order_parameter_mean.to_string(),
                st.components_max.to_string(),
                feasibility(m, rep, att).to_owned(),
                String::new(),
            ]),
            Err(e) => {
                record.extend(std::iter::repeat_n(String::new(), 10));
                record.extend([feasibility(m, rep, att).to_owned(), e.clone()]);
            }
        }
        w.write_record(&record).map_err(csv_err)?;
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok("sweep.csv".to_owned())
}

/// One run of the grid.
fn run_one(
    base: &Config,
    axes: &[Axis],
    values: &[f64],
    (seed, threads): (u64, usize),
    steps: Option<u64>,
) -> Result<RunStats, String> {
    let mut cfg = base.clone();
    cfg.seed = seed;
    if let Some(k) = steps {
        cfg.steps = k;
    }
    for (a, v) in axes.iter().zip(values) {
        let key =
            setter(&a.name).ok_or_else(|| format!("{} is not a sweepable parameter", a.name))?;
        key.set(&mut cfg, *v);
    }
    let mut sim = Simulation::new(&cfg).map_err(|e| e.to_string())?;
    sim.set_threads(threads);
    sim.run_with(|_| {});
    let per = sim.robot_summaries();
    let n = per.len() as f64;
    let flock = sim.metrics().flocking_summary();
    Ok(RunStats {
        speed_commanded_max: per
            .iter()
            .filter_map(|r| r.speed_commanded_max)
            .fold(0.0, f64::max),
        speed_actual_max: per.iter().map(|r| r.speed_actual_max).fold(0.0, f64::max),
        collisions: flock.map_or(0, |f| f.collisions),
        order_parameter_mean: flock
            .and_then(|f| f.order_parameter_mean)
            .unwrap_or(f64::NAN),
        components_max: flock.map_or(0, |f| f.components_max),
        digest: sim.digest().hex(),
        free_mean: per
            .iter()
            .map(|r| r.bsrt_percent.free.unwrap_or(0.0))
            .sum::<f64>()
            / n,
        free_robot1: per[0].bsrt_percent.free.unwrap_or(0.0),
        switches_mean: per.iter().map(|r| r.switches as f64).sum::<f64>() / n,
        r_min: per
            .iter()
            .filter_map(|r| r.r_min)
            .fold(f64::INFINITY, f64::min),
    })
}

/// Mean free-action BSRT over the seeds (and any further axes) on the first two axes.
// One figure, drawn top to bottom.
#[allow(clippy::too_many_lines)]
#[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // cell indices from chart coordinates
fn heat_map(
    rows: &[Row],
    axes: &[Axis],
    m: usize,
    base: &Config,
    path: &Path,
) -> anyhow::Result<()> {
    crate::figures::register_font()?;
    let (ax, ay) = (&axes[0], &axes[1]);
    let (nx, ny) = (ax.values.len(), ay.values.len());
    let mut sum = vec![vec![(0.0, 0usize); ny]; nx];
    for r in rows {
        if let Ok(st) = &r.outcome {
            let ix = ax
                .values
                .iter()
                .position(|v| *v == r.values[0])
                .unwrap_or(0);
            let iy = ay
                .values
                .iter()
                .position(|v| *v == r.values[1])
                .unwrap_or(0);
            sum[ix][iy].0 += st.free_mean;
            sum[ix][iy].1 += 1;
        }
    }
    let root = BitMapBackend::new(path, (1100, 900)).into_drawing_area();
    let (root, footer) = root.split_vertically(860);
    let (root, bar) = root.split_horizontally(980);
    root.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    colour_bar(&bar)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Free-action BSRT (mean over robots and seeds), {m} robots"),
            ("sans-serif", 22),
        )
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(64)
        .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
        .map_err(|e| anyhow!("{e}"))?;
    // Plain numbers: 23.5, not 23.500.
    let plain = |v: f64| format!("{}", (v * 1000.0).round() / 1000.0);
    let xl = |v: &f64| {
        ax.values
            .get(v.round().max(0.0) as usize)
            .map_or(String::new(), |x| plain(*x))
    };
    let yl = |v: &f64| {
        ay.values
            .get(v.round().max(0.0) as usize)
            .map_or(String::new(), |y| plain(*y))
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} (m)", ax.name))
        .y_desc(format!("{} (m)", ay.name))
        .x_labels(nx.min(12))
        .y_labels(ny.min(12))
        .x_label_formatter(&xl)
        .y_label_formatter(&yl)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(|e| anyhow!("{e}"))?;
    for (ix, col) in sum.iter().enumerate() {
        for (iy, &(total, n)) in col.iter().enumerate() {
            let (x, y) = (ix as f64, iy as f64);
            let cell = [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)];
            if n == 0 {
                chart
                    .draw_series([Rectangle::new(cell, RGBColor(200, 200, 200).filled())])
                    .map_err(|e| anyhow!("{e}"))?;
                continue;
            }
            let v = total / n as f64;
            let c = free_colour(v);
            chart
                .draw_series([Rectangle::new(cell, c.filled())])
                .map_err(|e| anyhow!("{e}"))?;
            let values = [ax.values[ix], ay.values[iy]];
            let (rep, att) = band_of(&axes[..2], &values, base);
            let mark = if feasibility(m, rep, att) == "infeasible" {
                " ×"
            } else {
                ""
            };
            // Light text on the dark end of the scale, dark text on the light end.
            let ink = if v < 55.0 { WHITE } else { BLACK };
            chart
                .draw_series([Text::new(
                    format!("{v:.1}{mark}"),
                    (x - 0.3, y + 0.1),
                    ("sans-serif", 13).into_font().color(&ink),
                )])
                .map_err(|e| anyhow!("{e}"))?;
        }
    }
    let note = format!(
        "× : no arrangement of {m} robots has every distance in (r_rep, r_att) (needs r_att/r_rep > {})",
        min_diameter_ratio(m).map_or("?".to_owned(), |d| format!("{d:.4}"))
    );
    footer.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    footer
        .draw(&Text::new(note, (20, 12), ("sans-serif", 14)))
        .map_err(|e| anyhow!("{e}"))?;
    root.present().map_err(|e| anyhow!("{e}"))
}

/// The heat map's colour of `percent` free action (0 to 100): viridis's purple, teal and
/// yellow, which read the same to colour-blind eyes and in grey.
fn free_colour(percent: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 3] = [
        (68.0, 1.0, 84.0),
        (33.0, 145.0, 140.0),
        (253.0, 231.0, 37.0),
    ];
    let t = (percent / 100.0).clamp(0.0, 1.0) * 2.0;
    let (a, b, f) = if t <= 1.0 {
        (STOPS[0], STOPS[1], t)
    } else {
        (STOPS[1], STOPS[2], t - 1.0)
    };
    let mix = |x: f64, y: f64| x + (y - x) * f;
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    RGBColor(
        mix(a.0, b.0) as u8,
        mix(a.1, b.1) as u8,
        mix(a.2, b.2) as u8,
    )
}

/// The colour bar beside the heat map: what each colour means, in per cent of free action.
fn colour_bar(area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> anyhow::Result<()> {
    area.fill(&WHITE).map_err(|e| anyhow!("{e}"))?;
    let (top, bottom, x0) = (80i32, 790i32, 20i32);
    let span = f64::from(bottom - top);
    for py in top..bottom {
        let percent = 100.0 * f64::from(bottom - py) / span;
        area.draw(&Rectangle::new(
            [(x0, py), (x0 + 26, py + 1)],
            free_colour(percent).filled(),
        ))
        .map_err(|e| anyhow!("{e}"))?;
    }
    for percent in [0i32, 25, 50, 75, 100] {
        #[allow(clippy::cast_possible_truncation)]
        let py = bottom - (f64::from(percent) / 100.0 * span) as i32;
        area.draw(&Text::new(
            format!("{percent} %"),
            (x0 + 32, py - 7),
            ("sans-serif", 14),
        ))
        .map_err(|e| anyhow!("{e}"))?;
    }
    area.draw(&Text::new("free %", (x0 - 4, top - 30), ("sans-serif", 15)))
        .map_err(|e| anyhow!("{e}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_23_every_sweepable_key_sets_its_own_field() {
        for k in NumericKey::all() {
            let key = k.name();
            let mut cfg = preset::by_name("flock-2d").unwrap();
            // A value no preset has, whole for the one integer key.
            let v = if key == "delay_steps" { 3.0 } else { 0.123_456 };
            k.set(&mut cfg, v);
            let toml = cfg.to_toml();
            // A table's key is written under its table's header.
            let (table, name) = key.rsplit_once('.').unwrap_or(("", key));
            let line = if key == "delay_steps" {
                "delay_steps = 3".to_owned()
            } else {
                format!("{name} = {v}")
            };
            let lines: Vec<&str> = toml.lines().map(str::trim).collect();
            let at = lines.iter().position(|l| *l == line);
            assert!(at.is_some(), "{key}: {toml}");
            if table.starts_with("schedule.") {
                let header = lines[..at.unwrap()]
                    .iter()
                    .rev()
                    .find(|l| l.starts_with('['));
                assert_eq!(
                    header,
                    Some(&format!("[{table}]").as_str()),
                    "{key}: {toml}"
                );
            }
        }
    }

    #[test]
    fn axes_parse_ranges_and_lists_and_refuse_the_rest() {
        assert_eq!(
            parse_axis("r_att=23:25:3").unwrap().values,
            vec![23.0, 24.0, 25.0]
        );
        assert_eq!(parse_axis("k1=1,2.5").unwrap().values, vec![1.0, 2.5]);
        assert!(parse_axis("seed=1:2:2").is_err());
        assert!(parse_axis("r_att=23:25").is_err());
        assert_eq!(parse_axis("v_max=0,2").unwrap().values, [0.0, 2.0]);
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.steps = 300;
        let limited = run_one(
            &cfg,
            &[parse_axis("v_max=2").unwrap()],
            &[2.0],
            (1, 1),
            None,
        )
        .unwrap();
        let free = run_one(
            &cfg,
            &[parse_axis("v_max=0").unwrap()],
            &[0.0],
            (1, 1),
            None,
        )
        .unwrap();
        assert!(limited.speed_actual_max <= 2.0 + 1e-9);
        assert!(free.speed_actual_max > 2.0);
        assert!(
            limited.speed_commanded_max > 2.0,
            "the controller still asks for more"
        );
        assert!(parse_axis("r_att=a,b").is_err());
    }

    #[test]
    fn table_4_1s_2a_has_no_room_for_four_robots_to_act_freely() {
        // 23/17 = 1.353 < √2: four points cannot all be 17–23 m apart; that is why 2a shows
        // free action only in its placeholder row.
        assert_eq!(feasibility(4, 17.0, 23.0), "infeasible");
        assert_eq!(feasibility(4, 16.5, 23.5), "feasible");
        assert_eq!(feasibility(4, 15.0, 25.0), "feasible");
        assert_eq!(feasibility(3, 15.0, 15.1), "feasible");
        assert_eq!(feasibility(9, 15.0, 25.0), "unknown (more than 8 robots)");
    }
}
