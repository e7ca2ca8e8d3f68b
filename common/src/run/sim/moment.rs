//! One step of the in-process simulator, shared among threads: what every robot's step reads
//! (the swarm as the step before left it), and the parts the robots are cut into, one of
//! which also measures the flocking metrics of the step's poses meanwhile.

use std::ops::Range;
use std::time::{Duration, Instant};

use crate::model::geometry::{distance, distances_from, within};
use crate::model::grid::Grid;
use crate::model::id::RobotId;
use crate::model::law::ControlLaw;
use crate::model::neighbours::{Gathered, Peers, Seen};
use crate::model::params::ModelParams;
use crate::model::rng::Mt19937;
use crate::model::sensing::Perception;
use crate::model::state::{Pose, RobotState};
use crate::model::step::{StepOutcome, step_checked};
use crate::run::config::Config;
use crate::run::digest::TrajectoryDigest;
use crate::run::flocking::FlockingTrack;
use crate::run::metrics::{Observation, RobotMetrics, StepFrame};

/// What every robot's step at one moment reads: the swarm as the step before left it.
pub(super) struct Moment<'a> {
    pub k: u64,
    pub params: &'a SwarmParams,
    /// The law every robot steers by, when not its configuration's.
    pub law: Option<&'a dyn ControlLaw>,
    pub robots: &'a [RobotState],
    /// Every robot's id, position and heading, in id order.
    pub all: Seen<'a>,
    /// The poses a delayed perception reads (imperfect sensing).
    pub delayed: Option<&'a [Pose]>,
    /// The robots of `delayed` by cell, when a range lets a robot look only near itself.
    pub grid: Option<Near<'a>>,
    pub interacting: bool,
    /// Every robot in and its pose at this step, for the flocking metrics.
    pub present: &'a [(RobotId, Pose)],
    /// Every pair's distance, `[i * n + j]`, when they were measured before the step.
    pub distances: Option<Matrix<'a>>,
    /// What a robot's metrics of this step are recorded with (`None`: no robot is in).
    pub frame: Option<StepFrame>,
    /// The robots taken out (by index), once any is: `all` then holds the others only, and
    /// `slots[i]` is robot i's place in it.
    pub gone: Option<(&'a [bool], &'a [usize])>,
}

/// The parameters of a swarm's robots.
#[derive(Clone, Debug)]
pub(super) struct SwarmParams {
    /// Robot i's, or one set for all of them: 504 bytes a robot read at every step stream
    /// 5 MB through the cache at 10,000 robots, where one set stays in it (9% of a step).
    each: Vec<ModelParams>,
}

impl SwarmParams {
    /// Every robot's of `cfg`: one set when no robot's entry gives gains or a law of its
    /// own, as they are then the same by construction (equal values of their own could still
    /// differ in a zero's sign).
    pub fn new(cfg: &Config) -> Self {
        let uniform = cfg
            .robots
            .iter()
            .all(|r| r.own.is_empty() && r.controller.is_none());
        let each = if uniform {
            vec![cfg.params_of(RobotId::FIRST)]
        } else {
            RobotId::all(cfg.robots.len())
                .map(|id| cfg.params_of(id))
                .collect()
        };
        Self { each }
    }

    /// Robot i's.
    #[inline]
    pub fn of(&self, i: usize) -> &ModelParams {
        if let [one] = self.each.as_slice() {
            one
        } else {
            &self.each[i]
        }
    }
}

/// Where a robot looks for its peers when a range lets it look only near itself.
#[derive(Clone, Copy)]
pub(super) struct Near<'a> {
    /// The robots of the delayed step by cell.
    pub grid: &'a Grid,
    /// The swarm's sensing range, metres.
    pub range: f64,
    /// Whether a perceived position is noisy. Else what is in range is perceived as it is,
    /// and a robot's perception is not visited at all: perceptions lie 2.5 KB apart (each
    /// holds a Mersenne Twister), and reading one was a cache miss a robot and step, 7% of a
    /// 10,000-robot step.
    pub noisy: bool,
}

/// The distances of every pair, measured once each, `[i * n + j]`.
#[derive(Clone, Copy)]
pub(super) struct Matrix<'a> {
    pub d: &'a [f64],
    /// Whether both halves are filled; else only `i < j` is, and a robot reads its row's
    /// first part down its column.
    pub full: bool,
}

/// One thread's buffers, kept from step to step to reuse the allocations.
#[derive(Clone, Debug, Default)]
pub(super) struct Scratch {
    /// The distances to what a robot perceives.
    distances: Vec<f64>,
    /// A robot's distances to every robot, or to those before it (perfect sensing).
    row: Vec<f64>,
    /// The robots near it, from the grid.
    near: Vec<usize>,
    /// What it perceives of them (kept here, not in its perception: one buffer a thread stays
    /// in cache, where one a robot is a few misses a step).
    gathered: Gathered,
    /// The robots of this part whose law failed at this step, and how.
    pub failed: Vec<(usize, String)>,
    /// The robots recorded at this step, each with its farthest distance from the centre
    /// before it (to put back if a law failed, which moves the step's centre).
    pub reached: Vec<(usize, f64)>,
    /// The farthest of them from the centre.
    pub radius: f64,
}

/// The random streams of one part of a step.
pub(super) enum Rngs<'a> {
    /// The swarm's one stream.
    One(&'a mut Mt19937),
    /// One per robot of the part.
    Each(&'a mut [Mt19937]),
}

/// The robots one thread steps, with what their steps change, and perhaps the flocking
/// metrics to measure as well.
pub(super) struct Part<'a> {
    pub range: Range<usize>,
    pub rngs: Rngs<'a>,
    /// The robots' perceptions (empty under perfect sensing).
    pub perception: &'a mut [Perception],
    /// Where the robots' states after the step go.
    pub next: &'a mut [RobotState],
    /// The robots' metrics, each recorded as it steps.
    pub metrics: &'a mut [RobotMetrics],
    pub scratch: &'a mut Scratch,
    pub flocking: Option<&'a mut FlockingTrack>,
    /// The digest, when it still lacks this step's poses: the part takes them in.
    pub digest: Option<&'a mut TrajectoryDigest>,
}

impl<'a> Part<'a> {
    /// The parts `ranges` of a step, with their streams, perceptions, metrics, next states and
    /// buffers; the first measures the flocking metrics and takes the poses into the digest
    /// too.
    pub fn cut(
        ranges: &[Range<usize>],
        rngs: Vec<Rngs<'a>>,
        (perceptions, metrics): (Vec<&'a mut [Perception]>, Vec<&'a mut [RobotMetrics]>),
        (next, scratch): (Vec<&'a mut [RobotState]>, &'a mut [Scratch]),
        (mut flocking, mut digest): (
            Option<&'a mut FlockingTrack>,
            Option<&'a mut TrajectoryDigest>,
        ),
    ) -> Vec<Self> {
        ranges
            .iter()
            .cloned()
            .zip(rngs)
            .zip(perceptions.into_iter().zip(metrics))
            .zip(next.into_iter().zip(scratch))
            .map(
                |(((range, rngs), (perception, metrics)), (next, scratch))| Self {
                    range,
                    rngs,
                    perception,
                    next,
                    metrics,
                    scratch,
                    flocking: flocking.take(),
                    digest: digest.take(),
                },
            )
            .collect()
    }
}

impl Moment<'_> {
    /// [`Self::step`] of `part`, timed, for the balance of several parts.
    pub fn run(&self, part: Part<'_>) -> Duration {
        let started = Instant::now();
        self.step(part);
        started.elapsed()
    }

    /// Steps `part`: its flocking metrics and digest first, then its robots.
    pub fn step(&self, part: Part<'_>) {
        let Part {
            range,
            mut rngs,
            perception,
            next,
            metrics,
            scratch,
            flocking,
            digest,
        } = part;
        if let Some(track) = flocking {
            self.observe_flocking(track);
        }
        if let Some(digest) = digest {
            digest_poses(digest, self.k, self.robots, |i| {
                self.gone.is_some_and(|(gone, _)| gone[i])
            });
        }
        scratch.failed.clear();
        scratch.reached.clear();
        scratch.radius = 0.0;
        // A robot out stays where it was, and one whose law fails now stays at this step.
        for (o, i) in range.enumerate() {
            if self.gone.is_some_and(|(gone, _)| gone[i]) {
                next[o] = self.robots[i];
                continue;
            }
            let rng = match &mut rngs {
                Rngs::One(rng) => &mut **rng,
                Rngs::Each(v) => &mut v[o],
            };
            next[o] = match self.step_one(i, perception.get_mut(o), rng, scratch) {
                Ok(stepped) => {
                    if let Some(frame) = &self.frame {
                        self.record(frame, i, &stepped, &mut metrics[o], scratch);
                    }
                    stepped.next
                }
                Err(why) => {
                    scratch.failed.push((i, why));
                    self.robots[i]
                }
            };
        }
    }

    /// Records robot `i`'s step `next` in its metrics `m`, on the thread that stepped it (its
    /// metrics then stay in that core's cache, and the step's serial part does not grow with
    /// the swarm).
    fn record(
        &self,
        frame: &StepFrame,
        i: usize,
        next: &StepOutcome,
        m: &mut RobotMetrics,
        scratch: &mut Scratch,
    ) {
        let o = Observation {
            pose: self.robots[i].pose,
            separation: next.separation,
            behaviour: next.next.command.behaviour,
            commanded_v: Some(next.next.command.v),
        };
        let (d, before) = m.observe(frame, &o);
        scratch.reached.push((i, before));
        scratch.radius = scratch.radius.max(d);
    }

    /// The flocking metrics of this step's poses: from the distances already measured, or from
    /// the track's own grid (as the world measures them; the same bits).
    fn observe_flocking(&self, track: &mut FlockingTrack) {
        let present = self.present;
        match self.distances {
            Some(m) => track.observe_measured(present, m.d),
            None => track.observe(present, |i, j| {
                distance(present[i].1.position(), present[j].1.position())
            }),
        }
    }

    /// Robot `i`'s step, perceiving through `perception` (imperfect sensing) and drawing from
    /// `rng`, or why its law gave none.
    fn step_one(
        &self,
        i: usize,
        perception: Option<&mut Perception>,
        rng: &mut Mt19937,
        scratch: &mut Scratch,
    ) -> Result<StepOutcome, String> {
        let me = self.robots[i];
        let p = self.params.of(i);
        let id = RobotId::from_index(i);
        let law = self.law.unwrap_or_else(|| p.law.get());
        let mut step = |peers| {
            step_checked(p, law, id, self.k, &me, peers, rng)
                .map_err(|failure| format!("its law '{}' {failure}", law.name()))
        };
        let Some(perception) = perception else {
            // Models without interaction have no peers and no distances.
            let peers = if self.interacting {
                let n = self.all.len();
                match (self.distances, self.gone) {
                    (_, Some((_, slots))) => {
                        // The robots still in, from its place among them.
                        let all = self.all.positions();
                        scratch.row.resize(n, 0.0);
                        distances_from(all[slots[i]], all, &mut scratch.row);
                        Peers::without(self.all, &scratch.row, slots[i])
                    }
                    (distances, None) => match distances {
                        Some(Matrix { d, full: true }) => {
                            Peers::without(self.all, &d[i * n..(i + 1) * n], i)
                        }
                        Some(Matrix { d, full: false }) => {
                            scratch.row.clear();
                            scratch.row.extend((0..i).map(|j| d[j * n + i]));
                            Peers::around(self.all, &scratch.row, &d[i * n + i + 1..(i + 1) * n], i)
                        }
                        None => {
                            // Its own row ([`super::MATRIX_UP_TO`]).
                            let all = self.all.positions();
                            scratch.row.resize(n, 0.0);
                            distances_from(all[i], all, &mut scratch.row);
                            Peers::without(self.all, &scratch.row, i)
                        }
                    },
                }
            } else {
                Peers::none()
            };
            return step(peers);
        };
        // Every robot perceives the same delayed true positions in id order, as an agent
        // delays what it is given; what it perceives then has its own distances.
        let at = me.pose.position();
        let delayed = self.delayed.unwrap_or_default();
        // The range is measured from where the robot was at the delayed step too.
        let from = delayed.get(i).map_or(at, Pose::position);
        // Out of range is not perceived and draws nothing (readings are never lost with a
        // grid): the robots near it, in id order, are perceived as every robot would be.
        let out = |j: usize| self.gone.is_some_and(|(gone, _)| gone[j]);
        let seen = if let Some(Near { grid, range, noisy }) = self.grid {
            let near = |j: usize| !out(j) && within(from, delayed[j].position(), range);
            grid.near_sorted(from, i, near, &mut scratch.near);
            let peers = scratch
                .near
                .iter()
                .map(|&j| (RobotId::from_index(j), delayed[j]));
            let gathered = &mut scratch.gathered;
            if noisy {
                perception.perceive_in_range(peers, gathered)
            } else {
                gathered.fill(peers.map(|(id, p)| (id, p.position(), p.theta)))
            }
        } else {
            let peers = (0..delayed.len())
                .filter(|&j| self.interacting && j != i && !out(j))
                .map(|j| (RobotId::from_index(j), delayed[j]));
            perception.perceive_delayed(from, peers, &mut scratch.gathered)
        };
        let peers = Peers::measure(at, seen, &mut scratch.distances);
        step(peers)
    }
}

/// Takes the poses of `robots` at step `k` into `digest`, but those `gone`, in id order.
pub(super) fn digest_poses(
    digest: &mut TrajectoryDigest,
    k: u64,
    robots: &[RobotState],
    gone: impl Fn(usize) -> bool,
) {
    for (i, r) in robots.iter().enumerate() {
        if !gone(i) {
            let p = r.pose;
            digest.add(k, RobotId::from_index(i), p.x, p.y, p.theta);
        }
    }
}

/// How many robots the part that also measures the flocking metrics (and takes in the digest)
/// steps, learnt from the last steps' times: the parts then end together. Only where a robot
/// is stepped depends on it (and so on the clock), never what its step computes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Balance {
    /// That part's robots as a share of an even part's: below 1 when its extra work takes
    /// long, above when its thread runs faster than the others.
    share: f64,
}

impl Default for Balance {
    fn default() -> Self {
        Self { share: 1.0 }
    }
}

impl Balance {
    /// The parts `n` robots are cut into on `threads` threads, the first of which also
    /// measures the flocking metrics or takes in the digest if `more_first`. With one stream
    /// for the swarm (`shared`), one part steps every robot, and those have a thread of their
    /// own.
    pub fn ranges(
        self,
        n: usize,
        threads: usize,
        more_first: bool,
        shared: bool,
    ) -> Vec<Range<usize>> {
        if shared {
            return if more_first && threads > 1 {
                vec![0..0, 0..n]
            } else {
                std::iter::once(0..n).collect()
            };
        }
        if !more_first || threads < 2 {
            return super::parallel::even(n, threads);
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)] // share >= 0
        let first = ((n as f64 / threads as f64) * self.share).round() as usize;
        let first = first.min(n);
        std::iter::once(0..first)
            .chain(
                super::parallel::even(n - first, threads - 1)
                    .into_iter()
                    .map(|r| r.start + first..r.end + first),
            )
            .collect()
    }

    /// Learns from the times `took` of the parts `ranges` (the first measured the flocking
    /// metrics and took in the digest too): what those cost, and so how many robots the first
    /// part should have for the parts to end together.
    pub fn learn(&mut self, ranges: &[Range<usize>], took: &[Duration]) {
        let (Some(first), Some(others)) = (ranges.first(), ranges.get(1..)) else {
            return;
        };
        let robots: usize = others.iter().map(Range::len).sum();
        let time: f64 = took
            .get(1..)
            .unwrap_or_default()
            .iter()
            .map(Duration::as_secs_f64)
            .sum();
        if robots == 0 || others.is_empty() || time <= 0.0 {
            return;
        }
        let per_robot = time / robots as f64;
        let even = (robots + first.len()) as f64 / ranges.len() as f64;
        let extra = took[0].as_secs_f64() - per_robot * first.len() as f64;
        // The first part ends with the others when its robots take what theirs do less its
        // extra work F: n₀ = (n − F (T − 1) / ρ) / T.
        let parts = ranges.len() as f64;
        let n = robots as f64 + first.len() as f64;
        // (A negative F: its thread ran faster than the others.)
        let want = (n - extra * (parts - 1.0) / per_robot) / parts;
        let share = (want / even).clamp(0.0, parts);
        // Halfway there each step: one noisy step moves it little.
        self.share = 0.5 * (self.share + share);
    }
}
