//! Command-line interface of `swarm-world` (clap derive). Raw flags are turned into a checked
//! [`swarm_common::run::config::Config`] by [`RunArgs::to_config`].

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use swarm_common::model::law::Law;
use swarm_common::run::config::{CenterMode, RngMode};
use swarm_ipc::wire::Topology;
use swarm_ipc::wire::service_names::SwarmName;

const AFTER_HELP: &str = "Exit codes: 0 success, 1 runtime failure, 2 bad usage or bad input.";

/// The swarm's world: runs the dissertation's swarms and experiments.
#[derive(Debug, Parser)]
#[command(
    name = "swarm-world",
    version,
    about,
    long_about = None,
    after_help = AFTER_HELP,
    arg_required_else_help = true
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// The shared-memory domain to live in (default: the host's single domain). Processes of
    /// different domains never see each other's shared memory.
    #[arg(long, global = true, value_name = "NAME", env = "SWARM_DOMAIN")]
    pub domain: Option<String>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one swarm and print its summary.
    Run(RunArgs),
    /// The lab's commands: experiments, exports, reports, sweeps and studies.
    #[command(flatten)]
    Lab(LabCommand),
    /// List the presets.
    Presets,
    /// Compare two records: print "identical", or the first step, robot and field where their
    /// trajectories differ (exit code 1).
    Diff {
        /// The first record (A).
        #[arg(value_name = "A")]
        a: PathBuf,
        /// The second record (B).
        #[arg(value_name = "B")]
        b: PathBuf,
    },
    /// Play a record into a swarm's services as if it were live, for `swarm-monitor --swarm NAME`.
    Replay {
        /// The record.
        #[arg(value_name = "RECORD")]
        record: PathBuf,
        /// Swarm name to play it on.
        #[arg(
            long,
            value_name = "NAME",
            default_value = "replay",
            env = "SWARM_NAME"
        )]
        swarm: SwarmName,
        /// Steps per second (100 = real time at T = 0.01 s); the monitor's +/- change it.
        #[arg(
            long,
            value_name = "HZ",
            default_value_t = 100.0,
            allow_negative_numbers = true
        )]
        rate: f64,
        /// Start paused, so a monitor can attach first; its p starts the playback.
        #[arg(long)]
        paused: bool,
    },
    /// Remove what crashed processes of a swarm left in shared memory and list what remains
    /// (exit code 1 if anything of the swarm is still there).
    Clean {
        /// Swarm name.
        #[arg(
            long,
            value_name = "NAME",
            env = "SWARM_NAME",
            required_unless_present = "all",
            conflicts_with = "all"
        )]
        swarm: Option<SwarmName>,
        /// Every swarm of this user in this domain that holds anything in shared memory.
        #[arg(long)]
        all: bool,
        /// Only list, remove nothing.
        #[arg(long)]
        dry_run: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

/// The studies (`swarm_lab::study::Study`), named as the command line takes them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StudyName {
    /// BSRT and collisions against sensing delay and noise.
    Sensing,
    /// Half the swarm with another `r_att`.
    Heterogeneity,
    /// The largest speed without and with `v_max`.
    Speed,
    /// The largest speed near an obstacle under Article 2's `f3` (apf-repulse), without and
    /// with `v_max`, at 4 and 16 robots.
    F3,
    /// BSRT and separations against the largest accelerations (`a_max`, `alpha_max`).
    Dynamics,
    /// BSRT and separations against lost readings, independent or in bursts.
    Loss,
    /// BSRT and separations against the sensing range.
    Range,
    /// BSRT, switches and separations against gains and radii scheduled by behaviour.
    Schedule,
    /// Lee's, the linear and the additive law on Table 4.1's simulations.
    Laws,
}

/// The lab's commands, dispatched by `lab::dispatch` (refused by a world built without the lab).
#[derive(Debug, Subcommand)]
pub enum LabCommand {
    /// Reproduce one of the dissertation's tables over several seeds.
    Experiment(ExperimentArgs),
    /// Export a run record (`run --record FILE`) as CSV and/or MCAP.
    #[command(group = clap::ArgGroup::new("out").required(true).multiple(true))]
    Export {
        /// The record.
        #[arg(value_name = "RECORD")]
        record: PathBuf,
        /// CSV file to write: one row per robot per step (`step,id,x,y,theta,state,behaviour`;
        /// doubles round-trip, so it gives the run's digest).
        #[arg(long, value_name = "FILE", group = "out")]
        csv: Option<PathBuf>,
        /// MCAP file to write (Foxglove, Rerun): a channel per robot and one for events.
        #[arg(long, value_name = "FILE", group = "out")]
        mcap: Option<PathBuf>,
    },
    /// Write a Markdown report with the dissertation's tables and PNG figures for a record.
    Report {
        /// The record.
        #[arg(value_name = "RECORD")]
        record: PathBuf,
        /// Directory to write `report.md` and the figures into.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Run a grid of parameters × seeds in parallel; write one CSV row per run and a heat map of
    /// free-action BSRT with the free region's feasibility.
    Sweep {
        /// Preset the grid starts from (a flock preset).
        #[arg(long, default_value = "flock-2d", value_name = "NAME")]
        preset: String,
        /// A swept parameter: NAME=FROM:TO:COUNT or NAME=V1,V2,… (repeat for more axes).
        #[arg(long, value_name = "NAME=SPEC", required = true)]
        param: Vec<String>,
        /// Seeds 1..=S per grid point.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=10_000))]
        seeds: u64,
        /// Steps per run (default: the preset's).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        steps: Option<u64>,
        /// Directory for `sweep.csv` and `free_bsrt.png`.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Ask the dissertation's open questions (§5.1): run one study over seeds and write its CSV,
    /// Markdown table and figure.
    Study {
        /// Which study.
        #[arg(value_name = "NAME", value_enum)]
        name: StudyName,
        /// Seeds 1..=S per case (30 by default: enough for a t interval; the dissertation
        /// averaged 10 runs).
        #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u64).range(1..=1_000))]
        seeds: u64,
        /// Steps per run (default: the simulation's own, 6000).
        #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
        steps: Option<u64>,
        /// Robots per run (default: the simulation's four; f3: 4 and 16); a random start
        /// scales its disc with √N.
        #[arg(long, value_name = "N")]
        robots: Option<usize>,
        /// The subswarm centre of every run (default: the equations' mean of the peers; the
        /// original code's self-including centre is `dissertation`).
        #[arg(long, value_enum, default_value_t = CenterArg::Peers)]
        center: CenterArg,
        /// Where the robots start: a random start per seed, the same for every case (robots
        /// uniform in a disc, no two within `r_rep`), or the preset's.
        #[arg(long, value_enum, default_value_t = StartArg::Random)]
        start: StartArg,
        /// Where the runs run (processes: each run a swarm of agent processes, one at a time).
        #[arg(long, value_enum, default_value_t = Backend::InProcess)]
        backend: Backend,
        /// Directory for NAME.csv, NAME.md and NAME.png.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// `study --start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// A random start per seed.
    Random,
    /// The preset's start.
    Preset,
}

/// `--rng`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RngArg {
    /// One MT19937 stream shared by all robots, as the original code (in-process only).
    Dissertation,
    /// One stream per robot derived from (seed, id): the default.
    PerRobot,
}

impl From<RngArg> for RngMode {
    fn from(a: RngArg) -> Self {
        match a {
            RngArg::Dissertation => Self::Dissertation,
            RngArg::PerRobot => Self::PerRobot,
        }
    }
}

/// `--controller`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Lee's tracking controller to the switched potential's targets (the dissertation's).
    Lee,
    /// A linear law in the polar error, gains scheduled by behaviour (`[linear]`).
    Linear,
    /// The additive social potential: every peer's component summed.
    Additive,
    /// The additive potential on the subswarms' means: Lee's law without eq 4.13's priority.
    AdditiveMean,
}

impl From<ControllerArg> for Law {
    fn from(a: ControllerArg) -> Self {
        match a {
            ControllerArg::Lee => Self::Lee,
            ControllerArg::Linear => Self::Linear,
            ControllerArg::Additive => Self::Additive,
            ControllerArg::AdditiveMean => Self::AdditiveMean,
        }
    }
}

/// `--center`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CenterArg {
    /// As code C.1: sums start at the robot itself (reproduces Table 4.1): the default.
    Dissertation,
    /// As equations 4.18/4.23: the mean of the peers.
    Peers,
}

impl From<CenterArg> for CenterMode {
    fn from(a: CenterArg) -> Self {
        match a {
            CenterArg::Dissertation => Self::Dissertation,
            CenterArg::Peers => Self::Peers,
        }
    }
}

/// `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// Every robot stepped in this process (the reference simulator).
    InProcess,
    /// One `swarm-agent` OS process per robot, in lockstep over shared memory.
    Processes,
}

impl Backend {
    /// The name printed in summaries and written in records.
    pub fn name(self) -> &'static str {
        swarm_common::run::summary::Backend::from(self).name()
    }
}

impl From<Backend> for swarm_common::run::summary::Backend {
    fn from(b: Backend) -> Self {
        match b {
            Backend::InProcess => Self::InProcess,
            Backend::Processes => Self::Processes,
        }
    }
}

/// `--topology`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TopologyArg {
    /// Every agent reads every peer's publisher (O(N²) connections).
    Mesh,
    /// The world republishes one snapshot of all poses with each tick.
    Relay,
}

impl From<TopologyArg> for Topology {
    fn from(t: TopologyArg) -> Self {
        match t {
            TopologyArg::Mesh => Self::Mesh,
            TopologyArg::Relay => Self::Relay,
        }
    }
}

/// Flags of `run` (CLI switches are naturally many bools).
#[allow(clippy::struct_excessive_bools)]
#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Preset to start from (see `swarm-world presets`); default `demo`.
    #[arg(long, value_name = "NAME", conflicts_with = "config")]
    pub preset: Option<String>,
    /// TOML file with any parameter and the initial poses (keys as `--print-config` writes).
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Number of robots; a flock of another size than the preset's starts on a sunflower (Vogel's
    /// spiral) whose nearest neighbours are about (`r_rep` + `r_att`) / 2 apart, in the free band.
    #[arg(long, value_name = "N")]
    pub robots: Option<usize>,
    /// Seed of the free-action random numbers.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Simulated duration, seconds (steps = tmax / dt).
    #[arg(
        long,
        value_name = "SECONDS",
        conflicts_with = "steps",
        allow_negative_numbers = true
    )]
    pub tmax: Option<f64>,
    /// Number of steps.
    #[arg(long, value_name = "K")]
    pub steps: Option<u64>,
    /// Where the robots run.
    #[arg(long, value_enum, default_value_t = Backend::InProcess)]
    pub backend: Backend,
    /// In-process: step the robots on up to N threads (default: one per core). Any N gives
    /// the same trajectory, to the bit.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=1024))]
    pub threads: Option<u16>,
    /// With `--backend processes`: start the agents from the world (else agents started by a
    /// script join by `--swarm NAME --id I`).
    #[arg(long)]
    pub spawn_agents: bool,
    /// With `--spawn-agents`: start PATH for every robot instead of the `swarm-agent` beside
    /// this executable (a robot of your own, or the agent under a wrapper). It is given
    /// `--swarm NAME --id I` (and `--domain D`), and `SWARM_AGENT_WAIT_S` in its environment.
    #[arg(long, value_name = "PATH", requires = "spawn_agents")]
    pub agent_exe: Option<PathBuf>,
    /// Swarm name (processes backend): its services live under `swarm/<NAME>/`.
    #[arg(long, value_name = "NAME", default_value = "swarm", env = "SWARM_NAME")]
    pub swarm: SwarmName,
    /// How agents read their peers' poses (processes backend). The relay is the default: it
    /// was faster than the mesh at every size measured (`scripts/bench.sh lockstep`: 4 to
    /// 1,024 robots) and needs N connections instead of N².
    #[arg(long, value_enum, default_value_t = TopologyArg::Relay)]
    pub topology: TopologyArg,
    /// How long a robot may stay silent in a tick before the world looks at it (processes
    /// backend). It is evicted as hung only on evidence: stopped (SIGSTOP) at that look, or
    /// asleep using no CPU until the next look; a robot that is working is waited for up to 40
    /// deadlines (at least 10 s). The look moves out to 8x the median tick on a slow machine,
    /// and the first three ticks get at least 20 s while connections form.
    #[arg(long, value_name = "MS", default_value_t = 250, value_parser = clap::value_parser!(u64).range(1..=3_600_000))]
    pub tick_deadline_ms: u64,
    /// How long the world waits with no agent joining before it gives up (processes backend),
    /// seconds: the wait starts again with every robot that joins, and the agents it starts
    /// itself wait as long for it.
    #[arg(long, value_name = "SECONDS", default_value_t = 60, value_parser = clap::value_parser!(u64).range(1..=86_400))]
    pub join_timeout: u64,
    /// Run until stopped (SIGINT/SIGTERM) instead of for the preset's steps (processes backend).
    #[arg(long, conflicts_with_all = ["steps", "tmax"])]
    pub live: bool,
    /// Print a status line to stderr once a second.
    #[arg(long)]
    pub progress: bool,
    /// Random streams.
    #[arg(long, value_enum)]
    pub rng: Option<RngArg>,
    /// Subswarm centre convention.
    #[arg(long, value_enum)]
    pub center: Option<CenterArg>,
    /// The control law of every robot (flock model; a robot's own `controller` in the
    /// configuration still wins).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Pace steps to wall time, steps per second (100 = real time at T = 0.01 s).
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub rate: Option<f64>,
    /// Write every robot's state at every step, the configuration and every event to FILE
    /// (flushed every 100 steps, so a crash loses at most that many).
    #[arg(long, value_name = "FILE")]
    pub record: Option<PathBuf>,
    /// Write a Markdown report with the dissertation's tables and PNG figures into DIR when
    /// the run ends (the run is recorded to DIR/run.rec unless --record names a file).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print one JSON object with the summary when the run ends.
    #[arg(long)]
    pub json: bool,
    /// Print the effective configuration as TOML and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Write a checkpoint into the record every K steps (0: none; default 100, the record's
    /// flush period, so a crash leaves a record that resumes from where it ends): all a run
    /// needs to go on from that step, to the same bits. In a processes run each agent sends its
    /// robot's state at those steps, and its agents wait for a world that resumes the run
    /// (for `SWARM_AGENT_WAIT_S`) when theirs dies.
    #[arg(long, value_name = "K")]
    pub checkpoint_every: Option<u64>,
    /// Go on with the run recorded in RECORD from its last checkpoint, on the backend that
    /// recorded it (give --backend processes for a processes run): the summary and its digest
    /// are the whole run's; with --record, the steps from the checkpoint on are recorded to a
    /// new file. A processes run's agents that wait for it join it; with --spawn-agents the
    /// others are started.
    #[arg(long, value_name = "RECORD", conflicts_with_all = [
        "preset", "config", "robots", "seed", "tmax", "steps", "rng", "center", "controller",
        "live", "print_config",
    ])]
    pub resume: Option<PathBuf>,
}

/// Which table `experiment` reproduces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Table {
    /// Table 2.2: robot 1's convergence / free-action BSRT for simulations 1a–1e.
    #[value(name = "table-2-2")]
    Table2_2,
    /// Tables 4.1 and 4.2: robot 1's BSRT and separations for simulations 2a–2d.
    #[value(name = "table-4-1")]
    Table4_1,
}

/// Flags of `experiment`.
#[derive(Debug, Clone, Args)]
pub struct ExperimentArgs {
    /// The table.
    #[arg(value_enum)]
    pub table: Table,
    /// Runs per simulation (the dissertation averaged 10).
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub runs: u64,
    /// Seed of the first run; run i uses seed0 + i.
    #[arg(long, default_value_t = 1)]
    pub seed0: u64,
    /// Random streams.
    #[arg(long, value_enum, default_value_t = RngArg::PerRobot)]
    pub rng: RngArg,
    /// Subswarm centre convention.
    #[arg(long, value_enum, default_value_t = CenterArg::Dissertation)]
    pub center: CenterArg,
    /// The control law of every robot (table 4-1 only: the pair model has Lee's).
    #[arg(long, value_enum, default_value_t = ControllerArg::Lee)]
    pub controller: ControllerArg,
    /// Where the robots run.
    #[arg(long, value_enum, default_value_t = Backend::InProcess)]
    pub backend: Backend,
    /// Also write DIR/experiment.md (the table in Markdown) and DIR/experiment.png (robot 1's
    /// mean BSRT beside the published values).
    #[arg(long, value_name = "DIR")]
    pub report: Option<std::path::PathBuf>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}
