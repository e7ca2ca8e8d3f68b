//! `swarm-boids`: a robot of the swarm that flies by Reynolds' boids, or, with `simulate`, a
//! whole swarm of them in one process, or, with `study`, boids in a study of
//! `swarm-world study`'s: beside the built-in laws in the laws study, alone in the others.

use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

use clap::Parser;
use std::io::Read as _;
use swarm_boids::Boids;

use swarm_common::run::config::Config;
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_common::run::summary::{Backend, RunSummary};

const PROGRAM: &str = "swarm-boids";

/// `swarm-boids simulate`: the in-process simulator with every robot a boid.
#[derive(Debug, Parser)]
#[command(name = "swarm-boids simulate", version, about = "A swarm of boids in one process, summarised as `swarm-world run` summarises a run", long_about = None)]
struct Simulate {
    /// A configuration file (as `swarm-world run --config`; default: the demo preset), so that
    /// boids start where a run of a built-in law starts.
    #[arg(long, value_name = "FILE")]
    config: Option<std::path::PathBuf>,
    /// Number of robots (on a sunflower, as `swarm-world run --robots`).
    #[arg(long, value_name = "N")]
    robots: Option<usize>,
    /// Steps to run (default: the demo preset's).
    #[arg(long, value_name = "K")]
    steps: Option<u64>,
    /// Seed of the robots' random streams.
    #[arg(long, value_name = "S")]
    seed: Option<u64>,
    /// The summary as JSON, with `trajectory_digest` (as `swarm-world run --json`).
    #[arg(long)]
    json: bool,
}

/// `swarm-boids study [NAME]`: a study of `swarm-world study` asked of boids.
#[derive(Debug, Parser)]
#[command(name = "swarm-boids study", version, about = "A study of swarm-world's asked of boids: laws (the default) puts boids beside Lee's, the linear and the additive law on the same simulations, seeds and starts; every other study (sensing, heterogeneity, speed, dynamics, loss, range, schedule) runs each of its cases with boids; f3 is of the APF model, which has no law to replace", long_about = None)]
struct Study {
    /// The study: sensing, heterogeneity, speed, dynamics, loss, range, schedule or laws.
    #[arg(value_name = "NAME", default_value = "laws", value_parser = study_named)]
    name: swarm_lab::study::Study,
    /// Seeds 1..=S per case.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=1_000))]
    seeds: u64,
    /// Steps per run (default: the simulation's own, 6000).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Robots per run (default: the simulation's four).
    #[arg(long, value_name = "N")]
    robots: Option<usize>,
    /// The subswarm centre of the built-in laws' runs.
    #[arg(long, value_enum, default_value_t = CenterArg::Peers)]
    center: CenterArg,
    /// Where the robots start: a random start per seed (the same for every law), or the
    /// preset's.
    #[arg(long, value_enum, default_value_t = StartArg::Random)]
    start: StartArg,
    /// Directory for NAME.csv, NAME.md and NAME.png.
    #[arg(long, value_name = "DIR")]
    out: std::path::PathBuf,
}

/// A study by the name `swarm-world study` gives it.
fn study_named(name: &str) -> Result<swarm_lab::study::Study, String> {
    swarm_lab::study::Study::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = swarm_lab::study::Study::ALL
            .iter()
            .map(|s| s.name())
            .collect();
        format!("no study '{name}' (the studies: {})", names.join(", "))
    })
}

/// `study --center`, as `swarm-world study` takes it.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum CenterArg {
    /// The equations' mean of the peers.
    Peers,
    /// The original code's self-including centre.
    Dissertation,
}

/// `study --start`, as `swarm-world study` takes it.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
enum StartArg {
    /// A random start per seed.
    Random,
    /// The preset's start.
    Preset,
}

fn main() -> ExitCode {
    let mut args: Vec<std::ffi::OsString> = std::env::args_os().collect();
    if args.get(1).is_some_and(|a| a == "simulate") {
        args.remove(1);
        return simulate(args);
    }
    if args.get(1).is_some_and(|a| a == "study") {
        args.remove(1);
        return study(args);
    }
    swarm_agent::main_with_law(PROGRAM, Boids::default())
}

fn simulate(args: Vec<std::ffi::OsString>) -> ExitCode {
    let s: Simulate = match swarm_entry::parse_from(PROGRAM, args) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let usage =
        |e: &dyn std::fmt::Display| swarm_entry::fail(PROGRAM, &e.to_string(), swarm_entry::USAGE);
    let cfg = match &s.config {
        Some(path) => read_config(path),
        None => preset::by_name(preset::DEFAULT).map_err(|e| e.to_string()),
    };
    let mut cfg = match cfg {
        Ok(cfg) => cfg,
        Err(e) => return usage(&e),
    };
    if let Some(n) = s.robots
        && let Err(e) = cfg.set_robot_count(n)
    {
        return usage(&e);
    }
    if let Some(seed) = s.seed {
        cfg.seed = seed;
    }
    if let Some(steps) = s.steps {
        cfg.steps = steps;
    }
    if let Err(e) = cfg.validate() {
        return usage(&e);
    }
    let mut sim = match Simulation::with_law(&cfg, Arc::new(Boids::default())) {
        Ok(sim) => sim,
        Err(e) => return usage(&e),
    };
    // Every core, as `swarm-world run` steps: the same trajectory on any number.
    sim.set_threads(std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get));
    let start = Instant::now();
    // A robot whose law panics, or commands what is not finite, leaves the swarm and the run
    // goes on, as in a swarm of processes; its panic's message is said once, in its event.
    std::panic::set_hook(Box::new(|_| {}));
    let ran = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| sim.run_with(|_| {})));
    let _ = std::panic::take_hook();
    if let Err(panic) = ran {
        let why = swarm_common::usage::panic_text(panic.as_ref());
        let at = sim.step_index();
        return swarm_entry::fail(
            PROGRAM,
            &format!("the simulation panicked at step {at} ({why})"),
            1,
        );
    }
    for e in sim.events() {
        if e.kind == swarm_common::run::event::EventKind::Quarantined {
            swarm_common::eline!(
                "{PROGRAM}: robot {} quarantined at step {}: {}; the run goes on without it",
                e.id,
                e.tick,
                e.detail
            );
        }
    }
    let summary =
        RunSummary::from_simulation(&sim, Backend::InProcess, start.elapsed().as_secs_f64());
    let text = if s.json {
        serde_json::to_string(&summary).map_err(|e| e.to_string())
    } else {
        Ok(summary.to_text())
    };
    match text {
        Ok(t) => {
            use std::io::Write as _;
            let mut out = std::io::stdout().lock();
            match writeln!(out, "{t}").and_then(|()| out.flush()) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
                Err(e) => {
                    swarm_entry::fail(PROGRAM, &format!("cannot write to standard output: {e}"), 1)
                }
            }
        }
        Err(e) => swarm_entry::fail(PROGRAM, &e, 1),
    }
}

fn study(args: Vec<std::ffi::OsString>) -> ExitCode {
    let s: Study = match swarm_entry::parse_from(PROGRAM, args) {
        Ok(s) => s,
        Err(code) => return code,
    };
    let opts = swarm_lab::study::Options {
        seeds: s.seeds,
        steps: s.steps,
        robots: s.robots,
        center: match s.center {
            CenterArg::Peers => swarm_common::run::config::CenterMode::Peers,
            CenterArg::Dissertation => swarm_common::run::config::CenterMode::Dissertation,
        },
        start: match s.start {
            StartArg::Random => swarm_lab::study::Start::Random,
            StartArg::Preset => swarm_lab::study::Start::Preset,
        },
    };
    match swarm_lab::study::run_with_law(
        s.name,
        &opts,
        &s.out,
        &(Arc::new(Boids::default()) as Arc<dyn swarm_common::model::law::ControlLaw>),
    ) {
        Ok(said) => {
            swarm_common::eline!("{PROGRAM}: {said}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            let code = if e
                .downcast_ref::<swarm_common::usage::UsageError>()
                .is_some()
            {
                swarm_entry::USAGE
            } else {
                1
            };
            swarm_entry::fail(PROGRAM, &format!("{e:#}"), code)
        }
    }
}

/// The configuration in the file at `path`, or why not, in one line.
fn read_config(path: &std::path::Path) -> Result<Config, String> {
    let shown = path.display().to_string();
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| {
            // No more than a configuration may be: a larger file is refused, not read whole.
            let limit = swarm_common::run::config::MAX_CONFIG_BYTES as u64 + 1;
            f.take(limit).read_to_string(&mut text)
        })
        .map_err(|e| format!("{shown}: {e}"))?;
    Config::from_toml(&text, &shown).map_err(|e| e.to_string())
}
