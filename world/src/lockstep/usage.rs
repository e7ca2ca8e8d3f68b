//! What a multi-process run costs the machine, measured from `/proc` by the world: start-up
//! time, CPU per tick of the world and of its agents, the agents' memory and file descriptors,
//! and the files in `/dev/shm`. Read twice per run (after the join and at the end), never per
//! tick.

use std::time::Instant;

use swarm_common::model::id::IdVec;
use swarm_common::run::summary::Resources;
use swarm_ipc::liveness::activity;
use swarm_ipc::wire::Roster;

/// CPU time of `pid`, nanoseconds (0 if it is gone).
fn cpu_ns(pid: u32) -> u64 {
    activity(pid).map_or(0, |a| a.cpu_ns)
}

/// The first reading, taken when every agent has joined.
pub(super) struct UsageProbe {
    started: Instant,
    joined: Instant,
    world_cpu_ns: u64,
    world_switches: u64,
    agents_cpu_ns: IdVec<u64>,
}

impl UsageProbe {
    /// Reads the world's and every agent's CPU time now; `started` is when the run began.
    pub(super) fn after_join(started: Instant, pids: &IdVec<u32>) -> Self {
        Self {
            started,
            joined: Instant::now(),
            world_cpu_ns: cpu_ns(std::process::id()),
            world_switches: voluntary_switches(),
            agents_cpu_ns: IdVec::from_fn(pids.len(), |id| cpu_ns(pids[id])),
        }
    }

    /// The cost of the `ticks` ticks since the first reading, over the robots of `roster`.
    pub(super) fn finish(&self, ticks: u64, roster: &Roster, pids: &IdVec<u32>) -> Resources {
        let per_tick = |ns: u64| ns as f64 / 1e6 / ticks.max(1) as f64;
        let (mut agent_ns, mut rss, mut fds, mut n) = (0u64, 0.0, 0.0, 0.0);
        for id in roster.ids() {
            let pid = pids[id];
            agent_ns += cpu_ns(pid).saturating_sub(self.agents_cpu_ns[id]);
            rss += rss_kib(pid);
            fds += std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, Iterator::count) as f64;
            n += 1.0;
        }
        let n_f = if n > 0.0 { n } else { 1.0 };
        Resources {
            startup_seconds: self.joined.duration_since(self.started).as_secs_f64(),
            world_cpu_ms_per_tick: per_tick(
                cpu_ns(std::process::id()).saturating_sub(self.world_cpu_ns),
            ),
            world_wakeups_per_tick: voluntary_switches().saturating_sub(self.world_switches) as f64
                / ticks.max(1) as f64,
            agent_cpu_ms_per_tick: per_tick(agent_ns) / n_f,
            agent_rss_kib: rss / n_f,
            agent_fds: fds / n_f,
            shm_files: std::fs::read_dir("/dev/shm").map_or(0, Iterator::count),
        }
    }
}

/// Voluntary context switches of the calling thread (the world's tick loop), from `/proc`.
fn voluntary_switches() -> u64 {
    std::fs::read_to_string("/proc/thread-self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("voluntary_ctxt_switches:"))
                .and_then(|v| v.trim().parse().ok())
        })
        .unwrap_or(0)
}

/// `VmRSS` of `pid`, KiB (0 if it is gone).
fn rss_kib(pid: u32) -> f64 {
    std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("VmRSS:"))
                .and_then(|v| v.split_whitespace().next()?.parse().ok())
        })
        .unwrap_or(0.0)
}
