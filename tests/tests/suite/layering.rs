//! The workspace's layering, checked: which crate may import which, and that only the transport
//! names iceoryx2 (ARCHITECTURE.md, "Crates").

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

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
                .filter(|k| k.starts_with("swarm-") && *k != "swarm-hack")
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
    // How a binary starts and ends, shared by the four: above the model, beside the transport.
    assert_eq!(swarm_deps("entry"), ["swarm-common"]);
    for binary in ["agent", "monitor", "bridge"] {
        assert_eq!(
            swarm_deps(binary),
            ["swarm-common", "swarm-entry", "swarm-ipc"],
            "{binary}"
        );
    }
    assert_eq!(
        swarm_deps("world"),
        [
            "swarm-common",
            "swarm-entry",
            "swarm-ipc",
            "swarm-lab",
            "swarm-viz"
        ]
    );
    // The Foxglove server reads the swarm as the monitor does, and draws what the lab exports.
    assert_eq!(
        swarm_deps("viz"),
        [
            "swarm-common",
            "swarm-entry",
            "swarm-ipc",
            "swarm-lab",
            "swarm-monitor"
        ]
    );
    // A robot of a user's is built on the agent, as a user's own crate would be: never on the
    // transport itself. It studies its law with the lab.
    assert_eq!(
        swarm_deps("examples/boids"),
        ["swarm-agent", "swarm-common", "swarm-entry", "swarm-lab"]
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
        ("entry", ["iceoryx2", "swarm-ipc"].as_slice()),
        ("world", ["plotters", "mcap", "iceoryx2"].as_slice()),
        ("agent", ["iceoryx2", "plotters"].as_slice()),
        ("monitor", ["iceoryx2", "plotters"].as_slice()),
        ("bridge", ["iceoryx2", "plotters", "mcap"].as_slice()),
        ("viz", ["iceoryx2", "plotters", "mcap"].as_slice()),
        ("examples/boids", ["iceoryx2", "swarm-ipc"].as_slice()),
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
    for folder in [
        "common", "lab", "agent", "world", "monitor", "bridge", "viz", "examples",
    ] {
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
fn only_the_viewer_crate_names_foxglove() {
    for folder in [
        "common", "ipc", "lab", "entry", "agent", "world", "monitor", "bridge", "tests",
    ] {
        assert!(
            !all_deps(folder).iter().any(|d| d == "foxglove"),
            "{folder} depends on foxglove"
        );
    }
    assert!(all_deps("viz").iter().any(|d| d == "foxglove"));
}

#[test]
fn only_the_bridge_depends_on_the_network_engine() {
    for folder in [
        "common", "ipc", "lab", "agent", "world", "monitor", "viz", "tests",
    ] {
        assert!(
            !all_deps(folder).iter().any(|d| d == "zenoh"),
            "{folder} depends on zenoh"
        );
    }
    assert!(all_deps("bridge").iter().any(|d| d == "zenoh"));
}

/// Every package build `cargo tree` resolves for `args`, with its role and features: `host`
/// for what build scripts and proc macros use (cargo resolves its features apart), `target`
/// for the rest.
fn resolved(args: &[&str], dev: bool) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let edges = if dev {
        "normal,build,dev"
    } else {
        "normal,build"
    };
    let out = Command::new(cargo)
        .current_dir(root())
        .args(["tree", "--offline", "--locked", "--charset", "ascii"])
        .args(["--format", "{p} [{f}]", "--edges", edges])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo tree {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    roles(&String::from_utf8(out.stdout).unwrap())
}

/// The lines of an indented `cargo tree` (ASCII), each with its role: a package is built for
/// the host if it is a proc macro, is listed under `[build-dependencies]`, or is below either.
fn roles(tree: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    // Per depth: the role of the package open at that depth, and whether the entries at that
    // depth under the current parent follow a `[build-dependencies]` header (a header sits at
    // its parent's depth, its entries one deeper).
    let mut hosts: Vec<bool> = Vec::new();
    let mut build_section: Vec<bool> = Vec::new();
    for line in tree.lines() {
        let text = line.trim_start_matches(['|', '`', '-', ' ']);
        if text.is_empty() {
            continue;
        }
        let depth = (line.len() - text.len()) / 4;
        if text.starts_with('[') {
            build_section.resize(depth + 2, false);
            build_section[depth + 1] = text == "[build-dependencies]";
            continue;
        }
        build_section.resize(depth + 1, false);
        build_section.truncate(depth + 1);
        hosts.truncate(depth);
        let host = hosts.last().copied().unwrap_or(false)
            || build_section[depth]
            || text.contains(" (proc-macro) ");
        hosts.push(host);
        let package = text.trim_end_matches(" (*)").replace(" (proc-macro)", "");
        out.insert(format!(
            "{} {package}",
            if host { "host" } else { "target" }
        ));
    }
    out
}

#[test]
fn issue_20_every_package_set_resolves_the_workspaces_features() {
    // Each script builds the packages it needs; a set that resolved other features than the
    // workspace build rebuilt the shared crates (minutes of zenoh for two-hosts.sh). With the
    // hack crate every package alone resolves what the whole workspace does, so any union of
    // them does too: after one build of the workspace, no script and no bench compiles a
    // dependency. A miss here means `cargo hakari generate` (hack/Cargo.toml).
    let manifest: toml::Table =
        toml::from_str(&std::fs::read_to_string(root().join("Cargo.toml")).unwrap()).unwrap();
    let members: Vec<&str> = manifest["workspace"]["members"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(toml::Value::as_str)
        .collect();
    assert!(members.contains(&"hack"), "{members:?}");
    for dev in [false, true] {
        let whole = resolved(&["--workspace"], dev);
        for folder in &members {
            // The folder's last part names the package (`examples/boids` is swarm-boids).
            let last = folder.rsplit('/').next().unwrap_or(folder);
            let package = format!("swarm-{}", last.trim_start_matches("swarm-"));
            let alone = resolved(&["-p", &package], dev);
            let split: Vec<&String> = alone.difference(&whole).collect();
            assert!(
                split.is_empty(),
                "{package}{} resolves other features than the workspace: {split:?}",
                if dev {
                    " with its dev-dependencies"
                } else {
                    ""
                }
            );
        }
    }
    // `cargo test --workspace` after `cargo build --workspace` builds only the tests.
    let built = resolved(&["--workspace"], false);
    let tested = resolved(&["--workspace"], true);
    let name = |line: &String| line.split(" [").next().unwrap_or_default().to_owned();
    assert!(built.iter().any(|l| l.starts_with("host ")), "{built:?}");
    let both: BTreeSet<String> = built.iter().map(name).collect();
    let changed: Vec<&String> = tested
        .iter()
        .filter(|l| both.contains(&name(l)) && !built.contains(*l))
        .collect();
    assert!(
        changed.is_empty(),
        "the tests' dev-dependencies change {changed:?}"
    );
}

/// The modules in `src` (a crate's, or a module's folder that `prefix` names), each with the
/// others its shipped code names through `prefix` (a unit-test module, like a dev-dependency,
/// may look up: it is not part of what depends on what).
fn module_imports(
    src: &Path,
    prefix: &str,
) -> std::collections::BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let module = |f: &Path| {
        let rel = f.strip_prefix(src).unwrap();
        let first = rel
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy();
        first.trim_end_matches(".rs").to_owned()
    };
    let top: BTreeSet<String> = files
        .iter()
        .map(|f| module(f))
        .filter(|m| m != "lib" && m != "main" && m != "bin")
        .collect();
    let mut imports = std::collections::BTreeMap::new();
    for f in &files {
        let m = module(f);
        if !top.contains(&m) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let shipped = text.split("#[cfg(test)]\nmod ").next().unwrap();
        let code: String = shipped
            .lines()
            .map(|l| l.split("//").next().unwrap())
            .collect::<Vec<_>>()
            .join("\n");
        let named: &mut BTreeSet<String> = imports.entry(m.clone()).or_default();
        for (i, _) in code.match_indices(prefix) {
            let rest = &code[i + prefix.len()..];
            // `crate::{a::x, b}` names a and b; `crate::a::x` names a.
            let names: Vec<&str> = match rest.strip_prefix('{') {
                Some(group) => split_group(&group[..group.find(';').unwrap_or(group.len())]),
                None => vec![rest],
            };
            for n in names {
                let n: String = n
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                if top.contains(&n) && n != m {
                    named.insert(n);
                }
            }
        }
    }
    imports
}

/// The items of a brace group at its own depth.
fn split_group(group: &str) -> Vec<&str> {
    let (mut depth, mut start, mut items) = (0, 0, Vec::new());
    for (i, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                items.push(&group[start..i]);
                return items;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&group[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    items.push(&group[start..]);
    items
}

/// A module that reaches itself through the imports, with the way round, if there is one.
fn circle(imports: &std::collections::BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        at: &str,
        imports: &std::collections::BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(i) = path.iter().position(|p| p == at) {
            let mut round = path[i..].to_vec();
            round.push(at.to_owned());
            return Some(round);
        }
        if !done.insert(at.to_owned()) {
            return None;
        }
        path.push(at.to_owned());
        for next in imports.get(at).into_iter().flatten() {
            if let Some(round) = visit(next, imports, path, done) {
                return Some(round);
            }
        }
        path.pop();
        None
    }
    let mut done = BTreeSet::new();
    imports
        .keys()
        .find_map(|m| visit(m, imports, &mut Vec::new(), &mut done))
}

#[test]
fn no_two_top_level_modules_of_any_crate_import_each_other_in_a_circle() {
    let crates = [
        "common",
        "ipc",
        "lab",
        "entry",
        "agent",
        "world",
        "monitor",
        "bridge",
        "viz",
        "tests",
        "examples/boids",
    ];
    let mut modules = 0;
    for folder in crates {
        let imports = module_imports(&root().join(folder).join("src"), "crate::");
        modules += imports.len();
        assert_eq!(circle(&imports), None, "{folder}: a circle of imports");
    }
    assert!(modules > 40, "found only {modules} modules");
    // The same check inside the model and the run: their modules form no circle either.
    for layer in ["model", "run"] {
        let imports = module_imports(
            &root().join("common/src").join(layer),
            &format!("crate::{layer}::"),
        );
        assert!(imports.len() > 5, "{layer}: found {}", imports.len());
        assert!(
            imports.values().any(|i| !i.is_empty()),
            "{layer}: no imports found"
        );
        assert_eq!(
            circle(&imports),
            None,
            "common's {layer}: a circle of imports"
        );
    }
    let common = module_imports(&root().join("common/src"), "crate::");
    assert_eq!(
        common
            .get("model")
            .map(|m| m.iter().map(String::as_str).collect::<Vec<_>>()),
        Some(vec!["usage"]),
        "the model names nothing of the run above it"
    );
    // The checker finds a circle where there is one.
    let knot = [("a", "b"), ("b", "c"), ("c", "a")]
        .into_iter()
        .map(|(from, to)| (from.to_owned(), BTreeSet::from([to.to_owned()])))
        .collect();
    assert_eq!(
        circle(&knot),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
}
