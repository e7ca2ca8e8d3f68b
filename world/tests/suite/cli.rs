//! `swarm-world` as a user runs it: fidelity claims, the JSON contract, experiments, configs and
//! bad input.

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::process::Command;

use crate::support::{assert_usage_error, json, world};
use serde_json::Value;

fn digest(args: &[&str]) -> String {
    json(args)["trajectory_digest"].as_str().unwrap().to_owned()
}

#[test]
fn flock_2d_seed_1_dissertation_rng_prints_the_original_digest() {
    assert_eq!(
        digest(&[
            "run",
            "--preset",
            "flock-2d",
            "--seed",
            "1",
            "--rng",
            "dissertation",
            "--json"
        ]),
        "cacb57527c266656"
    );
}

#[test]
fn pair_1c_seed_1_dissertation_rng_prints_the_original_digest() {
    assert_eq!(
        digest(&[
            "run",
            "--preset",
            "pair-1c",
            "--seed",
            "1",
            "--rng",
            "dissertation",
            "--json"
        ]),
        "31971b148554bcf4"
    );
}

#[test]
fn json_summary_has_every_field_of_the_contract() {
    let v = json(&["run", "--preset", "flock-2a", "--steps", "500", "--json"]);
    for key in [
        "preset",
        "robots",
        "steps",
        "seed",
        "backend",
        "rng",
        "center",
        "trajectory_digest",
        "wall_seconds",
        "steps_per_second",
        "per_robot",
        "events",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["backend"], "in-process");
    assert_eq!(v["rng"], "per-robot");
    assert_eq!(v["center"], "dissertation");
    assert_eq!(v["steps"], 500);
    let robots = v["per_robot"].as_array().unwrap();
    assert_eq!(robots.len(), 4);
    for r in robots {
        for key in [
            "id",
            "bsrt_counts",
            "bsrt_percent",
            "r_min",
            "r_min_post",
            "r_max_post",
            "r_max",
            "switches",
        ] {
            assert!(r.get(key).is_some(), "missing per_robot.{key}");
        }
        let c = &r["bsrt_counts"];
        let total: u64 = ["repulsion", "attraction", "free"]
            .iter()
            .map(|k| c[k].as_u64().unwrap())
            .sum();
        assert_eq!(total, 500);
    }
    let pair = json(&["run", "--preset", "pair-1a", "--steps", "100", "--json"]);
    let c = &pair["per_robot"][0]["bsrt_counts"];
    assert!(
        c.get("convergence").is_some() && c.get("free").is_some() && c.get("repulsion").is_none()
    );
}

#[test]
fn every_preset_runs_and_both_modes_change_the_trajectory() {
    let base = digest(&["run", "--preset", "flock-2c", "--steps", "800", "--json"]);
    let peers = digest(&[
        "run", "--preset", "flock-2c", "--steps", "800", "--center", "peers", "--json",
    ]);
    let diss = digest(&[
        "run",
        "--preset",
        "flock-2c",
        "--steps",
        "800",
        "--rng",
        "dissertation",
        "--json",
    ]);
    assert_ne!(base, peers);
    assert_ne!(base, diss);
    let list = world(&["presets"]);
    let text = String::from_utf8(list.stdout).unwrap();
    for name in text.lines().map(|l| l.split_whitespace().next().unwrap()) {
        let v = json(&["run", "--preset", name, "--steps", "50", "--json"]);
        assert_eq!(v["preset"], name);
    }
}

#[test]
fn table_4_1_with_the_dissertation_rng_equals_the_original_means() {
    let v = json(&[
        "experiment",
        "table-4-1",
        "--runs",
        "10",
        "--rng",
        "dissertation",
        "--json",
    ]);
    // docs/ORIGINAL.md §4: rep %, att %, free %, post-delay min, max r_ik (2 decimals as published there).
    let oracle = [
        ("2a", [79.54, 20.45, 0.0167, 16.56, 25.36]),
        ("2b", [64.35, 13.53, 22.12, 16.07, 23.86]),
        ("2c", [32.38, 4.97, 62.66, 15.83, 24.01]),
        ("2d", [9.96, 0.75, 89.29, 14.62, 25.14]),
    ];
    for (col, (sim, want)) in v["columns"].as_array().unwrap().iter().zip(oracle) {
        assert_eq!(col["sim"], sim);
        let stats = col["stats"].as_array().unwrap();
        let mean = |i: usize| stats[i]["mean"].as_f64().unwrap();
        let ours = [mean(0), mean(1), mean(2), mean(4), mean(6)];
        for (o, w) in ours.iter().zip(want) {
            // The oracle's figures are rounded to their last printed digit.
            let tol = if w < 0.1 { 0.00005 } else { 0.0051 };
            assert!((o - w).abs() <= tol, "{sim}: ours {ours:?} oracle {want:?}");
        }
        assert!((stats[3]["mean"].as_f64().unwrap() - 200f64.sqrt()).abs() < 1e-12);
    }
}

#[test]
fn table_2_2_with_the_dissertation_rng_equals_the_original_means() {
    let v = json(&[
        "experiment",
        "table-2-2",
        "--runs",
        "10",
        "--rng",
        "dissertation",
        "--json",
    ]);
    let oracle = [60.11, 35.30, 22.59, 15.22, 11.02];
    for (col, want) in v["columns"].as_array().unwrap().iter().zip(oracle) {
        let conv = col["stats"][0]["mean"].as_f64().unwrap();
        assert!(
            (conv - want).abs() <= 0.0051,
            "{}: {conv} vs {want}",
            col["sim"]
        );
    }
}

#[test]
fn per_robot_streams_reproduce_the_tables_within_the_run_to_run_spread() {
    // docs/ORIGINAL.md §4: over 50 seeds robot 1's percentages vary with a standard deviation of about
    // 0.7 (2a), 1 (2b), 3.4 (2c) and 2.6 (2d) points. A different but fair stream must land its
    // ten-run mean within one such deviation of the original code's ten-run mean.
    let v = json(&["experiment", "table-4-1", "--runs", "10", "--json"]);
    let original = [
        [79.54, 20.45, 0.0167],
        [64.35, 13.53, 22.12],
        [32.38, 4.97, 62.66],
        [9.96, 0.75, 89.29],
    ];
    let sd = [0.7, 1.0, 3.4, 2.6];
    for ((col, want), sd) in v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .zip(original)
        .zip(sd)
    {
        for (i, w) in want.iter().enumerate() {
            let m = col["stats"][i]["mean"].as_f64().unwrap();
            assert!(
                (m - w).abs() <= sd,
                "{} stat {i}: {m} vs {w} (sd {sd})",
                col["sim"]
            );
        }
    }
}

#[test]
fn bare_swarm_world_lists_its_commands() {
    let out = world(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    for command in [
        "run",
        "experiment",
        "export",
        "diff",
        "report",
        "replay",
        "clean",
    ] {
        assert!(
            err.lines().any(|l| l.trim_start().starts_with(command)),
            "{command}: {err}"
        );
    }
}

#[test]
fn printed_config_runs_to_the_same_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.toml");
    let args = [
        "run", "--preset", "flock-1b", "--seed", "5", "--robots", "7", "--steps", "300",
    ];
    let out = world(&[&args[..], &["--print-config"]].concat());
    assert!(out.status.success());
    std::fs::write(&path, &out.stdout).unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("[[robots]]") && text.contains("r_rep = 15.0"),
        "{text}"
    );
    // The warning comes first, and every top-level key before the first table.
    assert!(text.starts_with("# Top-level keys first"), "{text}");
    let first_table = text.find("\n[").unwrap();
    assert!(text.find("\nr_rep =").unwrap() < first_table, "{text}");
    let direct = digest(&[&args[..], &["--json"]].concat());
    let from_file = digest(&["run", "--config", path.to_str().unwrap(), "--json"]);
    assert_eq!(direct, from_file);
}

#[test]
fn robots_flag_lays_a_ring_and_apf_reports_every_start() {
    let v = json(&[
        "run", "--preset", "demo", "--robots", "16", "--steps", "1", "--json",
    ]);
    assert_eq!(v["per_robot"].as_array().unwrap().len(), 16);
    // Step 0 is the sunflower itself: every robot's nearest peer is in the free-action band.
    for r in v["per_robot"].as_array().unwrap() {
        let near = r["r_min"].as_f64().unwrap();
        assert!(near > 15.0 && near < 25.0, "{r}");
    }
    for name in ["apf-attract", "apf-repulse"] {
        let v = json(&["run", "--preset", name, "--json"]);
        let starts = v["apf"].as_array().unwrap();
        assert_eq!(starts.len(), 8);
        for s in starts {
            assert!(s["max_deviation"].as_f64().unwrap().is_finite());
        }
    }
}

#[test]
fn bad_input_gets_one_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let file = |name: &str, text: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_owned()
    };
    assert_usage_error(
        &["run", "--preset", "flock-9z"],
        &["flock-9z", "unknown preset"],
    );
    assert_usage_error(
        &["run", "--config", &file("a.toml", "k9 = 2.0\n")],
        &["k9", "unknown field"],
    );
    assert_usage_error(
        &[
            "run",
            "--config",
            &file("b.toml", "preset = \"flock-2d\"\nr_rep = 30.0\n"),
        ],
        &["r_rep = 30", "r_att = 25", "must not exceed"],
    );
    assert_usage_error(
        &["run", "--config", &file("c.toml", "k1 = nan\n")],
        &["k1 = NaN", "finite"],
    );
    assert_usage_error(
        &["run", "--config", &file("d.toml", "k3 = -2.0\n")],
        &["k3 = -2", "0 or greater"],
    );
    assert_usage_error(&["run", "--robots", "0"], &["robots = 0", "at least 1"]);
    assert_usage_error(&["run", "--steps", "0"], &["steps = 0"]);
    assert_usage_error(
        &["run", "--preset", "pair-1a", "--robots", "3"],
        &["robots = 3", "exactly 2"],
    );
    assert_usage_error(&["run", "--tmax", "-1"], &["--tmax -1"]);
    assert_usage_error(&["run", "--rate", "0"], &["--rate 0"]);
    assert_usage_error(
        &["run", "--config", "/nonexistent/x.toml"],
        &["/nonexistent/x.toml"],
    );
    assert_usage_error(&["run", "--frobnicate"], &["--frobnicate"]);
    assert_usage_error(&["experiment", "table-9-9"], &["table-9-9"]);
}

/// The digest of a CSV export, computed here from the text alone (docs/ORIGINAL.md §7).
fn digest_of_csv(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        eat(&f[0].parse::<u64>().unwrap().to_le_bytes());
        eat(&f[1].parse::<u32>().unwrap().to_le_bytes());
        for v in &f[2..5] {
            eat(&v.parse::<f64>().unwrap().to_le_bytes());
        }
    }
    format!("{h:016x}")
}

#[test]
fn a_recorded_run_exports_to_a_csv_with_the_runs_digest() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let csv = dir.path().join("run.csv");
    let v = json(&[
        "run",
        "--preset",
        "pair-1c",
        "--rng",
        "dissertation",
        "--record",
        rec.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["trajectory_digest"], "31971b148554bcf4");
    let out = world(&[
        "export",
        rec.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("complete, up to step 6000"));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 6001 * 2);
    assert!(text.starts_with("step,id,x,y,theta,state"));
    assert_eq!(digest_of_csv(&text), "31971b148554bcf4");
}

#[test]
fn a_file_that_is_not_a_record_is_refused_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.rec");
    std::fs::write(&bad, b"not a record at all").unwrap();
    let csv = dir.path().join("x.csv");
    assert_usage_error(
        &[
            "export",
            bad.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ],
        &["not a swarm record"],
    );
}

#[test]
fn an_mcap_export_reads_back_with_an_independent_reader() {
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let out = dir.path().join("run.mcap");
    json(&[
        "run",
        "--preset",
        "flock-2d",
        "--steps",
        "50",
        "--record",
        rec.to_str().unwrap(),
        "--json",
    ]);
    let o = world(&[
        "export",
        rec.to_str().unwrap(),
        "--mcap",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    let mut per_topic = std::collections::BTreeMap::<String, u64>::new();
    let mut first_of_robot_1 = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *per_topic.entry(m.channel.topic.clone()).or_default() += 1;
        // Our own channels are JSON (the metrics too, as the live server's); the scene's
        // (`/swarm/…`, `/tf`) are Foxglove's Protobuf.
        let ours = m.channel.topic.starts_with("/robot/")
            || m.channel.topic == "/events"
            || m.channel.topic == "/swarm/metrics";
        let (message, schema) = if ours {
            ("json", "jsonschema")
        } else {
            ("protobuf", "protobuf")
        };
        assert_eq!(m.channel.message_encoding, message, "{}", m.channel.topic);
        assert_eq!(m.channel.schema.as_ref().unwrap().encoding, schema);
        if m.channel.topic == "/robot/1/pose" && first_of_robot_1.is_none() {
            first_of_robot_1 = Some(serde_json::from_slice::<Value>(&m.data).unwrap());
        }
    }
    for id in 1..=4 {
        assert_eq!(per_topic[&format!("/robot/{id}/pose")], 51, "{per_topic:?}");
    }
    let p = first_of_robot_1.unwrap();
    assert_eq!(
        (p["x"].as_f64(), p["y"].as_f64(), p["behaviour"].as_str()),
        (Some(0.0), Some(10.0), Some("free"))
    );
    assert_usage_error(&["export", rec.to_str().unwrap()], &["--csv", "--mcap"]);
}

#[test]
fn a_report_has_the_dissertations_tables_and_figures_that_decode() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let run = json(&[
        "run",
        "--preset",
        "flock-2d",
        "--seed",
        "1",
        "--rng",
        "dissertation",
        "--report",
        out.to_str().unwrap(),
        "--json",
    ]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    // The flocking metrics, recomputed from the record, are the run's own.
    let row = format!(
        "| {:.4} | {:.4} | {:.4} | {} | {:.4} | {} |",
        run["order_parameter_mean"].as_f64().unwrap(),
        run["order_parameter_min"].as_f64().unwrap(),
        run["polarisation_mean"].as_f64().unwrap(),
        run["collisions"],
        run["min_separation"].as_f64().unwrap(),
        run["components_max"]
    );
    assert!(md.contains(&row), "{row} not in {md}");
    // Robot 1 of flock-2d seed 1 in the original code: 748 / 12 / 5240 (oracle/flock_runs_seeds1-2.csv).
    assert!(md.contains("| 1 | 748 | 12 | 5240 |"), "{md}");
    assert!(
        md.contains("| 1 | 14.1421 | 14.5786 | 25.1208 | 25.1208 |"),
        "{md}"
    );
    assert!(md.contains("cacb57527c266656"));
    for png in [
        "trajectories.png",
        "centre.png",
        "robot1.png",
        "centre_path.png",
        "bsrt.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        let (w, h) = (
            u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
            u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
        );
        assert!(w >= 900 && h >= 600, "{png}: {w}x{h}");
        assert!(md.contains(&format!("]({png})")), "{png} not in the report");
    }
}

#[test]
fn a_sweep_writes_a_row_per_run_and_a_heat_map_with_the_feasibility_of_the_free_region() {
    let dir = tempfile::tempdir().unwrap();
    let out = world(&[
        "sweep",
        "--param",
        "r_att=23,25",
        "--param",
        "r_rep=15,17",
        "--seeds",
        "2",
        "--steps",
        "300",
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(dir.path().join("sweep.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 8);
    // 23/17 < √2: four robots cannot all stand in the free band; 25/15 > √2: they can.
    assert!(
        rows.iter()
            .any(|r| r.starts_with("23,17,") && r.contains(",infeasible,")),
        "{csv}"
    );
    assert!(
        rows.iter()
            .any(|r| r.starts_with("25,15,") && r.contains(",feasible,")),
        "{csv}"
    );
    // The same grid point and seed as a plain run gives the same trajectory.
    let v = json(&[
        "run", "--preset", "flock-2d", "--seed", "2", "--steps", "300", "--json",
    ]);
    let digest = v["trajectory_digest"].as_str().unwrap();
    assert!(
        rows.iter()
            .any(|r| r.starts_with("25,15,2,") && r.contains(digest)),
        "{csv}"
    );
    let png = std::fs::read(dir.path().join("free_bsrt.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert_usage_error(
        &[
            "sweep",
            "--param",
            "seed=1:3:3",
            "--out",
            dir.path().to_str().unwrap(),
        ],
        &["seed=1:3:3", "not a sweepable"],
    );
}

#[test]
fn an_article_2_report_has_the_star_diagram_and_the_f3_curve() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("apf");
    json(&[
        "run",
        "--preset",
        "apf-repulse",
        "--steps",
        "2000",
        "--report",
        out.to_str().unwrap(),
        "--json",
    ]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for png in ["star.png", "f3.png", "trajectories.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png}");
        assert!(md.contains(&format!("]({png})")), "{png} not in the report");
    }
    assert!(!md.contains("robot1.png"), "no peers in Article 2");
}

#[test]
fn an_experiment_report_has_the_table_and_its_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = world(&[
        "experiment",
        "table-2-2",
        "--runs",
        "2",
        "--report",
        dir.path().to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.path().join("experiment.md")).unwrap();
    assert!(md.contains("| convergence % | 59.84 |"), "{md}");
    let png = std::fs::read(dir.path().join("experiment.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn issue_11_numbers_out_of_range_are_refused_where_they_enter() {
    assert_usage_error(
        &["run", "--rate", "1e-20", "--steps", "5"],
        &["1e-20", "between"],
    );
    assert_usage_error(&["run", "--tmax", "1e300"], &["steps", "at most"]);
    assert_usage_error(
        &["run", "--steps", "2000000000"],
        &["2000000000", "at most"],
    );
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("run.rec");
    let rec = rec.to_str().unwrap();
    json(&[
        "run", "--preset", "flock-2d", "--steps", "20", "--record", rec, "--json",
    ]);
    assert_usage_error(&["replay", rec, "--rate", "1e-300"], &["1e-300", "between"]);
    let out = dir.path().join("sweep");
    assert_usage_error(
        &[
            "sweep",
            "--param",
            "r_att=20:30:1000",
            "--param",
            "r_rep=10:15:1000",
            "--param",
            "k1=1:3:1000",
            "--out",
            out.to_str().unwrap(),
        ],
        &["1000 × 1000 × 1000", "at most", "100000"],
    );
    assert!(!out.exists(), "a refused sweep created its directory");
}

#[test]
fn issue_11_devices_and_huge_files_are_refused_before_they_are_read() {
    assert_usage_error(
        &["run", "--config", "/dev/zero"],
        &["/dev/zero", "regular file"],
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("x.csv");
    assert_usage_error(
        &["export", "/dev/zero", "--csv", csv.to_str().unwrap()],
        &["/dev/zero", "regular file"],
    );
    let big = dir.path().join("big.toml");
    let limit = swarm_common::run::config::MAX_CONFIG_BYTES;
    std::fs::write(&big, "#".repeat(limit + 1)).unwrap();
    assert_usage_error(&["run", "--config", big.to_str().unwrap()], &["too large"]);
}

/// A record of `robots` (each `(id, x)`) at one step, with a valid header.
fn record_with(path: &std::path::Path, robots: &[(u32, f64)]) {
    use swarm_common::run::record::{Frame, MAGIC, RobotRecord, VERSION, encode};
    let mut bytes = MAGIC.to_vec();
    let cfg = swarm_common::run::preset::by_name("flock-2d").unwrap();
    bytes.extend(encode(&Frame::Header {
        version: VERSION,
        config_toml: cfg.to_toml(),
        backend: "in-process".into(),
    }));
    bytes.extend(encode(&Frame::Step {
        step: 0,
        robots: robots
            .iter()
            .map(|&(id, x)| RobotRecord {
                id: swarm_common::model::id::RobotId::new(id).unwrap(),
                x,
                y: 0.0,
                theta: 0.0,
                behaviour: 2,
            })
            .collect(),
    }));
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn issue_11_a_record_that_cannot_be_a_run_is_refused_by_report_export_and_replay() {
    let dir = tempfile::tempdir().unwrap();
    for (name, robots, needle) in [
        ("nan.rec", vec![(1, f64::NAN), (2, 0.0)], "non-finite"),
        ("stranger.rec", vec![(1, 0.0), (9, 1.0)], "robot 9"),
    ] {
        let path = dir.path().join(name);
        record_with(&path, &robots);
        let p = path.to_str().unwrap();
        let out = dir.path().join("out");
        assert_usage_error(&["report", p, "--out", out.to_str().unwrap()], &[needle]);
        let csv = dir.path().join("x.csv");
        assert_usage_error(&["export", p, "--csv", csv.to_str().unwrap()], &[needle]);
        assert_usage_error(&["replay", p, "--swarm", "never-used"], &[needle]);
    }
}

#[test]
fn issue_11_a_printed_custom_configuration_reads_back_to_the_same_run() {
    let dir = tempfile::tempdir().unwrap();
    let first = dir.path().join("first.toml");
    // No preset key: the configuration is "custom", and so is what --print-config writes.
    std::fs::write(
        &first,
        "r_att = 24.0\nr_rep = 14.5\nseed = 9\nsteps = 300\n",
    )
    .unwrap();
    let printed = world(&["run", "--config", first.to_str().unwrap(), "--print-config"]);
    assert!(printed.status.success());
    let text = String::from_utf8(printed.stdout).unwrap();
    assert!(text.contains("preset = \"custom\""), "{text}");
    let second = dir.path().join("second.toml");
    std::fs::write(&second, &text).unwrap();
    let again = world(&[
        "run",
        "--config",
        second.to_str().unwrap(),
        "--print-config",
    ]);
    assert_eq!(String::from_utf8(again.stdout).unwrap(), text);
    assert_eq!(
        digest(&["run", "--config", first.to_str().unwrap(), "--json"]),
        digest(&["run", "--config", second.to_str().unwrap(), "--json"])
    );
    // And a record of it can be reported.
    let rec = dir.path().join("run.rec");
    json(&[
        "run",
        "--config",
        second.to_str().unwrap(),
        "--record",
        rec.to_str().unwrap(),
        "--json",
    ]);
    let out = dir.path().join("report");
    let r = world(&[
        "report",
        rec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn issue_14_bad_sensing_bodies_and_laws_get_one_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 14] = [
        (
            "[sensing]\nnoise_sd_m = -0.5\n",
            &["sensing.noise_sd_m = -0.5", "0 or greater"],
        ),
        ("[sensing]\nloss = 1.0\n", &["sensing.loss = 1", "below 1"]),
        ("[sensing]\nloss = -0.1\n", &["sensing.loss = -0.1"]),
        (
            "steps = 50\n[sensing]\ndelay_steps = 50\n",
            &["sensing.delay_steps = 50", "shorter than the run"],
        ),
        ("[sensing]\nrange = 3.0\n", &["range", "unknown field"]),
        (
            "controller = \"pid\"\n",
            &["pid", "lee", "linear", "additive"],
        ),
        (
            "preset = \"pair-1a\"\ncontroller = \"additive\"\n",
            &["additive", "pair"],
        ),
        (
            "wheel_speed_max = 2.0\n",
            &["wheel_base_m", "wheel_speed_max"],
        ),
        (
            "controller = \"linear\"\n[linear]\nfree = { k_rho = 0.0, k_alpha = 1.0 }\n",
            &["linear.free.k_rho = 0", "greater than 0"],
        ),
        // Gains scheduled by behaviour (issue 24).
        (
            "[schedule.repulsion]\nr_rep = 30.0\n",
            &["robot 1", "in repulsion", "r_rep = 30", "r_att = 25"],
        ),
        (
            "[schedule.free]\nk1 = -1.0\n",
            &["schedule.free.k1 = -1", "greater than 0"],
        ),
        (
            "preset = \"apf-repulse\"\n[schedule.free]\nk1 = 1.0\n",
            &["[schedule]", "apf-repulse"],
        ),
        ("[schedule.free]\nk4 = 1.0\n", &["k4", "unknown field"]),
        // Free action's step is a robot's own, never scheduled.
        (
            "[schedule.free]\nk_random = 1.0\n",
            &["k_random", "unknown field"],
        ),
    ];
    for (i, (text, needles)) in cases.iter().enumerate() {
        let p = dir.path().join(format!("{i}.toml"));
        std::fs::write(&p, text).unwrap();
        assert_usage_error(&["run", "--config", p.to_str().unwrap()], needles);
    }
    assert_usage_error(
        &[
            "experiment",
            "table-2-2",
            "--controller",
            "linear",
            "--runs",
            "1",
        ],
        &["linear", "pair"],
    );
    assert_usage_error(&["run", "--controller", "pid"], &["pid"]);
    assert_usage_error(
        &[
            "sweep",
            "--param",
            "delay_steps=0,1.5",
            "--out",
            dir.path().to_str().unwrap(),
        ],
        &["delay_steps", "whole"],
    );
}

#[test]
fn issue_14_every_study_writes_its_runs_table_and_figure() {
    let dir = tempfile::tempdir().unwrap();
    // Cases per study: 5 delays + 5 noises; 3 groups; 5 limits; 3 limits at 4 and 16 robots;
    // 4 + 4 accelerations; no loss and 3 kinds of it; 5 ranges; 4 bands + 3 gains;
    // 4 simulations × (4 laws and Lee's with the original centre).
    for (name, cases) in [
        ("sensing", 10),
        ("heterogeneity", 3),
        ("speed", 5),
        ("f3", 6),
        ("dynamics", 8),
        ("loss", 4),
        ("range", 5),
        ("schedule", 7),
        ("laws", 20),
    ] {
        let out = world(&[
            "study",
            name,
            "--seeds",
            "2",
            "--steps",
            "300",
            "--out",
            dir.path().to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let csv = std::fs::read_to_string(dir.path().join(format!("{name}.csv"))).unwrap();
        assert_eq!(csv.lines().count(), 1 + cases * 2, "{name}:\n{csv}");
        let md = std::fs::read_to_string(dir.path().join(format!("{name}.md"))).unwrap();
        assert!(md.contains(&format!("]({name}.png)")), "{md}");
        let png = std::fs::read(dir.path().join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}");
    }
    // The laws differ, and a speed limit is kept: the studies measure what they say.
    let laws = std::fs::read_to_string(dir.path().join("laws.csv")).unwrap();
    let mut by_run: std::collections::HashMap<(&str, &str), std::collections::HashSet<&str>> =
        std::collections::HashMap::new();
    for l in laws.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        by_run.entry((f[0], f[3])).or_default().insert(f[4]);
    }
    assert_eq!(by_run.len(), 8, "{laws}");
    assert!(
        by_run.values().all(|d| d.len() == 5),
        "a law or the centre changed nothing: {laws}"
    );
    let speed = std::fs::read_to_string(dir.path().join("speed.md")).unwrap();
    assert!(
        speed.contains("| v_max 2 |") && speed.contains("| 2.00 ± 0.00 [2.00..2.00] |"),
        "{speed}"
    );
    assert_usage_error(
        &["study", "wind", "--out", dir.path().to_str().unwrap()],
        &["wind", "sensing", "laws"],
    );
}

#[test]
fn issue_20_a_swarm_beyond_the_open_files_limit_is_refused_in_one_line_naming_it() {
    // The world would hold about six descriptors a robot; a hard limit below that is said up
    // front, before anything is created (and a soft limit below it is raised: not tested here,
    // since a test cannot lower its machine's hard limit for itself and raise it again).
    let out = Command::new("sh")
        .args([
            "-c",
            r#"ulimit -Sn 512 && ulimit -Hn 512 && exec "$0" run --backend processes --spawn-agents --swarm t-limit --robots 2000 --steps 5"#,
            env!("CARGO_BIN_EXE_swarm-world"),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("RLIMIT_NOFILE") && err.contains("--robots 2000"),
        "{err}"
    );
}

#[test]
fn issue_24_a_range_below_r_att_is_said_before_the_run_and_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    for (range, warned) in [(20.0, true), (30.0, false)] {
        let path = dir.path().join(format!("range-{range}.toml"));
        std::fs::write(&path, format!("steps = 50\n[sensing]\nrange_m = {range}\n")).unwrap();
        let out = world(&["run", "--config", path.to_str().unwrap(), "--json"]);
        assert!(out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            err.contains("warning: sensing.range_m = 20 is below r_att = 25"),
            warned,
            "{range}: {err}"
        );
        assert_eq!(err.lines().count(), usize::from(warned), "{err}");
    }
}
