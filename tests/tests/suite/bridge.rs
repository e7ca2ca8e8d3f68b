//! A swarm across hosts: two iceoryx2 domains on this machine (they share no memory, as two
//! machines would not), joined by two `swarm-bridge` processes over TCP on 127.0.0.1.

use std::process::Command;
use std::sync::atomic::{AtomicU16, Ordering};
use std::time::{Duration, Instant};

use swarm_tests::hosts::Hosts;
use swarm_tests::{
    ChildGuard, assert_swarm_clean, bin, events_of, finish, in_process_digest, summary,
    unique_swarm, wait_for_tick, wait_until, world,
};
use swarm_tests::{processes_args, processes_world};

const LONG: Duration = Duration::from_secs(300);

/// The far host's domain (each test has its own swarm in it).
const FAR: &str = swarm_tests::FAR_DOMAIN;

/// A TCP port for this test's bridges.
fn port() -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let base = 20_000 + u16::try_from(std::process::id() % 20_000).unwrap_or(0);
    base + NEXT.fetch_add(1, Ordering::Relaxed)
}

fn home_bridge(swarm: &str, hosts: &Hosts) -> ChildGuard {
    let mut cmd = hosts.home(&bin("swarm-bridge"));
    cmd.args(["--swarm", swarm, "--listen", &hosts.listen()]);
    if hosts.listens_beyond_loopback() {
        cmd.arg("--allow-remote");
    }
    ChildGuard::spawn(cmd, "bridge on the world's host")
}

fn far_bridge(swarm: &str, hosts: &Hosts, robots: &str) -> ChildGuard {
    far_bridge_with(swarm, hosts, robots, &[])
}

fn far_bridge_with(swarm: &str, hosts: &Hosts, robots: &str, extra: &[&str]) -> ChildGuard {
    let mut cmd = hosts.far(&bin("swarm-bridge"));
    cmd.args([
        "--swarm",
        swarm,
        "--connect",
        &hosts.connect(),
        "--robots",
        robots,
        "--domain",
        FAR,
        "--host",
        "far",
        "--wait-s",
        "120",
    ])
    .args(extra);
    ChildGuard::spawn(cmd, "bridge on the far host")
}

/// How long an agent of these tests waits for its world: a far host's world (its bridge) exists
/// only once the world's host has answered, which on a loaded 2-core machine with 64 agents
/// starting takes longer than an agent's default 10 s.
const AGENT_WAIT_S: &str = "120";

fn far_agent(swarm: &str, id: u32, hosts: &Hosts) -> ChildGuard {
    let mut cmd = hosts.far(&bin("swarm-agent"));
    cmd.args(["--swarm", swarm, "--id", &id.to_string(), "--domain", FAR])
        .env("SWARM_AGENT_WAIT_S", AGENT_WAIT_S);
    ChildGuard::spawn(cmd, &format!("far agent {id}"))
}

/// A world waiting for `robots` agents, with `extra` run flags.
fn waiting_world(swarm: &str, robots: u32, extra: &[&str], hosts: &Hosts) -> ChildGuard {
    let n = robots.to_string();
    let mut cmd = hosts.home(&bin("swarm-world"));
    cmd.args(processes_args(swarm))
        .args(["--robots", &n, "--json", "--join-timeout", "180"])
        .args(extra);
    ChildGuard::spawn(cmd, "world")
}

/// World, both bridges and every agent: robots 1..=local on the world's host, the rest far.
struct Split {
    world: ChildGuard,
    home: ChildGuard,
    far: ChildGuard,
    near_agents: Vec<ChildGuard>,
    far_agents: Vec<ChildGuard>,
    /// Last: the processes go before their hosts.
    hosts: Hosts,
}

fn split(swarm: &str, robots: u32, local: u32, extra: &[&str]) -> Split {
    split_over(swarm, (robots, local), extra, Hosts::loopback(port()), &[])
}

/// [`split`] over `hosts`, with `far_extra` flags for the far bridge.
fn split_over(
    swarm: &str,
    (robots, local): (u32, u32),
    extra: &[&str],
    hosts: Hosts,
    far_extra: &[&str],
) -> Split {
    let world = waiting_world(swarm, robots, extra, &hosts);
    let home = home_bridge(swarm, &hosts);
    let near_agents = (1..=local)
        .map(|i| {
            let mut cmd = hosts.home(&bin("swarm-agent"));
            cmd.args(["--swarm", swarm, "--id", &i.to_string()])
                .env("SWARM_AGENT_WAIT_S", AGENT_WAIT_S);
            ChildGuard::spawn(cmd, &format!("agent {i}"))
        })
        .collect();
    let far = far_bridge_with(swarm, &hosts, &format!("{}-{robots}", local + 1), far_extra);
    let far_agents = (local + 1..=robots)
        .map(|i| far_agent(swarm, i, &hosts))
        .collect();
    Split {
        world,
        home,
        far,
        near_agents,
        far_agents,
        hosts,
    }
}

/// Waits for `guard`'s process to exit within `timeout` and returns its output, leaving a
/// finished placeholder in its place (the rest of the split is still dropped, and reaped, as a
/// whole).
fn wait_out(guard: &mut ChildGuard, timeout: Duration) -> std::process::Output {
    std::mem::replace(
        guard,
        ChildGuard::spawn(Command::new("true"), "placeholder"),
    )
    .wait(timeout)
}

/// Asserts that the far domain holds nothing of `swarm`.
fn assert_far_clean(swarm: &str) {
    let mut last = String::new();
    let clean = wait_until(Duration::from_secs(5), || {
        let out = world(&["clean", "--swarm", swarm, "--domain", FAR, "--dry-run"])
            .output()
            .expect("swarm-world clean runs");
        last = String::from_utf8_lossy(&out.stdout).into_owned();
        out.status.success()
    });
    assert!(clean, "the far domain kept resources of '{swarm}': {last}");
}

fn end(s: Split) {
    let _ = s.home.wait(Duration::from_secs(10));
    let _ = s.far.wait(Duration::from_secs(10));
    finish(s.near_agents);
    finish(s.far_agents);
}

#[test]
fn issue_13_a_swarm_over_two_hosts_gives_the_in_process_trajectory() {
    for (robots, local) in [(8u32, 4u32), (64, 32)] {
        let swarm = unique_swarm("two-hosts");
        let steps = if robots == 8 { "600" } else { "200" };
        let mut s = split(&swarm, robots, local, &["--steps", steps]);
        let out = wait_out(&mut s.world, LONG);
        let got = summary(&out);
        let n = robots.to_string();
        assert_eq!(
            got["trajectory_digest"],
            in_process_digest(&["--robots", &n, "--steps", steps]).as_str(),
            "{robots} robots over two hosts"
        );
        end(s);
        assert_swarm_clean(&swarm);
        assert_far_clean(&swarm);
    }
}

#[test]
fn issue_13_the_script_runs_two_hosts_on_one_machine_and_ends_with_the_worlds_json() {
    let swarm = unique_swarm("script");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut cmd = Command::new("bash");
    cmd.arg(root.join("scripts/two-hosts.sh"));
    if !swarm_tests::bin_dir().ends_with("release") {
        cmd.arg("--debug");
    }
    let port = port().to_string();
    cmd.args(["-n", "6", "--port", &port, "--swarm", &swarm, "--"]);
    cmd.args(["--steps", "300", "--json"]);
    cmd.env("SWARM_AGENT_WAIT_S", AGENT_WAIT_S);
    let _ = bin("swarm-bridge");
    let out = ChildGuard::spawn(cmd, "two-hosts.sh").wait(Duration::from_secs(600));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let got = summary(&out);
    assert_eq!(
        got["trajectory_digest"],
        in_process_digest(&["--robots", "6", "--steps", "300"]).as_str()
    );
    assert_swarm_clean(&swarm);
}

#[test]
fn issue_13_a_killed_far_agent_is_evicted_at_once_and_its_restart_rejoins() {
    let swarm = unique_swarm("far-kill");
    let mut s = split(&swarm, 4, 2, &["--steps", "900", "--rate", "200"]);
    wait_for_tick(&swarm, 100, &mut s.world);
    let killed_at = Instant::now();
    s.far_agents[1].signal("KILL");
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    assert!(
        wait_until(Duration::from_secs(10), || watch
            .latest()
            .is_some_and(|st| st.alive == 3)),
        "the far robot 4 was not evicted"
    );
    let took = killed_at.elapsed();
    s.far_agents[1] = far_agent(&swarm, 4, &s.hosts);
    assert!(
        wait_until(Duration::from_secs(30), || watch
            .latest()
            .is_some_and(|st| st.alive == 4)),
        "the far robot 4 did not rejoin"
    );
    drop(watch);
    let out = wait_out(&mut s.world, LONG);
    let got = summary(&out);
    assert_eq!(got["steps"], 900);
    let died = events_of(&got, "died");
    assert!(died.len() == 1 && died[0]["id"] == 4, "{}", got["events"]);
    assert!(
        died[0]["detail"].as_str().unwrap().contains("host 'far'"),
        "{}",
        died[0]["detail"]
    );
    assert_eq!(events_of(&got, "rejoined").len(), 1, "{}", got["events"]);
    // As fast as a local death: the far bridge watches its agents every 2 ms.
    assert!(took < Duration::from_secs(5), "eviction took {took:?}");
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

#[test]
fn issue_13_a_lost_far_host_is_evicted_the_run_goes_on_and_a_bridge_that_comes_back_rejoins() {
    let swarm = unique_swarm("far-lost");
    let mut s = split(&swarm, 4, 2, &["--steps", "1200", "--rate", "200"]);
    wait_for_tick(&swarm, 100, &mut s.world);
    s.far.signal("KILL");
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    assert!(
        wait_until(Duration::from_secs(10), || watch
            .latest()
            .is_some_and(|st| st.alive == 2)),
        "the far host's robots were not evicted"
    );
    // Their world (the far bridge) is gone: the far agents leave within about a second.
    let since = Instant::now();
    for a in std::mem::take(&mut s.far_agents) {
        let out = a.wait(Duration::from_secs(5));
        assert_eq!(out.status.code(), Some(1));
    }
    assert!(since.elapsed() < Duration::from_secs(3));
    // The host comes back: a new bridge, new agents. The old bridge is reaped first, as its
    // shell would: iceoryx2 takes an unreaped (zombie) process for a live one.
    let _ = wait_out(&mut s.far, Duration::from_secs(5));
    s.far = far_bridge(&swarm, &s.hosts, "3-4");
    s.far_agents = (3..=4).map(|i| far_agent(&swarm, i, &s.hosts)).collect();
    if !wait_until(Duration::from_secs(30), || {
        watch.latest().is_some_and(|st| st.alive == 4)
    }) {
        stuck(s, "the far host's robots did not rejoin");
    }
    drop(watch);
    let out = wait_out(&mut s.world, LONG);
    let got = summary(&out);
    assert_eq!(got["steps"], 1200, "the run went on");
    let died = events_of(&got, "died");
    assert_eq!(died.len(), 2, "{}", got["events"]);
    for d in &died {
        assert!(
            d["detail"]
                .as_str()
                .unwrap()
                .contains("lost with host 'far'"),
            "{d}"
        );
    }
    assert_eq!(events_of(&got, "rejoined").len(), 2, "{}", got["events"]);
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

#[test]
fn issue_13_when_the_world_dies_the_far_agents_exit_within_about_a_second() {
    let swarm = unique_swarm("far-orphan");
    let mut s = split(&swarm, 4, 2, &["--steps", "100000", "--rate", "200"]);
    wait_for_tick(&swarm, 50, &mut s.world);
    s.world.signal("KILL");
    let since = Instant::now();
    for a in std::mem::take(&mut s.far_agents) {
        let out = a.wait(Duration::from_secs(5));
        assert_eq!(
            out.status.code(),
            Some(1),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let took = since.elapsed();
    assert!(
        took < Duration::from_millis(2500),
        "far agents took {took:?}"
    );
    let far = wait_out(&mut s.far, Duration::from_secs(5));
    assert!(String::from_utf8_lossy(&far.stderr).contains("gone"));
    end(s);
    let _ = world(&["clean", "--swarm", &swarm]).output();
    assert_far_clean(&swarm);
}

/// Bad command lines, each with its exit code and a word of its one line.
fn bad_command_lines() -> Vec<(Vec<&'static str>, i32, &'static str)> {
    vec![
        (
            vec!["--swarm", "x", "--listen", "127.0.0.1:7447"],
            2,
            "not valid",
        ),
        (
            vec!["--swarm", "x", "--listen", "udp/127.0.0.1:7447"],
            2,
            "only tcp",
        ),
        // Beyond loopback only when asked for: the link is not authenticated.
        (
            vec!["--swarm", "x", "--listen", "tcp/0.0.0.0:7447"],
            2,
            "--allow-remote",
        ),
        (vec!["--swarm", "x", "--allow-remote"], 2, "--listen"),
        (
            vec!["--swarm", "x", "--listen", "--heal-s", "5"],
            2,
            "--connect",
        ),
        (
            vec![
                "--swarm",
                "x",
                "--connect",
                "tcp/127.0.0.1:7447",
                "--robots",
                "3-4",
                "--heal-s",
                "-1",
            ],
            2,
            "--heal-s",
        ),
        (
            vec![
                "--swarm",
                "x",
                "--connect",
                "tcp/127.0.0.1:7447",
                "--robots",
                "4-3",
            ],
            2,
            "FIRST-LAST",
        ),
        (vec!["--swarm", "x"], 2, "--listen"),
        (
            vec![
                "--swarm",
                "x",
                "--connect",
                "tcp/127.0.0.1:1",
                "--robots",
                "3-4",
            ],
            1,
            "cannot reach",
        ),
    ]
}

#[test]
fn issue_13_bad_endpoints_unreachable_hosts_and_a_second_bridge_for_the_same_robots_are_refused() {
    let run = |args: &[&str]| {
        let mut cmd = Command::new(bin("swarm-bridge"));
        cmd.args(args);
        ChildGuard::spawn(cmd, "bridge").wait(Duration::from_secs(30))
    };
    for (args, code, needle) in bad_command_lines() {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(code), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
    // A second far bridge naming robots another far host already runs.
    let swarm = unique_swarm("dup");
    let s = split(&swarm, 4, 2, &["--steps", "100000", "--rate", "100"]);
    let mut w = s.world;
    wait_for_tick(&swarm, 20, &mut w);
    let port = s.hosts.connect();
    let out = run(&[
        "--swarm",
        &swarm,
        "--connect",
        &port,
        "--robots",
        "4-4",
        "--domain",
        FAR,
        "--host",
        "other",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("already bridged from host 'far'"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // And one naming a robot whose agent runs on the world's host.
    let out = run(&[
        "--swarm",
        &swarm,
        "--connect",
        &port,
        "--robots",
        "2-2",
        "--domain",
        FAR,
        "--host",
        "third",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("already has an agent"), "{err}");
    w.signal("TERM");
    let _ = w.wait(Duration::from_secs(10));
    let _ = s.home.wait(Duration::from_secs(10));
    let _ = s.far.wait(Duration::from_secs(10));
    finish(s.near_agents);
    finish(s.far_agents);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

#[test]
fn issue_13_a_monitor_on_the_far_host_sees_every_robot_and_stops_the_swarm() {
    let swarm = unique_swarm("far-monitor");
    let mut s = split(&swarm, 4, 2, &["--live", "--rate", "50"]);
    let monitor = bin("swarm-monitor");
    let tmux = swarm_tests::Tmux::start(
        &format!("{} --swarm {swarm} --domain {FAR}", monitor.display()),
        160,
        45,
    );
    let mut screen = String::new();
    // The far host's monitor reads the world's status and every robot's pose through its
    // bridge: its own agents' and, republished, those of the world's host.
    let ready = wait_until(Duration::from_secs(60), || {
        screen = tmux.screen();
        screen.contains("[running]")
            && (1..=4).all(|id| screen.lines().any(|l| l.starts_with(&format!("│{id} "))))
    });
    assert!(ready, "the far monitor never showed the swarm:\n{screen}");
    // Its stop request crosses to the world's host.
    tmux.keys(&["q"]);
    assert!(wait_until(Duration::from_secs(10), || tmux
        .screen()
        .contains("Stop the swarm too?")));
    tmux.keys(&["y"]);
    let out = wait_out(&mut s.world, Duration::from_secs(30));
    assert!(summary(&out)["steps"].as_u64().unwrap() > 0);
    drop(tmux);
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

/// Why a far host's robots did not do what the test waited for: everyone's log.
fn stuck(s: Split, what: &str) -> ! {
    let text = |g: ChildGuard| {
        g.signal("TERM");
        String::from_utf8_lossy(&g.wait(Duration::from_secs(10)).stderr).into_owned()
    };
    let far = text(s.far);
    let agents: Vec<String> = s.far_agents.into_iter().map(text).collect();
    let home = text(s.home);
    panic!(
        "{what}\nfar bridge: {far}\nfar agents: {agents:?}\nhome bridge: {home}\nworld: {}",
        text(s.world)
    );
}

#[test]
fn issue_22_a_cut_link_heals_by_itself_and_the_far_robots_rejoin() {
    let swarm = unique_swarm("heal");
    let hosts = Hosts::parted(port());
    let far_monitor = format!(
        "{}{} --swarm {swarm} --domain {FAR}",
        hosts.far_prefix(),
        bin("swarm-monitor").display()
    );
    let mut s = split_over(
        &swarm,
        (8, 4),
        &["--steps", "6000", "--rate", "250"],
        hosts,
        &[],
    );
    let tmux = swarm_tests::Tmux::start(&far_monitor, 160, 45);
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    wait_for_tick(&swarm, 100, &mut s.world);
    s.hosts.cut();
    if !wait_until(Duration::from_secs(20), || {
        watch.latest().is_some_and(|st| st.alive == 4)
    }) {
        stuck(
            s,
            "the far host's robots were not evicted when the link was cut",
        );
    }
    // The far side keeps its agents, reconnects, and says so on its monitor.
    let mut screen = String::new();
    let told = wait_until(Duration::from_secs(20), || {
        screen = tmux.screen();
        screen.contains("[link to the world's host down]")
    });
    assert!(
        told,
        "the far monitor did not say the link is down:\n{screen}"
    );
    // Down for a while longer than any lease or retry period.
    let until = Instant::now() + Duration::from_secs(3);
    wait_until(Duration::from_secs(4), || Instant::now() >= until);
    assert!(
        s.far.is_running(),
        "the far bridge left while the link was down"
    );
    for a in &mut s.far_agents {
        assert!(a.is_running(), "a far agent left while the link was down");
    }
    s.hosts.restore();
    let restored = Instant::now();
    if !wait_until(Duration::from_secs(60), || {
        watch.latest().is_some_and(|st| st.alive == 8)
    }) {
        stuck(
            s,
            "the far host's robots did not rejoin when the link came back",
        );
    }
    let healed = restored.elapsed();
    let back = wait_until(Duration::from_secs(20), || {
        screen = tmux.screen();
        screen.contains("[running]")
    });
    assert!(
        back,
        "the far monitor did not show the run again:\n{screen}"
    );
    drop((tmux, watch));
    let out = wait_out(&mut s.world, LONG);
    let got = summary(&out);
    assert_eq!(got["steps"], 6000, "the run went on");
    let died = events_of(&got, "died");
    let rejoined = events_of(&got, "rejoined");
    assert_eq!(died.len(), 4, "{}", got["events"]);
    assert_eq!(rejoined.len(), 4, "{}", got["events"]);
    for (d, r) in died.iter().zip(&rejoined) {
        assert!(
            d["detail"]
                .as_str()
                .unwrap()
                .contains("lost with host 'far'"),
            "{d}"
        );
        assert!(r["tick"].as_u64() > d["tick"].as_u64(), "{d} {r}");
    }
    let far = wait_out(&mut s.far, Duration::from_secs(10));
    let log = String::from_utf8_lossy(&far.stderr);
    assert!(
        log.contains("the link to the world's host is down"),
        "{log}"
    );
    assert!(log.contains("is back after"), "{log}");
    eprintln!(
        "healed {:.2} s after the link came back ({})",
        healed.as_secs_f64(),
        if s.hosts.are_namespaces() {
            "namespaces"
        } else {
            "loopback relay"
        }
    );
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

#[test]
fn issue_22_a_link_down_longer_than_the_heal_period_stops_the_far_host() {
    let swarm = unique_swarm("unhealed");
    let hosts = Hosts::parted(port());
    // A far bridge that waits one second for its link.
    let args = ["--steps", "100000", "--rate", "200"];
    let mut s = split_over(&swarm, (4, 2), &args, hosts, &["--heal-s", "1"]);
    let mut watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).unwrap();
    if !wait_until(Duration::from_secs(60), || {
        watch
            .latest()
            .is_some_and(|st| st.alive == 4 && st.tick > 50)
    }) {
        stuck(s, "the far host's robots never ran");
    }
    s.hosts.cut();
    let far = wait_out(&mut s.far, Duration::from_secs(30));
    let log = String::from_utf8_lossy(&far.stderr);
    assert_eq!(far.status.code(), Some(1), "{log}");
    assert!(log.contains("stayed down for 1 s"), "{log}");
    for a in std::mem::take(&mut s.far_agents) {
        let out = a.wait(Duration::from_secs(10));
        assert_eq!(
            out.status.code(),
            Some(1),
            "a far agent outlived its bridge"
        );
    }
    drop(watch);
    s.world.signal("TERM");
    let _ = wait_out(&mut s.world, Duration::from_secs(30));
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}

#[test]
fn issue_22_a_two_host_record_holds_the_far_robots_and_resumes_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("two-hosts.rec");
    let swarm = unique_swarm("two-host-rec");
    let steps = "450";
    let mut s = split(
        &swarm,
        8,
        4,
        &["--steps", steps, "--record", rec.to_str().unwrap()],
    );
    let out = wait_out(&mut s.world, LONG);
    let whole = summary(&out);
    end(s);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !stderr.contains("checkpoint"),
        "a checkpoint was skipped: {stderr}"
    );
    // Every checkpoint holds robots 5-8, whose agents ran on the far host.
    let read = swarm_world::recorder::read(&rec).unwrap();
    assert_eq!(read.checkpoints_at(), [100, 200, 300, 400]);
    // Torn after its second checkpoint, the run goes on on the world's host alone (its own
    // agents for every robot) to the bits of the run over two hosts.
    let bytes = std::fs::read(&rec).unwrap();
    let torn = dir.path().join("torn.rec");
    let checkpoints_within = |at: usize| {
        std::fs::write(&torn, &bytes[..at]).unwrap();
        swarm_world::recorder::read(&torn).map_or(0, |r| r.checkpoints_at().len())
    };
    // The shortest prefix that holds two (a longer prefix never holds fewer).
    let (mut lo, mut hi) = (0, bytes.len());
    while lo < hi {
        let mid = usize::midpoint(lo, hi);
        if checkpoints_within(mid) >= 2 {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    assert_eq!(checkpoints_within(lo + 500), 2);
    let resumed_swarm = unique_swarm("two-host-resumed");
    let out = processes_world(
        &resumed_swarm,
        &[
            "--resume",
            torn.to_str().unwrap(),
            "--spawn-agents",
            "--json",
        ],
    )
    .output()
    .unwrap();
    let resumed = summary(&out);
    assert_eq!(resumed["trajectory_digest"], whole["trajectory_digest"]);
    assert_eq!(
        whole["trajectory_digest"],
        in_process_digest(&["--robots", "8", "--steps", steps]).as_str()
    );
    assert_swarm_clean(&resumed_swarm);
}

#[test]
fn issue_22_a_two_host_run_whose_world_is_killed_resumes_over_both_hosts_to_the_same_bits() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("killed.rec");
    let rec_arg = rec.to_str().unwrap();
    let swarm = unique_swarm("two-host-kill");
    let steps = "600";
    let mut s = split(
        &swarm,
        8,
        4,
        &["--steps", steps, "--record", rec_arg, "--rate", "250"],
    );
    wait_for_tick(&swarm, 250, &mut s.world);
    s.world.signal("KILL");
    // The bridges end with the world, and the far agents with their bridge; the agents of the
    // world's host wait for a world that resumes their run.
    let _ = wait_out(&mut s.home, LONG);
    let _ = wait_out(&mut s.far, LONG);
    for a in &mut s.far_agents {
        let _ = wait_out(a, LONG);
    }
    // The far host comes back with new agents, which take their robots up from the states
    // that came down with the welcome.
    let hosts = Hosts::loopback(port());
    let mut cmd = hosts.home(&bin("swarm-world"));
    cmd.args(processes_args(&swarm))
        .args(["--resume", rec_arg, "--json"]);
    let mut world = ChildGuard::spawn(cmd, "resumed world");
    let home = home_bridge(&swarm, &hosts);
    let far = far_bridge(&swarm, &hosts, "5-8");
    let far_agents: Vec<ChildGuard> = (5..=8).map(|i| far_agent(&swarm, i, &hosts)).collect();
    let out = wait_out(&mut world, LONG);
    let got = summary(&out);
    assert_eq!(
        got["trajectory_digest"],
        in_process_digest(&["--robots", "8", "--steps", steps]).as_str(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let joined = events_of(&got, "joined");
    let resumed = joined
        .iter()
        .filter(|e| {
            e["detail"]
                .as_str()
                .is_some_and(|d| d.contains("resumed from the checkpoint"))
        })
        .count();
    assert_eq!(resumed, 8, "{joined:?}");
    let _ = home.wait(Duration::from_secs(10));
    let _ = far.wait(Duration::from_secs(10));
    finish(far_agents);
    finish(std::mem::take(&mut s.near_agents));
    drop(s);
    drop(hosts);
    assert_swarm_clean(&swarm);
    assert_far_clean(&swarm);
}
