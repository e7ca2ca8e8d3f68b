//! `swarm-world run --resume RECORD`: a run cut short (its record torn at a crash) goes on from
//! its last checkpoint to the summary and digest of the run that was never cut.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::Path;
use std::process::{Command, Output};

use serde_json::Value;

fn world(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm-world"))
        .args(args)
        .output()
        .unwrap()
}

/// The summary, without what wall time decides.
fn summary(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut v: Value = serde_json::from_slice(&out.stdout).unwrap();
    for wall in ["wall_seconds", "steps_per_second"] {
        v.as_object_mut().unwrap().remove(wall);
    }
    v
}

fn arg(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn issue_22_a_run_resumed_from_a_torn_record_gives_the_uninterrupted_summary() {
    let dir = tempfile::tempdir().unwrap();
    let sensing = dir.path().join("sensing.toml");
    let printed = world(&[
        "run",
        "--preset",
        "flock-2d",
        "--steps",
        "400",
        "--print-config",
    ]);
    let toml = String::from_utf8(printed.stdout).unwrap();
    std::fs::write(
        &sensing,
        format!(
            "{toml}\n[sensing]\nrange_m = 40.0\nnoise_sd_m = 0.3\ndelay_steps = 7\nloss = 0.2\n"
        ),
    )
    .unwrap();
    // A table with fields left at 0 (a range, no noise): the configuration leaves them out,
    // and a checkpoint must not.
    let range_only = dir.path().join("range.toml");
    std::fs::write(
        &range_only,
        format!("{toml}\n[sensing]\nrange_m = 40.0\ndelay_steps = 2\n"),
    )
    .unwrap();
    // A heterogeneous swarm: robot 2 with its own gain and law.
    let mixed = dir.path().join("mixed.toml");
    let second = toml.match_indices("[[robots]]").nth(1).unwrap().0 + "[[robots]]\n".len();
    let mut other = toml.clone();
    other.insert_str(second, "k1 = 3.0\ncontroller = \"linear\"\n");
    std::fs::write(&mixed, other).unwrap();
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "flock",
            vec!["--preset", "flock-2d", "--steps", "400", "--seed", "3"],
        ),
        (
            "dissertation-rng",
            vec![
                "--preset",
                "flock-1a",
                "--steps",
                "400",
                "--rng",
                "dissertation",
            ],
        ),
        (
            "linear",
            vec![
                "--preset",
                "flock-2d",
                "--steps",
                "400",
                "--controller",
                "linear",
            ],
        ),
        (
            "additive",
            vec![
                "--preset",
                "flock-2d",
                "--steps",
                "400",
                "--controller",
                "additive",
            ],
        ),
        ("pair", vec!["--preset", "pair-1b", "--steps", "400"]),
        ("apf", vec!["--preset", "apf-repulse", "--steps", "400"]),
        ("sensing", vec!["--config", arg(&sensing)]),
        ("range-only", vec!["--config", arg(&range_only)]),
        ("mixed", vec!["--config", arg(&mixed)]),
    ];
    for (name, args) in cases {
        torn_then_resumed(dir.path(), name, &args);
    }
}

/// Runs `args` with checkpoints every 50 steps, tears its record at two places (neither on a
/// frame's boundary) and resumes each: the run goes on from the last checkpoint before the tear
/// to the summary of the run that was never torn.
fn torn_then_resumed(dir: &Path, name: &str, args: &[&str]) {
    let full = dir.join(format!("{name}.rec"));
    let mut run = vec![
        "run",
        "--json",
        "--checkpoint-every",
        "50",
        "--record",
        arg(&full),
    ];
    run.extend(args);
    let whole = summary(&world(&run));
    let bytes = std::fs::read(&full).unwrap();
    for cut in [bytes.len() * 2 / 5 + 3, bytes.len() * 4 / 5 + 1] {
        let torn = dir.join(format!("{name}-{cut}.rec"));
        std::fs::write(&torn, &bytes[..cut]).unwrap();
        let rest = dir.join(format!("{name}-{cut}-rest.rec"));
        let resumed = summary(&world(&[
            "run",
            "--json",
            "--resume",
            arg(&torn),
            "--record",
            arg(&rest),
        ]));
        assert_eq!(resumed, whole, "{name}, torn at byte {cut}");
        // The rest names the record it goes on from, and starts with that checkpoint.
        let read = swarm_world::recorder::read(&rest).unwrap();
        let (parent, step) = read.parent().unwrap();
        assert_eq!(parent, arg(&torn), "{name}");
        assert_eq!(read.checkpoints_at().first(), Some(&step), "{name}");
        // The rest is a record of its own, readable to its end.
        let csv = dir.join("rest.csv");
        let out = world(&["export", arg(&rest), "--csv", arg(&csv)]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn issue_22_what_cannot_be_resumed_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let plain = dir.path().join("plain.rec");
    let out = world(&[
        "run",
        "--steps",
        "80",
        "--checkpoint-every",
        "0",
        "--record",
        arg(&plain),
    ]);
    assert!(out.status.success());
    let with = dir.path().join("with.rec");
    let out = world(&[
        "run",
        "--steps",
        "80",
        "--checkpoint-every",
        "20",
        "--record",
        arg(&with),
    ]);
    assert!(out.status.success());
    for (args, says) in [
        (vec!["run", "--resume", arg(&plain)], "no checkpoint"),
        (
            vec!["run", "--resume", arg(&with), "--backend", "processes"],
            "resume it with --backend in-process",
        ),
        (
            vec!["run", "--resume", arg(&with), "--record", arg(&with)],
            "record the rest to another file",
        ),
        (
            vec!["run", "--resume", arg(&with), "--seed", "4"],
            "cannot be used with",
        ),
    ] {
        let out = world(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn issue_22_a_record_holds_a_small_checkpoint_at_every_flush() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let whole = summary(&world(&[
        "run",
        "--json",
        "--preset",
        "flock-2d",
        "--steps",
        "450",
        "--record",
        arg(&rec),
    ]));
    let read = swarm_world::recorder::read(&rec).unwrap();
    let flush = swarm_world::recorder::FLUSH_EVERY;
    let every_flush: Vec<u64> = (flush..450)
        .step_by(usize::try_from(flush).unwrap())
        .collect();
    assert_eq!(read.checkpoints_at(), every_flush);
    // Random streams kept as seeds and counts: with their 624 words, one robot's checkpoint
    // alone was more than 2.5 KiB.
    let (_, state) = read.last_checkpoint().unwrap();
    assert!(
        state.len() < 2048,
        "a checkpoint of 4 robots takes {} bytes",
        state.len()
    );
    // Torn just past the last checkpoint, the record goes on from it.
    let bytes = std::fs::read(&rec).unwrap();
    let torn = dir.path().join("torn.rec");
    std::fs::write(&torn, &bytes[..bytes.len() - 40]).unwrap();
    let resumed = summary(&world(&["run", "--json", "--resume", arg(&torn)]));
    assert_eq!(resumed, whole);
}

#[test]
fn issue_22_a_record_of_the_old_layout_is_read_but_not_resumed() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let out = world(&["run", "--steps", "250", "--record", arg(&rec)]);
    assert!(out.status.success());
    // The same record with a version 1 header: frames are 4 bytes of length, 4 of checksum and
    // the payload, after the 8 of the magic.
    let bytes = std::fs::read(&rec).unwrap();
    let len = u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize;
    let read = swarm_world::recorder::read(&rec).unwrap();
    let header = swarm_common::run::record::Frame::Header {
        version: 1,
        config_toml: read.config_toml().unwrap().to_owned(),
        backend: read.backend().unwrap().to_owned(),
    };
    let mut old = swarm_common::run::record::MAGIC.to_vec();
    old.extend(swarm_common::run::record::encode(&header));
    old.extend(&bytes[16 + len..]);
    let old_rec = dir.path().join("old.rec");
    std::fs::write(&old_rec, old).unwrap();
    let csv = dir.path().join("old.csv");
    let out = world(&["export", arg(&old_rec), "--csv", arg(&csv)]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = world(&["run", "--resume", arg(&old_rec)]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("version 1"), "{err}");
}
