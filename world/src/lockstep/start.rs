//! Setting a multi-process run up: the checks, the announcement, the world's ports, the agents
//! it starts, the record; then the lockstep runs it, and what the run left is removed.

use std::time::{Duration, Instant};

use swarm_common::model::id::RobotId;
use swarm_common::run::config::{Config, RngMode};
use swarm_common::run::summary::RunSummary;
use swarm_ipc::wire::Announcement;
use swarm_ipc::world::WorldPorts;

use super::{Lockstep, ProcessOptions, WorldCheckpoint, session_id};
use crate::UsageError;
use crate::recorder::Recorder;
use crate::spawn::Agents;

/// Runs `cfg` with one `swarm-agent` process per robot.
pub fn run_processes(cfg: &Config, opts: &ProcessOptions) -> anyhow::Result<RunSummary> {
    run_from(cfg, opts, None)
}

/// Goes on with a run of `cfg` from `cp`, one of its checkpoints: the agents of its roster's
/// robots join at its step (with `--spawn-agents`, those not already waiting are started) and
/// take up the states it holds for them.
pub(crate) fn resume_processes(
    cfg: &Config,
    opts: &ProcessOptions,
    cp: WorldCheckpoint,
    parent: &std::path::Path,
) -> anyhow::Result<RunSummary> {
    run_from(cfg, opts, Some((cp, parent)))
}

fn run_from(
    cfg: &Config,
    opts: &ProcessOptions,
    resume: Option<(WorldCheckpoint, &std::path::Path)>,
) -> anyhow::Result<RunSummary> {
    let (resume, parent) = resume.unzip();
    let started = Instant::now();
    check_runnable(cfg)?;
    let n = cfg.robots.len();
    let announcement = Announcement {
        session: session_id(),
        world_pid: std::process::id(),
        topology: opts.topology,
        bounded: opts.bounded,
        replay: false,
        config: cfg.clone(),
        resume: resume.as_ref().map(|cp| swarm_ipc::wire::ResumeFrom {
            session: cp.session,
            step: cp.step,
        }),
        checkpoint_every: if opts.record.is_some() {
            opts.checkpoint_every
        } else {
            0
        },
    };
    let mut ports = WorldPorts::create(&opts.swarm, n, &announcement.to_bytes(), opts.topology)
        .map_err(crate::ipc_error)?;
    if let Some(cp) = &resume {
        ports
            .offer_resume(&swarm_common::run::resume::table::encode(
                &cp.robots,
                &cp.poses(),
            ))
            .map_err(crate::ipc_error)?;
    }
    let to_start = agents_to_start(&ports, n, resume.as_ref(), opts.spawn_agents);
    let mut agents = if opts.spawn_agents {
        let exe = match &opts.agent_exe {
            Some(path) => path.clone(),
            None => crate::spawn::agent_executable()?,
        };
        let exe_of = |id: RobotId| {
            opts.robot_exes
                .get(id.index())
                .and_then(Option::as_deref)
                .unwrap_or(&exe)
        };
        Agents::spawn(&opts.swarm, exe_of, to_start, opts.join_timeout, || {
            ports.serve_announcement();
        })?
    } else {
        Agents::default()
    };
    let mut recorder = match &opts.record {
        Some(path) => Some(Recorder::create(
            path,
            cfg,
            swarm_common::run::summary::Backend::Processes,
        )?),
        None => None,
    };
    // A resumed run's record starts with the checkpoint it goes on from, in this run's name:
    // killed before its own first checkpoint, it resumes from that one, and the agents that
    // wait for this run (not the one before) take it up.
    if let (Some(r), Some(cp), Some(parent)) = (&mut recorder, &resume, parent) {
        r.parent(parent, cp.step)?;
        r.checkpoint(cp.step, cp.for_session(announcement.session).encode())?;
    }
    let mut run = Lockstep::new(cfg, announcement.session, ports, opts, recorder);
    run.started = started;
    if let Some(cp) = resume {
        run.restore(cp);
    }
    let result = run.join(&mut agents).and_then(|()| run.run());
    run.stop();
    agents.reap(Duration::from_secs(2));
    let Lockstep {
        faults,
        recorder,
        ports,
        ..
    } = run;
    let summary = result.map(|summary| (summary, faults.events.clone()));
    // Whatever a killed agent left is removed now, not by the next user of the host: first the
    // worker's pending sweeps, then one more after the world's own ports are gone.
    drop(faults);
    drop(ports);
    if let Err(e) =
        swarm_ipc::clean::inspect_within(&opts.swarm, true, swarm_ipc::clean::CLEAN_WAIT)
    {
        swarm_common::eline!("swarm-world: gave up the clean-up at the end of the run: {e}");
    }
    let (mut summary, events) = summary?;
    summary.events = events;
    if let Some(r) = recorder {
        r.finish(&summary.events, summary.steps, &summary.trajectory_digest)?;
    }
    Ok(summary)
}

/// Refuses, in one line, a run the processes backend cannot take.
fn check_runnable(cfg: &Config) -> anyhow::Result<()> {
    if cfg.rng != RngMode::PerRobot {
        return Err(UsageError(
            "--backend processes needs --rng per-robot: the dissertation's shared stream exists only in-process".into(),
        )
        .into());
    }
    if !cfg.model.is_interacting() {
        return Err(UsageError(format!(
            "--backend processes runs the flock and pair models; {} runs in-process only",
            cfg.model.name()
        ))
        .into());
    }
    cfg.check_processes()
        .map_err(|e| UsageError(e.to_string()))?;
    let n = cfg.robots.len();
    swarm_ipc::limits::open_files(
        swarm_ipc::limits::WORLD_FDS_PER_ROBOT * n as u64 + swarm_ipc::limits::BASE_FDS,
    )
    .map_err(|why| UsageError(format!("--robots {n}: {why}")))?;
    Ok(())
}

/// The robots whose agents `--spawn-agents` starts. A resumed run starts agents only for its
/// roster's robots whose agents are not waiting for it already (they hold their robots' names);
/// the others are out, as they were. A new run first lets the agents of a dead world's run see
/// that it is not theirs, and go.
fn agents_to_start(
    ports: &WorldPorts,
    n: usize,
    resume: Option<&WorldCheckpoint>,
    spawning: bool,
) -> Vec<RobotId> {
    if let Some(cp) = resume {
        return cp
            .roster
            .iter()
            .copied()
            .filter(|&id| ports.agent_pid(id).is_none())
            .collect();
    }
    if spawning {
        crate::spawn::let_old_agents_go(n, |id| ports.agent_pid(id), || ports.serve_announcement());
    }
    RobotId::all(n).collect()
}
