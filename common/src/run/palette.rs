//! One colour code for the monitor, the figures and the tables: a robot keeps its colour
//! everywhere, a behaviour keeps its own, and reference circles are grey, never a robot's
//! colour. The colours are Okabe and Ito's palette, which stays distinct under the common forms
//! of colour blindness. (Plain RGB triples: each front end makes its own colour type of them.)

use crate::model::id::RobotId;
use crate::model::state::Behaviour;

/// Okabe–Ito, in their order: orange, sky blue, bluish green, yellow, blue, vermillion,
/// reddish purple, black.
pub const OKABE_ITO: [(u8, u8, u8); 8] = [
    (230, 159, 0),
    (86, 180, 233),
    (0, 158, 115),
    (240, 228, 66),
    (0, 114, 178),
    (213, 94, 0),
    (204, 121, 167),
    (0, 0, 0),
];

/// Robots' colours: Okabe–Ito's without its yellow (hard to see on white) and its black (lost
/// on a dark terminal), and a dark gold in their place, readable on both.
pub const ROBOTS: [(u8, u8, u8); 7] = [
    OKABE_ITO[0],
    OKABE_ITO[1],
    OKABE_ITO[2],
    OKABE_ITO[4],
    OKABE_ITO[5],
    OKABE_ITO[6],
    (150, 120, 0),
];

/// Reference circles and bands (`r_conv`, `r_rep`, `r_att`, `r_d ± ε`): grey, dashed where the
/// medium allows.
pub const REFERENCE: (u8, u8, u8) = (110, 110, 110);

/// Robot `id`'s colour.
pub fn robot(id: RobotId) -> (u8, u8, u8) {
    ROBOTS[id.index() % ROBOTS.len()]
}

/// A behaviour's colour: repulsion vermillion, attraction blue, free action bluish green,
/// convergence orange.
pub fn behaviour(b: Behaviour) -> (u8, u8, u8) {
    match b {
        Behaviour::Repulsion => OKABE_ITO[5],
        Behaviour::Attraction => OKABE_ITO[4],
        Behaviour::Free => OKABE_ITO[2],
        Behaviour::Convergence => OKABE_ITO[0],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn behaviours_are_distinct_and_circles_are_no_robots_colour() {
        let b: Vec<_> = Behaviour::ALL.iter().map(|&b| behaviour(b)).collect();
        for (i, x) in b.iter().enumerate() {
            assert!(!b[i + 1..].contains(x));
        }
        assert!(!OKABE_ITO.contains(&REFERENCE));
        assert_eq!(robot(RobotId::FIRST), robot(RobotId::from_index(7)));
    }

    /// WCAG's relative luminance of an sRGB colour.
    fn luminance((r, g, b): (u8, u8, u8)) -> f64 {
        let lin = |c: u8| {
            let c = f64::from(c) / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        0.2126 * lin(r) + 0.7152 * lin(g) + 0.0722 * lin(b)
    }

    #[test]
    fn issue_26_every_robot_stands_out_on_white_and_on_black() {
        for (i, &c) in ROBOTS.iter().enumerate() {
            let l = luminance(c);
            // Contrast ratios against white and black; Okabe–Ito's yellow has 1.3 on white.
            let (on_white, on_black) = (1.05 / (l + 0.05), (l + 0.05) / 0.05);
            assert!(
                on_white >= 2.0 && on_black >= 3.0,
                "robot colour {i}: {on_white:.2} / {on_black:.2}"
            );
        }
    }
}
