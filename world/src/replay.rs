//! `swarm-world replay RECORD [--rate HZ] [--swarm NAME]`: plays a recorded run into a swarm's
//! services as if it were live, so `swarm-monitor` shows it (and can pause and pace it) exactly
//! as it shows a running swarm. The world speaks for the robots: it publishes their recorded
//! poses, with BSRT counters and separations recomputed as it goes.

use std::path::Path;
use std::time::{Duration, Instant};

use swarm_common::model::id::IdVec;
use swarm_common::model::potential::Separation;
use swarm_common::model::state::Behaviour;
use swarm_common::model::state::Pose;
use swarm_common::run::config::Config;
use swarm_common::run::metrics::{Observation, SwarmMetrics};
use swarm_common::run::observer::Observer;
use swarm_common::run::record::RobotRecord;
use swarm_ipc::wire::agent_to_world::flags;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_ipc::wire::{Announcement, PoseMsg, Roster, StatusMsg, TickMsg, Topology};
use swarm_ipc::wire::{Command, Request, RunState};
use swarm_ipc::world::{PosePublisher, WorldPorts};

use crate::pace::{Pace, Refusals};

/// Plays `path` into swarm `swarm` at `rate` steps per second (100 = real time at 0.01 s).
pub fn replay(path: &Path, swarm: &SwarmName, rate: f64, paused: bool) -> anyhow::Result<u64> {
    let rec = crate::recorder::read(path)?;
    let cfg: Config = rec
        .validate()
        .map_err(|e| crate::UsageError(format!("{}: {e}", path.display())))?;
    // A replay plays to monitors through the swarm's shared memory, sized as for processes.
    cfg.check_processes()
        .map_err(|e| crate::UsageError(format!("{}: {e}", path.display())))?;
    let n = cfg.robots.len();
    let session = crate::lockstep::session_id();
    let ann = Announcement {
        session,
        world_pid: std::process::id(),
        topology: Topology::Mesh,
        bounded: true,
        replay: true,
        config: cfg.clone(),
        resume: None,
        checkpoint_every: 0,
    };
    let ports =
        WorldPorts::create(swarm, n, &ann.to_bytes(), Topology::Mesh).map_err(crate::ipc_error)?;
    let mut player = Player {
        poses: ports.pose_publisher()?,
        ports,
        session,
        robots: u32::try_from(n).unwrap_or(u32::MAX),
        dt_s: cfg.dt_s,
        refused: Refusals::new("swarm-world: replay"),
        laws: IdVec::from_fn(n, |id| PoseMsg::law_field(cfg.params_of(id).law.name())),
    };
    let mut pace = Pace::new(Some(rate), 0);
    if paused {
        // As a bag player does: wait for a monitor to attach and press p.
        pace.pause();
    }
    // The replay feeds the observer every backend feeds, so that the counters it shows are
    // the run's and its digest can be checked against the record's.
    let mut seen = Replayed::new(&cfg);
    let mut last_status: Option<Instant> = None;
    let steps: Vec<_> = rec.steps().collect();
    let steps_len = steps.len();
    let mut shown = 0u64;
    let started = Instant::now();
    let mut i = 0;
    while i < steps.len() {
        if player.ports.stop_requested() || !player.obey(&mut pace, i as u64) {
            break;
        }
        // A monitor that attaches at any time needs the announcement.
        player.ports.serve_announcement();
        if last_status.is_none_or(|t| t.elapsed() >= Duration::from_millis(100)) {
            let tps = shown as f64 / started.elapsed().as_secs_f64().max(1e-9);
            player.status(shown, state_of(&pace), &pace, tps);
            last_status = Some(Instant::now());
        }
        let wait = pace.wait_for(i as u64);
        if pace.is_paused() || !wait.is_zero() {
            std::thread::sleep(wait.clamp(Duration::from_millis(1), Duration::from_millis(20)));
            continue;
        }
        let (step, robots) = steps[i];
        player.step(step, robots, &mut seen)?;
        shown = step;
        i += 1;
    }
    // A record that holds its whole run, played to its end, gives the digest its writer wrote.
    if let (Some((steps, digest)), None) = (rec.ended_with(), rec.parent())
        && shown == steps
        && i == steps_len
    {
        let replayed = seen.observer.digest().hex();
        if replayed == digest {
            swarm_common::eline!(
                "swarm-world: replay: every step's poses give the record's digest {digest}"
            );
        } else {
            swarm_common::eline!(
                "swarm-world: replay: the recorded poses give digest {replayed}, but the record ends with {digest}"
            );
        }
    }
    player.refused.sum_up();
    player.status(shown, RunState::Finished, &pace, 0.0);
    player.ports.tick(&TickMsg {
        session,
        tick: shown,
        command: Command::Stop.code(),
        robots: player.robots,
        roster: Roster::default(),
    })?;
    Ok(shown)
}

fn state_of(pace: &Pace) -> RunState {
    if pace.is_paused() {
        RunState::Paused
    } else {
        RunState::Running
    }
}

/// The ports a replay speaks through, and what every message of it carries.
struct Player {
    poses: PosePublisher,
    ports: WorldPorts,
    session: u64,
    robots: u32,
    dt_s: f64,
    refused: Refusals,
    /// Each robot's law, by id, as a pose names it.
    laws: IdVec<[u8; swarm_ipc::wire::MAX_LAW_NAME]>,
}

impl Player {
    /// Applies the monitors' requests; false if one asked to stop.
    fn obey(&mut self, pace: &mut Pace, step: u64) -> bool {
        for c in self.ports.controls() {
            if c.session != self.session {
                continue;
            }
            let refused = match c.request() {
                Ok(Request::Pause) => {
                    pace.pause();
                    None
                }
                Ok(Request::Resume) => {
                    pace.resume(step);
                    None
                }
                Ok(Request::SetRate) => pace.set_rate(c.rate_hz, step).err(),
                Ok(Request::Stop) => return false,
                Err(unknown) => Some(unknown.to_string()),
            };
            if let Some(why) = refused {
                self.refused.refuse(&why);
            }
        }
        true
    }

    fn status(&self, tick: u64, state: RunState, pace: &Pace, ticks_per_s: f64) {
        self.ports.status(&StatusMsg {
            session: self.session,
            tick,
            state: state.code(),
            robots: self.robots,
            alive: self.robots,
            joined: self.robots,
            rate_hz: pace.rate_hz().unwrap_or(0.0),
            ticks_per_s,
            dt_s: self.dt_s,
        });
    }

    /// Publishes every robot of one recorded step (with counters and separations recomputed),
    /// then the tick.
    fn step(&self, step: u64, robots: &[RobotRecord], seen: &mut Replayed) -> anyhow::Result<()> {
        let mut roster = Roster::default();
        // Every robot's nearest and farthest at once, without measuring every pair.
        let positions: Vec<_> = robots.iter().map(RobotRecord::position).collect();
        let separations = swarm_common::run::extremes::separations(&positions);
        seen.take_in(step, robots, &separations);
        for (r, &sep) in robots.iter().zip(&separations) {
            roster.insert(r.id);
            let Some(m) = seen.observer.metrics().robots().get(r.id) else {
                continue;
            };
            self.poses.send(&PoseMsg {
                session: self.session,
                step,
                id: r.id.get(),
                behaviour: r.behaviour,
                flags: if sep.is_some() {
                    flags::HAS_SEPARATION
                } else {
                    0
                },
                x: r.x,
                y: r.y,
                theta: r.theta,
                nearest: sep.map_or(0.0, |s| s.nearest),
                farthest: sep.map_or(0.0, |s| s.farthest),
                bsrt: m.counts(),
                switches: m.switches(),
                law: self.laws.get(r.id).copied().unwrap_or_default(),
                ..PoseMsg::default()
            })?;
        }
        self.ports.tick(&TickMsg {
            session: self.session,
            tick: step,
            command: Command::Step.code(),
            robots: self.robots,
            roster,
        })?;
        Ok(())
    }
}

/// What the replay makes of the record: the metrics and the digest, and the step before's
/// poses and separations, from which each robot's decision of that step is taken in (a step's
/// rows hold the behaviour its robots decided at the step before).
struct Replayed {
    observer: Observer,
    before: IdVec<Option<(Pose, Option<Separation>)>>,
    /// Kept to reuse the allocation.
    obs: IdVec<Option<Observation>>,
}

impl Replayed {
    /// Nothing taken in yet, of a run of `cfg`. The counters need no flocking metrics, and a
    /// replay at speed would pay for them every step.
    fn new(cfg: &Config) -> Self {
        let n = cfg.robots.len();
        Self {
            observer: Observer::new(SwarmMetrics::new(n, cfg.r_conv(), cfg.dt_s)),
            before: IdVec::filled(n, None),
            obs: IdVec::filled(n, None),
        }
    }

    /// Takes in step `step`'s rows, with the separations measured on them.
    fn take_in(&mut self, step: u64, robots: &[RobotRecord], separations: &[Option<Separation>]) {
        let pose = |r: &RobotRecord| Pose {
            x: r.x,
            y: r.y,
            theta: r.theta,
        };
        if step > 0 && self.before.values().iter().any(Option::is_some) {
            self.obs.values_mut().fill(None);
            for r in robots {
                if let Some(Some((p, separation))) = self.before.get(r.id).copied() {
                    self.obs[r.id] = Some(Observation {
                        pose: p,
                        separation,
                        behaviour: behaviour_of(r),
                        commanded_v: None,
                    });
                }
            }
            self.observer.decided_partial(step - 1, &self.obs);
        }
        self.observer.poses(
            step,
            robots.iter().map(|r| (r.id, pose(r), behaviour_of(r))),
        );
        self.before.values_mut().fill(None);
        for (r, &sep) in robots.iter().zip(separations) {
            if let Some(b) = self.before.get_mut(r.id) {
                *b = Some((pose(r), sep));
            }
        }
    }
}

fn behaviour_of(r: &RobotRecord) -> Behaviour {
    Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free)
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::model::id::RobotId;
    use swarm_common::run::preset;
    use swarm_common::run::sim::Simulation;

    #[test]
    fn issue_23_a_replay_takes_a_run_in_as_the_run_did() {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.set_robot_count(7).unwrap();
        cfg.steps = 400;
        let mut sim = Simulation::new(&cfg).unwrap();
        sim.keep_rows();
        let mut seen = Replayed::new(&cfg);
        let mut take_in = |step: u64, rows: &[RobotRecord]| {
            let positions: Vec<_> = rows.iter().map(RobotRecord::position).collect();
            seen.take_in(
                step,
                rows,
                &swarm_common::run::extremes::separations(&positions),
            );
        };
        take_in(0, sim.rows());
        while !sim.is_done() {
            sim.advance();
            take_in(sim.step_index(), sim.rows());
        }
        assert_eq!(seen.observer.digest(), sim.digest());
        let switched: u64 = RobotId::all(7)
            .map(|id| sim.metrics().robots()[id].switches())
            .sum();
        assert!(
            switched > 0,
            "a run whose robots never switch shows nothing"
        );
        let names = swarm_common::run::sim::model_behaviours(cfg.model);
        for id in RobotId::all(7) {
            let summary = |m: &SwarmMetrics| m.robot_summary(id, names, true);
            let (replayed, ran) = (summary(seen.observer.metrics()), summary(sim.metrics()));
            // The one thing a record does not hold: the speed each robot commanded.
            assert_eq!(replayed.speed_commanded_max, None);
            assert_eq!(
                replayed,
                swarm_common::run::metrics::RobotSummary {
                    speed_commanded_max: None,
                    ..ran
                },
                "{id}"
            );
        }
    }
}
