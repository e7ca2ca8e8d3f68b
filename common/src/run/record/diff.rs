//! Where two records part: the first step, robot and field at which their trajectories differ.
//! A run compared with another by its digest alone says only that they differ; this says where,
//! which is where a search for the cause starts.

use super::{Record, RobotRecord};
use crate::model::id::RobotId;
use crate::model::state::Behaviour;

/// Where two records' trajectories first differ, if they do.
#[derive(Clone, Debug, PartialEq)]
pub enum Parting {
    /// Every step of both is the same, to the bit.
    Identical {
        /// Steps compared.
        steps: usize,
    },
    /// A robot present in both differs at a step.
    Field {
        /// The step.
        step: u64,
        /// The robot (the lowest id that differs).
        id: RobotId,
        /// `x`, `y`, `theta` or `behaviour`.
        field: &'static str,
        /// Its value in the first record.
        a: String,
        /// Its value in the second.
        b: String,
        /// Every robot that differs at that step, in id order.
        robots: Vec<RobotId>,
    },
    /// A robot is at a step in one record and not in the other.
    Presence {
        /// The step.
        step: u64,
        /// The robot.
        id: RobotId,
        /// Whether the first record is the one that has it.
        in_a: bool,
    },
    /// The records recorded different steps: one has a step the other has not, at the same
    /// place, or goes on after the other ends.
    Steps {
        /// The step the first has there (`None`: it has ended).
        a: Option<u64>,
        /// The step the second has there.
        b: Option<u64>,
    },
}

impl std::fmt::Display for Parting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let side = |in_a: bool| if in_a { "A" } else { "B" };
        match self {
            Self::Identical { steps } => write!(f, "identical: {steps} steps, to the bit"),
            Self::Field {
                step,
                id,
                field,
                a,
                b,
                robots,
            } => {
                write!(
                    f,
                    "first difference at step {step}, robot {id}, {field}: {a} in A, {b} in B"
                )?;
                if robots.len() > 1 {
                    let ids: Vec<String> = robots.iter().map(ToString::to_string).collect();
                    write!(f, " (robots differing at that step: {})", ids.join(", "))?;
                }
                Ok(())
            }
            Self::Presence { step, id, in_a } => write!(
                f,
                "first difference at step {step}: robot {id} is in {} only",
                side(*in_a)
            ),
            Self::Steps { a, b } => match (a, b) {
                (Some(a), None) => write!(f, "A goes on after B ends: A has step {a}"),
                (None, Some(b)) => write!(f, "B goes on after A ends: B has step {b}"),
                (Some(a), Some(b)) => write!(f, "the records part at step {a} in A, {b} in B"),
                (None, None) => write!(f, "both records end here"),
            },
        }
    }
}

/// Where the configurations of two records first differ, line by line, if they do: what the
/// search for why two runs part looks at next.
pub fn config_difference(a: &Record, b: &Record) -> Option<String> {
    let (ca, cb) = (a.config_toml().unwrap_or(""), b.config_toml().unwrap_or(""));
    if ca == cb {
        return None;
    }
    let (mut la, mut lb) = (ca.lines(), cb.lines());
    let shown = |l: &str| {
        if l.trim().is_empty() {
            "an empty line".to_owned()
        } else {
            format!("`{l}`")
        }
    };
    for line in 1.. {
        match (la.next(), lb.next()) {
            (Some(x), Some(y)) if x == y => {}
            (Some(x), Some(y)) => {
                return Some(format!(
                    "the configurations differ, first at line {line}: {} in A, {} in B",
                    shown(x),
                    shown(y)
                ));
            }
            (Some(x), None) => {
                return Some(format!(
                    "A's configuration goes on at line {line}: {}",
                    shown(x)
                ));
            }
            (None, Some(y)) => {
                return Some(format!(
                    "B's configuration goes on at line {line}: {}",
                    shown(y)
                ));
            }
            (None, None) => break,
        }
    }
    Some("the configurations differ".to_owned())
}

/// The first field of two records of one robot at one step that differs, with both values.
fn field_apart(a: &RobotRecord, b: &RobotRecord) -> Option<(&'static str, String, String)> {
    // Compared by their bits, as the digest does: -0.0 and 0.0 differ, and a NaN is itself.
    for (name, x, y) in [
        ("x", a.x, b.x),
        ("y", a.y, b.y),
        ("theta", a.theta, b.theta),
    ] {
        if x.to_bits() != y.to_bits() {
            return Some((name, format!("{x:?}"), format!("{y:?}")));
        }
    }
    (a.behaviour != b.behaviour).then(|| {
        let name = |i: u8| Behaviour::from_index(i).map_or(format!("#{i}"), |b| b.name().into());
        ("behaviour", name(a.behaviour), name(b.behaviour))
    })
}

/// Where `a` and `b` first part.
pub fn first_parting(a: &Record, b: &Record) -> Parting {
    let (mut sa, mut sb) = (a.steps(), b.steps());
    let mut steps = 0;
    loop {
        let (step, ra, rb) = match (sa.next(), sb.next()) {
            (None, None) => return Parting::Identical { steps },
            (Some((x, _)), None) => {
                return Parting::Steps {
                    a: Some(x),
                    b: None,
                };
            }
            (None, Some((y, _))) => {
                return Parting::Steps {
                    a: None,
                    b: Some(y),
                };
            }
            (Some((x, _)), Some((y, _))) if x != y => {
                return Parting::Steps {
                    a: Some(x),
                    b: Some(y),
                };
            }
            (Some((x, ra)), Some((_, rb))) => (x, ra, rb),
        };
        steps += 1;
        // Walked side by side in id order (sorted here: the reader does not insist on it).
        let sorted = |rs: &[RobotRecord]| {
            let mut v = rs.to_vec();
            v.sort_by_key(|r| r.id);
            v
        };
        let (ra, rb) = (sorted(ra), sorted(rb));
        let (mut i, mut j) = (0, 0);
        let mut first: Option<Parting> = None;
        let mut robots = Vec::new();
        loop {
            let only = |id: RobotId, in_a: bool| Parting::Presence { step, id, in_a };
            match (ra.get(i).map(|r| r.id), rb.get(j).map(|r| r.id)) {
                (None, None) => break,
                (Some(x), Some(y)) if x == y => {
                    if let Some((field, va, vb)) = field_apart(&ra[i], &rb[j]) {
                        robots.push(x);
                        first.get_or_insert(Parting::Field {
                            step,
                            id: x,
                            field,
                            a: va,
                            b: vb,
                            robots: Vec::new(),
                        });
                    }
                    i += 1;
                    j += 1;
                }
                // A robot in one record only: the step's first difference unless a field came
                // before it.
                (a, b) if first.is_none() => {
                    return match (a, b) {
                        (Some(x), Some(y)) => only(x.min(y), x < y),
                        (Some(x), None) => only(x, true),
                        (_, y) => only(y.unwrap_or(RobotId::FIRST), false),
                    };
                }
                _ => break,
            }
        }
        if let Some(mut p) = first {
            if let Parting::Field { robots: r, .. } = &mut p {
                *r = robots;
            }
            return p;
        }
    }
}
