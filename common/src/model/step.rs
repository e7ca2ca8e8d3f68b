//! The per-robot step: the one function both backends call, so an agent process and the
//! in-process simulator move a robot identically, to the last bit.

use crate::model::controller::Velocity;
use crate::model::drive::drive;
use crate::model::id::RobotId;
use crate::model::kinematics::{step_heading_first, step_heading_last};
use crate::model::law::{ControlLaw, Situation};
use crate::model::mode::Model;
use crate::model::params::ModelParams;
use crate::model::potential::{self, Peers, Separation};
use crate::model::rng::Mt19937;
use crate::model::state::{Command, RobotState};
use crate::model::{apf, pair};

/// What one step produced for one robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The robot at step `k + 1`.
    pub next: RobotState,
    /// Nearest and farthest peer at step `k` (before moving); `None` without peers.
    pub separation: Option<Separation>,
    /// Whether the command was sampled at this step (else it was held).
    pub sampled: bool,
}

/// Advances one robot from step `k` to `k + 1`.
///
/// `law` steers a flock (it is `p.law`'s unless the robot runs a law of its own). `peers` are
/// the other robots at step `k`, in ascending id order (the order the original sums them in,
/// which matters for the last bit), with their distances. `rng` is the robot's stream, or the
/// shared stream in `dissertation` mode; the built-in laws draw from it only in free action.
pub fn step_robot(
    p: &ModelParams,
    law: &dyn ControlLaw,
    id: RobotId,
    k: u64,
    me: &RobotState,
    peers: Peers<'_>,
    rng: &mut Mt19937,
) -> StepOutcome {
    // Sample on step counts, never on float time: MATLAB's mod(t, Ts) snaps to 0 where C's
    // fmod would hold on almost every step (docs/ORIGINAL.md §2).
    let sampled = k.is_multiple_of(p.hold_steps);
    let pose = me.pose;
    // A flock robot steers and classifies by its behaviour's constants where they are
    // scheduled: those of the behaviour it decided last.
    let scheduled;
    let p = match &p.schedule {
        Some(s) if p.model == Model::Flock => {
            scheduled = p.scheduled(s, me.command.behaviour);
            &scheduled
        }
        _ => p,
    };
    let (command, separation) = match p.model {
        Model::Flock => {
            let s = potential::subswarms_of(p, pose, peers);
            let c = if sampled {
                let at = Situation {
                    id,
                    params: p,
                    step: k,
                    me,
                    peers: &peers,
                    subswarms: &s,
                };
                law.decide(&at, rng).command(&at)
            } else {
                me.command
            };
            (c, s.separation)
        }
        Model::Pair => {
            let peer = peers.first();
            let separation = peer.map(|q| pair::separation(pose, q));
            let c = match peer {
                Some(q) if sampled => pair::decide(p, pose, q, rng),
                Some(_) => me.command,
                // A pair robot whose peer is gone has nothing to converge to: it stops.
                None => Command {
                    v: 0.0,
                    omega: 0.0,
                    ..Command::PLACEHOLDER
                },
            };
            (c, separation)
        }
        Model::ApfAttract | Model::ApfRepulse => {
            let c = if sampled {
                apf::decide(p, pose)
            } else {
                me.command
            };
            (c, None)
        }
    };
    // The robot drives what its body can: the command itself, and the behaviour, stay as
    // decided.
    let u = drive(
        p,
        Velocity {
            v: command.v,
            omega: command.omega,
        },
        me.driven,
    );
    let next_pose = match p.model {
        Model::Flock => step_heading_first(pose, u, p.dt_s),
        _ => step_heading_last(pose, u, p.dt_s),
    };
    StepOutcome {
        next: RobotState {
            pose: next_pose,
            command,
            driven: u,
        },
        separation,
        sampled,
    }
}

/// Why a law gave its robot no step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LawFailure {
    /// It panicked, saying this.
    Panicked(String),
    /// It commanded a speed or a turn rate that is not finite.
    NotFinite,
}

impl std::fmt::Display for LawFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Panicked(why) => write!(f, "panicked ({why})"),
            Self::NotFinite => f.write_str("gave a command that is not finite"),
        }
    }
}

/// [`step_robot`] with a law that may fail (a user's): a panic or a command that is not
/// finite is the robot's failure, not its caller's. Both backends take that robot out of the
/// swarm and go on without it.
pub fn step_checked(
    p: &ModelParams,
    law: &dyn ControlLaw,
    id: RobotId,
    k: u64,
    me: &RobotState,
    peers: Peers<'_>,
    rng: &mut Mt19937,
) -> Result<StepOutcome, LawFailure> {
    let stepped = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        step_robot(p, law, id, k, me, peers, rng)
    }));
    match stepped {
        Ok(out) if out.next.command.v.is_finite() && out.next.command.omega.is_finite() => Ok(out),
        Ok(_) => Err(LawFailure::NotFinite),
        Err(panic) => Err(LawFailure::Panicked(
            crate::usage::panic_text(panic.as_ref()).to_owned(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::geometry::Position;
    use crate::model::state::{Behaviour, Pose};
    use crate::run::preset;
    use proptest::prelude::*;

    /// Robot 2 at `at`, heading 0.
    fn one(at: &[Position; 1]) -> crate::model::neighbours::Seen<'_> {
        crate::model::neighbours::Seen::new(&[crate::model::id::RobotId::FIRST], at, &[0.0])
    }

    proptest! {
        #[test]
        fn a_finite_pose_steps_to_a_finite_pose(
            x in -1e3f64..1e3, y in -1e3f64..1e3, th in -50.0f64..50.0,
            px in -1e3f64..1e3, py in -1e3f64..1e3, seed in 0u64..1000,
            name in prop::sample::select(vec!["flock-2a", "flock-2d", "pair-1c", "apf-attract", "apf-repulse"]),
        ) {
            let p = ModelParams::from(&preset::by_name(name).unwrap());
            let me = RobotState::at(Pose { x, y, theta: th });
            let mut rng = Mt19937::per_robot(seed, crate::model::id::RobotId::FIRST);
            let peer = [Position::new(px, py)];
            let mut scratch = Vec::new();
            let peers = Peers::measure(me.pose.position(), one(&peer), &mut scratch);
            let out = step_robot(&p, p.law.get(), RobotId::FIRST, 0, &me, peers, &mut rng);
            prop_assert!(out.next.pose.is_finite(), "{:?}", out.next);
        }
    }

    #[test]
    fn a_scheduled_radius_holds_a_robot_in_its_behaviour_across_the_band() {
        // Hysteresis: in repulsion r_rep is 16, elsewhere 15; a peer 15.5 m away repels a robot
        // already in repulsion, and leaves one in free action free.
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.schedule.repulsion = Some(crate::model::gains::Scheduled {
            r_rep: Some(16.0),
            ..crate::model::gains::Scheduled::default()
        });
        let p = ModelParams::from(&cfg);
        let peer = [Position::new(15.5, 0.0)];
        let mut scratch = Vec::new();
        let decided = |was: Behaviour, scratch: &mut Vec<f64>| {
            let mut me = RobotState::at(Pose::default());
            me.command.behaviour = was;
            let mut rng = Mt19937::per_robot(1, RobotId::FIRST);
            let peers = Peers::measure(me.pose.position(), one(&peer), scratch);
            step_robot(&p, p.law.get(), RobotId::FIRST, 0, &me, peers, &mut rng)
                .next
                .command
                .behaviour
        };
        assert_eq!(
            decided(Behaviour::Repulsion, &mut scratch),
            Behaviour::Repulsion
        );
        assert_eq!(decided(Behaviour::Free, &mut scratch), Behaviour::Free);
    }

    #[test]
    fn held_steps_reuse_the_previous_command() {
        let mut cfg = preset::by_name("flock-2d").unwrap();
        cfg.sampling_period_s = 0.05;
        let p = ModelParams::from(&cfg);
        assert_eq!(p.hold_steps, 5);
        let mut rng = Mt19937::per_robot(1, crate::model::id::RobotId::FIRST);
        let me = RobotState::at(Pose {
            x: 0.0,
            y: 10.0,
            theta: 0.0,
        });
        let mut scratch = Vec::new();
        let peer = [Position::new(10.0, 0.0)];
        let peers = Peers::measure(me.pose.position(), one(&peer), &mut scratch);
        let first = step_robot(&p, p.law.get(), RobotId::FIRST, 0, &me, peers, &mut rng);
        assert!(first.sampled);
        let peer = [Position::new(-50.0, 0.0)];
        let peers = Peers::measure(first.next.pose.position(), one(&peer), &mut scratch);
        let second = step_robot(
            &p,
            p.law.get(),
            RobotId::FIRST,
            1,
            &first.next,
            peers,
            &mut rng,
        );
        assert!(!second.sampled);
        assert_eq!(second.next.command, first.next.command);
        assert_eq!(first.next.command.behaviour, Behaviour::Repulsion);
    }
}
