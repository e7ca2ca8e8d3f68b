//! `swarm-world clean`: removes what crashed processes of a swarm left in shared memory, and
//! says what is still there. Live processes are never touched.

use crate::out;
use swarm_ipc::clean::inspect_within;

/// How long `clean` may take: longer than a world's own clean-up, since it is asked for; not
/// for good, since the transport can wait for good on a damaged file.
const CLEAN_COMMAND_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// `swarm-world clean`: removes what dead processes left (unless `dry_run`) and lists the rest;
/// an error if anything of the swarm remains.
pub fn command(swarm: &str, dry_run: bool, json: bool) -> anyhow::Result<()> {
    let left = inspect_within(swarm, !dry_run, CLEAN_COMMAND_WAIT).map_err(crate::ipc_error)?;
    if json {
        out::sayln!("{}", serde_json::to_string(&left)?)?;
    } else {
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
        if left.is_empty() {
            out::sayln!("swarm '{swarm}': nothing left in shared memory")?;
        }
    }
    if left.is_empty() {
        Ok(())
    } else {
        Err(anyhow::anyhow!(
            "swarm '{swarm}' still holds shared-memory resources"
        ))
    }
}
