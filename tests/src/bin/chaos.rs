//! A bounded chaos soak: N agents under random kills, hangs and restarts for a set number of
//! ticks; then it stops by itself and reports faults injected and detected, detection and rejoin
//! latency, ticks lost and files left. A hung agent is let go after 400 ms and must ask to join
//! again by itself, as an evicted agent does. Run it with `scripts/chaos.sh` (release binaries).
//!
//! With `--far F` the last F robots run on a second "host" (an iceoryx2 domain of their own,
//! joined by two `swarm-bridge` processes over TCP), and one fault in four strikes that host:
//! its bridge is killed, or its link is cut for 1 to 3 s. Its robots must be evicted as lost
//! with their host; after a kill they rejoin when the bridge and their agents come back, after a
//! cut by themselves, once the link is back. The two hosts are two network namespaces joined by
//! a veth pair where they can be made (as root), and this machine's loopback through a relay the
//! soak cuts elsewhere.
//!
//! With `--world-kills K` the run is recorded with checkpoints and its world is killed K times
//! (SIGKILL, at ticks drawn from the seed); each time the soak resumes it from its record
//! (`run --resume`), and the agents, which wait for that, join the resumed run. With `--every 0`
//! (no other fault) the run must end with the uninterrupted run's digest.
//!
//! `chaos [--robots N] [--ticks T] [--rate HZ] [--seed S] [--every MS] [--far F] [--world-kills K]`

use std::collections::HashMap;
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use swarm_tests::hosts::Hosts;

fn unix_ms() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64() * 1e3)
}

/// xorshift64*: enough randomness for a fault schedule, and reproducible from the seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

fn arg(args: &[String], name: &str, default: u64) -> Result<u64, String> {
    // 0 means "none" where none makes sense: no agent faults, no world kills.
    let least = u64::from(!matches!(name, "--every" | "--world-kills"));
    match args.iter().position(|a| a == name) {
        None => Ok(default),
        Some(i) => args
            .get(i + 1)
            .and_then(|v| v.parse().ok())
            .filter(|&v| v >= least)
            .ok_or_else(|| format!("{name} needs a whole number of at least {least}")),
    }
}

/// Ticks without a new fault before the world is killed: more than the checkpoint interval
/// (100) and the time a fault takes to be seen, so every fault's event is in the checkpoint the
/// resumed run goes on from.
const QUIET_BEFORE_KILL: u64 = 250;

/// Files of swarms in shared memory: the segments in `/dev/shm` and the node and service files
/// in each swarm's directory there. An older layout's management segments (`…global_mgmt`,
/// one per domain, which no swarm removes) are not counted.
fn count_files() -> usize {
    let n = |p: &str| {
        std::fs::read_dir(p).map_or(0, |d| {
            d.filter_map(Result::ok)
                .filter(|e| !e.file_name().to_string_lossy().ends_with("global_mgmt"))
                .count()
        })
    };
    // Every swarm's own directory is in /dev/shm too (and what an older layout left in
    // /tmp/iceoryx2 is counted all the same).
    let dirs = std::fs::read_dir("/dev/shm").map_or(0, |d| {
        d.filter_map(Result::ok)
            .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
            .map(|e| {
                n(&format!("{}/nodes", e.path().display()))
                    + n(&format!("{}/services", e.path().display()))
            })
            .sum()
    });
    n("/dev/shm") + dirs + n("/tmp/iceoryx2/nodes") + n("/tmp/iceoryx2/services")
}

fn quantiles(v: &mut [f64]) -> String {
    if v.is_empty() {
        return "-".into();
    }
    v.sort_by(f64::total_cmp);
    format!(
        "median {:.1} ms, max {:.1} ms (n = {})",
        v[v.len() / 2],
        v[v.len() - 1],
        v.len()
    )
}

#[allow(clippy::too_many_lines)] // one soak, read top to bottom
fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.iter().any(|a| a == "--help" || a == "-h") {
        println!(
            "chaos [--robots N] [--ticks T] [--rate HZ] [--seed S] [--every MS] [--far F] [--world-kills K]"
        );
        return ExitCode::SUCCESS;
    }
    let parsed = (|| -> Result<_, String> {
        Ok((
            arg(&args, "--robots", 8)?,
            arg(&args, "--ticks", 6000)?,
            arg(&args, "--rate", 200)?,
            arg(&args, "--seed", 1)?,
            arg(&args, "--every", 400)?,
            if args.iter().any(|a| a == "--far") {
                arg(&args, "--far", 1)?
            } else {
                0
            },
            arg(&args, "--world-kills", 0)?,
        ))
    })();
    let (robots, ticks, rate, seed, every, far, world_kills) = match parsed {
        Ok(v) => v,
        Err(e) => {
            eprintln!("chaos: {e}");
            return ExitCode::from(2);
        }
    };
    if far >= robots {
        eprintln!("chaos: --far {far} leaves no robot on the world's host (--robots {robots})");
        return ExitCode::from(2);
    }
    if world_kills > 0 && ticks < 300 {
        eprintln!(
            "chaos: --world-kills needs --ticks 300 or more (the first checkpoint is at 100)"
        );
        return ExitCode::from(2);
    }
    if world_kills > 0 && far > 0 {
        eprintln!(
            "chaos: --world-kills with --far: a far host's robots are not checkpointed, so their run cannot be resumed"
        );
        return ExitCode::from(2);
    }
    // Robots first_far..=robots run on the far host.
    let first_far = robots - far + 1;
    // Next to this binary: target/<profile>/.
    iceoryx2::prelude::set_log_level(iceoryx2::prelude::LogLevel::Fatal);
    let bin = std::env::current_exe()
        .ok()
        .and_then(|p| p.parent().map(std::path::Path::to_path_buf))
        .expect("own path");
    let swarm = format!("chaos-{}", std::process::id());
    let files_before = count_files();
    let log = std::env::temp_dir().join(format!("{swarm}.log"));
    let port = 30_000 + u16::try_from(std::process::id() % 20_000).unwrap_or(0);
    let hosts = if far > 0 {
        Hosts::parted(port)
    } else {
        Hosts::loopback(port)
    };
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let records = std::env::temp_dir().join(format!("{swarm}-records"));
    let _ = std::fs::create_dir_all(&records);
    let record_of = |i: u64| records.join(format!("run-{i}.rec"));
    let run_args = [
        "--robots".to_owned(),
        robots.to_string(),
        "--steps".to_owned(),
        ticks.to_string(),
    ];
    let start_world = |extra: &[String]| -> Child {
        let log_file = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log);
        hosts
            .home(&bin.join("swarm-world"))
            .args(["run", "--backend", "processes", "--swarm", &swarm])
            .args(extra)
            .args(["--rate", &rate.to_string(), "--json"])
            .stdout(Stdio::piped())
            .stderr(log_file.map_or_else(|_| Stdio::null(), Stdio::from))
            .spawn()
            .expect("swarm-world starts")
    };
    let mut first_args = run_args.to_vec();
    if world_kills > 0 {
        let rec = record_of(0).to_string_lossy().into_owned();
        first_args.extend(["--record".to_owned(), rec]);
        first_args.extend(["--checkpoint-every".to_owned(), "100".to_owned()]);
    }
    let mut world = start_world(&first_args);
    let (listen, connect) = (hosts.listen(), hosts.connect());
    // One name for every soak: iceoryx2 keeps one management file per domain.
    let far_domain = "chaos-far".to_owned();
    let bridge = |side: &[&str]| -> Child {
        let far_side = side.first() == Some(&"--connect");
        let program = bin.join("swarm-bridge");
        let mut cmd = if far_side {
            hosts.far(&program)
        } else {
            hosts.home(&program)
        };
        cmd.args(["--swarm", &swarm])
            .args(side)
            .stdin(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("swarm-bridge starts")
    };
    let far_range = format!("{first_far}-{robots}");
    let far_side = [
        "--connect",
        connect.as_str(),
        "--robots",
        far_range.as_str(),
        "--domain",
        far_domain.as_str(),
        "--host",
        "far",
    ];
    let home_side: Vec<&str> = if hosts.listens_beyond_loopback() {
        vec!["--listen", &listen, "--allow-remote"]
    } else {
        vec!["--listen", &listen]
    };
    let mut bridges: Option<(Child, Child)> =
        (far > 0).then(|| (bridge(&home_side), bridge(&far_side)));
    let spawn = |id: u64| -> Child {
        let program = bin.join("swarm-agent");
        let mut cmd = if id >= first_far {
            hosts.far(&program)
        } else {
            hosts.home(&program)
        };
        cmd.args(["--swarm", &swarm, "--id", &id.to_string()]);
        if id >= first_far {
            cmd.args(["--domain", &far_domain]);
        }
        // Long enough for any resume the soak makes.
        cmd.env("SWARM_AGENT_WAIT_S", "120");
        // What an agent says goes to the world's log: a soak that fails keeps it.
        let log_file = std::fs::OpenOptions::new().append(true).open(&log);
        cmd.stdin(Stdio::null())
            .stderr(log_file.map_or_else(|_| Stdio::null(), Stdio::from))
            .spawn()
            .expect("swarm-agent starts")
    };
    let mut agents: HashMap<u64, Child> = (1..=robots).map(|id| (id, spawn(id))).collect();
    let mut kills: Vec<(u64, f64)> = Vec::new();
    let mut hangs: Vec<(u64, f64)> = Vec::new();
    let mut restarts: Vec<(u64, f64)> = Vec::new();
    // Far hosts lost (the far bridge killed): one entry per far robot, and when to bring the
    // bridge back.
    let mut host_losses: Vec<(u64, f64)> = Vec::new();
    let mut bridge_back: Option<Instant> = None;
    // Links cut: one entry per far robot; when the link comes back; when it came back, one entry
    // per far robot (each must rejoin by itself).
    let mut link_losses: Vec<(u64, f64)> = Vec::new();
    let mut cut_until: Option<Instant> = None;
    let mut heals: Vec<(u64, f64)> = Vec::new();
    // Stopped agents: when to let them go, the tick the swarm was at, and their entry in `hangs`.
    let mut stopped: Vec<(u64, Instant, u64, usize)> = Vec::new();
    // Hangs that fell inside one tick the robot had answered already (a tick stalled by another
    // fault): the swarm never waited for the robot, so no eviction was due.
    let mut unseen_hangs = 0;
    // Hung agents let go: each must ask to join again by itself, as an evicted agent does.
    let mut woken: Vec<(u64, f64)> = Vec::new();
    // Killed or evicted agents: when to start them again.
    let mut down: Vec<(u64, Instant)> = Vec::new();
    // Restarted agents, spared until this instant.
    let mut cooling: Vec<(u64, Instant)> = Vec::new();
    let mut watch =
        swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm)).expect("a node");
    let mut next_fault = Instant::now() + Duration::from_millis(every);
    // The ticks to kill the world at, in order, and each resume's kill → running latency.
    // Past the first checkpoint (tick 100): before it there is nothing to resume from.
    let mut kill_at: Vec<u64> = (0..world_kills)
        .map(|_| 150 + rng.below((ticks * 9 / 10).saturating_sub(150).max(1)))
        .collect();
    kill_at.sort_unstable();
    let mut resumes: Vec<f64> = Vec::new();
    let mut world_lost: Option<String> = None;
    // Since when a resumed world has been gathering its robots.
    let mut resuming: Option<Instant> = None;
    let mut last_fault_tick = 0;
    let start = Instant::now();
    while matches!(world.try_wait(), Ok(None)) {
        std::thread::sleep(Duration::from_millis(10));
        let now = Instant::now();
        for (id, at, tick, hang) in std::mem::take(&mut stopped) {
            if now >= at {
                let stalled = watch.tick() == tick;
                if stalled {
                    // Not a hang the world could see: it is not expected.
                    hangs[hang].1 = f64::NAN;
                    unseen_hangs += 1;
                }
                if let Some(c) = agents.get(&id) {
                    let _ = Command::new("kill")
                        .args(["-CONT", &c.id().to_string()])
                        .stderr(Stdio::null())
                        .status();
                    if !stalled {
                        woken.push((id, unix_ms()));
                    }
                }
                // Left alone while it rejoins.
                cooling.push((id, now + Duration::from_secs(3)));
            } else {
                stopped.push((id, at, tick, hang));
            }
        }
        if cut_until.is_some_and(|at| now >= at) {
            hosts.restore();
            cut_until = None;
            let at = unix_ms();
            for id in first_far..=robots {
                heals.push((id, at));
                // Left alone until surely back: they rejoin by themselves.
                cooling.push((id, now + Duration::from_secs(4)));
            }
        }
        if bridge_back.is_some_and(|at| now >= at)
            && let Some((_, far_bridge)) = &mut bridges
        {
            let _ = far_bridge.kill();
            let _ = far_bridge.wait();
            *far_bridge = bridge(&far_side);
            bridge_back = None;
        }
        for (id, at) in std::mem::take(&mut down) {
            if now >= at {
                if let Some(mut old) = agents.remove(&id) {
                    let _ = old.kill();
                    let _ = old.wait();
                }
                restarts.push((id, unix_ms()));
                agents.insert(id, spawn(id));
                // Left alone until it is surely back in the roster: a robot killed while
                // still joining was never in it, so nobody could notice it die.
                cooling.push((id, now + Duration::from_secs(2)));
            } else {
                down.push((id, at));
            }
        }
        if let Some(killed) = resuming {
            // No fault while the resumed world gathers its robots (the restarts and wake-ups
            // above go on: a robot killed before the world was must come back to the new one).
            let state = watch.latest().and_then(|s| s.run_state().ok());
            if state == Some(swarm_ipc::wire::RunState::Running) {
                resumes.push(killed.elapsed().as_secs_f64() * 1e3);
                resuming = None;
                next_fault = now + Duration::from_millis(every.max(200));
            } else if killed.elapsed() > Duration::from_secs(120) {
                world_lost = Some(format!(
                    "the world resumed after kill {} never ran",
                    resumes.len() + 1
                ));
                break;
            }
            continue;
        }
        // A stopped agent cannot let go of its ports on the dead world's services, and the
        // next world cannot make its own while they are held: the world dies only while no
        // agent is stopped.
        let tick = watch.tick();
        if stopped.is_empty()
            && down.is_empty()
            && tick >= last_fault_tick + QUIET_BEFORE_KILL
            && kill_at.first().is_some_and(|&k| tick >= k)
        {
            // The world dies outright; a new one resumes its run from the record's last
            // checkpoint, and the waiting agents join it.
            kill_at.remove(0);
            let _ = world.kill();
            let _ = world.wait();
            drop(watch);
            let i = u64::try_from(resumes.len()).unwrap_or(0);
            let resume = [
                "--resume".to_owned(),
                record_of(i).to_string_lossy().into_owned(),
                "--record".to_owned(),
                record_of(i + 1).to_string_lossy().into_owned(),
            ];
            resuming = Some(Instant::now());
            world = start_world(&resume);
            watch = swarm_ipc::watch::StatusWatch::new(&swarm_tests::swarm_name(&swarm))
                .expect("a node");
            continue;
        }
        // Nor in the run's last half second: a fault the world has no tick left to see would
        // count as missed (the one unmatched kill of a `--far 2` soak came in its last tick).
        if every == 0 || now < next_fault || watch.tick() < 50 || watch.tick() + rate / 2 >= ticks {
            continue;
        }
        // The swarm is left alone before a world kill: a resumed run goes back to its last
        // checkpoint, and a fault whose event came after it would be undone with the kill.
        if kill_at
            .first()
            .is_some_and(|&k| watch.tick() + QUIET_BEFORE_KILL + 50 >= k)
        {
            continue;
        }
        last_fault_tick = watch.tick();
        next_fault = now + Duration::from_millis(every / 2 + rng.below(every));
        cooling.retain(|(_, until)| now < *until);
        let busy: Vec<u64> = stopped
            .iter()
            .map(|s| s.0)
            .chain(down.iter().chain(cooling.iter()).map(|(id, _)| *id))
            .collect();
        // While the link is cut the far robots are out of reach: a fault there would be one
        // the world cannot see, and would take the cut's eviction for its own.
        let cut_off = |id: &u64| cut_until.is_some() && *id >= first_far;
        let candidates: Vec<u64> = (1..=robots)
            .filter(|id| !busy.contains(id) && !cut_off(id))
            .collect();
        if candidates.is_empty() {
            continue;
        }
        let far_all_up = (first_far..=robots).all(|id| candidates.contains(&id))
            && bridge_back.is_none()
            && cut_until.is_none();
        if far > 0 && far_all_up && rng.below(4) == 0 {
            let at = unix_ms();
            if rng.below(2) == 0 {
                // The far host's link is cut: its bridge and agents stay, and must come back
                // by themselves once it is restored.
                hosts.cut();
                for id in first_far..=robots {
                    link_losses.push((id, at));
                }
                cut_until = Some(now + Duration::from_millis(1000 + rng.below(2000)));
            } else if let Some((_, far_bridge)) = &mut bridges {
                // The far host is lost: its bridge dies, its agents follow their world out;
                // the bridge and then its agents come back.
                let _ = far_bridge.kill();
                let _ = far_bridge.wait();
                for id in first_far..=robots {
                    host_losses.push((id, at));
                    down.push((id, now + Duration::from_millis(900)));
                }
                bridge_back = Some(now + Duration::from_millis(600));
            }
            continue;
        }
        let id = candidates[usize::try_from(rng.below(candidates.len() as u64)).expect("fits")];
        let Some(c) = agents.get_mut(&id) else {
            continue;
        };
        // A far robot's hang is seen only at the hard ceiling (its bridge is busy for it), so
        // the far host gets kills and host losses only.
        if id < first_far && rng.below(3) == 0 {
            // Timed before it is sent: the world may see it before `kill` returns.
            let at = unix_ms();
            let _ = Command::new("kill")
                .args(["-STOP", &c.id().to_string()])
                .stderr(Stdio::null())
                .status();
            hangs.push((id, at));
            stopped.push((
                id,
                now + Duration::from_millis(400),
                watch.tick(),
                hangs.len() - 1,
            ));
        } else {
            let at = unix_ms();
            let _ = c.kill();
            kills.push((id, at));
            let _ = c.wait();
            down.push((id, now + Duration::from_millis(50 + rng.below(300))));
        }
    }
    let wall = start.elapsed();
    // A cut the run outlived: its robots' eviction counts, their return cannot be seen.
    if cut_until.take().is_some() {
        hosts.restore();
    }
    let out = world.wait_with_output().expect("world output");
    for (_, mut c) in agents {
        let _ = Command::new("kill")
            .args(["-CONT", &c.id().to_string()])
            .stderr(Stdio::null())
            .status();
        let deadline = Instant::now() + Duration::from_secs(2);
        while matches!(c.try_wait(), Ok(None)) && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        let _ = c.kill();
        let _ = c.wait();
    }
    if let Some((mut home, mut far_bridge)) = bridges.take() {
        for b in [&mut home, &mut far_bridge] {
            let deadline = Instant::now() + Duration::from_secs(3);
            while matches!(b.try_wait(), Ok(None)) && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(5));
            }
            let _ = b.kill();
            let _ = b.wait();
        }
    }
    drop(watch);
    let _ = swarm_ipc::clean::inspect(&swarm_tests::swarm_name(&swarm), true);
    let far_left = far > 0
        && !Command::new(bin.join("swarm-world"))
            .args(["clean", "--swarm", &swarm, "--domain", &far_domain])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
    let summary: serde_json::Value = match serde_json::from_slice(&out.stdout) {
        Ok(v) => v,
        Err(e) => {
            let text = std::fs::read_to_string(&log).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            eprintln!(
                "chaos: the world did not finish its run ({e}); its log {} ends:",
                log.display()
            );
            for l in tail.iter().rev() {
                eprintln!("  {l}");
            }
            return ExitCode::from(1);
        }
    };
    let events = summary["events"].as_array().cloned().unwrap_or_default();
    let of = |kind: &str| {
        events
            .iter()
            .filter(|e| e["kind"] == kind)
            .cloned()
            .collect::<Vec<_>>()
    };
    let mut all_kills = kills.clone();
    all_kills.extend_from_slice(&host_losses);
    all_kills.extend_from_slice(&link_losses);
    let (died_lat, died_missed) = swarm_tests::match_faults(&all_kills, &events, "died");
    let lost_events = events
        .iter()
        .filter(|e| {
            e["kind"] == "died"
                && e["detail"]
                    .as_str()
                    .is_some_and(|d| d.contains("lost with host"))
        })
        .count();
    hangs.retain(|(_, at)| !at.is_nan());
    let (hung_lat, hung_missed) = swarm_tests::match_faults(&hangs, &events, "hung");
    let (rejoin_lat, _) = swarm_tests::match_faults(&restarts, &events, "rejoined");
    let (mut wake_lat, wake_missed) = swarm_tests::match_faults(&woken, &events, "rejoined");
    let (mut heal_lat, heal_missed) = swarm_tests::match_faults(&heals, &events, "rejoined");
    let (died_found, hung_found, rejoined) = (died_lat.len(), hung_lat.len(), rejoin_lat.len());
    let (mut died_lat, mut hung_lat, mut rejoin_lat) = (died_lat, hung_lat, rejoin_lat);
    for (what, missed) in [
        ("kill", &died_missed),
        ("hang", &hung_missed),
        ("wake", &wake_missed),
        ("heal", &heal_missed),
    ] {
        for (id, at) in missed {
            println!("missed: {what} of robot {id} at unix_ms={at:.1} has no matching event");
        }
    }
    let steps = summary["steps"].as_u64().unwrap_or(0);
    let left = swarm_ipc::clean::inspect(&swarm_tests::swarm_name(&swarm), false)
        .map_or(usize::MAX, |l| {
            l.alive_nodes.len() + l.dead_nodes.len() + l.services.len()
        });
    let files_after = count_files();
    println!(
        "chaos soak: {robots} agents, {ticks} ticks at {rate} Hz, seed {seed}, {:.1} s",
        wall.as_secs_f64()
    );
    println!(
        "faults injected: {} kills, {} hangs; restarts {}",
        kills.len(),
        hangs.len(),
        restarts.len()
    );
    if far > 0 {
        let per_host = usize::try_from(far).unwrap_or(1);
        println!(
            "far host: robots {first_far}-{robots} behind a bridge ({}); {} host losses and {} link cuts ({} robots), {lost_events} died events naming the lost host",
            if hosts.are_namespaces() {
                "two network namespaces"
            } else {
                "loopback through a relay"
            },
            host_losses.len() / per_host,
            link_losses.len() / per_host,
            host_losses.len() + link_losses.len()
        );
        println!(
            "link cuts healed: {}/{} (every far robot back by itself within 2 s of the link); heal latency, link back → rejoined: {}",
            (heals.len() - heal_missed.len()) / per_host,
            heals.len() / per_host,
            quantiles(&mut heal_lat)
        );
    }
    println!(
        "faults detected: {died_found}/{} kills and host losses as died, {hung_found}/{} hangs as hung ({} died, {} hung events)",
        all_kills.len(),
        hangs.len(),
        of("died").len(),
        of("hung").len()
    );
    println!(
        "detection latency, kill → died: {}",
        quantiles(&mut died_lat)
    );
    println!(
        "detection latency, stop → hung: {} (the tick deadline is 250 ms); {unseen_hangs} stops fell inside one stalled tick the robot had answered, and are not counted",
        quantiles(&mut hung_lat)
    );
    println!(
        "rejoin latency, restart → rejoined: {} ({rejoined} of {} restarts)",
        quantiles(&mut rejoin_lat),
        restarts.len()
    );
    println!(
        "woken hung agents rejoined by themselves: {} of {}; wake → rejoined: {}",
        woken.len() - wake_missed.len(),
        woken.len(),
        quantiles(&mut wake_lat)
    );
    let mut digest_kept = true;
    if world_kills > 0 {
        println!(
            "world kills survived: {} of {world_kills} (SIGKILL, then run --resume from the record's last checkpoint); kill → resumed world running: {}",
            resumes.len(),
            quantiles(&mut resumes)
        );
        if let Some(why) = &world_lost {
            println!("world lost: {why}");
        }
        if every == 0 {
            // No other fault: the run is the uninterrupted one, to the bit.
            let whole = Command::new(bin.join("swarm-world"))
                .arg("run")
                .args(&run_args)
                .arg("--json")
                .output()
                .ok()
                .and_then(|o| serde_json::from_slice::<serde_json::Value>(&o.stdout).ok());
            let expected = whole.as_ref().map(|w| w["trajectory_digest"].clone());
            digest_kept = expected.as_ref() == Some(&summary["trajectory_digest"]);
            println!(
                "digest: {} (uninterrupted, in-process: {})",
                summary["trajectory_digest"],
                expected.unwrap_or_default()
            );
        }
    }
    println!("ticks lost: {}", ticks.saturating_sub(steps));
    println!(
        "resources of the swarm left: {left}; files in /dev/shm and /tmp/iceoryx2: {files_before} before, {files_after} after"
    );

    let ok = steps == ticks
        && digest_kept
        && world_lost.is_none()
        && resumes.len() == usize::try_from(world_kills).unwrap_or(0)
        && left == 0
        && !far_left
        && lost_events >= host_losses.len() + link_losses.len()
        && heal_missed.is_empty()
        && files_after <= files_before
        && died_found == all_kills.len()
        && hung_found == hangs.len();
    let _ = std::fs::remove_dir_all(&records);
    if ok {
        let _ = std::fs::remove_file(&log);
        ExitCode::SUCCESS
    } else {
        println!("the world's log is kept: {}", log.display());
        ExitCode::from(1)
    }
}
