//! `swarm-world study NAME`: the dissertation's open questions (§5.1, "Further Research") asked
//! of the model, each as a set of runs over seeds, a CSV of every run, a Markdown table and one
//! figure. Every case of a study runs on the same seeds, from the same random start of each seed
//! (robots uniform in a disc, no pair inside `r_rep`, headings uniform) and by default with the
//! equations' centre (`--center peers`), so that two cases differ in one thing and compare seed
//! by seed. The studies are fixed so that a figure in the README is one command away:
//!
//! - `sensing`: BSRT and collisions against the perception delay and the position noise;
//! - `heterogeneity`: a swarm whose half has another `r_att`, against the homogeneous one;
//! - `speed`: the largest commanded and driven speed, without and with `v_max`;
//! - `f3`: the same for §5.1's own case, Article 2's `f3` repulsion from an obstacle, unbounded
//!   as a robot comes close, at 4 and 16 robots;
//! - `dynamics`: BSRT, closest approach and collisions against a body's largest linear and
//!   angular accelerations (`a_max`, `alpha_max`), the first "true dynamic model";
//! - `loss`: the same against lost readings, independent or in bursts of a radio link's
//!   (Gilbert–Elliott), at one share of losses;
//! - `range`: the same against how far a robot sees, down to below `r_att`;
//! - `schedule`: BSRT, switches and closest approach against gains and radii scheduled by
//!   behaviour: a hysteresis band on `r_rep` and `r_att`, and a slower free action;
//! - `laws`: Lee's controller against the linear and additive laws on Table 4.1's simulations.

mod plans;
mod plot;

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::{Context as _, anyhow};
use swarm_common::model::law::ControlLaw;
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::{CenterMode, Config, Model};
use swarm_common::run::metrics::RobotSummary;
use swarm_common::run::summary::RunSummary;
use swarm_common::usage::UsageError;

use crate::experiment::Runner;
use crate::stats::Interval;
use plans::{BSRT, Size, base};
use plot::{Panel, Series, Spread};

/// The studies: each a fixed set of runs that asks one of §5.1's open questions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Study {
    /// BSRT and collisions against sensing delay and noise.
    Sensing,
    /// Half the swarm with another `r_att`.
    Heterogeneity,
    /// The largest speed without and with `v_max`.
    Speed,
    /// The largest speed near an obstacle under Article 2's `f3`, without and with `v_max`.
    F3,
    /// BSRT and separations against the largest accelerations.
    Dynamics,
    /// BSRT and separations against independent and bursty losses.
    Loss,
    /// BSRT and separations against the sensing range.
    Range,
    /// BSRT, switches and separations against constants scheduled by behaviour.
    Schedule,
    /// Lee's, the linear and the additive law on Table 4.1's simulations.
    Laws,
}

impl Study {
    /// Every study.
    pub const ALL: [Self; 9] = [
        Self::Sensing,
        Self::Heterogeneity,
        Self::Speed,
        Self::F3,
        Self::Dynamics,
        Self::Loss,
        Self::Range,
        Self::Schedule,
        Self::Laws,
    ];

    /// Its name, as the command line and the files it writes spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sensing => "sensing",
            Self::Heterogeneity => "heterogeneity",
            Self::Speed => "speed",
            Self::F3 => "f3",
            Self::Dynamics => "dynamics",
            Self::Loss => "loss",
            Self::Range => "range",
            Self::Schedule => "schedule",
            Self::Laws => "laws",
        }
    }

    /// The study named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// Where a study's robots start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// Each seed its own start: the robots uniform in a disc of radius `r_att·√N/2`, no two
    /// within `r_rep`, headings uniform; the same start for every case of that seed.
    Random,
    /// The preset's start (Table 4.1's four robots at the corners of a square), for every seed.
    Preset,
}

/// How a study runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Seeds 1..=`seeds` per case.
    pub seeds: u64,
    /// Steps per run (default: the simulation's own).
    pub steps: Option<u64>,
    /// Robots per run (default: the simulation's own four).
    pub robots: Option<usize>,
    /// The subswarm centre of every run.
    pub center: CenterMode,
    /// Where the robots start.
    pub start: Start,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            seeds: 30,
            steps: None,
            robots: None,
            center: CenterMode::Peers,
            start: Start::Random,
        }
    }
}

/// Places `cfg`'s robots for seed `seed` as [`Start::Random`] says, or says why it cannot. An
/// APF model's robots act alone, each on the obstacle (or goal) at the origin. Under `f3`
/// repulsion (`apf-repulse`), what matters is how close a robot starts: its distance is spread
/// evenly in its logarithm, from `r_rep`/100 to `r_rep`, so that each decade of closeness has
/// as many starts.
fn scatter(cfg: &mut Config, seed: u64) -> Result<(), String> {
    use std::f64::consts::{PI, TAU};
    let n = cfg.robots.len();
    let (radius, gap) = match cfg.model {
        Model::ApfRepulse => (cfg.gains.r_rep, 0.0),
        Model::ApfAttract => (cfg.gains.r_att, 0.0),
        Model::Flock | Model::Pair => (cfg.gains.r_att * (n as f64).sqrt() / 2.0, cfg.gains.r_rep),
    };
    let log_spread = cfg.model == Model::ApfRepulse;
    #[allow(clippy::cast_possible_truncation)] // the two halves of the seed
    let key = [seed as u32, (seed >> 32) as u32, 0x5354_4152];
    let mut rng = swarm_common::model::rng::Mt19937::from_key(&key);
    let mut placed: Vec<(f64, f64)> = Vec::with_capacity(n);
    for robot in &mut cfg.robots {
        let mut tries = 0u32;
        let (x, y) = loop {
            let (u, a) = (rng.next_f64(), rng.next_f64());
            let r = if log_spread {
                radius * 100f64.powf(u - 1.0)
            } else {
                radius * u.sqrt()
            };
            let (x, y) = (r * (TAU * a).cos(), r * (TAU * a).sin());
            if placed.iter().all(|&(px, py)| (px - x).hypot(py - y) > gap) {
                break (x, y);
            }
            tries += 1;
            if tries > 100_000 {
                return Err(format!(
                    "cannot place {n} robots more than r_rep = {gap} m apart in a disc of radius {radius:.1} m"
                ));
            }
        };
        placed.push((x, y));
        robot.x = x;
        robot.y = y;
        robot.theta = TAU * rng.next_f64() - PI;
    }
    Ok(())
}

/// Which robots of a run a case's numbers are about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Robots {
    All,
    /// Robots 1, 3, 5, … (those that keep the swarm's parameters in `heterogeneity`).
    Odd,
    /// Robots 2, 4, 6, …
    Even,
}

impl Robots {
    fn takes(self, r: &RobotSummary) -> bool {
        match self {
            Self::All => true,
            Self::Odd => r.id.get() % 2 == 1,
            Self::Even => r.id.get().is_multiple_of(2),
        }
    }
}

/// One bar group of a panel: a configuration, run over the seeds, and the robots it is about.
struct Case {
    /// The panels it is drawn in (a run serves every panel of its case).
    panels: &'static [usize],
    label: String,
    /// What tells apart cases of one label (a control law), drawn as series of their own.
    variant: Option<String>,
    cfg: Config,
    /// A law of a user's that every robot of the case steers by, instead of `cfg`'s.
    law: Option<Arc<dyn ControlLaw>>,
    robots: Robots,
    /// The subswarm centre of this case, where it is not the study's (`--center`).
    center: Option<CenterMode>,
}

/// A quantity drawn as one series.
#[derive(Clone, Copy, Debug)]
enum Quantity {
    Bsrt(Behaviour),
    Collisions,
    MinSeparation,
    SpeedCommanded,
    SpeedDriven,
    /// Vásárhelyi's order parameter of the velocities, the run's mean.
    Order,
    /// The decimal logarithms of the largest commanded and driven speeds, and of how far from
    /// the obstacle the robots end (their mean): under `f3` they span orders of magnitude.
    SpeedCommandedLog,
    SpeedDrivenLog,
    EndDistanceLog,
    /// The largest distance between a robot and its ideal point, the robots' mean (APF).
    Deviation,
    /// How often a robot changed behaviour, the robots' mean.
    Switches,
}

impl Quantity {
    fn name(self) -> String {
        match self {
            Self::Bsrt(b) => format!("{} %", b.name()),
            Self::Collisions => "collisions (count)".into(),
            Self::MinSeparation => "closest approach (m)".into(),
            Self::SpeedCommanded => "largest commanded speed (m/s)".into(),
            Self::SpeedDriven => "largest driven speed (m/s)".into(),
            Self::Order => "order parameter (mean)".into(),
            Self::SpeedCommandedLog => "largest commanded speed (log10 m/s)".into(),
            Self::SpeedDrivenLog => "largest driven speed (log10 m/s)".into(),
            Self::EndDistanceLog => "distance from the obstacle at the end (log10 m)".into(),
            Self::Deviation => "largest distance from the ideal point (m)".into(),
            Self::Switches => "behaviour switches (count)".into(),
        }
    }

    /// Its value in one run, over the case's robots.
    fn of(self, run: &RunSummary, robots: Robots) -> f64 {
        let chosen = || run.per_robot.iter().filter(|r| robots.takes(r));
        let mean = |f: &dyn Fn(&RobotSummary) -> f64| {
            let (sum, n) = chosen().fold((0.0, 0.0), |(s, n), r| (s + f(r), n + 1.0));
            sum / n
        };
        match self {
            Self::Bsrt(b) => mean(&|r| {
                let p = &r.bsrt_percent;
                match b {
                    Behaviour::Repulsion => p.repulsion,
                    Behaviour::Attraction => p.attraction,
                    Behaviour::Convergence => p.convergence,
                    Behaviour::Free => p.free,
                }
                .unwrap_or(0.0)
            }),
            Self::Collisions => run.flocking.map_or(0.0, |f| f.collisions as f64),
            Self::MinSeparation => run
                .flocking
                .and_then(|f| f.min_separation)
                .unwrap_or(f64::NAN),
            Self::SpeedCommanded => chosen()
                .filter_map(|r| r.speed_commanded_max)
                .fold(0.0, f64::max),
            Self::SpeedDriven => chosen().map(|r| r.speed_actual_max).fold(0.0, f64::max),
            Self::Order => run
                .flocking
                .and_then(|f| f.order_parameter_mean)
                .unwrap_or(f64::NAN),
            Self::SpeedCommandedLog => Self::SpeedCommanded.of(run, robots).log10(),
            Self::SpeedDrivenLog => Self::SpeedDriven.of(run, robots).log10(),
            Self::EndDistanceLog => apf_mean(run, |a| a.actual_end_distance_to_goal.log10()),
            Self::Deviation => apf_mean(run, |a| a.max_deviation),
            Self::Switches => mean(&|r| r.switches as f64),
        }
    }
}

/// The mean over a run's APF starts of `f` (NaN for a run of another model).
fn apf_mean(run: &RunSummary, f: impl Fn(&swarm_common::run::sim::ApfStart) -> f64) -> f64 {
    let n = run.apf.len() as f64;
    run.apf.iter().map(f).sum::<f64>() / n
}

/// A study: its panels and its cases.
struct Plan {
    title: String,
    panels: Vec<PanelPlan>,
    cases: Vec<Case>,
}

/// One panel of a study's figure: its title, its axes (one unit each) and its series.
struct PanelPlan {
    title: String,
    x: &'static str,
    y: &'static str,
    quantities: Vec<Quantity>,
}

fn panel(title: &str, x: &'static str, y: &'static str, quantities: Vec<Quantity>) -> PanelPlan {
    PanelPlan {
        title: title.to_owned(),
        x,
        y,
        quantities,
    }
}

/// The plan of `study`. With a user's law (`extra`), the laws study runs it beside the
/// built-in laws, and every other study asks its question of that law: each of its cases
/// steers by it.
fn plan(study: Study, size: Size, extra: Option<&Arc<dyn ControlLaw>>) -> Plan {
    let mut plan = match study {
        Study::Sensing => plans::sensing(size),
        Study::Heterogeneity => plans::heterogeneity(size),
        Study::Speed => plans::speed(size),
        Study::F3 => plans::f3(size),
        Study::Dynamics => plans::dynamics(size),
        Study::Loss => plans::loss(size),
        Study::Range => plans::range(size),
        Study::Schedule => plans::schedule(size),
        Study::Laws => return plans::laws(size, extra),
    };
    if let Some(law) = extra {
        for case in &mut plan.cases {
            case.law = Some(law.clone());
        }
        plan.title = format!("{}, law '{}'", plan.title, law.name());
    }
    plan
}

/// Runs `study` as `opts` say on `runner` and writes `NAME.csv`, `NAME.md` and `NAME.png` into
/// `out`; returns what it wrote.
pub fn run(
    study: Study,
    opts: &Options,
    out: &Path,
    runner: &dyn Runner,
) -> anyhow::Result<String> {
    run_plan(study, opts, out, runner, None)
}

/// [`run`] with a law of a user's, in-process. In the `laws` study it runs beside the
/// built-in ones: each case is run with it too, on the same simulation, seeds and starts, and
/// drawn as a series of its own (and paired against Lee's, seed by seed). Every other study
/// asks its question of that law: each of its cases steers by it, on the seeds and starts the
/// built-in law's study has.
pub fn run_with_law(
    study: Study,
    opts: &Options,
    out: &Path,
    law: &Arc<dyn ControlLaw>,
) -> anyhow::Result<String> {
    if study == Study::F3 {
        return Err(UsageError(format!(
            "study f3 runs Article 2's APF model, which steers by its own potential, not by the law '{}'",
            law.name()
        ))
        .into());
    }
    run_plan(study, opts, out, &crate::experiment::InProcess, Some(law))
}

fn run_plan(
    study: Study,
    opts: &Options,
    out: &Path,
    runner: &dyn Runner,
    extra: Option<&Arc<dyn ControlLaw>>,
) -> anyhow::Result<String> {
    let name = study.name();
    let seeds = opts.seeds;
    if let Some(n) = opts.robots {
        // Checked here, where it can be said in one line, not in the middle of building cases.
        base(Size {
            steps: None,
            robots: None,
        })
        .set_robot_count(n)
        .map_err(|e| UsageError(format!("study {name}: {e}")))?;
    }
    let plan = plan(
        study,
        Size {
            steps: opts.steps,
            robots: opts.robots,
        },
        extra,
    );
    let mut jobs: Vec<Config> = Vec::new();
    for c in &plan.cases {
        for seed in 1..=seeds {
            let mut cfg = Config {
                seed,
                center: c.center.unwrap_or(opts.center),
                ..c.cfg.clone()
            };
            if opts.start == Start::Random {
                scatter(&mut cfg, seed).map_err(|e| UsageError(format!("study {name}: {e}")))?;
            }
            jobs.push(cfg);
        }
    }
    // Every run is checked before the folder is made: a study that cannot run leaves nothing.
    for cfg in &jobs {
        cfg.validate()
            .map_err(|e| UsageError(format!("study {name}: {e}")))?;
    }
    swarm_common::usage::check_output_dir(out, "study")?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let outcomes = if extra.is_none() {
        runner.run_all(&jobs)
    } else {
        in_process_with_laws(&plan, &jobs, seeds)
    }
    .with_context(|| format!("study {name}"))?;
    let per_case: Vec<&[RunSummary]> = outcomes
        .chunks(usize::try_from(seeds).expect("seeds fit usize"))
        .collect();
    let panels = panels(&plan, &per_case);
    write_csv(&plan, &per_case, &out.join(format!("{name}.csv")))?;
    let md = markdown(&plan, &panels, name, opts, runner.name());
    std::fs::write(out.join(format!("{name}.md")), md)
        .with_context(|| format!("cannot write {name}.md"))?;
    plot::draw(&plan.title, &panels, &out.join(format!("{name}.png")))?;
    Ok(format!(
        "study {name}: {} runs ({} cases × {seeds} seeds, {}) written to {}: {name}.csv, {name}.md, {name}.png",
        jobs.len(),
        plan.cases.len(),
        runner.name(),
        out.display()
    ))
}

/// Runs `jobs` (each case's configurations, seed after seed) in-process, each with its case's
/// law: a runner runs configurations only, and a user's law is not one.
fn in_process_with_laws(
    plan: &Plan,
    jobs: &[Config],
    seeds: u64,
) -> anyhow::Result<Vec<RunSummary>> {
    let per_case = usize::try_from(seeds).expect("seeds fit usize");
    let laws: Vec<(&Config, Option<&Arc<dyn ControlLaw>>)> = plan
        .cases
        .iter()
        .flat_map(|c| std::iter::repeat_n(c.law.as_ref(), per_case))
        .zip(jobs)
        .map(|(law, cfg)| (cfg, law))
        .collect();
    let workers = crate::pool::workers_for(laws.len());
    let threads = crate::pool::threads_per_run(workers);
    crate::pool::map(
        &laws,
        workers,
        |(cfg, law)| crate::experiment::run_in_process_with(cfg, threads, *law),
        |_| {},
    )
    .into_iter()
    .collect()
}

/// The panels' series: per category, the mean and range of each quantity over the seeds. Cases
/// of one category that differ by their variant (a control law) are series of their own.
fn panels(plan: &Plan, per_case: &[&[RunSummary]]) -> Vec<Panel> {
    plan.panels
        .iter()
        .enumerate()
        .map(|(i, pp)| {
            let (title, y, quantities) = (&pp.title, pp.y, &pp.quantities);
            let cases: Vec<&Case> = plan
                .cases
                .iter()
                .filter(|c| c.panels.contains(&i))
                .collect();
            let mut categories: Vec<String> = Vec::new();
            let mut variants: Vec<Option<String>> = Vec::new();
            for c in &cases {
                if !categories.contains(&c.label) {
                    categories.push(c.label.clone());
                }
                if !variants.contains(&c.variant) {
                    variants.push(c.variant.clone());
                }
            }
            let mut series = Vec::new();
            let series_at = |k: usize, v: usize| k * variants.len() + v;
            for (k, q) in quantities.iter().enumerate() {
                for (v, variant) in variants.iter().enumerate() {
                    let values = categories
                        .iter()
                        .map(|label| {
                            plan.cases
                                .iter()
                                .position(|c| {
                                    c.panels.contains(&i)
                                        && &c.label == label
                                        && c.variant == *variant
                                })
                                .map_or_else(Vec::new, |c| {
                                    let robots = plan.cases[c].robots;
                                    per_case[c].iter().map(|o| q.of(o, robots)).collect()
                                })
                        })
                        .collect::<Vec<Vec<f64>>>();
                    series.push(Series {
                        name: variant
                            .as_ref()
                            .map_or_else(|| q.name(), |name| format!("{name}: {}", q.name())),
                        colour: if variant.is_some() {
                            ink(v)
                        } else {
                            colour(*q, k)
                        },
                        values: values.iter().map(|v| Spread::of(v)).collect(),
                        raw: values,
                        // A variant (a law) is compared with the first (Lee's) on each case.
                        against: (variant.is_some() && v > 0).then(|| series_at(k, 0)),
                    });
                }
            }
            Panel {
                title: title.clone(),
                x_desc: pp.x,
                y_desc: y,
                categories,
                series,
            }
        })
        .collect()
}

/// Behaviours keep their colours; other quantities take the neutral inks.
fn colour(q: Quantity, k: usize) -> plotters::style::RGBColor {
    match q {
        Quantity::Bsrt(b) => crate::figures::behaviour_color(b),
        _ => ink(k),
    }
}

/// Inks for series that are not behaviours (quantities, control laws): six that no two series
/// share (the laws study has five built-in cases of a simulation and may have a user's), apart from the
/// behaviours' colours and readable on white.
fn ink(k: usize) -> plotters::style::RGBColor {
    const INKS: [(u8, u8, u8); 6] = [
        (30, 30, 30),
        (130, 130, 130),
        swarm_common::run::palette::OKABE_ITO[1],
        swarm_common::run::palette::OKABE_ITO[6],
        // The robots' dark gold, far enough from convergence's orange.
        (150, 120, 0),
        // A brown, apart from repulsion's vermilion.
        (110, 60, 30),
    ];
    crate::figures::rgb(INKS[k % INKS.len()])
}

fn write_csv(plan: &Plan, per_case: &[&[RunSummary]], path: &Path) -> anyhow::Result<()> {
    let err = |e: csv::Error| anyhow!("cannot write {}: {e}", path.display());
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record([
        "case",
        "variant",
        "robots",
        "seed",
        "trajectory_digest",
        "repulsion_pct",
        "attraction_pct",
        "free_pct",
        "collisions",
        "min_separation",
        "order_parameter_mean",
        "speed_commanded_max",
        "speed_actual_max",
    ])
    .map_err(err)?;
    for (case, outcomes) in plan.cases.iter().zip(per_case) {
        for o in *outcomes {
            let q = |q: Quantity| q.of(o, case.robots).to_string();
            w.write_record([
                case.label.clone(),
                case.variant.clone().unwrap_or_default(),
                format!("{:?}", case.robots).to_lowercase(),
                o.seed.to_string(),
                o.trajectory_digest.clone(),
                q(BSRT[0]),
                q(BSRT[1]),
                q(BSRT[2]),
                q(Quantity::Collisions),
                q(Quantity::MinSeparation),
                o.flocking
                    .and_then(|f| f.order_parameter_mean)
                    .map_or_else(String::new, |v| v.to_string()),
                q(Quantity::SpeedCommanded),
                q(Quantity::SpeedDriven),
            ])
            .map_err(err)?;
        }
    }
    w.flush()
        .with_context(|| format!("cannot write {}", path.display()))
}

fn markdown(plan: &Plan, panels: &[Panel], name: &str, opts: &Options, backend: &str) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Study {name}: {}\n", plan.title);
    let start = match opts.start {
        Start::Random => "a random start per seed (the same for every case)",
        Start::Preset => "the preset's start",
    };
    let _ = writeln!(
        md,
        "Seeds 1..{} per case, centre `{}`, {start}, backend {backend}. Each cell is the mean over the seeds ± the half-width of its 95% t interval [smallest..largest run].\n",
        opts.seeds,
        opts.center.name()
    );
    let cell = |v: crate::study::plot::Spread| {
        format!("{:.2} ± {:.2} [{:.2}..{:.2}]", v.mean, v.half, v.min, v.max)
    };
    for p in panels {
        let _ = writeln!(md, "## {}\n", p.title);
        let names: Vec<&str> = p.series.iter().map(|s| s.name.as_str()).collect();
        let _ = writeln!(md, "| case | {} |", names.join(" | "));
        let _ = writeln!(md, "|---|{}", "---:|".repeat(names.len()));
        for (c, label) in p.categories.iter().enumerate() {
            let cells: Vec<String> = p.series.iter().map(|s| cell(s.values[c])).collect();
            let _ = writeln!(md, "| {label} | {} |", cells.join(" | "));
        }
        let _ = writeln!(md);
        paired(&mut md, p);
    }
    let _ = writeln!(md, "![{}]({name}.png)", plan.title);
    md
}

/// The differences a panel measured, seed by seed: a variant (a law) against the first one on
/// each case, or else each case against the panel's first. Each cell is the mean difference ±
/// the half-width of its 95% interval, `n.s.` where that holds zero (no difference measured).
fn paired(md: &mut String, p: &Panel) {
    let diff = |a: &[f64], b: &[f64]| {
        let d = Interval::paired(a, b);
        let mark = if d.excludes_zero() { "" } else { " n.s." };
        format!("{:+.2} ± {:.2}{mark}", d.mean, d.half)
    };
    let against: Vec<(usize, usize)> = p
        .series
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.against.map(|b| (i, b)))
        .collect();
    if !against.is_empty() {
        let names: Vec<String> = against
            .iter()
            .map(|&(i, b)| format!("{} − {}", p.series[i].name, p.series[b].name))
            .collect();
        let _ = writeln!(
            md,
            "Seed by seed, each against the first (difference ± 95% interval; n.s.: no difference measured):\n"
        );
        let _ = writeln!(md, "| case | {} |", names.join(" | "));
        let _ = writeln!(md, "|---|{}", "---:|".repeat(names.len()));
        for (c, label) in p.categories.iter().enumerate() {
            let cells: Vec<String> = against
                .iter()
                .map(|&(i, b)| diff(&p.series[b].raw[c], &p.series[i].raw[c]))
                .collect();
            let _ = writeln!(md, "| {label} | {} |", cells.join(" | "));
        }
        let _ = writeln!(md);
        return;
    }
    let Some(base) = p.categories.first() else {
        return;
    };
    if p.categories.len() < 2 {
        return;
    }
    let names: Vec<&str> = p.series.iter().map(|s| s.name.as_str()).collect();
    let _ = writeln!(
        md,
        "Against `{base}`, seed by seed (difference ± 95% interval; n.s.: no difference measured):\n"
    );
    let _ = writeln!(md, "| case | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---:|".repeat(names.len()));
    for (c, label) in p.categories.iter().enumerate().skip(1) {
        let cells: Vec<String> = p
            .series
            .iter()
            .map(|s| diff(&s.raw[0], &s.raw[c]))
            .collect();
        let _ = writeln!(md, "| {label} | {} |", cells.join(" | "));
    }
    let _ = writeln!(md);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_24_a_random_start_is_the_seeds_own_and_keeps_every_pair_apart() {
        for n in [4, 16, 64] {
            let cfg = base(Size {
                steps: None,
                robots: Some(n),
            });
            let (mut a, mut b, mut c) = (cfg.clone(), cfg.clone(), cfg.clone());
            scatter(&mut a, 7).unwrap();
            scatter(&mut b, 7).unwrap();
            scatter(&mut c, 8).unwrap();
            let at = |c: &Config| -> Vec<(f64, f64, f64)> {
                c.robots.iter().map(|r| (r.x, r.y, r.theta)).collect()
            };
            assert_eq!(at(&a), at(&b), "one seed, one start");
            assert_ne!(at(&a), at(&c));
            let radius = cfg.gains.r_att * (n as f64).sqrt() / 2.0;
            for (i, p) in a.robots.iter().enumerate() {
                assert!(p.x.hypot(p.y) <= radius);
                for q in &a.robots[i + 1..] {
                    assert!((p.x - q.x).hypot(p.y - q.y) > cfg.gains.r_rep);
                }
            }
            a.validate().unwrap();
        }
    }

    /// A law of a test's own: every robot drives straight on at 1 m/s.
    struct Straight;

    impl ControlLaw for Straight {
        fn name(&self) -> &'static str {
            "straight"
        }

        fn decide(
            &self,
            _: &swarm_common::model::law::Situation<'_>,
            _: &mut swarm_common::model::rng::Mt19937,
        ) -> swarm_common::model::law::Decision {
            swarm_common::model::law::Decision::Command(swarm_common::model::state::Command {
                behaviour: Behaviour::Free,
                v: 1.0,
                omega: 0.0,
            })
        }
    }

    #[test]
    fn issue_27_a_law_of_a_users_runs_in_the_laws_study_beside_the_built_in_ones() {
        let out = tempfile::tempdir().unwrap();
        let law: Arc<dyn ControlLaw> = Arc::new(Straight);
        let opts = Options {
            seeds: 2,
            steps: Some(50),
            ..Options::default()
        };
        let said = run_with_law(Study::Laws, &opts, out.path(), &law).unwrap();
        assert!(said.contains("48 runs (24 cases × 2 seeds"), "{said}");
        let csv = std::fs::read_to_string(out.path().join("laws.csv")).unwrap();
        let rows: Vec<Vec<&str>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        for sim in ["2a", "2b", "2c", "2d"] {
            let of = |law: &str| -> Vec<&Vec<&str>> {
                rows.iter().filter(|r| r[0] == sim && r[1] == law).collect()
            };
            let (lee, mine) = (of("lee"), of("straight"));
            assert_eq!((lee.len(), mine.len()), (2, 2), "{sim}");
            // The same seeds and starts, another law: another trajectory, all free action.
            for (l, m) in lee.iter().zip(&mine) {
                assert_eq!(l[3], m[3]);
                assert_ne!(l[4], m[4], "{sim}: the law changed nothing");
                assert_eq!(m[7], "100", "{sim}: {m:?}");
            }
        }
        let md = std::fs::read_to_string(out.path().join("laws.md")).unwrap();
        assert!(md.contains("straight: free %"), "{md}");
        assert!(out.path().join("laws.png").is_file());
        // Another study asks its question of that law: every case steers by it.
        let speed = tempfile::tempdir().unwrap();
        let said = run_with_law(Study::Speed, &opts, speed.path(), &law).unwrap();
        assert!(said.contains("× 2 seeds"), "{said}");
        let csv = std::fs::read_to_string(speed.path().join("speed.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let commanded = header
            .iter()
            .position(|h| *h == "speed_commanded_max")
            .unwrap();
        for row in csv.lines().skip(1) {
            // Straight on at 1 m/s, whatever v_max a case sets above it.
            let cells: Vec<&str> = row.split(',').collect();
            assert_eq!(cells[commanded], "1", "{row}");
        }
        let md = std::fs::read_to_string(speed.path().join("speed.md")).unwrap();
        assert!(md.contains("law 'straight'"), "{md}");
    }

    #[test]
    fn issue_24_the_f3_study_starts_robots_close_to_the_obstacle_and_holds_them_to_v_max() {
        // Random starts of f3: between r_rep/100 and r_rep, each decade alike.
        let mut cfg = swarm_common::run::preset::by_name("apf-repulse").unwrap();
        cfg.set_robot_count(400).unwrap();
        scatter(&mut cfg, 7).unwrap();
        let r: Vec<f64> = cfg.robots.iter().map(|p| p.x.hypot(p.y)).collect();
        assert!(r.iter().all(|&r| (0.05..=5.0).contains(&r)), "{r:?}");
        let close = r.iter().filter(|&&r| r < 0.5).count();
        assert!((150..250).contains(&close), "{close} of 400 within 0.5 m");
        let out = tempfile::tempdir().unwrap();
        let opts = Options {
            seeds: 3,
            steps: Some(300),
            ..Options::default()
        };
        let said = run(Study::F3, &opts, out.path(), &crate::experiment::InProcess).unwrap();
        assert!(said.contains("18 runs (6 cases × 3 seeds"), "{said}");
        let csv = std::fs::read_to_string(out.path().join("f3.csv")).unwrap();
        let rows: Vec<Vec<&str>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect())
            .collect();
        let driven = |case: &str| -> Vec<f64> {
            rows.iter()
                .filter(|r| r[0] == case)
                .map(|r| r[12].parse().unwrap())
                .collect()
        };
        // Three seeds of 4 robots and three of 16: one start in them is close enough to be
        // flung faster than 10 m/s, and a limit holds every robot to it.
        assert!(driven("no limit").iter().any(|&v| v > 10.0), "{csv}");
        assert!(
            driven("v_max 10").iter().all(|&v| v <= 10.0 + 1e-9),
            "{csv}"
        );
        assert!(driven("v_max 1").iter().all(|&v| v <= 1.0 + 1e-9), "{csv}");
        // Its model has a law of its own.
        let law: Arc<dyn ControlLaw> = Arc::new(Straight);
        let err = run_with_law(Study::F3, &opts, out.path(), &law).unwrap_err();
        assert!(err.to_string().contains("APF model"), "{err}");
    }

    #[test]
    fn issue_24_the_schedule_study_changes_one_constant_set_at_a_time() {
        let out = tempfile::tempdir().unwrap();
        let opts = Options {
            seeds: 2,
            steps: Some(200),
            ..Options::default()
        };
        let said = run(
            Study::Schedule,
            &opts,
            out.path(),
            &crate::experiment::InProcess,
        )
        .unwrap();
        assert!(said.contains("14 runs (7 cases × 2 seeds"), "{said}");
        let csv = std::fs::read_to_string(out.path().join("schedule.csv")).unwrap();
        let digests = |case: &str| -> Vec<String> {
            csv.lines()
                .skip(1)
                .filter(|l| l.split(',').next() == Some(case))
                .map(|l| l.split(',').nth(4).unwrap().to_owned())
                .collect()
        };
        // The unscheduled case of each axis is one run; every schedule moves it.
        assert_eq!(digests("0"), digests("1 K1"));
        for case in ["0.5", "1", "2", "0.5 K1", "0.25 K1"] {
            let (moved, plain) = (digests(case), digests("0"));
            assert_eq!(moved.len(), 2);
            assert!(moved.iter().zip(&plain).all(|(a, b)| a != b), "{case}");
        }
        let md = std::fs::read_to_string(out.path().join("schedule.md")).unwrap();
        assert!(md.contains("## switches against hysteresis"), "{md}");
    }

    #[test]
    fn issue_24_a_law_is_compared_with_lee_seed_by_seed() {
        let plan = plan(
            Study::Laws,
            Size {
                steps: Some(10),
                robots: None,
            },
            None,
        );
        // Two seeds' worth of fake runs is enough to see the pairing.
        let series = |name: &str, against, raw: Vec<Vec<f64>>| Series {
            name: name.into(),
            colour: ink(0),
            values: raw.iter().map(|v| Spread::of(v)).collect(),
            raw,
            against,
        };
        let panel = Panel {
            title: "free action".into(),
            x_desc: "case",
            y_desc: "%",
            categories: vec!["2a".into()],
            series: vec![
                series("lee: free %", None, vec![vec![10.0, 50.0, 30.0]]),
                series("additive: free %", Some(0), vec![vec![12.0, 52.1, 31.9]]),
            ],
        };
        let mut md = String::new();
        paired(&mut md, &panel);
        assert!(md.contains("additive: free % − lee: free %"), "{md}");
        assert!(md.contains("| 2a | +2.00 ± 0.25 |"), "{md}");
        assert_eq!(
            plan.cases.len(),
            20,
            "4 simulations × 4 laws and Lee's with the original centre"
        );
        let original = plan
            .cases
            .iter()
            .filter(|c| c.center == Some(CenterMode::Dissertation));
        assert_eq!(original.count(), 4);
    }
}
