//! What crossing hosts costs: the same relay swarm in one iceoryx2 domain and split over two
//! domains joined by two `swarm-bridge` processes over TCP on 127.0.0.1, in the same run.
//! The per-tick overhead is the difference of the tick periods; a tick crosses the link twice
//! (tick down, answers up). Run it with `scripts/bench.sh two_hosts` (release binaries).

use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn spawn(name: &str, args: &[String]) -> Child {
    Command::new(swarm_tests::bin_dir().join(name))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("a release binary (scripts/bench.sh builds them)")
}

fn steps_per_second(out: &std::process::Output) -> f64 {
    assert!(
        out.status.success(),
        "swarm-world failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON summary");
    s["steps_per_second"].as_f64().unwrap_or(0.0)
}

fn world(swarm: &str, n: usize, ticks: u64, spawn_agents: bool) -> Command {
    let mut cmd = Command::new(swarm_tests::bin_dir().join("swarm-world"));
    cmd.args([
        "run",
        "--backend",
        "processes",
        "--json",
        "--topology",
        "relay",
    ])
    .args(["--robots", &n.to_string(), "--steps", &ticks.to_string()])
    .args(["--swarm", swarm]);
    if spawn_agents {
        cmd.arg("--spawn-agents");
    }
    cmd
}

fn one_domain(n: usize, ticks: u64) -> f64 {
    let swarm = format!("bench1-{}-{n}", std::process::id());
    steps_per_second(
        &world(&swarm, n, ticks, true)
            .output()
            .expect("swarm-world runs"),
    )
}

fn two_domains(n: usize, ticks: u64, port: u16) -> f64 {
    let swarm = format!("bench2-{}-{n}", std::process::id());
    let s = |v: &str| v.to_owned();
    let w = world(&swarm, n, ticks, false)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("swarm-world runs");
    let half = n.div_ceil(2);
    let mut others = vec![spawn(
        "swarm-bridge",
        &[
            s("--swarm"),
            swarm.clone(),
            s("--listen"),
            format!("tcp/127.0.0.1:{port}"),
        ],
    )];
    for i in 1..=half {
        others.push(spawn(
            "swarm-agent",
            &[s("--swarm"), swarm.clone(), s("--id"), i.to_string()],
        ));
    }
    others.push(spawn(
        "swarm-bridge",
        &[
            s("--swarm"),
            swarm.clone(),
            s("--connect"),
            format!("tcp/127.0.0.1:{port}"),
            s("--robots"),
            format!("{}-{n}", half + 1),
            s("--domain"),
            s("bench-far"),
        ],
    ));
    for i in half + 1..=n {
        others.push(spawn(
            "swarm-agent",
            &[
                s("--swarm"),
                swarm.clone(),
                s("--id"),
                i.to_string(),
                s("--domain"),
                s("bench-far"),
            ],
        ));
    }
    let out = w.wait_with_output().expect("swarm-world exits");
    for mut c in others {
        // They leave on their own after the last tick; a straggler is stopped.
        for _ in 0..200 {
            if c.try_wait().ok().flatten().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let _ = c.kill();
        let _ = c.wait();
    }
    steps_per_second(&out)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = !args.iter().any(|a| a == "--bench");
    if !swarm_tests::bin_dir().join("swarm-bridge").is_file() {
        eprintln!("two_hosts bench: build the binaries first (scripts/bench.sh does)");
        return;
    }
    let reps = if quick { 1 } else { 3 };
    println!(
        "crossing hosts: one relay swarm in one domain against the same swarm over two domains and two bridges (TCP, 127.0.0.1)"
    );
    println!("(best of {reps}; overhead = tick period over two domains − in one, in µs per tick)");
    println!(
        "{:>4} {:>7} {:>11} {:>12} {:>6} {:>12}",
        "N", "ticks", "one t/s", "two t/s", "ratio", "overhead µs"
    );
    let port = 21_000 + u16::try_from(std::process::id() % 20_000).unwrap_or(0);
    for (n, ticks) in [(4usize, 5_000u64), (16, 2_000), (64, 500)] {
        let ticks = if quick { (ticks / 10).max(10) } else { ticks };
        let (mut one, mut two) = (0.0f64, 0.0f64);
        for rep in 0..reps {
            one = one.max(one_domain(n, ticks));
            let p = port + u16::try_from(n * 4 + rep).unwrap_or(0);
            two = two.max(two_domains(n, ticks, p));
        }
        println!(
            "{n:>4} {ticks:>7} {one:>11.0} {two:>12.0} {:>5.0}% {:>12.0}",
            100.0 * two / one,
            1e6 * (1.0 / two - 1.0 / one)
        );
    }
}
