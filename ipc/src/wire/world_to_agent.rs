//! World → agent: the run announcement and the tick.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Serialize};

use swarm_common::model::id::RobotId;

use super::MAX_WIRE_ROBOTS;
use super::PoseMsg;
use super::agent_to_world::flags;
use swarm_common::run::config::Config;

/// What an agent needs of one peer's pose, as the relay's positions carry it: a whole
/// [`PoseMsg`] is 144 bytes, and each of N agents reads N of them each tick (at 256 robots that
/// was a sixth of an agent's time).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
pub struct PeerPos {
    /// The world's session of the pose.
    pub session: u64,
    /// The step of `x, y, theta`.
    pub step: u64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians (a law of a user's may read its peers' headings).
    pub theta: f64,
    /// Robot id.
    pub id: u32,
    /// 1 if a peer may step on it: not flagged as a peer fault and every number finite.
    pub usable: u8,
    /// Padding, zero.
    pub reserved: [u8; 3],
}

impl From<&PoseMsg> for PeerPos {
    fn from(p: &PoseMsg) -> Self {
        Self {
            session: p.session,
            step: p.step,
            x: p.x,
            y: p.y,
            theta: p.theta,
            id: p.id,
            usable: u8::from(p.flags & flags::PEER_FAULT == 0 && p.is_finite()),
            reserved: [0; 3],
        }
    }
}

/// How agents read their peers' poses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Topology {
    /// Every agent reads every peer's publisher directly (`O(N²)` connections).
    Mesh,
    /// The world republishes every position with each tick, in one sample.
    Relay,
}

impl Topology {
    /// Name used on the CLI and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mesh => "mesh",
            Self::Relay => "relay",
        }
    }
}

/// What the world announces once per run (published with history, so late agents read it).
/// Not on the hot path, but read by every agent as it starts: it travels as JSON in a byte slice
/// (self-describing, as the configuration's optional keys need, and strict: no unknown key). As
/// TOML it was a fifth of every agent's start-up CPU at 1,024 robots: each agent parses every
/// robot's entry, O(N²) for a swarm that starts at once.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Announcement {
    /// Identifies this run of the world; samples of another session are ignored.
    pub session: u64,
    /// Process id of the world, for messages and liveness.
    pub world_pid: u32,
    /// Peer topology.
    pub topology: Topology,
    /// Whether the run stops after `config.steps` (false: runs until stopped).
    pub bounded: bool,
    /// A replay of a record, not a live swarm: no agent takes part.
    #[serde(default)]
    pub replay: bool,
    /// The run's configuration.
    pub config: Config,
    /// Where a resumed run goes on from; the robots' states are on the resume service.
    #[serde(default)]
    pub resume: Option<ResumeFrom>,
    /// Ticks between the run's checkpoints (0: none). Only a run with checkpoints can be
    /// resumed, so only its agents wait for a world to resume it when theirs dies.
    #[serde(default)]
    pub checkpoint_every: u64,
}

/// The checkpoint a resumed run goes on from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResumeFrom {
    /// The session of the world that took the checkpoint: an agent whose world died waits for
    /// a world that resumes its own run, not another's.
    pub session: u64,
    /// The step the checkpoint was taken at, where the resumed run starts.
    pub step: u64,
}

impl Announcement {
    /// Encodes as JSON.
    pub fn to_bytes(&self) -> Vec<u8> {
        serde_json::to_vec(self).expect("an Announcement always serializes")
    }

    /// Decodes and checks, with a one-line reason on failure: an announcement is believed only
    /// if its configuration keeps every rule (no NaN gain, no million robots) and it names a
    /// world process.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        // A swarm of processes is small enough to say in 4 MiB (4,096 robots take about 400 KiB).
        if bytes.len() > 4 << 20 {
            return Err(format!(
                "{} bytes is too long for an announcement",
                bytes.len()
            ));
        }
        let a: Self = serde_json::from_slice(bytes).map_err(|e| e.to_string())?;
        a.config.validate().map_err(|e| e.to_string())?;
        a.config.check_processes().map_err(|e| e.to_string())?;
        if a.world_pid == 0 {
            return Err("world_pid = 0 names no process".into());
        }
        Ok(a)
    }
}

/// Words in the roster bit set.
pub const ROSTER_WORDS: usize = MAX_WIRE_ROBOTS.div_ceil(64);

/// The set of robot ids taking part in a tick.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, ZeroCopySend, bincode::Encode, bincode::Decode)]
pub struct Roster {
    bits: [u64; ROSTER_WORDS],
}

impl Default for Roster {
    fn default() -> Self {
        Self {
            bits: [0; ROSTER_WORDS],
        }
    }
}

impl Roster {
    /// Robots `1..=count`.
    pub fn full(count: usize) -> Self {
        let mut r = Self::default();
        for id in RobotId::all(count.min(MAX_WIRE_ROBOTS)) {
            r.insert(id);
        }
        r
    }

    /// Adds `id` (ids beyond the bit set are ignored).
    pub fn insert(&mut self, id: RobotId) {
        if let Some((w, b)) = Self::slot(id) {
            self.bits[w] |= 1 << b;
        }
    }

    /// Removes `id`.
    pub fn remove(&mut self, id: RobotId) {
        if let Some((w, b)) = Self::slot(id) {
            self.bits[w] &= !(1 << b);
        }
    }

    /// Whether `id` takes part.
    pub fn contains(&self, id: RobotId) -> bool {
        Self::slot(id).is_some_and(|(w, b)| self.bits[w] & (1 << b) != 0)
    }

    /// Whether the robot numbered `raw` (as it came off the wire) takes part; 0 never does.
    pub fn contains_raw(&self, raw: u32) -> bool {
        RobotId::new(raw).is_some_and(|id| self.contains(id))
    }

    /// Number of robots in the roster.
    pub fn len(&self) -> usize {
        self.bits.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Whether nobody takes part.
    pub fn is_empty(&self) -> bool {
        self.bits.iter().all(|&w| w == 0)
    }

    /// Ids in ascending order. Walks set bits only: agents call this every tick.
    pub fn ids(&self) -> impl Iterator<Item = RobotId> + '_ {
        self.bits
            .iter()
            .enumerate()
            .filter(|(_, w)| **w != 0)
            .flat_map(|(w, &word)| {
                let mut rest = word;
                std::iter::from_fn(move || {
                    (rest != 0).then(|| {
                        let b = rest.trailing_zeros() as usize;
                        rest &= rest - 1;
                        RobotId::from_index(w * 64 + b)
                    })
                })
            })
    }

    /// Calls `f` with the index (id − 1) of every member in ascending order, until it returns
    /// false; whether it went through. A plain loop over the words, for the hot paths that look
    /// at every member each tick (the iterator's adapters were a tenth of an agent's time at
    /// 1,024 robots).
    pub fn each_index(&self, mut f: impl FnMut(usize) -> bool) -> bool {
        for (w, &word) in self.bits.iter().enumerate() {
            let mut rest = word;
            while rest != 0 {
                let b = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if !f(w * 64 + b) {
                    return false;
                }
            }
        }
        true
    }

    fn slot(id: RobotId) -> Option<(usize, u32)> {
        let i = id.index();
        (i < MAX_WIRE_ROBOTS).then_some((i / 64, (i % 64).try_into().ok()?))
    }
}

wire_codes! {
    /// What a tick tells the agents.
    pub enum Command("tick command") {
        /// Step from `tick` to `tick + 1`.
        Step = 0,
        /// The run is over: exit.
        Stop = 1,
        /// Send the robot's state at `tick` (a checkpoint of it) to the world, then step.
        Save = 2,
    }
}

/// World → agents, once per tick (and once to stop).
#[repr(C)]
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Default, ZeroCopySend, bincode::Encode, bincode::Decode,
)]
pub struct TickMsg {
    /// The world's session.
    pub session: u64,
    /// The step the robots are at; they move to `tick + 1`.
    pub tick: u64,
    /// A [`Command`] code.
    pub command: u32,
    /// Number of robots of the run.
    pub robots: u32,
    /// Who takes part.
    pub roster: Roster,
}

impl TickMsg {
    /// What this tick says, unless the code is unknown.
    pub fn order(&self) -> Result<Command, super::UnknownCode> {
        Command::try_from(self.command)
    }

    /// Whether this tick ends the run.
    pub fn is_stop(&self) -> bool {
        self.order() == Ok(Command::Stop)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_common::run::preset;

    #[test]
    fn roster_ids_round_trip() {
        let id = |raw| RobotId::new(raw).unwrap();
        let mut r = Roster::full(70);
        r.remove(id(3));
        r.remove(id(65));
        assert_eq!(r.len(), 68);
        assert!(!r.contains(id(3)) && r.contains(id(64)) && !r.contains(id(65)));
        assert!(r.contains(id(70)) && !r.contains(id(71)));
        assert!(!r.contains_raw(0) && r.contains_raw(70));
        let ids: Vec<RobotId> = r.ids().collect();
        assert_eq!(ids.len(), 68);
        assert!(ids.windows(2).all(|w| w[0] < w[1]));
        r.insert(id(u32::MAX));
        assert_eq!(r.len(), 68);
    }

    #[test]
    fn announcement_round_trips_exactly() {
        let mut cfg = preset::by_name("flock-2c").unwrap();
        cfg.set_robot_count(9).unwrap();
        let a = Announcement {
            session: 7,
            world_pid: 1,
            topology: Topology::Mesh,
            bounded: true,
            replay: false,
            config: cfg,
            resume: None,
            checkpoint_every: 0,
        };
        assert_eq!(Announcement::from_bytes(&a.to_bytes()).unwrap(), a);
    }

    #[test]
    fn issue_20_every_bit_of_every_start_pose_survives_the_announcement() {
        // Agents step from what they read here: a start pose one ULP off is another trajectory.
        let mut cfg = preset::by_name("flock-2c").unwrap();
        cfg.set_robot_count(400).unwrap();
        let mut x = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            // Full mantissas over many binades, within the bounds a start pose keeps.
            let mantissa = f64::from_bits(0x3ff0_0000_0000_0000 | (x >> 12)) - 1.0;
            mantissa * f64::from(u32::try_from(x % 997).unwrap() + 1)
        };
        for r in &mut cfg.robots {
            (r.x, r.y, r.theta) = (next(), -next(), next() / 1e3);
        }
        let a = Announcement {
            session: u64::MAX,
            world_pid: 1,
            topology: Topology::Relay,
            bounded: false,
            replay: false,
            config: cfg,
            resume: None,
            checkpoint_every: 0,
        };
        let back = Announcement::from_bytes(&a.to_bytes()).unwrap();
        for (r, b) in a.config.robots.iter().zip(&back.config.robots) {
            assert_eq!(
                [r.x, r.y, r.theta].map(f64::to_bits),
                [b.x, b.y, b.theta].map(f64::to_bits)
            );
        }
        assert_eq!(back, a);
    }
}

/// World → the mesh's agents: which publisher speaks for a robot (one per robot, in id order;
/// published at the join and after every admission, with history, by the world alone).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ZeroCopySend)]
pub struct BindingMsg {
    /// The world's session.
    pub session: u64,
    /// The publisher's id as iceoryx2 stamps it on samples, high word first; zero: unbound.
    pub publisher: [u64; 2],
}

/// World → a restarted agent: it is admitted at `tick` and resumes from `resume`, the last pose
/// the world recorded for it (with its BSRT counters).
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, bincode::Encode, bincode::Decode,
)]
pub struct AdmitMsg {
    /// The world's session.
    pub session: u64,
    /// The tick the robot takes part in first.
    pub tick: u64,
    /// The robot.
    pub id: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// Where it resumes.
    pub resume: crate::wire::PoseMsg,
}

#[cfg(test)]
mod announcement_checks {
    use super::*;
    use swarm_common::run::preset;

    fn with(edit: impl FnOnce(&mut Announcement)) -> Result<Announcement, String> {
        let mut a = Announcement {
            session: 7,
            world_pid: 42,
            topology: Topology::Relay,
            bounded: true,
            replay: false,
            config: preset::by_name("flock-2d").unwrap(),
            resume: None,
            checkpoint_every: 0,
        };
        edit(&mut a);
        Announcement::from_bytes(&a.to_bytes())
    }

    #[test]
    fn issue_11_an_announcement_that_cannot_be_a_run_is_refused() {
        assert!(with(|_| {}).is_ok());
        assert!(with(|a| a.config.gains.k1 = f64::NAN).is_err());
        assert!(with(|a| a.config.gains.r_rep = 30.0).is_err());
        assert!(with(|a| a.world_pid = 0).is_err());
        assert!(Announcement::from_bytes(&vec![b'#'; 8 << 20]).is_err());
        assert!(with(|a| a.config.set_robot_count(4097).unwrap()).is_err());
    }
}
