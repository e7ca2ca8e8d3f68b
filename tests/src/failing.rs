//! A law of a user's that fails: Lee's law, except that one robot's law panics, or commands a
//! turn rate that is not finite, when it decides one step. The `rogue_agent` fixture runs it
//! in a process, and the tests run it in-process to compare the two.

use swarm_agent::{ControlLaw, Decision, Situation};
use swarm_common::model::id::RobotId;
use swarm_common::model::rng::Mt19937;
use swarm_common::model::state::Command;

/// Lee's law, until robot `who` decides the pose for step `at`, which its law fails to give.
#[derive(Clone, Copy, Debug)]
pub struct Failing {
    /// The robot whose law fails.
    pub who: RobotId,
    /// The step whose pose it fails to decide.
    pub at: u64,
    /// Whether it panics (else it commands an infinite turn rate).
    pub panics: bool,
}

impl ControlLaw for Failing {
    fn name(&self) -> &'static str {
        "failing"
    }

    fn decide(&self, s: &Situation<'_>, rng: &mut Mt19937) -> Decision {
        if s.id == self.who && s.step + 1 == self.at {
            assert!(!self.panics, "the law gave up at step {}", s.step);
            return Decision::Command(Command {
                omega: f64::INFINITY,
                ..Command::PLACEHOLDER
            });
        }
        swarm_common::model::law::Lee.decide(s, rng)
    }
}
