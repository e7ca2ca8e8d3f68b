//! `swarm-world clean`: removes what crashed processes of a swarm left in shared memory, and
//! says what is still there. Live processes are never touched.

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;
use swarm_common::wire::service_names;

use crate::UsageError;
use crate::world_link::ipc;

/// What a swarm still holds in shared memory.
#[derive(Debug, Default, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Leftovers {
    /// Nodes of the swarm whose process is alive.
    pub alive_nodes: Vec<String>,
    /// Nodes of the swarm whose process died without cleaning up.
    pub dead_nodes: Vec<String>,
    /// Services under `swarm/<name>/`.
    pub services: Vec<String>,
}

impl Leftovers {
    /// Whether nothing of the swarm is left.
    pub fn is_empty(&self) -> bool {
        self.alive_nodes.is_empty() && self.dead_nodes.is_empty() && self.services.is_empty()
    }
}

/// Lists what `swarm` holds; with `remove_dead`, first removes the resources of its dead nodes.
pub fn inspect(swarm: &str, remove_dead: bool) -> anyhow::Result<Leftovers> {
    service_names::validate(swarm).map_err(|e| UsageError(e.to_string()))?;
    let root = service_names::root(swarm);
    let config = Config::global_config();
    let mut out = Leftovers::default();
    let mut dead = Vec::new();
    Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(view) => {
                if let Some(d) = view
                    .details()
                    .as_ref()
                    .filter(|d| d.name().as_str().starts_with(&root))
                {
                    out.alive_nodes.push(format!(
                        "{} (pid {})",
                        d.name().as_str(),
                        d.process_id().value()
                    ));
                }
            }
            NodeState::Dead(view) => {
                if let Some(d) = view
                    .details()
                    .as_ref()
                    .filter(|d| d.name().as_str().starts_with(&root))
                {
                    dead.push((d.name().as_str().to_owned(), view));
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(ipc("cannot list nodes"))?;
    for (name, view) in dead {
        if remove_dead {
            match view.try_remove_stale_resources() {
                Ok(()) => {}
                Err(e) => out
                    .dead_nodes
                    .push(format!("{name} (cleanup failed: {e:?})")),
            }
        } else {
            out.dead_nodes.push(name);
        }
    }
    ipc::Service::list(config, |details| {
        let name = details.static_details.name().as_str();
        if name.starts_with(&root) {
            out.services.push(name.to_owned());
        }
        CallbackProgression::Continue
    })
    .map_err(ipc("cannot list services"))?;
    out.services.sort();
    Ok(out)
}

/// `swarm-world clean`: removes what dead processes left (unless `dry_run`) and lists the rest;
/// an error if anything of the swarm remains.
pub fn command(swarm: &str, dry_run: bool, json: bool) -> anyhow::Result<()> {
    let left = inspect(swarm, !dry_run)?;
    if json {
        println!("{}", serde_json::to_string(&left)?);
    } else {
        for (what, list) in [
            ("alive node", &left.alive_nodes),
            ("dead node", &left.dead_nodes),
            ("service", &left.services),
        ] {
            for item in list {
                println!("{what}: {item}");
            }
        }
        if left.is_empty() {
            println!("swarm '{swarm}': nothing left in shared memory");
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
