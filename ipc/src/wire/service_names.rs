//! The only place service and node names are built. Everything of one swarm lives under
//! `swarm/<name>/`, so two swarms on one host never see each other.

use swarm_common::model::id::RobotId;

/// Longest swarm name: iceoryx2 names are at most 255 bytes (services) and 128 (nodes).
pub const MAX_SWARM_NAME: usize = 64;

/// A swarm name that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "swarm name '{0}' is not allowed: use 1 to {MAX_SWARM_NAME} characters from A-Z a-z 0-9 _ - ."
)]
pub struct SwarmNameError(pub String);

/// A swarm's name, checked once where it enters (a flag, a directory found in shared memory):
/// 1 to [`MAX_SWARM_NAME`] characters from A-Z a-z 0-9 _ - . Everything the swarm holds is
/// named under it, so a name that passed here is safe in every service and node name.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SwarmName(String);

impl SwarmName {
    /// `name`, if it is a swarm name.
    pub fn new(name: &str) -> Result<Self, SwarmNameError> {
        let ok = !name.is_empty()
            && name.len() <= MAX_SWARM_NAME
            && name
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'));
        if ok {
            Ok(Self(name.to_owned()))
        } else {
            Err(SwarmNameError(name.to_owned()))
        }
    }

    /// The name.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl std::str::FromStr for SwarmName {
    type Err = SwarmNameError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::new(s)
    }
}

impl std::fmt::Display for SwarmName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl serde::Serialize for SwarmName {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.0)
    }
}

/// The prefix of every service and node of `swarm`.
pub fn root(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/")
}

/// The run announcement (configuration, session), published once with history.
pub fn config(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/config")
}

/// Tick messages, world → agents.
pub fn tick(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/tick")
}

/// How many robots publish their poses on one service: the world reads every publisher of a
/// service by scanning them from the first for each sample, so N robots on one service cost it
/// N²/2 looks a tick (half the world's time at 1,024 robots).
pub const POSE_SHARD: usize = 64;

/// The pose service robot `id` publishes on.
pub fn pose_shard_of(id: RobotId) -> usize {
    id.index() / POSE_SHARD
}

/// How many pose services a swarm of `robots` has.
pub fn pose_shards(robots: usize) -> usize {
    robots.div_ceil(POSE_SHARD).max(1)
}

/// The poses of the robots of shard `shard` (ids `64·shard + 1` to `64·shard + 64`), one
/// publisher per agent.
pub fn pose(swarm: &SwarmName, shard: usize) -> String {
    format!("swarm/{swarm}/pose/{shard}")
}

/// The relay topology's snapshot of all poses, world → bridges.
pub fn snapshot(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/snapshot")
}

/// The relay topology's positions of every robot, world → agents.
pub fn positions(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/positions")
}

/// The robots' states at a checkpoint, agents → world.
pub fn state(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/state")
}

/// The robots' states a resumed run goes on from, world → agents (with history).
pub fn resume(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/resume")
}

/// Admissions of restarted agents, world → agents.
pub fn admit(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/admit")
}

/// Which publisher speaks for each robot, world → the mesh's agents.
pub fn bindings(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/bindings")
}

/// The node of a bridge on the world's host.
pub fn bridge_node(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/bridge")
}

/// The world's status, world → monitors.
pub fn status(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/status")
}

/// The run's events, world → monitors.
pub fn events(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/events")
}

/// Control requests, monitors → world.
pub fn control(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/control")
}

/// Node name of a monitor (several may attach).
pub fn monitor_node(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/monitor")
}

/// Node name of the world.
pub fn world_node(swarm: &SwarmName) -> String {
    format!("swarm/{swarm}/world")
}

/// Node name of agent `id`.
pub fn agent_node(swarm: &SwarmName, id: u32) -> String {
    format!("swarm/{swarm}/agent/{id}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> SwarmName {
        SwarmName::new(s).unwrap()
    }

    #[test]
    fn names_of_two_swarms_never_overlap() {
        assert!(!pose(&name("a"), 0).starts_with(&root(&name("ab"))));
        assert!(agent_node(&name("a"), 1).starts_with(&root(&name("a"))));
    }

    #[test]
    fn robots_are_shared_out_to_pose_services_by_id_in_blocks() {
        let id = |raw| RobotId::new(raw).unwrap();
        assert_eq!(pose_shard_of(id(1)), 0);
        assert_eq!(pose_shard_of(id(64)), 0);
        assert_eq!(pose_shard_of(id(65)), 1);
        assert_eq!(
            (
                pose_shards(1),
                pose_shards(64),
                pose_shards(65),
                pose_shards(1024)
            ),
            (1, 1, 2, 16)
        );
        assert_ne!(pose(&name("a"), 0), pose(&name("a"), 1));
    }

    #[test]
    fn bad_names_are_refused() {
        assert!(SwarmName::new("demo-1.x_y").is_ok());
        for bad in ["", "a/b", "a b", &"x".repeat(65)] {
            assert!(SwarmName::new(bad).is_err(), "{bad}");
        }
    }
}
