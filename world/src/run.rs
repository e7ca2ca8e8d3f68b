//! `swarm-world run`: builds the effective configuration and runs it.

use crate::out;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use swarm_common::model::id::RobotId;
use swarm_common::run::config::{Config, ConfigError};
use swarm_common::run::preset;
use swarm_common::run::sim::Simulation;
use swarm_common::run::summary::RunSummary;
// The backend a run, its summary and its record name (the command line's is `cli::Backend`).
use swarm_common::run::summary::Backend as Wrote;

use crate::UsageError;
use crate::cli::{Backend, RunArgs};
use crate::lockstep::{ProcessOptions, run_processes};
use crate::recorder::Recorder;

impl RunArgs {
    /// The effective configuration: preset or file, then the flags, then every rule checked.
    pub fn to_config(&self) -> anyhow::Result<Config> {
        let mut cfg = if let Some(path) = &self.config {
            let bytes = crate::recorder::read_bounded(
                path,
                swarm_common::run::config::MAX_CONFIG_BYTES as u64,
                "configuration",
            )?;
            let text = String::from_utf8(bytes).map_err(|_| {
                UsageError(format!(
                    "{}: the configuration is not UTF-8 text",
                    path.display()
                ))
            })?;
            Config::from_toml(&text, &path.display().to_string()).map_err(usage)?
        } else {
            preset::by_name(self.preset.as_deref().unwrap_or(preset::DEFAULT))
                .map_err(|e| usage(e.into()))?
        };
        if let Some(n) = self.robots {
            cfg.set_robot_count(n).map_err(usage)?;
        }
        if let Some(seed) = self.seed {
            cfg.seed = seed;
        }
        if let Some(steps) = self.steps {
            cfg.steps = steps;
        }
        if let Some(t) = self.tmax {
            if t.is_nan() || t <= 0.0 {
                return Err(UsageError(format!(
                    "--tmax {t}: the duration must be a finite number of seconds greater than 0"
                ))
                .into());
            }
            cfg.set_tmax(t).map_err(usage)?;
        }
        if let Some(r) = self.rng {
            cfg.rng = r.into();
        }
        if let Some(c) = self.center {
            cfg.center = c.into();
        }
        if let Some(c) = self.controller {
            cfg.controller = c.into();
        }
        if let Some(rate) = self.rate {
            crate::pace::check_rate("--rate", rate).map_err(UsageError)?;
        }
        cfg.validate().map_err(usage)?;
        Ok(cfg)
    }
}

#[allow(clippy::needless_pass_by_value)] // used as map_err(usage)
fn usage(e: ConfigError) -> anyhow::Error {
    UsageError(e.to_string()).into()
}

/// Runs `args` and prints the summary.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    let mut cfg = args.to_config()?;
    if args.live {
        // Until stopped: as many steps as a run may have, which is what its record then says
        // (a record's steps are checked against its header's count).
        cfg.steps = swarm_common::run::config::MAX_STEPS;
    }
    let cfg = cfg;
    for warning in range_warning(&cfg)
        .into_iter()
        .chain(all_pairs_warning(&cfg))
    {
        swarm_common::eline!("swarm-world: {warning}");
    }
    if args.report.is_some() {
        crate::lab::require()?;
    }
    let mut args = args.clone();
    if let Some(dir) = &args.report {
        swarm_common::usage::check_output_dir(dir, "report")?;
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        if args.record.is_none() {
            args.record = Some(dir.join("run.rec"));
        }
    }
    let args = &args;
    if args.print_config {
        out::say!("{}", cfg.to_toml())?;
        return Ok(());
    }
    if args.agent_exe.is_some() && args.backend != Backend::Processes {
        return Err(UsageError("--agent-exe needs --backend processes".into()).into());
    }
    if args.live && args.backend != Backend::Processes {
        return Err(UsageError("--live needs --backend processes".into()).into());
    }
    if args.threads.is_some() && args.backend != Backend::InProcess {
        return Err(UsageError(
            "--threads is for --backend in-process (a swarm of processes has a process a robot)"
                .into(),
        )
        .into());
    }
    let how = InProcess {
        rate: args.rate,
        record: args.record.as_deref(),
        checkpoint_every: args.checkpoint_every.unwrap_or(DEFAULT_CHECKPOINT_EVERY),
        progress: args.progress,
        parent: args.resume.as_deref(),
        threads: args.threads.map_or_else(all_cores, usize::from),
    };
    if let Some(from) = &args.resume
        && args.record.as_deref().is_some_and(|r| same_file(r, from))
    {
        return Err(UsageError(format!(
            "--record {}: that is the record being resumed; record the rest to another file",
            from.display()
        ))
        .into());
    }
    let summary = match (&args.resume, args.backend) {
        (Some(from), Backend::InProcess) => resume(from, args.checkpoint_every, &how)?,
        (Some(from), Backend::Processes) => {
            let (point, cp) = resume_point(from)?;
            let opts = process_options(args, &point.cfg, Some(point.every))?;
            crate::lockstep::resume_processes(&point.cfg, &opts, cp, from)?
        }
        (None, Backend::InProcess) => drive(&cfg, Simulation::new(&cfg).map_err(usage)?, &how)?,
        (None, Backend::Processes) => run_processes(&cfg, &process_options(args, &cfg, None)?)?,
    };
    // The summary first: a report that fails (a record its reader refuses) must not take the
    // run's summary with it.
    if args.json {
        out::sayln!(
            "{}",
            serde_json::to_string(&summary).context("serializing the summary")?
        )?;
    } else {
        out::say!("{}", summary.to_text())?;
    }
    if let (Some(dir), Some(rec)) = (&args.report, &args.record) {
        crate::lab::report(&crate::recorder::read(rec)?, dir)?;
    }
    match &summary.ended_early {
        Some(why) => Err(anyhow::anyhow!("the run ended early: {why}")),
        None => Ok(()),
    }
}

/// Steps between two checkpoints of a record unless `--checkpoint-every` says otherwise: the
/// record's flush period, so that whatever a crash leaves of a record can be resumed from its
/// end. A robot's checkpoint is about 210 bytes (its random streams kept as seeds and counts),
/// a thirteenth of what the same 100 steps of it take in the record.
pub const DEFAULT_CHECKPOINT_EVERY: u64 = crate::recorder::FLUSH_EVERY;

/// How an in-process run is driven: paced, recorded, checkpointed, shown.
#[derive(Clone, Copy, Debug)]
pub struct InProcess<'a> {
    /// Steps per second to pace to.
    pub rate: Option<f64>,
    /// The record to write.
    pub record: Option<&'a Path>,
    /// Steps between checkpoints in the record (0: none).
    pub checkpoint_every: u64,
    /// A status line to stderr once a second.
    pub progress: bool,
    /// The record a resumed run goes on from (named in its own record).
    pub parent: Option<&'a Path>,
    /// Most threads a step may use.
    pub threads: usize,
}

/// One thread per core, the default of `--threads`.
fn all_cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// Runs `cfg` on the in-process reference simulator, optionally paced to `rate` steps/s and
/// recorded to `record`.
pub fn run_in_process(
    cfg: &Config,
    rate: Option<f64>,
    record: Option<&Path>,
    progress: bool,
) -> anyhow::Result<RunSummary> {
    let how = InProcess {
        rate,
        record,
        checkpoint_every: 0,
        progress,
        parent: None,
        threads: all_cores(),
    };
    drive(cfg, Simulation::new(cfg).map_err(usage)?, &how)
}

/// How `args` run a swarm of processes; the agent executable checked and made absolute (a bare
/// name would otherwise be looked for on the PATH, not where it was checked).
fn process_options(
    args: &RunArgs,
    cfg: &Config,
    parent_every: Option<u64>,
) -> anyhow::Result<ProcessOptions> {
    let agent_exe = args
        .agent_exe
        .as_deref()
        .map(|exe| crate::spawn::resolve_exe(exe, "--agent-exe"))
        .transpose()
        .map_err(UsageError)?;
    // Only `--spawn-agents` starts the robots' own programs: a script starts its own.
    let robot_exes = if args.spawn_agents {
        cfg.robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                r.agent
                    .as_deref()
                    .map(|exe| {
                        let what = format!("robot {}'s agent", i + 1);
                        crate::spawn::resolve_exe(Path::new(exe), &what)
                    })
                    .transpose()
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(UsageError)?
    } else {
        Vec::new()
    };
    Ok(ProcessOptions {
        swarm: args.swarm.clone(),
        topology: args.topology.into(),
        spawn_agents: args.spawn_agents,
        agent_exe,
        robot_exes,
        rate: args.rate,
        bounded: !args.live,
        tick_deadline: Duration::from_millis(args.tick_deadline_ms),
        join_timeout: Duration::from_secs(args.join_timeout),
        progress: args.progress,
        record: args.record.clone(),
        checkpoint_every: args
            .checkpoint_every
            .or(parent_every)
            .unwrap_or(DEFAULT_CHECKPOINT_EVERY),
    })
}

/// What a resume takes from the record it goes on from.
struct ResumePoint {
    /// The run's configuration.
    cfg: Config,
    /// Its last checkpoint's bytes.
    state: Vec<u8>,
    /// Steps between its checkpoints: the largest interval all their steps are multiples of (a
    /// resumed run that checkpointed every 1,000 steps where its parent did every 100 lost 900
    /// steps at each kill). A resumed run keeps it unless `--checkpoint-every` says otherwise.
    every: u64,
}

/// The record at `path`, read (once) for a resume: it must be of a run of the backend
/// `backend` wrote, and hold a checkpoint.
fn read_for_resume(path: &Path, backend: Wrote) -> anyhow::Result<ResumePoint> {
    let rec = crate::recorder::read(path)?;
    let bad = |why: String| UsageError(format!("{}: {why}", path.display()));
    let cfg = rec.validate().map_err(|e| bad(e.to_string()))?;
    if let Some(name) = rec.backend() {
        let other = Wrote::of_record(name).ok_or_else(|| {
            bad(format!(
                "the record names no backend this build knows ('{name}')"
            ))
        })?;
        if other != backend {
            return Err(bad(format!(
                "the record is of a run of the {} backend: resume it with --backend {}",
                other.name(),
                other.name()
            ))
            .into());
        }
    }
    if let Some(old) = rec
        .version()
        .filter(|v| *v < swarm_common::run::record::VERSION)
    {
        return Err(bad(format!(
            "the record is of version {old}, whose checkpoints this build does not resume (it keeps random streams otherwise); it can still be viewed, reported, exported and replayed"
        ))
        .into());
    }
    let (_, state) = rec.last_checkpoint().ok_or_else(|| {
        bad(
            "the record holds no checkpoint to resume from (record with --checkpoint-every K)"
                .into(),
        )
    })?;
    let gcd = |mut a: u64, mut b: u64| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a
    };
    let every = match rec.checkpoints_at().into_iter().reduce(gcd) {
        Some(every) if every > 0 => every,
        _ => DEFAULT_CHECKPOINT_EVERY,
    };
    Ok(ResumePoint {
        state: state.to_vec(),
        cfg,
        every,
    })
}

/// Where a multi-process run recorded at `path` goes on from.
fn resume_point(path: &Path) -> anyhow::Result<(ResumePoint, crate::lockstep::WorldCheckpoint)> {
    let point = read_for_resume(path, Wrote::Processes)?;
    let cp = crate::lockstep::WorldCheckpoint::decode(&point.state, &point.cfg)
        .map_err(|why| UsageError(format!("{}: {why}", path.display())))?;
    Ok((point, cp))
}

/// Goes on with the in-process run recorded in `path` from its last checkpoint, checkpointing
/// every `every` steps, or as the record did.
fn resume(path: &Path, every: Option<u64>, how: &InProcess<'_>) -> anyhow::Result<RunSummary> {
    let bad = |why: String| UsageError(format!("{}: {why}", path.display()));
    let point = read_for_resume(path, Wrote::InProcess)?;
    let checkpoint = swarm_common::run::sim::Checkpoint::decode(&point.state).map_err(bad)?;
    let sim = Simulation::resume(&point.cfg, checkpoint).map_err(bad)?;
    let how = InProcess {
        checkpoint_every: every.unwrap_or(point.every),
        ..*how
    };
    drive(&point.cfg, sim, &how)
}

/// Steps `sim`, a run of `cfg`, to its end as `how` says.
fn drive(cfg: &Config, mut sim: Simulation, how: &InProcess<'_>) -> anyhow::Result<RunSummary> {
    let (rate, progress) = (how.rate, how.progress);
    sim.set_threads(how.threads);
    let mut rec = how
        .record
        .map(|p| Recorder::create(p, cfg, Wrote::InProcess))
        .transpose()?;
    let ideals =
        |sim: &Simulation| -> Vec<(f64, f64)> { sim.ideals().iter().map(|p| (p.x, p.y)).collect() };
    let first = sim.step_index();
    if rec.is_some() {
        sim.keep_rows();
    }
    if let Some(r) = &mut rec {
        // A resumed run's record starts with the checkpoint it goes on from: killed before its
        // own first checkpoint, it resumes from that one.
        if first > 0 {
            if let Some(parent) = how.parent {
                r.parent(parent, first)?;
            }
            r.checkpoint(first, sim.checkpoint().encode())?;
        }
        r.step(first, sim.take_rows())?;
        if !sim.ideals().is_empty() {
            r.ideal(first, ideals(&sim))?;
        }
    }
    let mut too_large_said = false;
    let start = Instant::now();
    // The rate was checked where it entered (1/hz is at most 100 s).
    let period = rate.map(|hz| Duration::try_from_secs_f64(1.0 / hz).unwrap_or(Duration::MAX));
    let mut last_print = Instant::now();
    while !sim.is_done() {
        sim.advance();
        if progress && last_print.elapsed() >= Duration::from_secs(1) {
            last_print = Instant::now();
            let k = sim.step_index();
            swarm_common::eline!(
                "swarm-world: step {k} of {} (t = {:.2} s), {:.0} steps/s",
                cfg.steps,
                k as f64 * cfg.dt_s,
                k as f64 / start.elapsed().as_secs_f64().max(1e-9)
            );
        }
        if let Some(r) = &mut rec {
            r.step(sim.step_index(), sim.take_rows())?;
            if !sim.ideals().is_empty() {
                r.ideal(sim.step_index(), ideals(&sim))?;
            }
            let k = sim.step_index();
            if how.checkpoint_every > 0
                && k.is_multiple_of(how.checkpoint_every)
                && !sim.is_done()
                && !r.checkpoint(k, sim.checkpoint().encode())?
                && !too_large_said
            {
                too_large_said = true;
                swarm_common::eline!(
                    "swarm-world: step {k}: the checkpoint is too large for a record's frame ({} MiB at most); the run goes on without checkpoints",
                    swarm_common::run::record::MAX_FRAME >> 20
                );
            }
        }
        if let Some(p) = period {
            // Pace against the start, not the previous step, so sleep overshoot does not add up.
            let due = p.mul_f64((sim.step_index() - first) as f64);
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }
    let summary = RunSummary::from_simulation(
        &sim,
        swarm_common::run::summary::Backend::InProcess,
        start.elapsed().as_secs_f64(),
    );
    if let Some(r) = rec {
        r.finish(&summary.events, summary.steps, &summary.trajectory_digest)?;
    }
    Ok(summary)
}

/// What a range shorter than a robot's attraction radius does, said before the run: a peer
/// beyond the range is never seen, so no attraction to it ever acts (the run goes on as asked).
fn range_warning(cfg: &Config) -> Option<String> {
    let range = cfg.sensing.range_m;
    if range <= 0.0 || cfg.model != swarm_common::run::config::Model::Flock {
        return None;
    }
    let r_att = RobotId::all(cfg.robots.len())
        .map(|id| cfg.params_of(id).gains.r_att)
        .fold(0.0, f64::max);
    (range < r_att).then(|| {
        format!(
            "warning: sensing.range_m = {range} is below r_att = {r_att}: a peer beyond {range} m is never seen, so attraction to it never acts"
        )
    })
}

/// Robots from which a run without a sensing range is said to be slow: every robot measures
/// every other at every step.
const MANY_ROBOTS: usize = 16_384;

/// What a large swarm without a range costs, said before the run (which goes on as asked).
fn all_pairs_warning(cfg: &Config) -> Option<String> {
    let n = cfg.robots.len();
    (n > MANY_ROBOTS && cfg.sensing.range_m == 0.0 && cfg.model.is_interacting()).then(|| {
        format!(
            "warning: {n} robots without sensing.range_m: every robot measures every other at every step ({:.1e} distances a step); a range lets each look only near itself, on a grid",
            (n as f64) * (n as f64)
        )
    })
}

/// Whether `a` and `b` name one file (or `a` names no file yet and the two paths are equal).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}
