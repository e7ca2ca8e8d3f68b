//! Issue 25 from the command line: `--threads` changes nothing but the speed, a range lets
//! 10,000 robots run in-process, and the bounds of each backend are said in one line.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use crate::support::{assert_usage_error, json as summary};
use serde_json::Value;

/// A configuration file with a sensing range, in a directory that goes with the test.
fn ranged(dir: &tempfile::TempDir) -> String {
    let path = dir.path().join("range.toml");
    std::fs::write(
        &path,
        "preset = \"flock-2d\"\ncenter = \"peers\"\n[sensing]\nrange_m = 40.0\n",
    )
    .unwrap();
    path.to_string_lossy().into_owned()
}

#[test]
fn issue_25_any_number_of_threads_gives_one_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let config = ranged(&dir);
    for base in [
        vec![
            "run", "--preset", "flock-2d", "--robots", "300", "--steps", "30",
        ],
        vec![
            "run", "--config", &config, "--robots", "300", "--steps", "30",
        ],
    ] {
        let runs: Vec<Value> = ["1", "2", "3"]
            .iter()
            .map(|t| {
                let mut args = base.clone();
                args.extend(["--threads", t, "--json"]);
                let mut s = summary(&args);
                // All but the clock: the trajectory, every robot's figures, the flock's.
                let fields = s.as_object_mut().unwrap();
                fields.remove("wall_seconds").unwrap();
                fields.remove("steps_per_second").unwrap();
                assert!(fields.contains_key("min_separation") && fields.contains_key("per_robot"));
                s
            })
            .collect();
        for r in &runs[1..] {
            assert_eq!(r, &runs[0], "{base:?}");
        }
    }
}

#[test]
fn issue_25_ten_thousand_robots_with_a_range_run_in_process() {
    let dir = tempfile::tempdir().unwrap();
    let config = ranged(&dir);
    let s = summary(&[
        "run", "--config", &config, "--robots", "10000", "--steps", "3", "--json",
    ]);
    assert_eq!(s["per_robot"].as_array().unwrap().len(), 10_000);
    assert_eq!(s["steps"], 3);
    assert!(s["min_separation"].as_f64().unwrap() > 0.0);
    assert_eq!(s["sensing"]["range_m"], 40.0);
}

#[test]
fn issue_25_each_backend_s_bounds_are_said_in_one_line() {
    assert_usage_error(
        &["run", "--robots", "100001"],
        &["robots = 100001", "at most 100000"],
    );
    assert_usage_error(
        &[
            "run",
            "--backend",
            "processes",
            "--robots",
            "4097",
            "--steps",
            "1",
            "--swarm",
            &format!("bound-{}", std::process::id()),
        ],
        &["robots = 4097", "at most 4096 robots, one process each"],
    );
    assert_usage_error(&["run", "--threads", "0"], &["--threads"]);
    assert_usage_error(
        &["run", "--threads", "2", "--backend", "processes"],
        &["--threads is for --backend in-process"],
    );
}
