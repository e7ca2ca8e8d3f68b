//! The workspace's layering, checked: which crate may import which, and that only the transport
//! names iceoryx2 (ARCHITECTURE.md, "Crates").

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_owned()
}

/// The workspace packages `folder`'s Cargo.toml depends on (normal dependencies).
fn swarm_deps(folder: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(folder).join("Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&text).unwrap();
    let mut deps: Vec<String> = manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| {
            d.keys()
                .filter(|k| k.starts_with("swarm-"))
                .cloned()
                .collect()
        })
        .unwrap_or_default();
    deps.sort();
    deps
}

fn all_deps(folder: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(folder).join("Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&text).unwrap();
    manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn imports_point_down() {
    assert!(
        swarm_deps("common").is_empty(),
        "common imports none of the others"
    );
    assert_eq!(swarm_deps("ipc"), ["swarm-common"]);
    assert_eq!(swarm_deps("lab"), ["swarm-common"]);
    assert_eq!(swarm_deps("agent"), ["swarm-common", "swarm-ipc"]);
    assert_eq!(swarm_deps("monitor"), ["swarm-common", "swarm-ipc"]);
    assert_eq!(swarm_deps("bridge"), ["swarm-common", "swarm-ipc"]);
    assert_eq!(
        swarm_deps("world"),
        ["swarm-common", "swarm-ipc", "swarm-lab"]
    );
}

#[test]
fn the_model_is_pure_and_the_lab_never_touches_the_transport() {
    for (folder, banned) in [
        (
            "common",
            ["iceoryx2", "plotters", "mcap", "signal-hook", "rustix"].as_slice(),
        ),
        ("lab", ["iceoryx2", "swarm-ipc"].as_slice()),
        ("world", ["plotters", "mcap", "iceoryx2"].as_slice()),
        ("agent", ["iceoryx2", "plotters"].as_slice()),
        ("monitor", ["iceoryx2", "plotters"].as_slice()),
        ("bridge", ["iceoryx2", "plotters", "mcap"].as_slice()),
    ] {
        let deps = all_deps(folder);
        for b in banned {
            assert!(!deps.iter().any(|d| d == b), "{folder} depends on {b}");
        }
    }
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn only_the_transport_and_the_cross_process_tests_name_iceoryx2() {
    let mut files = Vec::new();
    for folder in ["common", "lab", "agent", "world", "monitor", "bridge"] {
        rust_files(&root().join(folder), &mut files);
    }
    assert!(files.len() > 20, "found only {} files", files.len());
    let naming: Vec<&PathBuf> = files
        .iter()
        .filter(|f| std::fs::read_to_string(f).unwrap().contains("iceoryx2"))
        .collect();
    assert!(naming.is_empty(), "{naming:?} name iceoryx2");
}

#[test]
fn only_the_bridge_depends_on_the_network_engine() {
    for folder in ["common", "ipc", "lab", "agent", "world", "monitor", "tests"] {
        assert!(
            !all_deps(folder).iter().any(|d| d == "zenoh"),
            "{folder} depends on zenoh"
        );
    }
    assert!(all_deps("bridge").iter().any(|d| d == "zenoh"));
}
