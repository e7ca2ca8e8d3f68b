//! `swarm-world experiment`: the dissertation's Tables 2.2, 4.1 and 4.2 over many seeds, robot
//! 1's numbers beside the published ones. Runs go in parallel on all cores; the result does not
//! depend on how they are scheduled.

use std::fmt::Write as _;
use std::time::Instant;

use serde::Serialize;
use swarm_common::model::law::Law;
use swarm_common::run::config::{CenterMode, Config, RngMode};
use swarm_common::run::metrics::RobotSummary;
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_common::run::summary::RunSummary;
use swarm_common::usage::UsageError;

use crate::pool;

/// Which table an experiment reproduces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Table {
    /// Table 2.2: robot 1's convergence / free-action BSRT for simulations 1a–1e.
    Table2_2,
    /// Tables 4.1 and 4.2: robot 1's BSRT and separations for simulations 2a–2d.
    Table4_1,
}

impl Table {
    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Table4_1 => "table-4-1",
            Self::Table2_2 => "table-2-2",
        }
    }
}

/// What an experiment runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExperimentSpec {
    /// The table.
    pub table: Table,
    /// Runs per simulation (the dissertation averaged 10).
    pub runs: u64,
    /// Seed of the first run; run i uses seed0 + i.
    pub seed0: u64,
    /// Random streams.
    pub rng: RngMode,
    /// Subswarm centre convention.
    pub center: CenterMode,
    /// The control law every robot steers by (flock tables).
    pub controller: Law,
}

impl ExperimentSpec {
    /// The dissertation's experiment for `table`: 10 runs from seed 1, per-robot streams, the
    /// original code's centre.
    pub fn new(table: Table) -> Self {
        Self {
            table,
            runs: 10,
            seed0: 1,
            rng: RngMode::PerRobot,
            center: CenterMode::Dissertation,
            controller: Law::Lee,
        }
    }
}

/// Where an experiment's or a study's runs run: it returns the summary of each configuration,
/// in the order given.
pub trait Runner: Sync {
    /// The backend's name in the output.
    fn name(&self) -> &'static str;
    /// Runs every configuration.
    fn run_all(&self, cfgs: &[Config]) -> anyhow::Result<Vec<RunSummary>>;
}

/// The in-process reference simulator, one run per core at a time.
#[derive(Clone, Copy, Debug, Default)]
pub struct InProcess;

impl Runner for InProcess {
    fn name(&self) -> &'static str {
        "in-process"
    }

    fn run_all(&self, cfgs: &[Config]) -> anyhow::Result<Vec<RunSummary>> {
        let workers = pool::workers_for(cfgs.len());
        let threads = pool::threads_per_run(workers);
        pool::map(cfgs, workers, |cfg| run_in_process(cfg, threads), |_| {})
            .into_iter()
            .collect()
    }
}

/// One configuration on the in-process simulator, stepped on up to `threads` threads.
pub fn run_in_process(cfg: &Config, threads: usize) -> anyhow::Result<RunSummary> {
    run_in_process_with(cfg, threads, None)
}

/// [`run_in_process`], every robot steering by `law` if one is given (a law of a user's).
pub fn run_in_process_with(
    cfg: &Config,
    threads: usize,
    law: Option<&std::sync::Arc<dyn swarm_common::model::law::ControlLaw>>,
) -> anyhow::Result<RunSummary> {
    let mut sim = match law {
        Some(law) => Simulation::with_law(cfg, law.clone()),
        None => Simulation::new(cfg).map_err(|e| e.to_string()),
    }
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    sim.set_threads(threads);
    sim.run_with(|_| {});
    Ok(RunSummary::from_simulation(
        &sim,
        swarm_common::run::summary::Backend::InProcess,
        0.0,
    ))
}

/// One quantity over the runs, beside its published value.
#[derive(Clone, Debug, Serialize)]
pub struct Stat {
    /// What it is.
    pub name: &'static str,
    /// The dissertation's value.
    pub published: f64,
    /// Mean over the runs.
    pub mean: f64,
    /// Smallest run.
    pub min: f64,
    /// Largest run.
    pub max: f64,
    /// Sample standard deviation over the runs (0 for one run).
    pub sd: f64,
}

/// One simulation (column) of a table.
#[derive(Clone, Debug, Serialize)]
pub struct Column {
    /// Simulation label, e.g. `2a`.
    pub sim: &'static str,
    /// Preset run.
    pub preset: &'static str,
    /// The quantities.
    pub stats: Vec<Stat>,
}

/// A reproduced table.
#[derive(Clone, Debug, Serialize)]
pub struct TableResult {
    /// `table-4-1` or `table-2-2`.
    pub table: &'static str,
    /// Runs per simulation.
    pub runs: u64,
    /// First seed.
    pub seed0: u64,
    /// RNG mode.
    pub rng: &'static str,
    /// Centre mode.
    pub center: &'static str,
    /// Control law.
    pub controller: &'static str,
    /// Backend.
    pub backend: &'static str,
    /// Wall time for all runs, seconds.
    pub wall_seconds: f64,
    /// Columns.
    pub columns: Vec<Column>,
}

type Extract = fn(&RobotSummary) -> f64;

struct Spec {
    sim: &'static str,
    preset: &'static str,
    published: &'static [f64],
}

fn pct(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

const T41_NAMES: [&str; 7] = [
    "repulsion %",
    "attraction %",
    "free action %",
    "overall min r",
    "post-delay min r",
    "post-delay max r",
    "overall max r",
];
const T41_EXTRACT: [Extract; 7] = [
    |r| pct(r.bsrt_percent.repulsion),
    |r| pct(r.bsrt_percent.attraction),
    |r| pct(r.bsrt_percent.free),
    |r| pct(r.r_min),
    |r| pct(r.r_min_post),
    |r| pct(r.r_max_post),
    |r| pct(r.r_max),
];
// Tables 4.1 and 4.2 as printed.
const T41: [Spec; 4] = [
    Spec {
        sim: "2a",
        preset: "flock-2a",
        published: &[79.54, 20.44, 0.02, 14.14, 16.56, 25.33, 25.33],
    },
    Spec {
        sim: "2b",
        preset: "flock-2b",
        published: &[64.35, 13.22, 22.43, 14.14, 16.08, 23.87, 23.87],
    },
    Spec {
        sim: "2c",
        preset: "flock-2c",
        published: &[33.19, 4.89, 61.92, 14.14, 15.84, 24.04, 24.04],
    },
    Spec {
        sim: "2d",
        preset: "flock-2d",
        published: &[11.11, 0.28, 88.61, 14.14, 14.54, 24.90, 24.90],
    },
];
const T22_NAMES: [&str; 2] = ["convergence %", "free action %"];
const T22_EXTRACT: [Extract; 2] = [
    |r| pct(r.bsrt_percent.convergence),
    |r| pct(r.bsrt_percent.free),
];
// Table 2.2 as printed.
const T22: [Spec; 5] = [
    Spec {
        sim: "1a",
        preset: "pair-1a",
        published: &[59.84, 40.16],
    },
    Spec {
        sim: "1b",
        preset: "pair-1b",
        published: &[35.71, 64.29],
    },
    Spec {
        sim: "1c",
        preset: "pair-1c",
        published: &[22.61, 77.39],
    },
    Spec {
        sim: "1d",
        preset: "pair-1d",
        published: &[15.35, 84.65],
    },
    Spec {
        sim: "1e",
        preset: "pair-1e",
        published: &[11.15, 88.85],
    },
];

fn stat(name: &'static str, published: f64, xs: &[f64]) -> Stat {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 {
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    Stat {
        name,
        published,
        mean,
        min: xs.iter().copied().fold(f64::INFINITY, f64::min),
        max: xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        sd: var.sqrt(),
    }
}

/// Reproduces the table `args` names with the runs on `runner`.
pub fn reproduce(args: &ExperimentSpec, runner: &dyn Runner) -> anyhow::Result<TableResult> {
    let (specs, names, extract): (&[Spec], &[&'static str], &[Extract]) = match args.table {
        Table::Table4_1 => (&T41, &T41_NAMES, &T41_EXTRACT),
        Table::Table2_2 => (&T22, &T22_NAMES, &T22_EXTRACT),
    };
    let mut cfgs = Vec::new();
    for spec in specs {
        for i in 0..args.runs {
            let mut cfg = preset::by_name(spec.preset).expect("table presets exist");
            cfg.seed = args.seed0 + i;
            cfg.rng = args.rng;
            cfg.center = args.center;
            cfg.controller = args.controller;
            cfg.validate()
                .map_err(|e| UsageError(format!("experiment {}: {e}", args.table.name())))?;
            cfgs.push(cfg);
        }
    }
    let start = Instant::now();
    let results: Vec<RobotSummary> = runner
        .run_all(&cfgs)?
        .into_iter()
        .map(|mut run| run.per_robot.swap_remove(0))
        .collect();
    let wall_seconds = start.elapsed().as_secs_f64();
    let runs = usize::try_from(args.runs).expect("runs fits usize");
    let columns = specs
        .iter()
        .zip(results.chunks(runs))
        .map(|(spec, rs)| Column {
            sim: spec.sim,
            preset: spec.preset,
            stats: names
                .iter()
                .zip(extract)
                .zip(spec.published)
                .map(|((name, f), &published)| {
                    stat(name, published, &rs.iter().map(f).collect::<Vec<_>>())
                })
                .collect(),
        })
        .collect();
    let cfg0 = &cfgs[0];
    Ok(TableResult {
        table: args.table.name(),
        runs: args.runs,
        seed0: args.seed0,
        rng: cfg0.rng.name(),
        center: cfg0.center.name(),
        controller: cfg0.controller.name(),
        backend: runner.name(),
        wall_seconds,
        columns,
    })
}

impl TableResult {
    /// The table as text: one row per quantity, for each simulation the published value and the
    /// mean [min..max] of the runs.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let title = match self.table {
            "table-4-1" => {
                "Tables 4.1 and 4.2: robot 1, behavioural state residency time (%) and r_ik (m)"
            }
            _ => "Table 2.2: robot 1, behavioural state residency time (%)",
        };
        let _ = writeln!(s, "{title}");
        let _ = writeln!(
            s,
            "{} runs per simulation, seeds {}..{}, rng {}, center {}, controller {}, {:.3} s wall\n",
            self.runs,
            self.seed0,
            self.seed0 + self.runs - 1,
            self.rng,
            self.center,
            self.controller,
            self.wall_seconds
        );
        let _ = write!(s, "{:<18}", "");
        for c in &self.columns {
            let _ = write!(
                s,
                "| {:>8} {:>8} {:>16} ",
                format!("{} pub.", c.sim),
                "mean",
                "[min..max]"
            );
        }
        let _ = writeln!(s);
        for (row, name) in self.columns[0].stats.iter().map(|st| st.name).enumerate() {
            let _ = write!(s, "{name:<18}");
            for c in &self.columns {
                let st = &c.stats[row];
                let _ = write!(
                    s,
                    "| {:>8.2} {:>8.2} [{:>6.2}..{:>6.2}] ",
                    st.published, st.mean, st.min, st.max
                );
            }
            let _ = writeln!(s);
        }
        s
    }
}
