//! `swarm-world clean`: removes what crashed processes of a swarm left in shared memory, and
//! says what is still there. Live processes are never touched.

use crate::out;
use swarm_ipc::clean::inspect_within;
use swarm_ipc::wire::service_names::SwarmName;

/// How long `clean` may take: longer than a world's own clean-up, since it is asked for; not
/// for good, since the transport can wait for good on a damaged file.
const CLEAN_COMMAND_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// `swarm-world clean`: removes what dead processes left (unless `dry_run`) and lists the rest;
/// an error if anything of the swarm remains.
pub fn command(swarm: &SwarmName, dry_run: bool, json: bool) -> anyhow::Result<()> {
    let left = inspect_within(swarm, !dry_run, CLEAN_COMMAND_WAIT).map_err(crate::ipc_error)?;
    if json {
        out::sayln!("{}", serde_json::to_string(&left)?)?;
    } else {
        say_left(swarm, &left)?;
    }
    if left.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "swarm '{swarm}' still holds shared-memory resources"
        ))
    }
}

/// `swarm-world clean --all`: [`command`] for every swarm of this user in this domain that
/// holds a segment; JSON: one object, swarm name to what is left.
pub fn all(dry_run: bool, json: bool) -> anyhow::Result<()> {
    let mut report = std::collections::BTreeMap::new();
    let mut failed = Vec::new();
    for swarm in swarm_ipc::clean::swarms_here() {
        match inspect_within(&swarm, !dry_run, CLEAN_COMMAND_WAIT) {
            Ok(left) => {
                if !json {
                    say_left(&swarm, &left)?;
                }
                if !left.is_empty() {
                    failed.push(swarm.clone());
                }
                report.insert(swarm, left);
            }
            // One stuck swarm does not keep the others from being cleaned.
            Err(e) => {
                swarm_common::eline!("swarm-world: {e}");
                failed.push(swarm);
            }
        }
    }
    if json {
        out::sayln!("{}", serde_json::to_string(&report)?)?;
    } else if report.is_empty() && failed.is_empty() {
        out::sayln!("no swarm of yours holds anything in shared memory")?;
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "still in shared memory: {}",
            failed
                .iter()
                .map(SwarmName::as_str)
                .collect::<Vec<_>>()
                .join(", ")
        ))
    }
}

/// Prints what `swarm` still holds, one item a line.
fn say_left(swarm: &SwarmName, left: &swarm_ipc::clean::Leftovers) -> anyhow::Result<()> {
    for (what, list) in [
        ("alive node", &left.alive_nodes),
        ("dead node", &left.dead_nodes),
        ("service", &left.services),
        ("file", &left.files),
    ] {
        for item in list {
            out::sayln!("{what}: {item}")?;
        }
    }
    let removed = if left.removed_any() {
        format!(
            "removed {} dead node{} and {} file{}; ",
            left.removed_dead_nodes,
            if left.removed_dead_nodes == 1 {
                ""
            } else {
                "s"
            },
            left.removed_files,
            if left.removed_files == 1 { "" } else { "s" },
        )
    } else {
        String::new()
    };
    if left.is_empty() {
        out::sayln!("swarm '{swarm}': {removed}nothing left in shared memory")?;
    } else if !removed.is_empty() {
        out::sayln!("swarm '{swarm}': {removed}the rest is still there")?;
    }
    Ok(())
}
