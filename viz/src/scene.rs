//! The swarm in Foxglove's message types: one frame of robots as a `foxglove.SceneUpdate`
//! (an arrow per robot, coloured by behaviour, its id as a label, a trail, and the selected
//! robot's `r_rep`/`r_att` circles), as `foxglove.FrameTransforms` (`world` → `robot_<id>`) and
//! as `foxglove.PosesInFrame`. Pure functions of a frame: the live server and the MCAP export
//! draw the same scene.

use std::collections::VecDeque;

use foxglove::messages::{
    ArrowPrimitive, Color, FrameTransform, FrameTransforms, KeyValuePair, LinePrimitive, Point3,
    Pose, PosesInFrame, Quaternion, SceneEntity, SceneEntityDeletion, SceneUpdate, TextPrimitive,
    Timestamp, Vector3, line_primitive, scene_entity_deletion,
};
use swarm_common::model::id::RobotId;
use swarm_common::model::state::Behaviour;
use swarm_common::run::palette;

/// The frame every robot is drawn in.
pub const WORLD_FRAME: &str = "world";

/// One robot of a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Robot {
    /// Its id.
    pub id: RobotId,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians.
    pub theta: f64,
    /// The behaviour of the command that brought it here.
    pub behaviour: Behaviour,
}

/// How a scene is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// `(r_rep, r_att)`, or `r_d ∓ ε` for the pair model, metres.
    pub bands: (f64, f64),
    /// The robot whose circles are drawn, if any.
    pub selected: Option<RobotId>,
    /// Arrow length, metres (about a fifth of `r_rep`, so that arrows of robots at `r_rep` do
    /// not overlap).
    pub arrow_m: f64,
}

impl Style {
    /// The style of a run with these bands.
    pub fn new(bands: (f64, f64), selected: Option<RobotId>) -> Self {
        let arrow_m = if bands.0 > 0.0 { bands.0 / 5.0 } else { 1.0 };
        Self {
            bands,
            selected,
            arrow_m,
        }
    }
}

/// The last positions of each robot, for trails.
#[derive(Clone, Debug, Default)]
pub struct Trails {
    len: usize,
    /// By robot index.
    points: Vec<VecDeque<(f64, f64)>>,
}

impl Trails {
    /// Trails of `len` points each (0: none).
    pub fn new(len: usize) -> Self {
        Self {
            len,
            points: Vec::new(),
        }
    }

    /// Adds a frame's positions.
    pub fn push(&mut self, robots: &[Robot]) {
        if self.len == 0 {
            return;
        }
        for r in robots {
            if self.points.len() <= r.id.index() {
                self.points.resize(r.id.index() + 1, VecDeque::new());
            }
            let trail = &mut self.points[r.id.index()];
            if trail.back() != Some(&(r.x, r.y)) {
                trail.push_back((r.x, r.y));
                if trail.len() > self.len {
                    trail.pop_front();
                }
            }
        }
    }

    /// Forgets every trail (a new run).
    pub fn clear(&mut self) {
        self.points.clear();
    }

    fn of(&self, id: RobotId) -> Option<&VecDeque<(f64, f64)>> {
        self.points.get(id.index())
    }
}

/// Simulated time `step · dt` as a Foxglove timestamp (saturating: a run of 136 years).
pub fn timestamp(step: u64, dt_s: f64) -> Timestamp {
    stamp(nanos(step, dt_s))
}

/// `ns` nanoseconds of simulated time as a Foxglove timestamp.
pub fn stamp(ns: u64) -> Timestamp {
    let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
    #[allow(clippy::cast_possible_truncation)]
    let nsec = (ns % 1_000_000_000) as u32;
    Timestamp::new(sec, nsec)
}

/// Simulated time `step · dt` in nanoseconds (rounded as the record's export rounds it).
pub fn nanos(step: u64, dt_s: f64) -> u64 {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let ns = (step as f64 * dt_s * 1e9).round() as u64;
    ns
}

fn color((r, g, b): (u8, u8, u8), a: f64) -> Color {
    Color {
        r: f64::from(r) / 255.0,
        g: f64::from(g) / 255.0,
        b: f64::from(b) / 255.0,
        a,
    }
}

/// A planar pose: heading `theta` about z.
fn pose(x: f64, y: f64, theta: f64) -> Pose {
    let half = theta / 2.0;
    Pose {
        position: Some(Vector3 { x, y, z: 0.0 }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: half.sin(),
            w: half.cos(),
        }),
    }
}

/// The frame id of robot `id`.
pub fn robot_frame(id: RobotId) -> String {
    format!("robot_{id}")
}

/// A circle of radius `r` around `(x, y)` as a closed line.
fn circle(x: f64, y: f64, r: f64, thickness: f64, a: f64) -> LinePrimitive {
    const SIDES: u32 = 72;
    LinePrimitive {
        r#type: line_primitive::Type::LineLoop as i32,
        pose: Some(pose(0.0, 0.0, 0.0)),
        thickness,
        scale_invariant: true,
        points: (0..SIDES)
            .map(|k| {
                let a = 2.0 * std::f64::consts::PI * f64::from(k) / f64::from(SIDES);
                Point3 {
                    x: x + r * a.cos(),
                    y: y + r * a.sin(),
                    z: 0.0,
                }
            })
            .collect(),
        color: Some(color(palette::REFERENCE, a)),
        ..LinePrimitive::default()
    }
}

/// The scene of one frame. Every update first deletes what the last one drew, so a robot that
/// left the roster leaves the scene.
pub fn scene(t: Timestamp, robots: &[Robot], trails: &Trails, style: &Style) -> SceneUpdate {
    let entities = robots
        .iter()
        .map(|r| {
            let colour = color(palette::behaviour(r.behaviour), 1.0);
            let mut lines = Vec::new();
            if let Some(trail) = trails.of(r.id).filter(|t| t.len() > 1) {
                lines.push(LinePrimitive {
                    r#type: line_primitive::Type::LineStrip as i32,
                    pose: Some(pose(0.0, 0.0, 0.0)),
                    thickness: 1.5,
                    scale_invariant: true,
                    points: trail
                        .iter()
                        .map(|&(x, y)| Point3 { x, y, z: 0.0 })
                        .collect(),
                    color: Some(color(palette::robot(r.id), 0.7)),
                    ..LinePrimitive::default()
                });
            }
            if style.selected == Some(r.id) {
                // r_rep thin and faint, r_att thicker: Foxglove draws no dashes.
                lines.push(circle(r.x, r.y, style.bands.0, 1.0, 0.6));
                lines.push(circle(r.x, r.y, style.bands.1, 2.5, 0.9));
            }
            SceneEntity {
                timestamp: Some(t),
                frame_id: WORLD_FRAME.to_owned(),
                id: robot_frame(r.id),
                frame_locked: false,
                metadata: vec![
                    KeyValuePair {
                        key: "robot".to_owned(),
                        value: r.id.to_string(),
                    },
                    KeyValuePair {
                        key: "behaviour".to_owned(),
                        value: r.behaviour.name().to_owned(),
                    },
                ],
                arrows: vec![ArrowPrimitive {
                    pose: Some(pose(r.x, r.y, r.theta)),
                    shaft_length: style.arrow_m * 0.7,
                    shaft_diameter: style.arrow_m * 0.15,
                    head_length: style.arrow_m * 0.3,
                    head_diameter: style.arrow_m * 0.35,
                    color: Some(colour),
                }],
                texts: vec![TextPrimitive {
                    pose: Some(pose(r.x, r.y + style.arrow_m * 0.6, 0.0)),
                    billboard: true,
                    font_size: 14.0,
                    scale_invariant: true,
                    color: Some(color(palette::robot(r.id), 1.0)),
                    text: r.id.to_string(),
                }],
                lines,
                ..SceneEntity::default()
            }
        })
        .collect();
    SceneUpdate {
        deletions: vec![SceneEntityDeletion {
            timestamp: Some(t),
            r#type: scene_entity_deletion::Type::All as i32,
            id: String::new(),
        }],
        entities,
    }
}

/// `world` → `robot_<id>` for every robot.
pub fn transforms(t: Timestamp, robots: &[Robot]) -> FrameTransforms {
    FrameTransforms {
        transforms: robots
            .iter()
            .map(|r| {
                let p = pose(r.x, r.y, r.theta);
                FrameTransform {
                    timestamp: Some(t),
                    parent_frame_id: WORLD_FRAME.to_owned(),
                    child_frame_id: robot_frame(r.id),
                    translation: p.position,
                    rotation: p.orientation,
                }
            })
            .collect(),
    }
}

/// Every robot's pose in `world`, in id order.
pub fn poses(t: Timestamp, robots: &[Robot]) -> PosesInFrame {
    PosesInFrame {
        timestamp: Some(t),
        frame_id: WORLD_FRAME.to_owned(),
        poses: robots.iter().map(|r| pose(r.x, r.y, r.theta)).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(id: u32, x: f64, theta: f64, behaviour: Behaviour) -> Robot {
        Robot {
            id: RobotId::new(id).unwrap(),
            x,
            y: -x,
            theta,
            behaviour,
        }
    }

    #[test]
    fn a_robot_is_an_arrow_at_its_pose_in_its_behaviours_colour() {
        let robots = [
            robot(1, 3.0, std::f64::consts::FRAC_PI_2, Behaviour::Repulsion),
            robot(2, -1.0, 0.0, Behaviour::Free),
        ];
        let style = Style::new((15.0, 25.0), Some(robots[1].id));
        let mut trails = Trails::new(4);
        trails.push(&robots);
        let moved: Vec<Robot> = robots
            .iter()
            .map(|r| Robot { x: r.x + 1.0, ..*r })
            .collect();
        trails.push(&moved);
        let s = scene(timestamp(150, 0.01), &moved, &trails, &style);
        assert_eq!(s.entities.len(), 2);
        let a = &s.entities[0];
        assert_eq!(a.id, "robot_1");
        let arrow = a.arrows[0].pose.unwrap();
        assert_eq!(arrow.position.unwrap().x, 4.0);
        assert_eq!(arrow.position.unwrap().y, -3.0);
        // Heading π/2: a quarter turn about z.
        let q = arrow.orientation.unwrap();
        assert!((q.z - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert_eq!(a.arrows[0].color.unwrap().r, 213.0 / 255.0);
        assert_eq!(a.texts[0].text, "1");
        // A trail only, and the selected robot's trail and two circles.
        assert_eq!(a.lines.len(), 1);
        assert_eq!(s.entities[1].lines.len(), 3);
        let r_att = &s.entities[1].lines[2];
        let p = r_att.points[0];
        assert!(((p.x - 0.0).hypot(p.y - 1.0) - 25.0).abs() < 1e-9);
        assert_eq!(s.deletions.len(), 1);
        let t = timestamp(150, 0.01);
        assert_eq!((t.sec(), t.nsec()), (1, 500_000_000));
    }

    #[test]
    fn transforms_and_poses_follow_the_robots() {
        let robots = [robot(3, 2.0, 1.0, Behaviour::Attraction)];
        let tf = transforms(timestamp(1, 0.01), &robots);
        assert_eq!(tf.transforms[0].child_frame_id, "robot_3");
        assert_eq!(tf.transforms[0].parent_frame_id, "world");
        assert_eq!(tf.transforms[0].translation.unwrap().x, 2.0);
        let p = poses(timestamp(1, 0.01), &robots);
        assert_eq!(p.poses.len(), 1);
        assert_eq!(p.frame_id, "world");
    }
}
