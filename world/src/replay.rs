//! `swarm-world replay RECORD [--rate HZ] [--swarm NAME]`: plays a recorded run into a swarm's
//! services as if it were live, so `swarm-monitor` shows it (and can pause and pace it) exactly
//! as it shows a running swarm. The world speaks for the robots: it publishes their recorded
//! poses, with BSRT counters and separations recomputed as it goes.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::anyhow;
use swarm_common::config::Config;
use swarm_common::controller::norm;
use swarm_common::metrics::RobotMetrics;
use swarm_common::potential::Separation;
use swarm_common::state::Behaviour;
use swarm_common::wire::agent_to_world::flags;
use swarm_common::wire::monitor::{control, world_state};
use swarm_common::wire::world_to_agent::command;
use swarm_common::wire::{Announcement, PoseMsg, Roster, StatusMsg, TickMsg, Topology};

use crate::pace::Pace;
use crate::recorder;
use crate::world_link::{WorldLink, ipc};

/// Plays `path` into swarm `swarm` at `rate` steps per second (100 = real time at 0.01 s).
pub fn replay(path: &Path, swarm: &str, rate: f64) -> anyhow::Result<u64> {
    let rec = recorder::read(path)?;
    let cfg = Config::from_toml(
        rec.config_toml()
            .ok_or_else(|| anyhow!("{}: no header", path.display()))?,
        "record",
    )
    .map_err(|e| anyhow!("the record's configuration does not parse: {e}"))?;
    let n = cfg.robots.len();
    let session = crate::lockstep::session_id();
    let ann = Announcement {
        session,
        world_pid: std::process::id(),
        topology: Topology::Mesh,
        bounded: true,
        config: cfg.clone(),
    };
    let link = WorldLink::create(swarm, n, &ann.to_bytes(), Topology::Mesh)?;
    let poses = link.pose_publisher()?;
    let mut pace = Pace::new(Some(rate), 0);
    let mut metrics = vec![RobotMetrics::default(); n + 1];
    let mut last_status: Option<Instant> = None;
    let steps: Vec<_> = rec.steps().collect();
    let mut shown = 0u64;
    let started = Instant::now();
    let mut i = 0;
    while i < steps.len() {
        if link.termination_requested() {
            break;
        }
        let mut stop = false;
        for c in link.controls().into_iter().filter(|c| c.session == session) {
            match c.command {
                control::PAUSE => pace.pause(),
                control::RESUME => pace.resume(i as u64),
                control::SET_RATE => pace.set_rate(c.rate_hz, i as u64),
                control::STOP => stop = true,
                _ => {}
            }
        }
        if stop {
            break;
        }
        let state = if pace.is_paused() {
            world_state::PAUSED
        } else {
            world_state::RUNNING
        };
        // A monitor that attaches at any time needs the announcement.
        link.serve_announcement();
        if last_status.is_none_or(|t| t.elapsed() >= Duration::from_millis(100)) {
            let tps = if started.elapsed().is_zero() {
                0.0
            } else {
                shown as f64 / started.elapsed().as_secs_f64()
            };
            link.status(&status(session, shown, state, n, &pace, tps, cfg.dt_s));
            last_status = Some(Instant::now());
        }
        let wait = pace.wait_for(i as u64);
        if pace.is_paused() || !wait.is_zero() {
            std::thread::sleep(wait.clamp(Duration::from_millis(1), Duration::from_millis(20)));
            continue;
        }
        let (step, robots) = steps[i];
        publish_step(&link, &poses, session, n, step, robots, &mut metrics)?;
        shown = step;
        i += 1;
    }
    link.status(&status(
        session,
        shown,
        world_state::FINISHED,
        n,
        &pace,
        0.0,
        cfg.dt_s,
    ));
    let robots_u32 = u32::try_from(n).unwrap_or(u32::MAX);
    link.tick(&TickMsg {
        session,
        tick: shown,
        command: command::STOP,
        robots: robots_u32,
        roster: Roster::default(),
    })?;
    Ok(shown)
}

/// Publishes every robot of one recorded step (with counters and separations recomputed),
/// then the tick.
fn publish_step(
    link: &WorldLink,
    poses: &iceoryx2::port::publisher::Publisher<iceoryx2::prelude::ipc::Service, PoseMsg, ()>,
    session: u64,
    n: usize,
    step: u64,
    robots: &[swarm_common::record::RobotRecord],
    metrics: &mut [RobotMetrics],
) -> anyhow::Result<()> {
    let mut roster = Roster::default();
    for r in robots {
        roster.insert(r.id);
        let b = Behaviour::from_index(r.behaviour).unwrap_or(Behaviour::Free);
        let (mut near, mut far) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in robots.iter().filter(|p| p.id != r.id) {
            let d = norm(p.x - r.x, p.y - r.y);
            near = near.min(d);
            far = far.max(d);
        }
        let sep = (far >= near).then_some(Separation {
            nearest: near,
            farthest: far,
        });
        if let Some(m) = metrics.get_mut(r.id as usize)
            && step > 0
        {
            m.record(step - 1, sep, b, false);
        }
        let m = metrics.get(r.id as usize).cloned().unwrap_or_default();
        let msg = PoseMsg {
            session,
            step,
            id: r.id,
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
            ..PoseMsg::default()
        };
        poses
            .loan_uninit()
            .map_err(ipc("cannot loan a pose"))?
            .write_payload(msg)
            .send()
            .map_err(ipc("cannot send a pose"))?;
    }
    let robots_u32 = u32::try_from(n).unwrap_or(u32::MAX);
    link.tick(&TickMsg {
        session,
        tick: step,
        command: command::STEP,
        robots: robots_u32,
        roster,
    })
}

fn status(
    session: u64,
    tick: u64,
    state: u32,
    n: usize,
    pace: &Pace,
    ticks_per_s: f64,
    dt_s: f64,
) -> StatusMsg {
    let n = u32::try_from(n).unwrap_or(u32::MAX);
    StatusMsg {
        session,
        tick,
        state,
        robots: n,
        alive: n,
        joined: n,
        rate_hz: pace.rate_hz().unwrap_or(0.0),
        ticks_per_s,
        dt_s,
    }
}
