//! `--replay RECORD`: the record played by `swarm-world replay` (the binary beside this one)
//! on a swarm name of the server's, which the server then serves as it serves a live swarm.
//! Pause and pace go to the player as they go to a world.

use std::path::{Path, PathBuf};
use std::process::{Child, Command};

use std::time::{Duration, Instant};

use anyhow::Context as _;
use swarm_ipc::node::StopFlag;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_monitor::source::Source;

use crate::tracker::Tracker;

/// How long a player may take to read its record and announce the run (a 4 GiB record is read
/// whole first).
const ANNOUNCED_WITHIN: Duration = Duration::from_secs(120);

/// The player failed with this exit code (2: it refused the record, and said why).
#[derive(Debug, thiserror::Error)]
#[error("the replay failed (exit code {0})")]
pub struct PlayerFailed(pub u8);

/// The player of a record, stopped with the server.
pub struct Player {
    child: Child,
    ended: bool,
}

impl Player {
    /// Starts `swarm-world replay RECORD --swarm SWARM --rate RATE --paused`: paused until the
    /// first viewer connects, so that it sees the run from its first step.
    pub fn start(
        record: &Path,
        swarm: &SwarmName,
        rate: f64,
        domain: Option<&str>,
    ) -> anyhow::Result<Self> {
        let world = world_exe()?;
        let mut cmd = Command::new(&world);
        cmd.arg("replay").arg(record).args([
            "--swarm",
            swarm.as_str(),
            "--rate",
            &rate.to_string(),
            "--paused",
        ]);
        if let Some(d) = domain {
            cmd.args(["--domain", d]);
        }
        let child = cmd
            .spawn()
            .with_context(|| format!("cannot start {}", world.display()))?;
        Ok(Self {
            child,
            ended: false,
        })
    }

    /// Waits until the player announced its run on `source` (or failed, or a stop came).
    pub fn announced(
        &mut self,
        source: &mut Source,
        tracker: &mut Tracker,
        stop: &StopFlag,
    ) -> anyhow::Result<()> {
        let deadline = Instant::now() + ANNOUNCED_WITHIN;
        while tracker.app.announcement.is_none() && !stop.is_raised() {
            if self.poll()? {
                anyhow::bail!("the replay ended before it announced its run");
            }
            anyhow::ensure!(
                Instant::now() < deadline,
                "the replay did not announce its run within {ANNOUNCED_WITHIN:?}"
            );
            source.poll(tracker);
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(())
    }

    /// `Err` with the player's exit code when it failed; `Ok(true)` once it ended well.
    pub fn poll(&mut self) -> Result<bool, PlayerFailed> {
        if self.ended {
            return Ok(true);
        }
        match self.child.try_wait() {
            Ok(Some(status)) if status.success() => {
                self.ended = true;
                Ok(true)
            }
            Ok(Some(status)) => {
                self.ended = true;
                Err(PlayerFailed(
                    status
                        .code()
                        .and_then(|c| u8::try_from(c).ok())
                        .unwrap_or(swarm_entry::FAILURE),
                ))
            }
            _ => Ok(false),
        }
    }
}

impl Drop for Player {
    fn drop(&mut self) {
        if self.child.try_wait().ok().flatten().is_none() {
            // SIGTERM, so that the player removes its services on the way out.
            if let Some(pid) = i32::try_from(self.child.id())
                .ok()
                .and_then(rustix::process::Pid::from_raw)
            {
                let _ = rustix::process::kill_process(pid, rustix::process::Signal::TERM);
            }
            let _ = self.child.wait();
        }
    }
}

/// `swarm-world`, beside this executable.
fn world_exe() -> anyhow::Result<PathBuf> {
    let me = std::env::current_exe().context("cannot locate the swarm-foxglove executable")?;
    let world = me.with_file_name("swarm-world");
    anyhow::ensure!(
        world.exists(),
        "--replay plays a record with swarm-world, which is not beside {} (build the workspace: cargo build --release)",
        me.display()
    );
    Ok(world)
}
