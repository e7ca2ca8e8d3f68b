//! What reading a record costs in memory, measured by the kernel: the peak resident size of
//! `export` and `report` beyond that of the same command on a record of one step, against the
//! bounds the README gives (twice the file, and 64 MiB more for a report's figures).

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test
#![allow(unsafe_code)] // wait4, the one call that gives a child's peak memory

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use swarm_common::run::record::{Frame, MAGIC, RobotRecord, VERSION, encode};

/// Runs `cmd` to its end (killed past a deadline) and gives its peak resident size, bytes.
#[allow(clippy::zombie_processes)] // reaped by wait4, which std's wait cannot replace here
fn peak_bytes(mut cmd: Command) -> u64 {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    let (mut status, mut usage) = (0, unsafe { std::mem::zeroed::<libc::rusage>() });
    loop {
        // SAFETY: `status` and `usage` are valid for writes; the pid is our own child's.
        let got = unsafe { libc::wait4(pid, &raw mut status, libc::WNOHANG, &raw mut usage) };
        assert!(got >= 0, "wait4: {}", std::io::Error::last_os_error());
        if got == pid {
            break;
        }
        if Instant::now() > deadline {
            // SAFETY: killing our own child, which has not been reaped.
            unsafe { libc::kill(pid, libc::SIGKILL) };
            panic!("{cmd:?} outlived its deadline");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "{cmd:?} failed ({status})"
    );
    // ru_maxrss is in KiB on Linux.
    u64::try_from(usage.ru_maxrss).unwrap() * 1024
}

/// A record of `steps` steps of `robots` robots each (0: empty steps).
fn record(path: &Path, steps: u64, robots: usize) -> u64 {
    let toml = {
        let out = Command::new(env!("CARGO_BIN_EXE_swarm-world"))
            .args(["run", "--robots", "4", "--steps"])
            .arg(steps.to_string())
            .arg("--print-config")
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8(out.stdout).unwrap()
    };
    let mut bytes = MAGIC.to_vec();
    bytes.extend(encode(&Frame::Header {
        version: VERSION,
        config_toml: toml,
        backend: "in-process".into(),
    }));
    for step in 0..steps {
        let robots = (0..robots)
            .map(|i| RobotRecord {
                id: swarm_common::model::id::RobotId::from_index(i),
                x: step as f64,
                y: i as f64,
                theta: 0.0,
                behaviour: 2,
            })
            .collect();
        bytes.extend(encode(&Frame::Step { step, robots }));
    }
    std::fs::write(path, &bytes).unwrap();
    bytes.len() as u64
}

fn world(args: &[&str], rec: &Path, out: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarm-world"));
    cmd.arg(args[0]).arg(rec).arg(args[1]).arg(out);
    cmd
}

#[test]
fn issue_21_a_record_is_read_in_at_most_twice_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let small = dir.path().join("small.rec");
    record(&small, 1, 4);
    let mib = |b: u64| b as f64 / f64::from(1u32 << 20);
    // Two million empty steps (the frames a list of frames held worst, at five times their
    // size), and four robots over 300,000 steps.
    for (name, steps, robots) in [("empty", 2_000_000, 0), ("four", 300_000, 4)] {
        let rec = dir.path().join(format!("{name}.rec"));
        let size = record(&rec, steps, robots);
        for (args, allowed) in [
            (["export", "--csv"], 2 * size),
            (["report", "--out"], 2 * size + (64 << 20)),
        ] {
            if args[0] == "report" && robots == 0 {
                continue; // a report of no robot draws nothing
            }
            let out = |r: &str| dir.path().join(format!("{name}-{r}.{}", args[0]));
            let base = peak_bytes(world(&args, &small, &out("small")));
            let peak = peak_bytes(world(&args, &rec, &out("big")));
            let beyond = peak.saturating_sub(base);
            eprintln!(
                "{} of a {:.1} MiB record ({name}): {:.1} MiB beyond a one-step record's {:.1} MiB",
                args[0],
                mib(size),
                mib(beyond),
                mib(base)
            );
            assert!(
                beyond <= allowed,
                "{} of a {:.1} MiB record took {:.1} MiB more than a one-step record's (at most {:.1})",
                args[0],
                mib(size),
                mib(beyond),
                mib(allowed)
            );
        }
    }
}
