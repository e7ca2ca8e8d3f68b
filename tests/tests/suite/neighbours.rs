//! Swarms on one host are strangers: each is an iceoryx2 world of its own (its own file prefix
//! and directory), so what one swarm's start, stop and cleanup look at is its own nodes, however
//! large a swarm runs beside it, and a swarm that is gone leaves no file at all.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::Path;
use std::time::Duration;

use swarm_tests::{
    LONG_RUN, assert_swarm_clean, in_process_digest, spawned_world, summary, unique_swarm,
    wait_for_tick,
};

/// The nodes iceoryx2 finds when it lists `swarm`'s nodes (the entries of its node directory
/// that are node monitors), and the directory's entries in all.
fn nodes_listed(swarm: &str) -> (usize, usize) {
    let dir = Path::new(&swarm_ipc::domain::root_dir(&swarm_tests::swarm_name(swarm)).unwrap())
        .join("nodes");
    let names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(Result::ok)
                .filter_map(|e| e.file_name().into_string().ok())
                .collect()
        })
        .unwrap_or_default();
    let monitors = names
        .iter()
        .filter(|n| n.ends_with(".node_monitor"))
        .count();
    (monitors, names.len())
}

#[test]
fn issue_20_a_small_swarm_looks_only_at_its_own_nodes_beside_a_large_one() {
    let (large, small) = (unique_swarm("large"), unique_swarm("small"));
    let mut big = spawned_world(&large, &["--robots", "32", "--live", "--rate", "50"]);
    wait_for_tick(&large, 5, &mut big);
    let args = ["--preset", "flock-2d", "--steps", "2000", "--seed", "5"];
    let mut little = spawned_world(&small, &[&args[..], &["--rate", "200"]].concat());
    wait_for_tick(&small, 5, &mut little);
    // Every scan of the small swarm (its world's start, its clean-up, `clean`) reads a
    // directory that holds its own 5 nodes, not the large swarm's 33.
    let (mine, entries) = nodes_listed(&small);
    assert_eq!(
        mine, 5,
        "the small swarm's node directory lists {mine} nodes"
    );
    assert!(entries < 5 * 5, "{entries} entries for 5 nodes");
    assert_eq!(nodes_listed(&large).0, 33);
    let s = summary(&little.wait(LONG_RUN));
    assert_eq!(s["trajectory_digest"], in_process_digest(&args).as_str());
    assert_swarm_clean(&small);
    // Gone means gone: not even iceoryx2's own management segment or an empty directory.
    assert!(
        !Path::new(&swarm_ipc::domain::root_dir(&swarm_tests::swarm_name(&small)).unwrap())
            .exists()
    );
    big.signal("INT");
    let _ = big.wait(Duration::from_secs(60));
    assert_swarm_clean(&large);
    assert!(
        !Path::new(&swarm_ipc::domain::root_dir(&swarm_tests::swarm_name(&large)).unwrap())
            .exists()
    );
}
