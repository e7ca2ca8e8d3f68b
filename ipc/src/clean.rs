//! What a swarm holds in shared memory, and removing what its dead processes left. Live
//! processes are never touched.

use iceoryx2::node::NodeView as _;
use iceoryx2::prelude::*;

use crate::error::{Result, port};
use crate::wire::service_names;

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
pub fn inspect(swarm: &str, remove_dead: bool) -> Result<Leftovers> {
    service_names::validate(swarm)?;
    let root = service_names::root(swarm);
    let config = &crate::domain::iceoryx2_config();
    let mut out = Leftovers::default();
    let mut dead = Vec::new();
    let ours = |name: &str| name.starts_with(&root);
    Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(view) => {
                if let Some(d) = view.details().as_ref().filter(|d| ours(d.name().as_str())) {
                    out.alive_nodes.push(format!(
                        "{} (pid {})",
                        d.name().as_str(),
                        d.process_id().value()
                    ));
                }
            }
            NodeState::Dead(view) => {
                if let Some(d) = view.details().as_ref().filter(|d| ours(d.name().as_str())) {
                    dead.push((d.name().as_str().to_owned(), view));
                }
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(port("list iceoryx2 nodes"))?;
    for (name, view) in dead {
        if !remove_dead {
            out.dead_nodes.push(name);
        } else if let Err(e) = view.try_remove_stale_resources() {
            out.dead_nodes.push(format!("{name} (cleanup failed: {e})"));
        }
    }
    ipc::Service::list(config, |details| {
        let name = details.static_details.name().as_str();
        if ours(name) {
            out.services.push(name.to_owned());
        }
        CallbackProgression::Continue
    })
    .map_err(port("list iceoryx2 services"))?;
    out.services.sort();
    Ok(out)
}
