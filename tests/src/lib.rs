//! The harness of the cross-process tests: finds (and builds, once) the real binaries, gives
//! every test a unique swarm name, keeps every child in a guard that kills and reaps it, polls
//! with deadlines instead of sleeping, and checks that a swarm left nothing in shared memory.
//!
//! It is *not* a test itself; the tests are in `tests/processes.rs`.

#![allow(clippy::missing_panics_doc)] // a harness that cannot set up is a failed test

pub mod failing;
pub mod hosts;

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::Once;
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::{Duration, Instant};

/// The directory of the binaries under test (`target/<profile>`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test> → target/<profile>
    exe.parent()
        .and_then(|d| d.parent())
        .expect("target dir")
        .to_path_buf()
}

/// Path of binary `name`, built once per test run with the profile of the tests themselves
/// (a test package cannot depend on another package's binaries).
pub fn bin(name: &str) -> PathBuf {
    static BUILD: Once = Once::new();
    BUILD.call_once(|| {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        // Every package set resolves one feature set (hack/Cargo.toml), so this reuses every
        // dependency the tests were built with and rebuilds nothing under a running test.
        cmd.args(["build", "--quiet", "--workspace", "--bins"]);
        if bin_dir().ends_with("release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("cargo runs");
        assert!(status.success(), "building the binaries failed");
    });
    bin_dir().join(name)
}

/// The far host's domain of the tests that split a swarm over two domains (one name for every
/// test, so iceoryx2's per-domain management file is one file, not one per run).
pub const FAR_DOMAIN: &str = "t-far-host";

std::thread_local! {
    /// The swarms this test's thread named: what a failing test leaves of them is removed.
    static NAMED: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
    /// The child guards this thread holds: the last one dropped while a test fails cleans up,
    /// once (a 256-robot test that cleaned at every guard spent four minutes doing it).
    static GUARDS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// A swarm name no other test (or earlier run) uses.
pub fn unique_swarm(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    let name = format!(
        "t-{tag}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    );
    NAMED.with(|n| n.borrow_mut().push(name.clone()));
    name
}

/// `swarm` as the transport takes it: the tests hold names as the command lines they build
/// do, and check them where they reach the transport.
pub fn swarm_name(swarm: &str) -> swarm_ipc::wire::service_names::SwarmName {
    swarm.parse().expect("a test's swarm name is a swarm name")
}

/// Removes what the dead processes of this thread's swarms left, in both test domains: a test
/// that fails never reaches its own clean-up, and its swarm's files would stay in `/dev/shm`.
fn clean_named_swarms() {
    let world = bin_dir().join("swarm-world");
    NAMED.with(|n| {
        for swarm in n.borrow().iter() {
            for domain in ["", FAR_DOMAIN] {
                let _ = Command::new(&world)
                    .args(["clean", "--swarm", swarm, "--domain", domain])
                    .stdin(Stdio::null())
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status();
            }
        }
    });
}

/// A child process that is killed and reaped when dropped, whatever the test did. Its stdout
/// and stderr are drained as it runs: a child that writes more than a pipe holds (a 256-robot
/// summary is hundreds of kilobytes) would otherwise block before it could exit.
pub struct ChildGuard {
    child: Option<Child>,
    drains: Option<(Drain, Drain)>,
    /// What it was, for messages.
    pub label: String,
}

/// What a thread reading one pipe has read so far, and whether it reached the end.
type Drain = std::sync::Arc<(std::sync::Mutex<Vec<u8>>, std::sync::atomic::AtomicBool)>;

fn drain(pipe: Option<impl std::io::Read + Send + 'static>) -> Drain {
    let shared: Drain = Drain::default();
    let out = shared.clone();
    std::thread::spawn(move || {
        if let Some(mut p) = pipe {
            let mut chunk = [0u8; 8192];
            while let Ok(n @ 1..) = p.read(&mut chunk) {
                out.0
                    .lock()
                    .expect("drain lock")
                    .extend_from_slice(&chunk[..n]);
            }
        }
        out.1.store(true, Ordering::Release);
    });
    shared
}

/// What `d` read, once its pipe ended or `by` passed: a grandchild that keeps the pipe open
/// (a script's leftover process) must not hang the test.
fn drained(d: &Drain, by: Instant) -> Vec<u8> {
    while !d.1.load(Ordering::Acquire) && Instant::now() < by {
        std::thread::sleep(Duration::from_millis(5));
    }
    std::mem::take(&mut *d.0.lock().expect("drain lock"))
}

impl ChildGuard {
    /// Starts `cmd`, stdout and stderr piped.
    pub fn spawn(mut cmd: Command, label: &str) -> Self {
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {label}: {e}"));
        let drains = (drain(child.stdout.take()), drain(child.stderr.take()));
        GUARDS.with(|g| g.set(g.get() + 1));
        Self {
            child: Some(child),
            drains: Some(drains),
            label: label.to_owned(),
        }
    }

    /// The exit status and everything it wrote, once it has exited.
    fn output(&mut self, mut child: Child) -> Output {
        let status = child.wait().expect("wait");
        let (out, err) = self.drains.take().expect("drained once");
        let by = Instant::now() + Duration::from_secs(2);
        Output {
            status,
            stdout: drained(&out, by),
            stderr: drained(&err, by),
        }
    }

    /// What it has written to stderr so far, for a failure message.
    pub fn stderr_so_far(&self) -> String {
        self.drains.as_ref().map_or_else(String::new, |(_, err)| {
            String::from_utf8_lossy(&err.0.lock().expect("drain lock")).into_owned()
        })
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.as_ref().expect("not yet waited").id()
    }

    /// Whether it is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(
            self.child.as_mut().expect("not yet waited").try_wait(),
            Ok(None)
        )
    }

    /// Sends `signal` (e.g. "INT", "TERM", "STOP").
    pub fn signal(&self, signal: &str) {
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &self.pid().to_string()])
            .status();
        assert!(
            status.is_ok_and(|s| s.success()),
            "kill -{signal} {} failed",
            self.label
        );
    }

    /// Waits for it to exit on its own within `timeout`, and returns its output; kills it and
    /// fails the test if it does not.
    pub fn wait(mut self, timeout: Duration) -> Output {
        let deadline = Instant::now() + timeout;
        let mut child = self.child.take().expect("waited once");
        loop {
            if child.try_wait().expect("try_wait").is_some() {
                return self.output(child);
            }
            if Instant::now() >= deadline {
                let _ = child.kill();
                let out = self.output(child);
                panic!(
                    "{} did not exit within {timeout:?}; stderr: {}",
                    self.label,
                    String::from_utf8_lossy(&out.stderr)
                );
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        let last = GUARDS.with(|g| {
            g.set(g.get().saturating_sub(1));
            g.get() == 0
        });
        if last && std::thread::panicking() {
            clean_named_swarms();
        }
    }
}

/// `scripts/run-swarm.sh` with `args`, as a terminal's foreground job: in a process group of
/// its own (Ctrl-C signals the whole group) and with SIGINT at its default (a shell that
/// inherits it ignored, as a job started in the background of a non-interactive shell does,
/// cannot trap it).
pub fn launch_script(args: &[&str], env: &[(&str, &str)]) -> ChildGuard {
    use std::os::unix::process::CommandExt as _;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    built_for_scripts(&root, args.contains(&"--debug"));
    let mut cmd = Command::new("env");
    cmd.args(["--default-signal=INT", "bash"]);
    cmd.arg(root.join("scripts/run-swarm.sh")).args(args);
    cmd.envs(env.iter().copied());
    cmd.process_group(0);
    ChildGuard::spawn(cmd, "run-swarm.sh")
}

/// Builds what `run-swarm.sh` builds, once per test binary and profile, before any script of
/// the binary starts: scripts that started together waited on cargo's lock in silence while
/// one of them built, and a silent minute on a loaded machine read as a hung script. cargo's
/// own progress shows on the test's stderr; a failed build fails the test.
fn built_for_scripts(root: &std::path::Path, debug: bool) {
    static BUILT: [std::sync::OnceLock<bool>; 2] =
        [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
    let ok = BUILT[usize::from(debug)].get_or_init(|| {
        let mut cmd = Command::new(root.join("scripts/build.sh"));
        if debug {
            cmd.arg("--debug");
        }
        cmd.args(["swarm-world", "swarm-agent", "swarm-monitor"])
            .stdin(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    });
    assert!(*ok, "scripts/build.sh failed (its output is above)");
}

/// Waits until `count` processes of `swarm` run, for as long as the script started by
/// [`launch_script`] makes progress: it builds the binaries first, which on a loaded machine
/// took longer than any fixed wait, and its build prints as it goes. It fails after
/// [`NO_PROGRESS`] with neither a new line from the script nor a new process.
pub fn wait_for_script_start(script: &ChildGuard, swarm: &str, count: usize) {
    let mut seen = (0, 0);
    let mut since = Instant::now();
    loop {
        let now = (processes_of(swarm).len(), script.stderr_so_far().len());
        if now.0 >= count {
            return;
        }
        if now != seen {
            seen = now;
            since = Instant::now();
        }
        assert!(
            since.elapsed() < NO_PROGRESS,
            "{count} processes of swarm '{swarm}' did not start ({} running), and the script said nothing new for {NO_PROGRESS:?}: {}",
            now.0,
            script.stderr_so_far()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Presses Ctrl-C on a script started by [`launch_script`] and asserts that it exits 130 and
/// every process of `swarm` is gone within `within`, saying what still runs if not.
pub fn ctrl_c(mut script: ChildGuard, swarm: &str, within: Duration) {
    let group = format!("-{}", script.pid());
    let sent = Command::new("kill").args(["-INT", "--", &group]).status();
    assert!(sent.is_ok_and(|s| s.success()), "kill -INT {group} failed");
    if !wait_until(within, || !script.is_running()) {
        let ps = Command::new("ps")
            .args(["-eo", "pid,ppid,pgid,stat,etime,args"])
            .output()
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default();
        let related: Vec<&str> = ps
            .lines()
            .filter(|l| l.contains(swarm) || l.contains("run-swarm"))
            .collect();
        panic!(
            "run-swarm.sh still runs {within:?} after Ctrl-C:\n{}",
            related.join("\n")
        );
    }
    let out = script.wait(Duration::from_secs(5));
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        wait_until(within, || processes_of(swarm).is_empty()),
        "{} processes of {swarm} left",
        processes_of(swarm).len()
    );
}

/// `swarm-world` with `args`.
pub fn world(args: &[&str]) -> Command {
    let mut cmd = Command::new(bin("swarm-world"));
    cmd.args(args);
    cmd
}

/// `swarm-world run --backend processes --swarm SWARM` with `args`: a world of the processes
/// backend, waiting for agents the test starts (or, with `--spawn-agents`, starting them).
pub fn processes_world(swarm: &str, args: &[&str]) -> Command {
    let mut cmd = world(&processes_args(swarm));
    cmd.args(args);
    cmd
}

/// The arguments that make `swarm-world` a processes world of `swarm`, for a command a test
/// builds around another program (a world inside a test's network namespace).
pub fn processes_args(swarm: &str) -> [&str; 5] {
    ["run", "--backend", "processes", "--swarm", swarm]
}

/// `swarm-agent --swarm swarm --id id`.
pub fn agent(swarm: &str, id: u32) -> Command {
    let mut cmd = Command::new(bin("swarm-agent"));
    cmd.args(["--swarm", swarm, "--id", &id.to_string()]);
    cmd
}

/// Polls `condition` until it holds or `timeout` passes; returns whether it held.
pub fn wait_until(timeout: Duration, mut condition: impl FnMut() -> bool) -> bool {
    let deadline = Instant::now() + timeout;
    loop {
        if condition() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// The JSON summary a run printed.
pub fn summary(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "run failed ({}): {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON object ({e}): {}",
            String::from_utf8_lossy(&out.stdout)
        )
    })
}

/// The longest a test waits for a whole run.
pub const LONG_RUN: Duration = Duration::from_secs(120);

/// Starts `swarm-world run` on the processes backend with spawned agents, `args` and `--json`.
pub fn spawned_world(swarm: &str, args: &[&str]) -> ChildGuard {
    ChildGuard::spawn(world(&spawned_run_args(swarm, args)), "world")
}

/// The arguments of `swarm-world` for [`spawned_world`]: `args` run on the processes backend
/// with spawned agents in `swarm`, the summary in JSON.
pub fn spawned_run_args<'a>(swarm: &'a str, args: &[&'a str]) -> Vec<&'a str> {
    let mut all = vec![
        "run",
        "--backend",
        "processes",
        "--spawn-agents",
        "--swarm",
        swarm,
    ];
    all.extend_from_slice(args);
    all.push("--json");
    all
}

/// Runs `args` on the processes backend with spawned agents and returns the summary.
pub fn spawned_run(swarm: &str, args: &[&str]) -> serde_json::Value {
    let mut all = args.to_vec();
    all.extend_from_slice(&["--tick-deadline-ms", "10000"]);
    summary(&spawned_world(swarm, &all).wait(LONG_RUN))
}

/// The in-process digest of `cfg` run for `steps`.
pub fn in_process_digest_of(cfg: &swarm_common::run::config::Config, steps: u64) -> String {
    let mut cfg = cfg.clone();
    cfg.steps = steps;
    let mut sim = swarm_common::run::sim::Simulation::new(&cfg).expect("a valid configuration");
    sim.run_with(|_| {});
    sim.digest().hex()
}

/// The in-process digest of a run with `args` (a `run` subcommand line without `--json`).
pub fn in_process_digest(args: &[&str]) -> String {
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.push("--json");
    let out = world(&all).output().expect("swarm-world runs");
    summary(&out)["trajectory_digest"]
        .as_str()
        .expect("digest")
        .to_owned()
}

/// Asserts that `swarm` holds nothing in shared memory (nodes, services), polling briefly:
/// processes that just exited may still be releasing their resources.
pub fn assert_swarm_clean(swarm: &str) {
    let mut last = String::new();
    let root = swarm_ipc::domain::root_dir(&swarm_name(swarm)).expect("the user's directory");
    let clean = wait_until(Duration::from_secs(5), || {
        match swarm_ipc::clean::inspect(&swarm_name(swarm), false) {
            // Not even an empty directory.
            Ok(left) if left.is_empty() && std::path::Path::new(&root).exists() => {
                last = format!("the empty directory {root}");
                false
            }
            Ok(left) if left.is_empty() => true,
            Ok(left) => {
                last = format!("{left:?}");
                false
            }
            Err(e) => {
                last = e.to_string();
                false
            }
        }
    });
    assert!(clean, "swarm '{swarm}' left resources behind: {last}");
}

/// Pids of live `swarm-*` processes (world, agents, monitor) whose command line names
/// `swarm` (zombies excluded).
pub fn processes_of(swarm: &str) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(Result::ok)
        .filter_map(|e| e.file_name().to_str().and_then(|n| n.parse::<u32>().ok()))
        .filter(|pid| {
            let cmd = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
            let zombie = stat
                .rsplit(')')
                .next()
                .is_some_and(|rest| rest.trim_start().starts_with('Z'));
            let ours = std::fs::read_to_string(format!("/proc/{pid}/comm"))
                .is_ok_and(|c| c.starts_with("swarm-"));
            ours && !zombie && cmd.split(|&b| b == 0).any(|arg| arg == swarm.as_bytes())
        })
        .collect()
}

/// CPU time (user + system) a process has used so far.
pub fn cpu_time(pid: u32) -> Duration {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit(')')
        .next()
        .unwrap_or("")
        .split_whitespace()
        .collect();
    // Fields after the command: state is [0]; utime and stime are fields 14 and 15 of stat.
    let ticks: u64 = [11, 12]
        .iter()
        .filter_map(|&i| fields.get(i)?.parse::<u64>().ok())
        .sum();
    // The kernel reports clock ticks of 1/100 s on Linux (USER_HZ).
    Duration::from_millis(ticks * 10)
}

/// A tmux server of its own (a unique socket), killed with everything in it when dropped: the
/// monitor needs a real terminal, and tmux gives one whose screen a test can read.
pub struct Tmux {
    socket: String,
}

impl Tmux {
    /// Starts `command` in a detached `width`×`height` session.
    pub fn start(command: &str, width: u16, height: u16) -> Self {
        static N: AtomicU32 = AtomicU32::new(0);
        let socket = format!(
            "swarm-test-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        );
        let status = Command::new("tmux")
            .args([
                "-L",
                &socket,
                "new-session",
                "-d",
                "-s",
                "m",
                "-x",
                &width.to_string(),
                "-y",
                &height.to_string(),
                command,
            ])
            .status()
            .expect("tmux runs (it is part of this machine image)");
        assert!(status.success(), "tmux new-session failed");
        Self { socket }
    }

    /// The screen, as text.
    pub fn screen(&self) -> String {
        let out = Command::new("tmux")
            .args(["-L", &self.socket, "capture-pane", "-p", "-t", "m"])
            .output();
        out.map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
            .unwrap_or_default()
    }

    /// Types `keys` (tmux key names).
    pub fn keys(&self, keys: &[&str]) {
        let mut args = vec!["-L", &self.socket, "send-keys", "-t", "m"];
        args.extend_from_slice(keys);
        let _ = Command::new("tmux").args(args).status();
    }
}

impl Tmux {
    /// Resizes the terminal, as a user dragging the window would.
    pub fn resize(&self, width: u16, height: u16) {
        let _ = Command::new("tmux")
            .args([
                "-L",
                &self.socket,
                "resize-window",
                "-t",
                "m",
                "-x",
                &width.to_string(),
                "-y",
                &height.to_string(),
            ])
            .status();
    }
}

impl Drop for Tmux {
    /// Kills the server and waits (up to 30 s) for the program in its pane to be gone: a hung-up
    /// program dies a while later on a busy machine, and what it leaves behind is a dead
    /// process's only once it has died.
    fn drop(&mut self) {
        let pane = Command::new("tmux")
            .args([
                "-L",
                &self.socket,
                "display-message",
                "-p",
                "-t",
                "m",
                "#{pane_pid}",
            ])
            .stderr(Stdio::null())
            .output()
            .ok()
            .and_then(|o| {
                String::from_utf8_lossy(&o.stdout)
                    .trim()
                    .parse::<u32>()
                    .ok()
            });
        let _ = Command::new("tmux")
            .args(["-L", &self.socket, "kill-server"])
            .stderr(Stdio::null())
            .status();
        if let Some(pid) = pane {
            wait_until(Duration::from_secs(30), || {
                !swarm_ipc::liveness::process_alive(pid)
            });
        }
    }
}

/// Waits for agents to exit on their own after their world ended (they stop at its last tick),
/// killing any that do not within 5 s.
pub fn finish(agents: Vec<ChildGuard>) {
    for a in agents {
        if a.child.is_some() {
            let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                a.wait(Duration::from_secs(5))
            }));
        }
    }
}

/// Matches each injected fault `(robot id, unix ms)` with the first event of `kind` for that
/// robot stamped at or after it (within 2 s), each event used once. Returns the latencies of
/// the matched faults (ms) and the faults nothing matched, so a report can name them.
pub fn match_faults(
    injected: &[(u64, f64)],
    events: &[serde_json::Value],
    kind: &str,
) -> (Vec<f64>, Vec<(u64, f64)>) {
    let stamp = |e: &serde_json::Value| {
        e["detail"]
            .as_str()
            .and_then(|d| d.split("unix_ms=").nth(1))
            .and_then(|t| t.split(|c: char| !(c.is_ascii_digit() || c == '.')).next())
            .and_then(|t| t.parse::<f64>().ok())
    };
    let mut used = vec![false; events.len()];
    let (mut latencies, mut missed) = (Vec::new(), Vec::new());
    for &(id, at) in injected {
        let hit = events.iter().enumerate().find(|(i, e)| {
            !used[*i]
                && e["kind"] == kind
                && e["id"] == id
                && stamp(e).is_some_and(|t| t >= at && t <= at + 2_000.0)
        });
        match hit {
            Some((i, e)) => {
                used[i] = true;
                latencies.push(stamp(e).unwrap_or(at) - at);
            }
            None => missed.push((id, at)),
        }
    }
    (latencies, missed)
}

/// Waits until the world of `swarm` is past `tick`, and returns the tick it is at; fails the
/// test with the world's stderr if it exits first.
pub fn wait_for_tick(swarm: &str, tick: u64, w: &mut ChildGuard) -> u64 {
    wait_for_tick_of(swarm, tick, w, &mut [])
}

/// [`wait_for_tick`] for a world whose agents the test started: a failure also says which
/// robots hold no node in the swarm and what every agent that exited or spoke said.
pub fn wait_for_tick_of(
    swarm: &str,
    tick: u64,
    w: &mut ChildGuard,
    agents: &mut [ChildGuard],
) -> u64 {
    let mut watch =
        swarm_ipc::watch::StatusWatch::new(&swarm_name(swarm)).expect("watch the status");
    // Paced by the machine: the wait goes on while the world makes progress (robots joining,
    // ticks passing), and fails after a minute without any.
    let mut progress = (0, 0);
    let mut since = Instant::now();
    loop {
        let now = watch.latest().map_or((0, 0), |s| (s.joined, s.tick));
        if now.1 > tick {
            return now.1;
        }
        if !w.is_running() || since.elapsed() > NO_PROGRESS {
            break;
        }
        if now != progress {
            progress = now;
            since = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    if !w.is_running() {
        let w = std::mem::replace(w, ChildGuard::spawn(Command::new("true"), "placeholder"));
        let out = w.wait(Duration::from_secs(1));
        panic!(
            "the world exited before tick {tick} ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // The world's log ends with what its agents (whose stderr is the world's) said: why a robot
    // did not join is in there.
    let log = w.stderr_so_far();
    let tail: Vec<&str> = log.lines().rev().take(20).collect();
    panic!(
        "the world never reached tick {tick}: no progress for {NO_PROGRESS:?} (last status {:?}); the world's log ends:\n{}{}",
        watch.latest(),
        tail.into_iter().rev().collect::<Vec<_>>().join("\n"),
        agents_report(swarm, agents)
    );
}

/// Which of `agents` (robots 1, 2, … in order) hold no node in `swarm`, and what those that
/// exited or wrote anything said.
fn agents_report(swarm: &str, agents: &mut [ChildGuard]) -> String {
    use std::fmt::Write as _;
    if agents.is_empty() {
        return String::new();
    }
    let nodes = swarm_ipc::clean::inspect(&swarm_name(swarm), false)
        .map(|l| l.alive_nodes)
        .unwrap_or_default();
    let mut out = String::from("\nagents:");
    for (i, a) in agents.iter_mut().enumerate() {
        let id = i + 1;
        let held = nodes.iter().any(|n| n.contains(&format!("/agent/{id} ")));
        let said = a.stderr_so_far();
        let running = a.is_running();
        if !held || !running || !said.is_empty() {
            let _ = write!(
                out,
                "\n  robot {id} (pid {}): {}, {}; said: {}",
                a.pid(),
                if running { "running" } else { "exited" },
                if held {
                    "holds its node"
                } else {
                    "holds no node"
                },
                said.trim_end()
            );
        }
    }
    out
}

/// How long a wait paced by the machine goes on without any progress before it fails.
pub const NO_PROGRESS: Duration = Duration::from_secs(60);

/// The events of `kind` in a run summary.
pub fn events_of<'a>(s: &'a serde_json::Value, kind: &str) -> Vec<&'a serde_json::Value> {
    s["events"]
        .as_array()
        .expect("a summary lists its events")
        .iter()
        .filter(|e| e["kind"] == kind)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue_12_a_detection_just_after_the_kill_is_matched_and_a_miss_is_named() {
        let ev = |id: u64, kind: &str, t: f64| serde_json::json!({"id": id, "kind": kind, "detail": format!("process gone; unix_ms={t:.1}")});
        let events = [
            ev(1, "died", 1000.4),
            ev(2, "hung", 2000.0),
            ev(1, "died", 5000.0),
        ];
        // The kill was timed before it was sent: a detection 0.4 ms later is its own.
        let (lat, missed) = match_faults(&[(1, 1000.0), (3, 1500.0)], &events, "died");
        assert_eq!(lat.len(), 1);
        assert!((lat[0] - 0.4).abs() < 1e-9);
        assert_eq!(missed, [(3, 1500.0)]);
        // An event from before the fault is not its detection.
        let (lat, missed) = match_faults(&[(2, 2000.5)], &events, "hung");
        assert!(lat.is_empty());
        assert_eq!(missed.len(), 1);
    }
}
