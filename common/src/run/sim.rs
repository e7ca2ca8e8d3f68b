//! The in-process reference simulator: every robot stepped in one process, in id order, with
//! the per-robot step function the agents use.

use serde::{Deserialize, Serialize};

use crate::model::controller::norm;
use crate::model::geometry::{Position, distances_from};
use crate::model::grid::Grid;
use crate::model::id::RobotId;
use crate::model::law::ControlLaw;
use crate::model::neighbours::Seen;
use crate::model::rng::Mt19937;
use crate::model::sensing::{DelayLine, Perception};
use crate::model::state::{Behaviour, Pose, RobotState};
use crate::run::config::{Config, ConfigError, Model, RngMode};
use crate::run::digest::TrajectoryDigest;
use crate::run::metrics::{RobotSummary, StepFrame, SwarmMetrics};
use crate::run::observer::Observer;
use crate::{model::apf, run::metrics::CohesionSummary};

mod moment;
mod parallel;
mod quarantine;

use moment::{Balance, Matrix, Moment, Near, Part, Rngs, Scratch, SwarmParams, digest_poses};
use quarantine::Quarantine;

pub use parallel::ROBOTS_PER_THREAD;

/// The random streams of a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
enum Streams {
    Shared(Box<Mt19937>),
    PerRobot(Vec<Mt19937>),
}

impl Streams {
    /// Every robot's stream, for one part that steps them all.
    fn whole(&mut self) -> Rngs<'_> {
        match self {
            Self::Shared(rng) => Rngs::One(rng.as_mut()),
            Self::PerRobot(v) => Rngs::Each(v),
        }
    }

    /// The streams of each part of `ranges`: the swarm's one stream goes to the part that
    /// steps robots (there is one), each robot's to its part.
    fn cut<'a>(&'a mut self, ranges: &[std::ops::Range<usize>]) -> Vec<Rngs<'a>> {
        match self {
            Self::Shared(rng) => {
                let mut one = Some(rng.as_mut());
                ranges
                    .iter()
                    .map(|r| match r.len() {
                        0 => Rngs::Each(&mut []),
                        _ => one.take().map_or(Rngs::Each(&mut []), Rngs::One),
                    })
                    .collect()
            }
            Self::PerRobot(v) => parallel::split(v, ranges)
                .into_iter()
                .map(Rngs::Each)
                .collect(),
        }
    }
}

/// The behaviours a model reports BSRT for, in report order.
pub fn model_behaviours(model: Model) -> &'static [Behaviour] {
    match model {
        Model::Flock => &[Behaviour::Repulsion, Behaviour::Attraction, Behaviour::Free],
        Model::Pair => &[Behaviour::Convergence, Behaviour::Free],
        Model::ApfAttract => &[Behaviour::Attraction, Behaviour::Free],
        Model::ApfRepulse => &[Behaviour::Repulsion, Behaviour::Free],
    }
}

/// A running in-process simulation.
#[derive(Clone, Debug)]
pub struct Simulation {
    cfg: Config,
    /// Each robot's parameters (a heterogeneous swarm's differ), or the one set every robot
    /// steps by.
    params: SwarmParams,
    step: u64,
    robots: Vec<RobotState>,
    ideals: Vec<Pose>,
    streams: Streams,
    /// The metrics, the digest and, for a recorded run, the record's rows.
    observer: Observer,
    /// Whether the digest still lacks this step's poses: the next step takes them in on the
    /// thread that measures the flocking metrics, beside the robots' steps, rather than alone
    /// between two steps ([`Observer::poses_undigested`]).
    undigested: bool,
    /// This step's positions and headings, by robot index, and the ids they are of.
    positions: Vec<Position>,
    headings: Vec<f64>,
    ids: Vec<RobotId>,
    /// This step's poses, for a delayed perception.
    poses: Vec<Pose>,
    /// The law every robot of a flock steers by, when not the configuration's.
    law: Option<UserLaw>,
    /// `distances[i * n + j]`: from robot i to robot j at this step, each pair measured once
    /// (one thread, up to [`MATRIX_UP_TO`] robots, perfect sensing or no grid).
    distances: Vec<f64>,
    apf: Vec<ApfTrack>,
    /// Each robot's perception of its peers; empty under perfect sensing.
    perception: Vec<Perception>,
    /// The true positions of the steps a delayed perception reads (under imperfect sensing).
    delay: Option<DelayLine>,
    /// With a sensing range and no lost readings, the range a robot looks for its peers in
    /// on [`Self::grid`] instead of among every robot.
    grid_range: Option<f64>,
    grid: Grid,
    /// Most threads a step may use, and the pool of those beside the caller's.
    threads: usize,
    pool: Option<std::sync::Arc<rayon::ThreadPool>>,
    /// The robots' states after the step being taken, each part writing its own (swapped with
    /// `robots` as the step ends).
    next: Vec<RobotState>,
    /// Each part's buffers, kept to reuse the allocations.
    scratch: Vec<Scratch>,
    /// Every robot in and its pose at this step, for the metrics (the flocking track's among
    /// them, measured beside the robots' steps), which take it at the step's end.
    present: Vec<(RobotId, Pose)>,
    balance: Balance,
    /// The robots taken out because their law failed, and the swarm without them.
    quarantine: Quarantine,
}

/// A law from outside the model, shared by every robot of a run.
#[derive(Clone)]
struct UserLaw(std::sync::Arc<dyn ControlLaw>);

impl std::fmt::Debug for UserLaw {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "UserLaw({})", self.0.name())
    }
}

#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
struct ApfTrack {
    max_deviation: f64,
    sum_deviation: f64,
}

/// Most memory the in-process simulator's perception may take: the true poses of the last
/// `delay_steps + 1` steps, shared by every robot, N (d + 1) × 24 bytes (4,096 robots with a
/// delay of 99 steps take 9.4 MiB), and, when readings can be lost, every robot's last reading
/// of every peer, N² × 32 bytes (512 MiB at 4,096 robots). No distance matrix is kept: each
/// robot measures its own row, or looks on a grid.
pub const MAX_MEMORY_BYTES: u64 = 2 << 30;

/// Most robots whose distances one thread keeps in a matrix, each pair measured once (128 MiB
/// at this bound). More robots measure each robot's row where it steps: every pair twice, but
/// in passes along rows.
pub const MATRIX_UP_TO: usize = 4096;

/// Most robots whose distances several threads keep in a matrix: they share its upper half
/// out by pairs, and each robot reads the first part of its row down its column, which misses
/// the cache beyond about this many robots (2 MiB of distances). More robots, on several
/// threads, measure their own rows.
pub const SHARED_MATRIX_UP_TO: usize = 512;

/// The range robots look for their peers in on a grid, when they can: a sensing range beyond
/// which nothing is perceived, an interacting model, enough robots for the grid to cost less
/// than every pair, and no lost readings (a lost reading draws for every peer, in range or
/// not, and stands for a peer wherever it went since, so every peer must be visited).
fn grid_range(cfg: &Config) -> Option<f64> {
    let s = &cfg.sensing;
    (s.range_m > 0.0
        && s.loss == 0.0
        && cfg.model.is_interacting()
        && cfg.robots.len() >= crate::run::flocking::GRID_FROM)
        .then_some(s.range_m)
}

/// Refuses a run whose perception would take more than [`MAX_MEMORY_BYTES`].
fn check_memory(cfg: &Config) -> Result<(), ConfigError> {
    if cfg.sensing.is_ideal() {
        return Ok(());
    }
    let n = cfg.robots.len();
    let line = DelayLine::bytes(&cfg.sensing, n);
    let bytes = line.saturating_add(Perception::swarm_bytes(&cfg.sensing, n));
    if bytes <= MAX_MEMORY_BYTES {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / f64::from(1u32 << 30);
    Err(ConfigError::Memory(format!(
        "sensing.delay_steps = {} with {n} robots needs {:.1} GiB in-process ({:.1} GiB of delayed poses: robots × (delay_steps + 1) × 24 bytes); at most {} GiB: shorten the delay",
        cfg.sensing.delay_steps,
        gib(bytes),
        gib(line),
        MAX_MEMORY_BYTES >> 30,
    )))
}

/// Everything an in-process run needs to go on from a step, to the same bits as if it had never
/// stopped: every robot's state, the random streams, the metrics so far, the digest so far, the
/// APF tracks and every robot's perception memory. What can be rebuilt from the configuration
/// (the parameters, the buffers a step reuses) is not kept.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Checkpoint {
    step: u64,
    robots: Vec<RobotState>,
    ideals: Vec<Pose>,
    streams: Streams,
    /// The metrics and the digest so far (bincode writes them as the two fields they were).
    observer: Observer,
    apf: Vec<ApfTrack>,
    perception: Vec<Perception>,
    delay: Option<DelayLine>,
}

/// Largest checkpoint decoded: a forged length inside one cannot ask for more.
const MAX_CHECKPOINT_BYTES: usize = 64 << 20;

impl Checkpoint {
    /// The step it was taken at (the next one to run).
    pub fn step(&self) -> u64 {
        self.step
    }

    /// The checkpoint as bytes (bincode, through serde).
    pub fn encode(&self) -> Vec<u8> {
        crate::run::record::encode_state(self)
    }

    /// A checkpoint from bytes [`Self::encode`] made; every length inside is checked against a
    /// bound before anything is allocated.
    pub fn decode(bytes: &[u8]) -> Result<Self, String> {
        crate::run::record::decode_state::<Self, MAX_CHECKPOINT_BYTES>(bytes, "the checkpoint")
            .map(|(cp, _)| cp)
    }
}

impl Simulation {
    /// What [`Self::resume`] needs to go on from this step.
    pub fn checkpoint(&self) -> Checkpoint {
        let mut robots = self.robots.clone();
        self.quarantine.mark(&mut robots);
        Checkpoint {
            step: self.step,
            robots,
            ideals: self.ideals.clone(),
            streams: self.streams.clone(),
            observer: {
                let mut observer = self.observer.clone();
                *observer.digest_mut() = self.digest();
                observer
            },
            apf: self.apf.clone(),
            perception: self.perception.clone(),
            delay: self.delay.clone(),
        }
    }

    /// The run of `cfg` as `cp` left it: the steps after it give what the run would have given
    /// had it never stopped. `cp` must be a checkpoint of a run of `cfg`.
    pub fn resume(cfg: &Config, cp: Checkpoint) -> Result<Self, String> {
        let mut sim = Self::new(cfg).map_err(|e| e.to_string())?;
        let fits = cp.step <= cfg.steps
            && cp.robots.len() == sim.robots.len()
            && cp.ideals.len() == sim.ideals.len()
            && cp.apf.len() == sim.apf.len()
            && cp.perception.len() == sim.perception.len()
            && cp.observer.metrics().robot_count() == sim.robots.len()
            && match &cp.delay {
                Some(line) => sim.delay.is_some() && line.fits(&cfg.sensing, sim.robots.len()),
                None => sim.delay.is_none(),
            }
            && match (&cp.streams, &sim.streams) {
                (Streams::Shared(_), Streams::Shared(_)) => true,
                (Streams::PerRobot(a), Streams::PerRobot(b)) => a.len() == b.len(),
                _ => false,
            };
        if !fits {
            return Err(format!(
                "the checkpoint of step {} is not one of a run of this configuration",
                cp.step
            ));
        }
        sim.step = cp.step;
        sim.quarantine = Quarantine::of_checkpoint(&cp.robots);
        sim.robots = cp.robots;
        sim.ideals = cp.ideals;
        sim.streams = cp.streams;
        sim.observer = cp.observer;
        sim.apf = cp.apf;
        sim.perception = cp.perception;
        sim.delay = cp.delay;
        Ok(sim)
    }
    /// Validates `cfg` and places the robots at step 0.
    pub fn new(cfg: &Config) -> Result<Self, ConfigError> {
        cfg.validate()?;
        check_memory(cfg)?;
        let robots: Vec<RobotState> = cfg
            .robots
            .iter()
            .map(|p| {
                RobotState::at(Pose {
                    x: p.x,
                    y: p.y,
                    theta: p.theta,
                })
            })
            .collect();
        let streams = match cfg.rng {
            RngMode::Dissertation => Streams::Shared(Box::new(Mt19937::dissertation(cfg.seed))),
            RngMode::PerRobot => Streams::PerRobot(
                RobotId::all(robots.len())
                    .map(|id| Mt19937::per_robot(cfg.seed, id))
                    .collect(),
            ),
        };
        let mut observer = Observer::new(cfg.swarm_metrics());
        observer.poses(
            0,
            robots
                .iter()
                .enumerate()
                .map(|(i, r)| (RobotId::from_index(i), r.pose, r.command.behaviour)),
        );
        let is_apf = !cfg.model.is_interacting();
        Ok(Self {
            params: SwarmParams::new(cfg),
            step: 0,
            ideals: if is_apf {
                robots.iter().map(|r| r.pose).collect()
            } else {
                Vec::new()
            },
            apf: if is_apf {
                vec![ApfTrack::default(); robots.len()]
            } else {
                Vec::new()
            },
            perception: if cfg.sensing.is_ideal() {
                Vec::new()
            } else {
                RobotId::all(robots.len())
                    .map(|id| {
                        Perception::delayed_elsewhere(cfg.sensing, robots.len(), cfg.seed, id)
                    })
                    .collect()
            },
            delay: (!cfg.sensing.is_ideal()).then(|| DelayLine::new(&cfg.sensing)),
            positions: Vec::with_capacity(robots.len()),
            headings: Vec::with_capacity(robots.len()),
            ids: RobotId::all(robots.len()).collect(),
            poses: Vec::new(),
            law: None,
            distances: Vec::new(),
            grid_range: grid_range(cfg),
            grid: Grid::default(),
            threads: 1,
            pool: None,
            next: Vec::new(),
            scratch: Vec::new(),
            present: Vec::with_capacity(robots.len()),
            balance: Balance::default(),
            quarantine: Quarantine::default(),
            observer,
            undigested: false,
            robots,
            streams,
            cfg: cfg.clone(),
        })
    }

    /// [`Self::new`] with every robot steering by `law` instead of the configuration's
    /// `controller` (a flock only: the other models have laws of their own).
    pub fn with_law(cfg: &Config, law: std::sync::Arc<dyn ControlLaw>) -> Result<Self, String> {
        if cfg.model != Model::Flock {
            return Err(format!(
                "the law '{}' steers a flock; model '{}' has a law of its own",
                law.name(),
                cfg.model.name()
            ));
        }
        let mut sim = Self::new(cfg).map_err(|e| e.to_string())?;
        sim.law = Some(UserLaw(law));
        Ok(sim)
    }

    /// Lets a step use up to `threads` threads (at least one; [`ROBOTS_PER_THREAD`] robots
    /// each at the fewest). The trajectory, the metrics and the digest are the same on any
    /// number; only a swarm with one random stream for every robot (`rng = "dissertation"`,
    /// drawn in id order) steps its robots on one, and shares its pairs' measurement only.
    pub fn set_threads(&mut self, threads: usize) {
        // More threads than parts ever has is as many as it can use.
        let threads = parallel::threads_for(self.robots.len(), threads);
        if threads != self.threads {
            self.threads = threads;
            self.pool = parallel::pool(threads);
        }
    }

    /// Whether a robot looks for its peers on a grid of cells (a sensing range, and no lost
    /// readings) rather than among every robot.
    pub fn uses_grid(&self) -> bool {
        self.grid_range.is_some()
    }

    /// Looks for peers among every robot even where a grid would do (`false`), or on a grid
    /// where one can (`true`, the default): the same bits either way, at another cost, for a
    /// benchmark or a test to compare.
    pub fn set_grid(&mut self, on: bool) {
        self.grid_range = if on { grid_range(&self.cfg) } else { None };
    }

    /// The robots taken out so far, each as a `quarantined` event and an `evicted` one, as the
    /// world logs an agent whose law failed: a law that panics or commands what is not finite
    /// takes its own robot out of the swarm, never the run.
    pub fn events(&self) -> &[crate::run::event::Event] {
        self.quarantine.events()
    }

    /// Whether robot `id` has been taken out (see [`Self::events`]): it stays where it was,
    /// and the digest and the metrics leave it out.
    pub fn is_out(&self, id: RobotId) -> bool {
        self.quarantine.is_gone(id.index())
    }

    /// The name of the law every robot steers by, when it is not the configuration's.
    pub fn user_law_name(&self) -> Option<&str> {
        self.law.as_ref().map(|UserLaw(law)| law.name())
    }

    /// The step the robots are at.
    pub fn step_index(&self) -> u64 {
        self.step
    }

    /// Whether every configured step has run.
    pub fn is_done(&self) -> bool {
        self.step >= self.cfg.steps
    }

    /// The robots at the current step, in id order.
    pub fn robots(&self) -> &[RobotState] {
        &self.robots
    }

    /// The ideal gradient-following points of the APF models (empty otherwise).
    pub fn ideals(&self) -> &[Pose] {
        &self.ideals
    }

    /// The configuration run.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Metrics so far.
    pub fn metrics(&self) -> &SwarmMetrics {
        self.observer.metrics()
    }

    /// From now on, keeps the record's rows of each step: the robots that are in, where they
    /// stand, with the behaviour each holds ([`Self::rows`]).
    pub fn keep_rows(&mut self) {
        let quarantine = &self.quarantine;
        self.observer.keep_rows(
            self.robots
                .iter()
                .enumerate()
                .filter(|&(i, _)| !quarantine.is_gone(i))
                .map(|(i, r)| (RobotId::from_index(i), r.pose, r.command.behaviour)),
        );
    }

    /// The record's rows of this step, once [`Self::keep_rows`] asked for them.
    pub fn rows(&self) -> &[crate::run::record::RobotRecord] {
        self.observer.rows()
    }

    /// [`Self::rows`], for the recorder to own.
    pub fn take_rows(&mut self) -> Vec<crate::run::record::RobotRecord> {
        self.observer.take_rows()
    }

    /// Digest of the trajectory so far.
    pub fn digest(&self) -> TrajectoryDigest {
        let mut digest = self.observer.digest();
        if self.undigested {
            digest_poses(&mut digest, self.step, &self.robots, |i| {
                self.quarantine.is_gone(i)
            });
        }
        digest
    }

    /// Advances every robot by one step (synchronously: all decide from the poses of this step).
    pub fn advance(&mut self) {
        let k = self.step;
        let frame = self.begin_step(k);
        let interacting = self.cfg.model.is_interacting();
        let n = self.robots.len();
        let threads = parallel::threads_for(n, self.threads);
        // Once a robot is out, each robot measures its own row among those still in.
        let matrix = interacting
            && !self.quarantine.any()
            && self.grid_range.is_none()
            && n <= if threads == 1 {
                MATRIX_UP_TO
            } else {
                SHARED_MATRIX_UP_TO
            };
        if matrix {
            self.measure_pairs(threads);
        }
        let delayed = self.delay.as_mut().map(|d| d.push(&self.poses));
        let grid = match (self.grid_range, delayed) {
            (Some(range), Some(delayed)) => {
                // The range is measured between positions of the delayed step.
                // Cells of half the range, 5 × 5 of them around a robot: 6.25 r² of candidates against
                // 9 r² for cells of the range (+9% at 10,000 robots on one thread; a third of the
                // range was slower again).
                self.grid
                    .build_fine(range, 2, delayed.iter().map(Pose::position));
                Some(Near {
                    grid: &self.grid,
                    range,
                    noisy: self.cfg.sensing.noise_sd_m > 0.0,
                })
            }
            _ => None,
        };
        // A user's law may fail, and the world leaves the robot it fails out of that step's
        // flocking metrics: they are measured once every robot has stepped, not beside them.
        let mut flocking = match self.law {
            Some(_) => None,
            None => self.observer.take_flocking(),
        };
        let (metrics, digest) = self.observer.metrics_and_digest_mut();
        let quarantine = &mut self.quarantine;
        let (all, gone) = if quarantine.any() {
            let (seen, gone, slots) = quarantine.still_in(&self.positions, &self.headings);
            (seen, Some((gone, slots)))
        } else {
            (Seen::new(&self.ids, &self.positions, &self.headings), None)
        };
        let at = Moment {
            k,
            params: &self.params,
            law: self.law.as_ref().map(|UserLaw(law)| law.as_ref()),
            robots: &self.robots,
            all,
            delayed,
            grid,
            interacting,
            present: &self.present,
            distances: matrix.then_some(Matrix {
                d: &self.distances,
                full: threads == 1,
            }),
            gone,
            frame,
        };
        let digest = std::mem::take(&mut self.undigested).then_some(digest);
        let metrics = metrics.robots_mut();
        if self.next.len() != n {
            self.next.clone_from(&self.robots);
        }
        if threads == 1 {
            // One part, without the vectors that cut a step into several (at 4 robots a step
            // takes a microsecond, and each allocation shows).
            self.scratch.resize_with(1, Scratch::default);
            at.step(Part {
                range: 0..n,
                rngs: self.streams.whole(),
                perception: &mut self.perception,
                next: &mut self.next,
                metrics,
                scratch: &mut self.scratch[0],
                flocking: flocking.as_mut(),
                digest,
            });
        } else {
            // One stream for the whole swarm is drawn in id order: one part steps every robot.
            let shared = matches!(self.streams, Streams::Shared(_));
            let more_first = flocking.is_some() || digest.is_some();
            let ranges = self.balance.ranges(n, threads, more_first, shared);
            self.scratch.resize_with(ranges.len(), Scratch::default);
            let parts = Part::cut(
                &ranges,
                self.streams.cut(&ranges),
                (
                    parallel::split(&mut self.perception, &ranges),
                    parallel::split(metrics, &ranges),
                ),
                (parallel::split(&mut self.next, &ranges), &mut self.scratch),
                (flocking.as_mut(), digest),
            );
            let took = parallel::run(self.pool.as_deref(), parts, |part| at.run(part));
            self.balance.learn(&ranges, &took);
        }
        self.finish_step(k, flocking, frame);
    }

    /// This step's positions and headings, its poses for a delayed perception and the robots
    /// in with their poses, side by side for the robots' steps and their metrics to read (one
    /// pass over the robots: at 10,000 they are more than a core's cache); and the frame their
    /// metrics are recorded in as they step, about the centre of those in.
    fn begin_step(&mut self, k: u64) -> Option<StepFrame> {
        self.positions.clear();
        self.headings.clear();
        self.poses.clear();
        self.present.clear();
        let delayed = self.delay.is_some();
        for (i, r) in self.robots.iter().enumerate() {
            let pose = r.pose;
            self.positions.push(pose.position());
            self.headings.push(pose.theta);
            if delayed {
                self.poses.push(pose);
            }
            if !self.quarantine.is_gone(i) {
                self.present.push((RobotId::from_index(i), pose));
            }
        }
        self.observer
            .metrics()
            .frame(k, self.present.iter().map(|(_, p)| p.position()))
    }

    /// Ends step `k` once every robot has stepped: the robots move, and the metrics, the APF
    /// tracks and the digest take the step in.
    fn finish_step(
        &mut self,
        k: u64,
        flocking: Option<crate::run::flocking::FlockingTrack>,
        frame: Option<StepFrame>,
    ) {
        let n = self.robots.len();
        // A robot whose law failed at this step is out from now on (in id order: the parts
        // are), and, as in the world, out of this step's metrics too.
        let mut failed = false;
        for scratch in &mut self.scratch {
            for (i, why) in scratch.failed.drain(..) {
                self.quarantine.take_out(n, i, k, &why);
                failed = true;
            }
        }
        std::mem::swap(&mut self.robots, &mut self.next);
        self.recorded(frame, failed);
        // The flocking metrics were measured beside the robots' steps, if they were taken out.
        if let Some(track) = flocking {
            self.observer.put_flocking(track);
        }
        for (i, ideal) in self.ideals.iter_mut().enumerate() {
            if self.quarantine.is_gone(i) {
                continue;
            }
            *ideal = apf::step_ideal(self.params.of(i), *ideal);
            let p = self.robots[i].pose;
            let d = norm(p.x - ideal.x, p.y - ideal.y);
            let t = &mut self.apf[i];
            t.max_deviation = t.max_deviation.max(d);
            t.sum_deviation += d;
        }
        self.step = k + 1;
        self.undigested = true;
        let quarantine = &self.quarantine;
        self.observer.poses_undigested(
            self.robots
                .iter()
                .enumerate()
                .filter(|&(i, _)| !quarantine.is_gone(i))
                .map(|(i, r)| (RobotId::from_index(i), r.pose, r.command.behaviour)),
        );
    }

    /// Ends the metrics of the step of `frame`, its robots recorded as they stepped (no frame:
    /// no robot was in). If a law `failed`, the robot it failed is out of the step, which moves
    /// the centre: the others' farthest distances from it are put back and measured again from
    /// the centre of those in.
    fn recorded(&mut self, frame: Option<StepFrame>, failed: bool) {
        let metrics = self.observer.metrics_and_digest_mut().0;
        let radius = self.scratch.iter().map(|s| s.radius).fold(0.0, f64::max);
        let mut step = frame.map(|frame| (frame, radius));
        if failed && let Some((frame, _)) = step {
            let robots = metrics.robots_mut();
            for &(i, before) in self.scratch.iter().flat_map(|s| &s.reached) {
                robots[i].unreach(before);
            }
            let quarantine = &self.quarantine;
            self.present
                .retain(|(id, _)| !quarantine.is_gone(id.index()));
            let present = &self.present;
            step = frame
                .recentered(present.iter().map(|(_, p)| p.position()))
                .map(|frame| {
                    let mut radius = 0.0f64;
                    for &(id, pose) in present {
                        let d = frame.distance(pose);
                        robots[id.index()].reach(d);
                        radius = radius.max(d);
                    }
                    (frame, radius)
                });
        }
        metrics.recorded(step, &mut self.present);
    }

    /// Every pair's distance at this step, each measured once: the distance from i to j is the
    /// distance from j to i to the bit (the differences only change sign, and a square does not
    /// see the sign), so robot j reads what robot i's measurement found. One thread fills both
    /// halves; several share the upper half's rows out by their pairs, and fill only it.
    fn measure_pairs(&mut self, threads: usize) {
        let n = self.positions.len();
        self.distances.resize(n * n, 0.0);
        if threads == 1 {
            for i in 0..n {
                let row = &mut self.distances[i * n + i + 1..(i + 1) * n];
                distances_from(self.positions[i], &self.positions[i + 1..], row);
                for j in i + 1..n {
                    self.distances[j * n + i] = self.distances[i * n + j];
                }
            }
            return;
        }
        let ranges = parallel::triangle(n, threads);
        let rows = parallel::split_rows(&mut self.distances, &ranges, n);
        let positions = &self.positions;
        parallel::run(
            self.pool.as_deref(),
            ranges.into_iter().zip(rows).collect(),
            |(range, rows): (std::ops::Range<usize>, &mut [f64])| {
                for (i, row) in range.zip(rows.chunks_mut(n)) {
                    distances_from(positions[i], &positions[i + 1..], &mut row[i + 1..]);
                }
            },
        );
    }

    /// Runs to the end, calling `observe` at step 0 and after every step.
    pub fn run_with(&mut self, mut observe: impl FnMut(&Self)) {
        if self.step == 0 {
            observe(self);
        }
        while !self.is_done() {
            self.advance();
            observe(self);
        }
    }

    /// Per-robot summaries in the dissertation's conventions.
    pub fn robot_summaries(&self) -> Vec<RobotSummary> {
        let names = model_behaviours(self.cfg.model);
        RobotId::all(self.robots.len())
            .map(|id| {
                self.observer
                    .metrics()
                    .robot_summary(id, names, self.cfg.model.is_interacting())
            })
            .collect()
    }

    /// Cohesion summary (interacting models only).
    pub fn cohesion_summary(&self) -> Option<CohesionSummary> {
        self.cfg
            .model
            .is_interacting()
            .then(|| self.observer.metrics().cohesion_summary())
    }

    /// Article 2's comparison of ideal and actual paths, per start (APF models only).
    pub fn apf_summary(&self) -> Vec<ApfStart> {
        self.apf
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let start = &self.cfg.robots[i];
                let actual = self.robots[i].pose;
                let ideal = self.ideals[i];
                ApfStart {
                    id: RobotId::from_index(i),
                    start: [start.x, start.y],
                    ideal_end: [ideal.x, ideal.y],
                    actual_end: [actual.x, actual.y, actual.theta],
                    max_deviation: t.max_deviation,
                    mean_deviation: t.sum_deviation / self.step.max(1) as f64,
                    final_deviation: norm(actual.x - ideal.x, actual.y - ideal.y),
                    ideal_end_distance_to_goal: norm(ideal.x, ideal.y),
                    actual_end_distance_to_goal: norm(actual.x, actual.y),
                }
            })
            .collect()
    }
}

/// One start of an Article 2 experiment: where the ideal and actual paths end and how far apart
/// they ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ApfStart {
    /// Start index, from 1.
    pub id: RobotId,
    /// Start position, metres.
    pub start: [f64; 2],
    /// Final position of the ideal point, metres.
    pub ideal_end: [f64; 2],
    /// Final pose of the actual robot (x, y metres; θ radians).
    pub actual_end: [f64; 3],
    /// Largest distance between ideal and actual at the same step, metres.
    pub max_deviation: f64,
    /// Mean of that distance over the steps, metres.
    pub mean_deviation: f64,
    /// That distance at the end, metres.
    pub final_deviation: f64,
    /// Ideal point's final distance to the goal (origin), metres.
    pub ideal_end_distance_to_goal: f64,
    /// Actual robot's final distance to the goal, metres.
    pub actual_end_distance_to_goal: f64,
}
