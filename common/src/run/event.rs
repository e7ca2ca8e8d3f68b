//! What happens to robots during a multi-process run: joins, deaths, hangs, evictions,
//! rejoins and quarantines. One enum of kinds; JSON, records and the monitor use its names.

use serde::{Deserialize, Serialize};

use crate::model::id::RobotId;

/// The kind of a robot event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EventKind {
    /// The robot's agent joined at the start of the run.
    Joined,
    /// Its process exited.
    Died,
    /// Its process lives but did not answer a tick in time.
    Hung,
    /// It left the roster (follows `died`, `hung` or `quarantined`).
    Evicted,
    /// A restarted agent took the robot back.
    Rejoined,
    /// It sent data that cannot be true (non-finite or absurd poses).
    Quarantined,
}

impl EventKind {
    /// Every kind.
    pub const ALL: [Self; 6] = [
        Self::Joined,
        Self::Died,
        Self::Hung,
        Self::Evicted,
        Self::Rejoined,
        Self::Quarantined,
    ];

    /// The name in JSON, records and on screen.
    pub fn name(self) -> &'static str {
        match self {
            Self::Joined => "joined",
            Self::Died => "died",
            Self::Hung => "hung",
            Self::Evicted => "evicted",
            Self::Rejoined => "rejoined",
            Self::Quarantined => "quarantined",
        }
    }

    /// The kind named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Something that happened to a robot during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Tick (step) at which it was observed.
    pub tick: u64,
    /// The robot.
    pub id: RobotId,
    /// What happened.
    pub kind: EventKind,
    /// Free text: reason and detection latency.
    pub detail: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_keep_their_names_in_json() {
        for k in EventKind::ALL {
            assert_eq!(serde_json_like(k), format!("\"{}\"", k.name()));
            assert_eq!(EventKind::from_name(k.name()), Some(k));
        }
        assert_eq!(EventKind::from_name("exploded"), None);
    }

    fn serde_json_like(k: EventKind) -> String {
        // TOML has no bare values; a one-key table shows the string the kind becomes.
        let t = toml::to_string(&std::collections::BTreeMap::from([("k", k)])).unwrap();
        t.trim().trim_start_matches("k = ").to_owned()
    }
}
