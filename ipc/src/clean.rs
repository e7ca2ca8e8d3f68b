//! What a swarm holds in shared memory, and removing what its dead processes left. Live
//! processes are never touched.
//!
//! Every file of a swarm carries the swarm's own prefix ([`crate::domain::file_prefix`]) or
//! lies in its own directory ([`crate::domain::root_dir`]), so what is left of a swarm is found
//! by name, and looking costs what the swarm's own nodes cost, whatever else runs on the host.

use std::path::{Path, PathBuf};

use iceoryx2::node::{DeadNodeView, NodeView as _};
use iceoryx2::prelude::*;

use std::time::{Duration, Instant};

use crate::error::{IpcError, Result, port};
use crate::generation::Locked;
use crate::wire::service_names;
use crate::wire::service_names::SwarmName;

/// What a swarm still holds in shared memory.
#[derive(Debug, Default, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Leftovers {
    /// Nodes of the swarm whose process is alive.
    pub alive_nodes: Vec<String>,
    /// Nodes of the swarm whose process died without cleaning up.
    pub dead_nodes: Vec<String>,
    /// Services under `swarm/<name>/`.
    pub services: Vec<String>,
    /// Files of the swarm in `/dev/shm`: its segments (by its prefix) and everything in its own
    /// directory (while it runs, its files; once it is gone, whatever nobody removed).
    pub files: Vec<String>,
    /// Dead nodes whose resources this look removed.
    pub removed_dead_nodes: usize,
    /// Files of the swarm this look removed (its dead nodes' among them).
    pub removed_files: usize,
}

impl Leftovers {
    /// Whether anything was removed.
    pub fn removed_any(&self) -> bool {
        self.removed_dead_nodes > 0 || self.removed_files > 0
    }

    /// Whether nothing of the swarm is left (what was removed aside).
    pub fn is_empty(&self) -> bool {
        self.alive_nodes.is_empty()
            && self.dead_nodes.is_empty()
            && self.services.is_empty()
            && self.files.is_empty()
    }
}

/// The names in `dir` that begin with `prefix`.
fn names_with(dir: &Path, prefix: &str) -> Vec<String> {
    std::fs::read_dir(dir).map_or_else(
        |_| Vec::new(),
        |entries| {
            entries
                .filter_map(std::result::Result::ok)
                .filter_map(|e| e.file_name().into_string().ok())
                .filter(|n| n.starts_with(prefix))
                .collect()
        },
    )
}

/// Every file under `dir`, depth first.
fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.filter_map(std::result::Result::ok) {
        let path = entry.path();
        if entry.file_type().is_ok_and(|t| t.is_dir()) {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// Every file of swarm `swarm`: its segments in `/dev/shm` (by prefix) and everything in its
/// own directory.
fn swarm_files(swarm: &SwarmName) -> Vec<PathBuf> {
    let shm = Path::new("/dev/shm");
    let mut out: Vec<PathBuf> = names_with(shm, &crate::domain::file_prefix(swarm))
        .into_iter()
        .map(|n| shm.join(n))
        .collect();
    if let Ok(root) = crate::domain::root_dir(swarm) {
        files_under(Path::new(&root), &mut out);
    }
    out
}

/// Once no node of swarm `swarm` is left (alive or dead), removes what iceoryx2 leaves of a
/// swarm: its management segment, a node counter that every node of a prefix opens or creates
/// when it is made and that iceoryx2 never removes (one 16-byte file per swarm forever, were it
/// left), and the swarm's directories once they are empty. Called by every process of the
/// swarm when its node is gone: the last one out removes them. A node made meanwhile has opened
/// the segment already (or makes it anew), and a process that finds a directory gone as it
/// makes its node tries again ([`crate::node`]).
///
/// A killed process's node is left for the last process out too: the world's last sweep does not
/// remove it while a monitor is still attached (iceoryx2 left a killed agent's node in 1 of about
/// 20 runs of 256 robots), and without a world nobody sweeps again. Once no claim is held (no
/// world, no agent about to join), whatever is left is a dead swarm's, and is cleaned up.
pub(crate) fn remove_remains_if_unused(swarm: &SwarmName) {
    if !remove_remains(swarm) {
        let claims = crate::claim::claims_dir(swarm);
        let world = crate::claim::ClaimName::world(swarm);
        if let (Ok(claims), Ok(world)) = (claims, world)
            && crate::claim::holder(&world).is_none()
            && !crate::claim::any_live(&claims)
        {
            let _ = inspect_within(swarm, true, LAST_OUT_WAIT);
        }
    }
}

/// How long the last process out of a swarm spends on a dead node's debris before it leaves.
const LAST_OUT_WAIT: Duration = Duration::from_secs(2);

/// The swarm's directory, locked for this process alone: [`Locked::Busy`] if another process
/// holds the lock for longer than [`LOCK_WAIT`] (or the directory cannot be looked at). Others
/// hold it briefly: one making its node (once it has, its node is seen), or one looking for
/// remains as this one does. Two processes leaving at once each found the other's node, or the
/// other holding the lock, and neither removed what the swarm left, had the lock not been awaited.
///
/// The directory is made first if it is not there: a process may make it (and its node, in a
/// generation of its own) just after a look found none, and a clean-up that went on without the
/// lock took that node for garbage and removed its generation (an agent then waited in a
/// generation no world would ever use).
fn lock_alone(swarm: &SwarmName) -> Locked {
    let Ok(root) = crate::domain::root_dir(swarm) else {
        return Locked::Busy;
    };
    let deadline = Instant::now() + LOCK_WAIT;
    loop {
        match crate::generation::alone_made(Path::new(&root)) {
            Ok(Locked::Held(held)) => return Locked::Held(held),
            // Busy, or removed by another process between the `mkdir` and the lock.
            Ok(_) if Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(2));
            }
            Ok(_) | Err(_) => return Locked::Busy,
        }
    }
}

/// How long [`lock_alone`] waits for the swarm's directory.
const LOCK_WAIT: Duration = Duration::from_secs(2);

/// [`remove_remains_if_unused`] without its clean-up of dead nodes; false if a node is left.
/// Done only while no other process is making a node of the swarm (one that is will be out
/// last itself), and the generation goes with the rest: the next start draws a new one.
fn remove_remains(swarm: &SwarmName) -> bool {
    match lock_alone(swarm) {
        Locked::Busy => true,
        held => remove_remains_under(swarm, &held),
    }
}

/// [`remove_remains`], with the swarm's directory locked already.
fn remove_remains_under(swarm: &SwarmName, held: &Locked) -> bool {
    let (Ok(root), Ok(claims)) = (
        crate::domain::root_dir(swarm),
        crate::claim::claims_dir(swarm),
    ) else {
        return true;
    };
    let root = PathBuf::from(root);
    // The same for every generation (the configuration's directories do not depend on it).
    let config = iceoryx2::config::Config::default();
    let mut dirs = config.global.clone();
    let root_path = iceoryx2::prelude::Path::new(root.as_os_str().as_encoded_bytes());
    if let Ok(p) = &root_path {
        dirs.set_root_path(p);
    }
    let nodes = PathBuf::from(dirs.node_dir().to_string());
    let any_node = std::fs::read_dir(&nodes).is_ok_and(|mut d| d.next().is_some());
    if any_node {
        return false;
    }
    let shm = Path::new("/dev/shm");
    for name in names_with(shm, &crate::domain::file_prefix(swarm)) {
        if name.ends_with(".global_mgmt") {
            let _ = std::fs::remove_file(shm.join(name));
        }
    }
    // Each only if empty: a directory that still holds something is not removed.
    let _ = std::fs::remove_dir(PathBuf::from(dirs.service_dir().to_string()));
    let _ = std::fs::remove_dir(&nodes);
    crate::claim::sweep(&claims);
    if let Locked::Held(held) = held {
        crate::generation::forget(&root, held);
    }
    let _ = std::fs::remove_dir(root);
    true
}

/// Removes every file of swarm `swarm` (its segments in `/dev/shm` and its directory), when no
/// process of it lives; whether nothing is left.
/// Called with the swarm's directory locked alone (see [`lock_alone`]): its generation goes too.
fn wipe(swarm: &SwarmName) -> bool {
    let (Ok(root), Ok(claims)) = (
        crate::domain::root_dir(swarm),
        crate::claim::claims_dir(swarm),
    ) else {
        return false;
    };
    // The claims are swept, not wiped: the one `clean` holds meanwhile is live, and so may be
    // an agent's that has not made its node yet.
    for file in swarm_files(swarm) {
        if !file.starts_with(&claims) {
            let _ = std::fs::remove_file(file);
        }
    }
    crate::claim::sweep(&claims);
    let root = PathBuf::from(root);
    let mut dirs = Vec::new();
    collect_dirs(&root, &mut dirs);
    // Deepest first.
    for dir in dirs.iter().rev() {
        let _ = std::fs::remove_dir(dir);
    }
    swarm_files(swarm).iter().all(|f| f.starts_with(&claims))
}

/// `dir` and every directory under it, parents before children.
fn collect_dirs(dir: &Path, out: &mut Vec<PathBuf>) {
    if !dir.is_dir() {
        return;
    }
    out.push(dir.to_owned());
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.filter_map(std::result::Result::ok) {
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                collect_dirs(&e.path(), out);
            }
        }
    }
}

/// The names of this user's swarms in this process's domain that hold segments in `/dev/shm`,
/// sorted: a segment's name carries its swarm's, and the key before it says whose swarm of
/// which domain it is (see [`crate::domain::file_prefix`]).
pub fn swarms_here() -> Vec<SwarmName> {
    let mut names: Vec<SwarmName> = names_with(Path::new("/dev/shm"), "sw-")
        .into_iter()
        .filter_map(|n| {
            // sw-<16 hex>-<swarm>_<rest>: the swarm name has no '_'-free guarantee, so every
            // cut at a '_' is tried and the one whose prefix is this user's wins.
            let rest = n.get(20..)?;
            rest.match_indices('_')
                .filter_map(|(i, _)| SwarmName::new(&rest[..i]).ok())
                .find(|name| n.starts_with(&crate::domain::file_prefix(name)))
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// How long a clean-up may take before it is given up: iceoryx2 waits without a deadline on a
/// segment that another process holds locked or that is damaged (a truncated `.dynamic`), and
/// a world stuck there at its end ignored SIGTERM for a quarter of an hour. Generous, since a
/// sweep while hundreds of agents leave at once takes seconds on a busy machine (with 2 s, a
/// killed agent's node outlived a 256-robot run); a stop signal ends the wait at once.
pub const CLEAN_WAIT: Duration = Duration::from_secs(10);

/// [`inspect`], given up after `limit` or as soon as a stop signal arrives (see
/// [`crate::node::stop_signalled`]). What was left running is a thread that dies with the
/// process.
pub fn inspect_within(swarm: &SwarmName, remove_dead: bool, limit: Duration) -> Result<Leftovers> {
    let stuck = || IpcError::Stuck {
        swarm: swarm.to_string(),
        what: if remove_dead { "clean" } else { "inspect" },
        waited_s: limit.as_secs_f64(),
    };
    let (tx, rx) = std::sync::mpsc::channel();
    let name = swarm.to_owned();
    std::thread::Builder::new()
        .name("swarm-inspect".into())
        .spawn(move || {
            let _ = tx.send(inspect(&name, remove_dead));
        })
        .map_err(|_| stuck())?;
    let deadline = Instant::now() + limit;
    loop {
        match rx.recv_timeout(Duration::from_millis(20)) {
            Ok(found) => return found,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout)
                if Instant::now() < deadline && !crate::stop::stop_signalled() => {}
            Err(_) => return Err(stuck()),
        }
    }
}

/// The swarm's nodes that iceoryx2 lists under `config`: the live ones named in `out`, the dead
/// ones in `dead`, for removal. Every node in the swarm's directory is the swarm's, named for a
/// role or not (an observer's): a live observer is as much the swarm as its world.
fn list_nodes(
    config: &iceoryx2::config::Config,
    out: &mut Leftovers,
    dead: &mut Vec<(String, DeadNodeView<ipc::Service>)>,
) -> Result<()> {
    Node::<ipc::Service>::list(config, |state| {
        match state {
            NodeState::Alive(view) => {
                let pid = view
                    .details()
                    .as_ref()
                    .map_or(0, |d| d.process_id().value());
                let name = view
                    .details()
                    .as_ref()
                    .map(|d| d.name().as_str())
                    .filter(|n| !n.is_empty())
                    .unwrap_or("an observer")
                    .to_owned();
                out.alive_nodes.push(format!("{name} (pid {pid})"));
            }
            NodeState::Dead(view) => {
                let name = view
                    .details()
                    .as_ref()
                    .map_or("an observer", |d| d.name().as_str())
                    .to_owned();
                dead.push((name, view));
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
        }
        CallbackProgression::Continue
    })
    .map_err(port("list iceoryx2 nodes"))?;
    Ok(())
}

/// Lists what `swarm` holds; with `remove_dead`, first removes the resources of its dead nodes
/// (and, once no node of the swarm is left, its management segment).
pub fn inspect(swarm: &SwarmName, remove_dead: bool) -> Result<Leftovers> {
    let root = service_names::root(swarm);
    let mut out = Leftovers::default();
    let mut dead = Vec::new();
    let ours = |name: &str| name.starts_with(&root);
    // Held from the listing to the removal: a node made between them would be taken for
    // garbage (and its generation with it).
    let held = if remove_dead {
        lock_alone(swarm)
    } else {
        Locked::Busy
    };
    // Listed once (the listing reads all of `/dev/shm`): what removal is measured against, and
    // whether anything is there to wipe.
    let before = if remove_dead {
        swarm_files(swarm)
    } else {
        Vec::new()
    };
    let files_before = before.len();
    // Without a generation no node or service of the swarm can be listed; whatever files are
    // left are found by name below.
    let config = crate::domain::existing_config(swarm)?;
    if let Some(config) = &config {
        list_nodes(config, &mut out, &mut dead)?;
    }
    // Nothing of the swarm alive, and no world about to start (its name is held here for the
    // while): every file of the swarm is garbage, and goes at once, without asking iceoryx2 to
    // open any of it (a damaged service file kept iceoryx2's listing waiting for good).
    // Removing what 257 killed processes left node by node took iceoryx2 2.6 s; unlinking the
    // files takes milliseconds.
    let claims = crate::claim::claims_dir(swarm)?;
    let wiped = remove_dead
        && !matches!(held, Locked::Busy)
        && out.alive_nodes.is_empty()
        && (!dead.is_empty() || before.iter().any(|f| !f.starts_with(&claims)))
        && match crate::claim::Claim::take(&crate::claim::ClaimName::world(swarm)?) {
            Ok(held) => {
                let wiped = wipe(swarm);
                // The claim's own file and directory go with it; then the swarm's directory.
                drop(held);
                let _ = std::fs::remove_dir(crate::domain::root_dir(swarm)?);
                wiped
            }
            Err(_) => false,
        };
    if wiped {
        out.removed_dead_nodes = dead.len();
        out.removed_files = files_before;
        return Ok(out);
    }
    for (name, view) in dead {
        if remove_dead {
            match view.try_remove_stale_resources() {
                Ok(()) => out.removed_dead_nodes += 1,
                Err(e) => out.dead_nodes.push(format!("{name} (cleanup failed: {e})")),
            }
        } else {
            out.dead_nodes.push(name);
        }
    }
    if let Some(config) = &config {
        ipc::Service::list(config, |details| {
            let name = details.static_details.name().as_str();
            if ours(name) {
                out.services.push(name.to_owned());
            }
            CallbackProgression::Continue
        })
        .map_err(port("list iceoryx2 services"))?;
    }
    out.services.sort();
    if remove_dead
        && !matches!(held, Locked::Busy)
        && out.alive_nodes.is_empty()
        && out.dead_nodes.is_empty()
    {
        remove_remains_under(swarm, &held);
    }
    out.files = swarm_files(swarm)
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    out.files.sort();
    out.removed_files = files_before.saturating_sub(out.files.len());
    Ok(out)
}
