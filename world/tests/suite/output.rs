//! `swarm-world` against what it writes to and the edges of its bounds: a reader that goes
//! away, a full disk, output paths that are not files, and values inside the types but outside
//! what a run can be.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::io::Read as _;
use std::process::{Command, Output, Stdio};
use std::time::Duration;

fn world() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarm-world"))
}

/// Runs `cmd` to its end, killing it if it outlives `limit` (a blocked `open` would). Its
/// output is read as it comes: a large summary would fill a pipe nobody drains.
fn finish(mut cmd: Command, limit: Duration) -> Output {
    let child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    if let Ok(out) = rx.recv_timeout(limit) {
        return out.unwrap();
    }
    let _ = Command::new("kill")
        .args(["-KILL", &pid.to_string()])
        .status();
    let _ = rx.recv_timeout(Duration::from_secs(10));
    panic!("{cmd:?} still ran after {limit:?}");
}

fn one_line_exit(out: &Output, code: i32, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(code), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    for n in needles {
        assert!(err.contains(n), "no '{n}' in: {err}");
    }
}

#[test]
fn issue_21_a_reader_that_goes_away_ends_the_program_quietly_with_exit_0() {
    for args in [
        &["run", "--preset", "flock-2d", "--steps", "200", "--json"][..],
        &["presets"],
    ] {
        let mut child = world()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // The reader leaves before a byte is written.
        drop(child.stdout.take());
        let status = child.wait().unwrap();
        let mut err = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        assert_eq!(status.code(), Some(0), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}

#[test]
fn issue_21_a_full_disk_is_one_line_and_exit_1() {
    let out = world()
        .args(["run", "--preset", "flock-2d", "--steps", "50", "--json"])
        .stdout(std::fs::File::create("/dev/full").unwrap())
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    one_line_exit(
        &out,
        1,
        &["cannot write to standard output", "No space left"],
    );
}

#[test]
fn issue_21_output_paths_that_are_not_files_are_refused_before_they_are_opened() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let fifo = fifo.to_str().unwrap();
    let record = dir.path().join("run.rec");
    let ok = finish(
        {
            let mut c = world();
            c.args(["run", "--preset", "flock-2d", "--steps", "20", "--record"])
                .arg(&record);
            c
        },
        Duration::from_secs(60),
    );
    assert!(ok.status.success());
    let record = record.to_str().unwrap();
    for (args, needle) in [
        (vec!["run", "--steps", "20", "--record", fifo], "a FIFO"),
        (vec!["export", record, "--csv", fifo], "a FIFO"),
        (vec!["export", record, "--mcap", "/dev/null"], "a device"),
        (vec!["report", record, "--out", fifo], "a FIFO"),
        (
            vec!["sweep", "--param", "k1=1,2", "--steps", "10", "--out", fifo],
            "a FIFO",
        ),
    ] {
        let mut cmd = world();
        cmd.args(&args);
        let out = finish(cmd, Duration::from_secs(60));
        one_line_exit(&out, 2, &[needle]);
    }
}

#[test]
fn issue_21_values_a_run_cannot_have_are_refused_in_short_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "preset = \"flock-2d\"\ndt_s = 1e300\nsampling_period_s = 1e300\n",
            "dt_s = 1e300 must be at most 3600",
        ),
        (
            "preset = \"demo\"\n[[robots]]\nx = 1.7e308\ny = 0\ntheta = 0\n[[robots]]\nx = 0\ny = 1\ntheta = 0\n",
            "start x or y = 1.7e308",
        ),
    ];
    for (i, (toml, needle)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("c{i}.toml"));
        std::fs::write(&path, toml).unwrap();
        for backend in ["in-process", "processes"] {
            let mut cmd = world();
            cmd.args(["run", "--backend", backend, "--config"])
                .arg(&path);
            let out = finish(cmd, Duration::from_secs(60));
            one_line_exit(&out, 2, &[needle]);
        }
    }
    let mut cmd = world();
    cmd.args(["run", "--steps", "18446744073709551615"]);
    one_line_exit(
        &finish(cmd, Duration::from_secs(60)),
        2,
        &["steps = 18446744073709551615: a run has at most 1000000000 steps"],
    );
    // A sweep or a study that no run of could have refuses before it makes its folder.
    for args in [&["sweep", "--param", "k1=1,2"][..], &["study", "speed"]] {
        let out_dir = dir.path().join(args[0]);
        let mut cmd = world();
        cmd.args(args)
            .args(["--steps", "18446744073709551615", "--out"])
            .arg(&out_dir);
        one_line_exit(&finish(cmd, Duration::from_secs(60)), 2, &["at most"]);
        assert!(!out_dir.exists(), "{args:?} left {}", out_dir.display());
    }
}

#[test]
fn issue_21_a_file_that_reads_more_than_its_size_is_refused_not_read_to_the_end() {
    // Of size 0, and text to read.
    let mut cmd = world();
    cmd.args(["export", "/proc/self/status", "--csv", "/tmp/never.csv"]);
    let out = finish(cmd, Duration::from_secs(60));
    one_line_exit(&out, 2, &["reads more than its size"]);
    assert!(!std::path::Path::new("/tmp/never.csv").exists());
}

/// `swarm-world` under a 4 GiB address-space limit, as a careless user's machine would be:
/// what a bound lets through must fit in it.
fn capped() -> Command {
    let mut cmd = Command::new("prlimit");
    cmd.arg(format!("--as={}", 4u64 << 30))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_swarm-world"));
    cmd
}

/// The configuration `swarm-world run ARGS --print-config` prints.
fn printed_config(args: &[&str]) -> String {
    let out = world()
        .args(["run"])
        .args(args)
        .arg("--print-config")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn issue_21_what_would_not_fit_in_memory_is_refused_with_its_figure() {
    use swarm_common::run::record::{Frame, MAGIC, VERSION, encode};
    let dir = tempfile::tempdir().unwrap();
    // A report of 4,096 robots over 40,000 (empty) recorded steps: 3.7 GiB of tracks from a
    // file of a few hundred kilobytes.
    let toml = printed_config(&["--robots", "4096", "--steps", "40000"]);
    let mut bytes = MAGIC.to_vec();
    bytes.extend(encode(&Frame::Header {
        version: VERSION,
        config_toml: toml.clone(),
        backend: "processes".into(),
    }));
    for step in 0..40_000 {
        bytes.extend(encode(&Frame::Step {
            step,
            robots: Vec::new(),
        }));
    }
    let rec = dir.path().join("wide.rec");
    std::fs::write(&rec, &bytes).unwrap();
    let mut cmd = capped();
    cmd.arg("report")
        .arg(&rec)
        .arg("--out")
        .arg(dir.path().join("report"));
    one_line_exit(
        &finish(cmd, Duration::from_secs(120)),
        2,
        &[
            "4096 robots over 40000 recorded steps needs 3.7 GiB",
            "at most 1 GiB",
        ],
    );
    // A delay of 99,999 steps for 4,096 robots in-process: 9.2 GiB of delayed poses (a delay of
    // 99 takes 9.4 MiB, shared by every robot, where every robot keeping its own took 37.5 GiB).
    let cfg = dir.path().join("delay.toml");
    std::fs::write(
        &cfg,
        format!("{toml}\n[sensing]\ndelay_steps = 99999\n")
            .replace("steps = 40000", "steps = 100000"),
    )
    .unwrap();
    let mut cmd = capped();
    cmd.args(["run", "--config"]).arg(&cfg);
    one_line_exit(
        &finish(cmd, Duration::from_secs(60)),
        2,
        &["needs 9.2 GiB in-process", "shorten the delay"],
    );
}
