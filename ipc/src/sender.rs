//! Who sent a pose: iceoryx2 stamps every sample with its publisher's id, and a process cannot
//! send under another publisher's id. The world binds each robot to the publisher that joined
//! it and tells the mesh's agents, so that both take a robot's poses only from that publisher.

use std::collections::VecDeque;

use swarm_common::model::id::{IdVec, RobotId};

use crate::wire::{BindingMsg, PoseMsg};

/// The publisher a sample came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SenderId(u128);

impl SenderId {
    /// The publisher of id `raw` (a sample's header names it; tests name their own).
    pub fn new(raw: u128) -> Self {
        Self(raw)
    }

    /// As it travels in a [`BindingMsg`].
    pub(crate) fn to_wire(self) -> [u64; 2] {
        let b = self.0.to_be_bytes();
        let word = |half: &[u8]| u64::from_be_bytes(half.try_into().unwrap_or([0; 8]));
        [word(&b[..8]), word(&b[8..])]
    }

    /// From a [`BindingMsg`]; `[0, 0]` binds nothing.
    pub(crate) fn from_wire(w: [u64; 2]) -> Option<Self> {
        let raw = (u128::from(w[0]) << 64) | u128::from(w[1]);
        (raw != 0).then_some(Self(raw))
    }
}

/// How many senders' poses an agent keeps per robot while it does not know who speaks for that
/// robot. An admitted robot publishes its resume pose before the world has bound it, so that pose
/// must wait for the binding; a stray process publishing in the robot's name takes one of these
/// places, and the oldest is dropped.
const UNBOUND_KEPT: usize = 4;

/// An agent's side of the binding: which publisher speaks for each peer, and the poses that came
/// from a publisher the agent has not seen bound (yet).
pub(crate) struct PeerBindings {
    session: u64,
    bound: IdVec<Option<SenderId>>,
    unbound: IdVec<VecDeque<(SenderId, PoseMsg)>>,
    /// Poses dropped because no binding named their publisher.
    pub(crate) ignored: u64,
}

impl PeerBindings {
    pub(crate) fn new(session: u64, robots: usize) -> Self {
        Self {
            session,
            bound: IdVec::filled(robots, None),
            unbound: IdVec::from_fn(robots, |_| VecDeque::new()),
            ignored: 0,
        }
    }

    /// Takes the world's bindings; a pose kept from a publisher now bound is handed to `on`.
    pub(crate) fn rebind(&mut self, bindings: &[BindingMsg], mut on: impl FnMut(&PoseMsg)) {
        for (b, id) in bindings.iter().zip(RobotId::all(self.bound.len())) {
            if b.session != self.session {
                continue;
            }
            let sender = SenderId::from_wire(b.publisher);
            if self.bound[id] == sender {
                continue;
            }
            self.bound[id] = sender;
            for (from, p) in std::mem::take(&mut self.unbound[id]) {
                if Some(from) == sender {
                    on(&p);
                } else {
                    self.ignored += 1;
                }
            }
        }
    }

    /// Hands `p` to `on` if its publisher speaks for its robot, keeps it if nobody is bound to
    /// that robot or the binding may be about to change, and counts it otherwise.
    pub(crate) fn offer(&mut self, p: &PoseMsg, from: SenderId, on: impl FnOnce(&PoseMsg)) {
        let Some(id) = RobotId::new(p.id).filter(|&id| self.bound.contains(id)) else {
            self.ignored += 1;
            return;
        };
        if self.bound[id] == Some(from) {
            on(p);
            return;
        }
        let kept = &mut self.unbound[id];
        if let Some(slot) = kept.iter_mut().find(|(s, _)| *s == from) {
            slot.1 = *p;
            return;
        }
        if kept.len() == UNBOUND_KEPT {
            kept.pop_front();
            self.ignored += 1;
        }
        kept.push_back((from, *p));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(id: u32, step: u64) -> PoseMsg {
        PoseMsg {
            session: 5,
            id,
            step,
            ..PoseMsg::default()
        }
    }

    fn binding(raw: u128) -> BindingMsg {
        BindingMsg {
            session: 5,
            publisher: SenderId(raw).to_wire(),
        }
    }

    #[test]
    fn only_the_bound_publisher_speaks_for_a_robot() {
        let mut b = PeerBindings::new(5, 2);
        let mut got = Vec::new();
        b.rebind(&[binding(11), binding(12)], |p| got.push(p.step));
        b.offer(&pose(1, 1), SenderId(11), |p| got.push(p.step));
        b.offer(&pose(1, 2), SenderId(99), |p| got.push(p.step));
        b.offer(&pose(2, 3), SenderId(11), |p| got.push(p.step));
        assert_eq!(got, [1]);
    }

    #[test]
    fn a_pose_sent_before_its_binding_is_used_once_the_binding_arrives() {
        let mut b = PeerBindings::new(5, 2);
        let mut got = Vec::new();
        b.rebind(&[binding(11), binding(12)], |p| got.push(p.step));
        // Robot 2 restarts: its resume pose comes from a new publisher, then the world binds it.
        b.offer(&pose(2, 40), SenderId(77), |p| got.push(p.step));
        b.offer(&pose(2, 40), SenderId(66), |p| got.push(p.step));
        assert!(got.is_empty());
        b.rebind(&[binding(11), binding(66)], |p| got.push(p.step));
        assert_eq!(got, [40]);
        assert_eq!(b.ignored, 1);
    }

    #[test]
    fn a_flood_of_strangers_is_bounded() {
        let mut b = PeerBindings::new(5, 1);
        for s in 1..1000 {
            b.offer(&pose(1, 1), SenderId(s), |_| {
                panic!("a stranger was believed")
            });
        }
        assert_eq!(b.unbound[RobotId::FIRST].len(), UNBOUND_KEPT);
        b.rebind(
            &[BindingMsg {
                session: 4,
                ..binding(3)
            }],
            |_| panic!("another session"),
        );
        b.offer(&pose(9, 1), SenderId(1), |_| panic!("no such robot"));
    }
}
