//! The trajectory digest of docs/ORIGINAL.md §7: FNV-1a 64 over the little-endian bytes of
//! `(step: u64, id: u32, x: f64, y: f64, theta: f64)` for every robot at every step, in step
//! order then id order. Anyone can recompute it from the CSV export.

use crate::model::id::RobotId;

const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// A running trajectory digest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct TrajectoryDigest(u64);

impl Default for TrajectoryDigest {
    fn default() -> Self {
        Self(OFFSET)
    }
}

/// FNV-1a 64 of `bytes`, continued from `state` (start from [`fnv1a`]'s `None`: the offset basis).
pub fn fnv1a(state: Option<u64>, bytes: &[u8]) -> u64 {
    bytes.iter().fold(state.unwrap_or(OFFSET), |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(PRIME)
    })
}

impl TrajectoryDigest {
    fn bytes(&mut self, bytes: &[u8]) {
        self.0 = fnv1a(Some(self.0), bytes);
    }

    /// Adds one robot at one step.
    pub fn add(&mut self, step: u64, id: RobotId, x: f64, y: f64, theta: f64) {
        self.bytes(&step.to_le_bytes());
        self.bytes(&id.get().to_le_bytes());
        self.bytes(&x.to_le_bytes());
        self.bytes(&y.to_le_bytes());
        self.bytes(&theta.to_le_bytes());
    }

    /// The digest value.
    pub fn value(&self) -> u64 {
        self.0
    }

    /// The digest as 16 lowercase hex digits.
    pub fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_digest_is_the_fnv_offset_basis() {
        assert_eq!(TrajectoryDigest::default().hex(), "cbf29ce484222325");
    }

    #[test]
    fn digest_depends_on_every_field() {
        let mut a = TrajectoryDigest::default();
        a.add(0, RobotId::FIRST, 0.0, 10.0, 0.0);
        let mut b = TrajectoryDigest::default();
        b.add(0, RobotId::FIRST, 0.0, 10.0, -0.0);
        assert_ne!(a, b);
    }
}
