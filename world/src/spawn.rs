//! Agents the world starts itself (`--spawn-agents`): found next to the world's executable,
//! killed and reaped whatever way the run ends.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context as _;
use swarm_common::model::id::RobotId;
use swarm_ipc::wire::service_names::SwarmName;

/// The `swarm-agent` executable beside this one.
pub fn agent_executable() -> anyhow::Result<PathBuf> {
    let me = std::env::current_exe().context("cannot locate the swarm-world executable")?;
    let agent = me.with_file_name(format!("swarm-agent{}", std::env::consts::EXE_SUFFIX));
    if agent.is_file() {
        Ok(agent)
    } else {
        anyhow::bail!(
            "--spawn-agents needs swarm-agent next to swarm-world, but {} does not exist (build it with `cargo build -p swarm-agent`)",
            agent.display()
        )
    }
}

/// Checks an `--agent-exe`: an executable file, said in one line before anything starts.
pub fn check_agent_exe(path: &Path) -> Result<(), String> {
    check_exe(path, "--agent-exe")
}

/// The executable at `path`, checked and made absolute (a bare name would otherwise be looked
/// for on the PATH, not where it was checked); `what` names it in the one-line refusal.
pub fn resolve_exe(path: &Path, what: &str) -> Result<PathBuf, String> {
    check_exe(path, what)?;
    std::fs::canonicalize(path).map_err(|e| format!("{what} {}: {e}", path.display()))
}

fn check_exe(path: &Path, what: &str) -> Result<(), String> {
    use std::os::unix::fs::PermissionsExt as _;
    let bad = |why: &str| format!("{what} {}: {why}", path.display());
    let meta = std::fs::metadata(path).map_err(|e| bad(&e.to_string()))?;
    if !meta.is_file() {
        return Err(bad("not a file"));
    }
    if meta.permissions().mode() & 0o111 == 0 {
        return Err(bad("not executable (chmod +x it)"));
    }
    Ok(())
}

/// How long a new run waits for the agents of a dead world's run to leave before it starts its
/// own: they wait for a world that resumes their run, and leave once they read that this one
/// does not (within a few polls of 20 ms).
const OLD_AGENTS_GO_WITHIN: Duration = Duration::from_secs(3);

/// Waits, up to 3 s (`OLD_AGENTS_GO_WITHIN`), until no process holds the name of any of the `robots`
/// robots (`holder` says who does), calling `serve` while it waits. Agents started while an old
/// one still held the name would be refused it.
pub fn let_old_agents_go(
    robots: usize,
    holder: impl Fn(RobotId) -> Option<u32>,
    mut serve: impl FnMut(),
) {
    let deadline = Instant::now() + OLD_AGENTS_GO_WITHIN;
    while RobotId::all(robots).any(|id| holder(id).is_some()) && Instant::now() < deadline {
        serve();
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Agent processes of one run; dropping it kills and reaps any still running.
#[derive(Debug, Default)]
pub struct Agents {
    children: Vec<(RobotId, Child)>,
}

impl Agents {
    /// Starts robots `ids` of `swarm`. Each waits for its world as long as the world waits for
    /// it (`join_timeout`, handed down as `SWARM_AGENT_WAIT_S`). `between` runs after every few
    /// starts: the world serves its announcement there, so the first agents read it while the
    /// last are still starting.
    pub fn spawn<'a>(
        swarm: &SwarmName,
        exe: impl Fn(RobotId) -> &'a Path,
        ids: impl IntoIterator<Item = RobotId>,
        join_timeout: Duration,
        mut between: impl FnMut(),
    ) -> anyhow::Result<Self> {
        let mut agents = Self::default();
        let wait = join_timeout.as_secs_f64().to_string();
        for id in ids {
            if agents.children.len() % 16 == 15 {
                between();
            }
            let exe = exe(id);
            let mut cmd = Command::new(exe);
            cmd.args(["--swarm", swarm.as_str(), "--id", &id.to_string()])
                .env("SWARM_AGENT_WAIT_S", &wait);
            let domain = swarm_ipc::domain::current();
            if !domain.is_empty() {
                cmd.args(["--domain", domain]);
            }
            let child = cmd
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .spawn()
                .with_context(|| format!("cannot start {} for robot {id}", exe.display()))?;
            agents.children.push((id, child));
        }
        Ok(agents)
    }

    /// The first agent that has exited, with how.
    pub fn exited(&mut self) -> Option<(RobotId, std::process::ExitStatus)> {
        self.children
            .iter_mut()
            .find_map(|(id, c)| c.try_wait().ok().flatten().map(|s| (*id, s)))
    }

    /// Waits up to `grace` for every agent to exit on its own, then kills the rest.
    pub fn reap(&mut self, grace: Duration) {
        let deadline = Instant::now() + grace;
        while Instant::now() < deadline
            && self
                .children
                .iter_mut()
                .any(|(_, c)| matches!(c.try_wait(), Ok(None)))
        {
            std::thread::sleep(Duration::from_millis(5));
        }
        for (_, c) in &mut self.children {
            if matches!(c.try_wait(), Ok(None)) {
                let _ = c.kill();
            }
            let _ = c.wait();
        }
        self.children.clear();
    }
}

impl Drop for Agents {
    fn drop(&mut self) {
        self.reap(Duration::ZERO);
    }
}
