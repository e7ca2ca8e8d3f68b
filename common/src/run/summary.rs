//! The run summary every backend prints (`--json` and the human table): the contract's fields
//! (README, "The summary"), plus cohesion and Article 2's per-start comparison.

use std::fmt::Write as _;

use serde::Serialize;

use crate::model::id::RobotId;
use crate::run::config::Config;
use crate::run::digest::TrajectoryDigest;
use crate::run::event::Event;
use crate::run::metrics::{CohesionSummary, RobotSummary, SwarmMetrics};
use crate::run::sim::{ApfStart, Simulation, model_behaviours};

/// Where a run ran: one process stepping every robot, or one process per robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// The reference simulator, every robot in one process.
    InProcess,
    /// A world and one agent process per robot.
    Processes,
    /// Read back from a record (`report`), whichever backend wrote it.
    Record,
}

impl Backend {
    /// Its name, as the command line, the summary and records spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::InProcess => "in-process",
            Self::Processes => "processes",
            Self::Record => "record",
        }
    }

    /// The backend a record names as the one that wrote it: `in-process` or `processes`.
    pub fn of_record(name: &str) -> Option<Self> {
        [Self::InProcess, Self::Processes]
            .into_iter()
            .find(|b| b.name() == name)
    }
}

/// The summary of one run.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// Preset name (or `custom`).
    pub preset: String,
    /// The model.
    pub model: crate::run::config::Model,
    /// Number of robots.
    pub robots: usize,
    /// Steps run.
    pub steps: u64,
    /// Simulated time, seconds.
    pub tmax_s: f64,
    /// Seed.
    pub seed: u64,
    /// Where the run ran.
    pub backend: Backend,
    /// RNG mode.
    pub rng: crate::run::config::RngMode,
    /// Centre mode.
    pub center: crate::run::config::CenterMode,
    /// FNV-1a trajectory digest, 16 hex digits.
    pub trajectory_digest: String,
    /// Wall time of the simulation, seconds.
    pub wall_seconds: f64,
    /// Steps per wall second.
    pub steps_per_second: f64,
    /// The law every robot steered by, by name (a built-in one, or a user's program's), or
    /// `mixed`; each robot's is in `per_robot`.
    pub controller: String,
    /// What the robots perceived of their peers, when not everything at once.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensing: Option<crate::model::sensing::Sensing>,
    /// Per-robot metrics.
    pub per_robot: Vec<RobotSummary>,
    /// Cohesion against `r_conv` (interacting models).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cohesion: Option<CohesionSummary>,
    /// Flocking metrics (interacting models): `order_parameter_mean`, `collisions`,
    /// `min_separation`, `components_max` and their companions, at the top level.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub flocking: Option<crate::run::flocking::FlockingSummary>,
    /// Article 2: ideal versus actual, per start.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub apf: Vec<ApfStart>,
    /// Robot events (faults, joins).
    pub events: Vec<Event>,
    /// Poses the world ignored because they came from a publisher not bound to their robot
    /// (processes backend; 0 in-process).
    pub ignored_poses: u64,
    /// `done` signals the world did not believe because they came before their robot's pose (a
    /// `done` names only a robot id, so anyone may send one; processes backend; 0 in-process).
    pub ignored_signals: u64,
    /// What a multi-process run cost the machine (processes backend only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub resources: Option<Resources>,
    /// Why the run ended before its last step, when it ended so on its own (every robot gone
    /// for good); the program then exits 1 after the summary.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ended_early: Option<String>,
}

/// What a multi-process run cost the machine, measured by the world.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Resources {
    /// From the world's start to the first tick (every agent joined), seconds.
    pub startup_seconds: f64,
    /// The world's CPU time per tick over the ticks, milliseconds.
    pub world_cpu_ms_per_tick: f64,
    /// How often the world's tick thread went to sleep and was woken, per tick (voluntary
    /// context switches): about one when only a tick's last answer wakes it.
    pub world_wakeups_per_tick: f64,
    /// One agent's CPU time per tick over the ticks, mean over the agents, milliseconds.
    pub agent_cpu_ms_per_tick: f64,
    /// Resident memory of one agent at the end, mean, KiB.
    pub agent_rss_kib: f64,
    /// Open file descriptors of one agent at the end, mean.
    pub agent_fds: f64,
    /// Files in `/dev/shm` at the end (every swarm on the host).
    pub shm_files: usize,
}

impl RunSummary {
    /// The summary of a finished in-process simulation.
    pub fn from_simulation(sim: &Simulation, backend: Backend, wall_seconds: f64) -> Self {
        let mut s = Self::from_metrics(
            sim.config(),
            sim.step_index(),
            sim.digest(),
            sim.metrics(),
            backend,
            wall_seconds,
        );
        s.apf = sim.apf_summary();
        s.events = sim.events().to_vec();
        if let Some(name) = sim.user_law_name() {
            s.set_laws(|_| name.to_owned());
        }
        s
    }

    /// The summary of a run of `steps` steps with these metrics and digest.
    pub fn from_metrics(
        cfg: &Config,
        steps: u64,
        digest: TrajectoryDigest,
        metrics: &SwarmMetrics,
        backend: Backend,
        wall_seconds: f64,
    ) -> Self {
        let names = model_behaviours(cfg.model);
        let interacting = cfg.model.is_interacting();
        // Once, not per robot: at 10,000 robots the per-robot question was 10^8 looks.
        let heterogeneous = cfg.is_heterogeneous();
        let mut s = Self {
            preset: cfg.preset.clone(),
            model: cfg.model,
            robots: cfg.robots.len(),
            steps,
            tmax_s: steps as f64 * cfg.dt_s,
            seed: cfg.seed,
            backend,
            rng: cfg.rng,
            center: cfg.center,
            trajectory_digest: digest.hex(),
            wall_seconds,
            steps_per_second: if wall_seconds > 0.0 {
                steps as f64 / wall_seconds
            } else {
                0.0
            },
            controller: cfg.controller.name().to_owned(),
            sensing: (!cfg.sensing.is_ideal()).then_some(cfg.sensing),
            per_robot: RobotId::all(cfg.robots.len())
                .map(|id| {
                    let mut r = metrics.robot_summary(id, names, interacting);
                    r.params = heterogeneous
                        .then(|| crate::run::metrics::RobotParams::from(&cfg.params_of(id)));
                    r
                })
                .collect(),
            cohesion: interacting.then(|| metrics.cohesion_summary()),
            flocking: metrics.flocking_summary(),
            apf: Vec::new(),
            events: Vec::new(),
            resources: None,
            ignored_poses: 0,
            ignored_signals: 0,
            ended_early: None,
        };
        s.set_laws(|id| cfg.params_of(id).law.name().to_owned());
        s
    }

    /// Names each robot's law (`law_of`), and the swarm's: the one every robot steered by, or
    /// `mixed`.
    pub fn set_laws(&mut self, law_of: impl Fn(RobotId) -> String) {
        for r in &mut self.per_robot {
            r.controller = law_of(r.id);
        }
        let mut names = self.per_robot.iter().map(|r| r.controller.as_str());
        if let Some(first) = names.next() {
            self.controller = if names.all(|n| n == first) {
                first.to_owned()
            } else {
                "mixed".to_owned()
            };
        }
    }

    /// A human-readable report.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} ({}), {} robots, {} steps ({:.2} s simulated), seed {}, rng {}, center {}, controller {}, backend {}",
            self.preset,
            self.model.name(),
            self.robots,
            self.steps,
            self.tmax_s,
            self.seed,
            self.rng.name(),
            self.center.name(),
            self.controller,
            self.backend.name()
        );
        let _ = writeln!(s, "trajectory digest {}", self.trajectory_digest);
        let _ = writeln!(
            s,
            "{:.3} s wall, {:.0} steps/s",
            self.wall_seconds, self.steps_per_second
        );
        let _ = writeln!(s);
        let f = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.4}"));
        let p = |v: Option<f64>| v.map_or_else(|| "-".to_owned(), |x| format!("{x:.2}"));
        let _ = writeln!(
            s,
            "{:>5}  {:>8} {:>8} {:>8} {:>8}  {:>9} {:>9} {:>9} {:>9}  {:>8}",
            "robot",
            "rep %",
            "att %",
            "conv %",
            "free %",
            "r_min",
            "post_min",
            "post_max",
            "r_max",
            "switches"
        );
        for r in &self.per_robot {
            let b = &r.bsrt_percent;
            let _ = writeln!(
                s,
                "{:>5}  {:>8} {:>8} {:>8} {:>8}  {:>9} {:>9} {:>9} {:>9}  {:>8}",
                r.id,
                p(b.repulsion),
                p(b.attraction),
                p(b.convergence),
                p(b.free),
                f(r.r_min),
                f(r.r_min_post),
                f(r.r_max_post),
                f(r.r_max),
                r.switches
            );
        }
        self.flocking_and_parameter_lines(&mut s);
        let out: Vec<String> = self
            .events
            .iter()
            .filter(|e| e.kind == crate::run::event::EventKind::Evicted)
            .map(|e| e.id.to_string())
            .collect();
        if !out.is_empty() {
            let _ = writeln!(
                s,
                "(robots {} left the roster during the run: their rows cover only the steps they took part in)",
                out.join(", ")
            );
        }
        if let Some(c) = &self.cohesion {
            let _ = writeln!(
                s,
                "\nswarm radius: max {:.3}, mean {:.3}, final {:.3} against r_conv {:.3} (within {:.1}% of steps)",
                c.max_radius,
                c.mean_radius,
                c.final_radius,
                c.r_conv,
                100.0 * c.fraction_within_r_conv
            );
        }
        self.apf_table(&mut s);
        s
    }

    /// The text summary's flocking line and, in a heterogeneous swarm, each robot's parameters.
    fn flocking_and_parameter_lines(&self, s: &mut String) {
        if let Some(p) = &self.sensing {
            let range = if p.range_m > 0.0 {
                format!("{} m", p.range_m)
            } else {
                "unlimited".to_owned()
            };
            let _ = writeln!(
                s,
                "sensing: range {range}, noise sd {} m per axis, delay {} steps, loss {} %",
                p.noise_sd_m,
                p.delay_steps,
                100.0 * p.loss
            );
        }
        if let Some(f) = &self.flocking {
            let _ = writeln!(
                s,
                "flocking: order parameter mean {} (min {}), polarisation {:.3}, {} collisions (radius {} m), min separation {}, components max {} (mean {:.2}, link {} m), largest cluster {:.0}% at least, algebraic connectivity mean {} (min {})",
                three(f.order_parameter_mean),
                three(f.order_parameter_min),
                f.polarisation_mean,
                f.collisions,
                f.robot_radius_m,
                f.min_separation
                    .map_or_else(|| "-".to_owned(), |m| format!("{m:.3} m")),
                f.components_max,
                f.components_mean,
                f.link_radius_m,
                100.0 * f.largest_cluster_fraction_min,
                three(f.algebraic_connectivity_mean),
                three(f.algebraic_connectivity_min)
            );
        }
        if self.per_robot.iter().any(|r| r.params.is_some()) {
            let _ = writeln!(
                s,
                "{:>5}  {:>8} {:>8} {:>8} {:>9} {:>8} {:>8}  {:<10} (a heterogeneous swarm: each robot's own parameters)",
                "robot", "K1", "K2", "K3", "K_random", "r_rep", "r_att", "controller"
            );
            for r in &self.per_robot {
                if let Some(p) = r.params {
                    let _ = writeln!(
                        s,
                        "{:>5}  {:>8} {:>8} {:>8} {:>9} {:>8} {:>8}  {:<10}",
                        r.id,
                        p.gains.k1,
                        p.gains.k2,
                        p.gains.k3,
                        p.gains.k_random,
                        p.gains.r_rep,
                        p.gains.r_att,
                        p.controller
                    );
                }
            }
        }
    }

    /// Article 2's per-start comparison, for the APF models.
    fn apf_table(&self, s: &mut String) {
        if self.apf.is_empty() {
            return;
        }
        let _ = writeln!(
            *s,
            "\n{:>5}  {:>21}  {:>21}  {:>21}  {:>12} {:>12}",
            "start", "from", "ideal end", "actual end", "max dev", "final dev"
        );
        for a in &self.apf {
            let _ = writeln!(
                *s,
                "{:>5}  {:>10.4},{:>10.4}  {:>10.4},{:>10.4}  {:>10.4},{:>10.4}  {:>12.6} {:>12.6}",
                a.id,
                a.start[0],
                a.start[1],
                a.ideal_end[0],
                a.ideal_end[1],
                a.actual_end[0],
                a.actual_end[1],
                a.max_deviation,
                a.final_deviation
            );
        }
    }
}

/// `v` to three decimals, or `-` when there is none.
fn three(v: Option<f64>) -> String {
    v.map_or_else(|| "-".to_owned(), |v| format!("{v:.3}"))
}
