//! The studies' plans: for each study, its cases (one configuration each, run over the seeds)
//! and the panels of its figure.

use std::sync::Arc;

use swarm_common::model::law::{ControlLaw, Law};
use swarm_common::model::sensing::Sensing;
use swarm_common::model::state::Behaviour;
use swarm_common::run::config::{CenterMode, Config};
use swarm_common::run::preset;

use super::{Case, PanelPlan, Plan, Quantity, Robots, panel};

/// The axes the studies share.
pub(super) const PERCENT: &str = "time in state (%)";
pub(super) const DELAY: &str = "delay_steps (steps of 0.01 s)";
pub(super) const NOISE: &str = "noise_sd_m (m)";
pub(super) const TABLE_4_1: &str = "Table 4.1's simulation";
pub(super) const A_MAX: &str = "a_max (m/s², none: unlimited)";
pub(super) const ALPHA_MAX: &str = "alpha_max (rad/s², none: unlimited)";
pub(super) const LOSSES: &str = "loss (share, mean burst in steps)";
pub(super) const RANGE: &str = "range_m (m)";
const HYSTERESIS_AXIS: &str =
    "hysteresis band (m): r_rep + h in repulsion, r_att − h in attraction";
const FREE_K1_AXIS: &str = "K1 in free action (share of the swarm's)";

pub(super) const BSRT: [Quantity; 3] = [
    Quantity::Bsrt(Behaviour::Repulsion),
    Quantity::Bsrt(Behaviour::Attraction),
    Quantity::Bsrt(Behaviour::Free),
];

/// The base of the studies: Table 4.1's simulation 2d (four robots, `r_rep` 15, `r_att` 25),
/// at its own length unless asked otherwise. (Eight robots cannot all be free in that band, so
/// a larger swarm would sit in repulsion and hide every effect.)
pub(super) fn base(size: Size) -> Config {
    size.apply(preset::by_name("flock-2d").expect("preset exists"))
}

/// How long and how large a study's runs are.
#[derive(Clone, Copy, Debug)]
pub(super) struct Size {
    pub(super) steps: Option<u64>,
    pub(super) robots: Option<usize>,
}

impl Size {
    /// `cfg` at this size (its own where none is asked).
    pub(super) fn apply(self, mut cfg: Config) -> Config {
        if let Some(k) = self.steps {
            cfg.steps = k;
        }
        if let Some(n) = self.robots {
            cfg.set_robot_count(n).expect("the robot count was checked");
        }
        cfg
    }

    /// The robots of `cfg`, as a title says them.
    pub(super) fn robots(cfg: &Config) -> String {
        format!("{} robots", cfg.robots.len())
    }
}

pub(super) fn case(panels: &'static [usize], label: String, cfg: Config, robots: Robots) -> Case {
    Case {
        panels,
        label,
        variant: None,
        cfg,
        law: None,
        robots,
        center: None,
    }
}

/// One kind of panel drawn against each axis of a study: its name, its unit and its series.
type Column = (&'static str, &'static str, &'static [Quantity]);

const BSRT_COLUMN: Column = ("BSRT", PERCENT, &BSRT);
const CLOSEST: Column = (
    "closest approach",
    "closest approach (m)",
    &[Quantity::MinSeparation],
);

/// The panels most studies draw against an axis: the behaviours, the closest approach, the
/// collisions and the order parameter.
const FLOCK_COLUMNS: [Column; 4] = [
    BSRT_COLUMN,
    CLOSEST,
    ("collisions", "collisions (count)", &[Quantity::Collisions]),
    ("order", "order parameter", &[Quantity::Order]),
];

/// Per axis (its name, its label), one panel of each of `columns` against it, in that order.
fn against(axes: &[(&str, &'static str)], columns: &[Column]) -> Vec<PanelPlan> {
    axes.iter()
        .flat_map(|&(axis, x)| {
            columns.iter().map(move |&(name, y, q)| {
                panel(&format!("{name} against {axis}"), x, y, q.to_vec())
            })
        })
        .collect()
}

/// [`against`] with the [`FLOCK_COLUMNS`]: four panels per axis.
pub(super) fn per_axis(axes: &[(&str, &'static str)]) -> Vec<PanelPlan> {
    against(axes, &FLOCK_COLUMNS)
}

pub(super) fn sensing(size: Size) -> Plan {
    let mut cases = Vec::new();
    for delay in [0, 10, 50, 100, 200] {
        let mut cfg = base(size);
        cfg.sensing.delay_steps = delay;
        cases.push(case(&[0, 1, 2, 3], delay.to_string(), cfg, Robots::All));
    }
    for noise in [0.0, 0.5, 1.0, 2.0, 4.0] {
        let mut cfg = base(size);
        cfg.sensing = Sensing {
            noise_sd_m: noise,
            ..Sensing::default()
        };
        cases.push(case(&[4, 5, 6, 7], format!("{noise}"), cfg, Robots::All));
    }
    Plan {
        title: format!(
            "Noisy and late peers: flock-2d ({})",
            Size::robots(&base(size))
        ),
        panels: per_axis(&[("delay", DELAY), ("noise", NOISE)]),
        cases,
    }
}

pub(super) fn heterogeneity(size: Size) -> Plan {
    let homogeneous = base(size);
    let mut mixed = base(size);
    for r in mixed.robots.iter_mut().skip(1).step_by(2) {
        r.own.r_att = Some(20.0);
    }
    let cases = vec![
        case(
            &[0, 1],
            "homogeneous, r_att 25".into(),
            homogeneous,
            Robots::All,
        ),
        case(
            &[0, 1],
            "mixed: the r_att 25 half".into(),
            mixed.clone(),
            Robots::Odd,
        ),
        case(
            &[0, 1],
            "mixed: the r_att 20 half".into(),
            mixed,
            Robots::Even,
        ),
    ];
    Plan {
        title: format!(
            "Heterogeneous swarm: flock-2d ({}), the even robots at r_att 20 instead of 25",
            Size::robots(&base(size))
        ),
        panels: vec![
            panel("BSRT by robots", "robots", PERCENT, BSRT.to_vec()),
            panel(
                "speeds by robots",
                "robots",
                "speed (m/s)",
                vec![Quantity::SpeedCommanded, Quantity::SpeedDriven],
            ),
        ],
        cases,
    }
}

pub(super) fn speed(size: Size) -> Plan {
    let mut cases = Vec::new();
    for v_max in [0.0, 20.0, 10.0, 5.0, 2.0] {
        let mut cfg = base(size);
        cfg.v_max = v_max;
        let label = if v_max == 0.0 {
            "no limit".into()
        } else {
            format!("v_max {v_max}")
        };
        cases.push(case(&[0, 1], label, cfg, Robots::All));
    }
    Plan {
        title: format!(
            "Excessive speeds: the largest speed without and with v_max, flock-2d ({})",
            Size::robots(&base(size))
        ),
        panels: vec![
            panel(
                "largest speed of any robot",
                "v_max (m/s)",
                "speed (m/s)",
                vec![Quantity::SpeedCommanded, Quantity::SpeedDriven],
            ),
            panel("BSRT", "v_max (m/s)", PERCENT, BSRT.to_vec()),
        ],
        cases,
    }
}

/// The limits of the `f3` study, m/s: none, one that a start close to the obstacle exceeds by
/// orders of magnitude, and one below what a start at 1 m commands (1.6 m/s).
const F3_V_MAX: [f64; 3] = [0.0, 10.0, 1.0];

/// The panels of each swarm size of the `f3` study.
const F3_PANELS: [&[usize]; 2] = [&[0, 1, 2, 3], &[4, 5, 6, 7]];

/// §5.1's "excessive speeds if the robot gets too close": Article 2's `f3` repulsion (code
/// B.2, `apf-repulse`), which grows as 1/r⁴ near the obstacle, from random starts between
/// `r_rep`/100 and `r_rep` from it (even in the logarithm), without and with `v_max`, at 4 and
/// 16 robots (each acts alone).
pub(super) fn f3(size: Size) -> Plan {
    let counts = size.robots.map_or_else(|| vec![4, 16], |n| vec![n]);
    let mut cases = Vec::new();
    let mut panels = Vec::new();
    for (&n, &at) in counts.iter().zip(&F3_PANELS) {
        for v_max in F3_V_MAX {
            let mut cfg = preset::by_name("apf-repulse").expect("preset exists");
            if let Some(k) = size.steps {
                cfg.steps = k;
            }
            cfg.set_robot_count(n).expect("the robot count was checked");
            cfg.v_max = v_max;
            let label = if v_max == 0.0 {
                "no limit".into()
            } else {
                format!("v_max {v_max}")
            };
            cases.push(case(at, label, cfg, Robots::All));
        }
        let x = "v_max (m/s)";
        panels.extend([
            panel(
                &format!("largest commanded speed, {n} robots"),
                x,
                "log10 of m/s",
                vec![Quantity::SpeedCommandedLog],
            ),
            panel(
                &format!("largest driven speed, {n} robots"),
                x,
                "log10 of m/s",
                vec![Quantity::SpeedDrivenLog],
            ),
            panel(
                &format!("end: distance from the obstacle, {n} robots"),
                x,
                "log10 of m",
                vec![Quantity::EndDistanceLog],
            ),
            panel(
                &format!("largest lag behind the ideal point, {n} robots"),
                x,
                "distance (m)",
                vec![Quantity::Deviation],
            ),
        ]);
    }
    Plan {
        title: "Excessive speeds near an obstacle: Article 2's f3 repulsion (apf-repulse, r_rep 5), without and with v_max".into(),
        panels,
        cases,
    }
}

/// The limits of the dynamics study, each varied alone: none, then tighter and tighter (a free
/// step's command jumps by tens of m/s and rad/s from one step to the next).
pub(super) const ACCELERATIONS: [f64; 4] = [0.0, 100.0, 20.0, 5.0];

pub(super) fn dynamics(size: Size) -> Plan {
    let label = |v: f64| {
        if v == 0.0 {
            "none".to_owned()
        } else {
            format!("{v}")
        }
    };
    let mut cases = Vec::new();
    for a in ACCELERATIONS {
        let mut cfg = base(size);
        cfg.a_max = a;
        cases.push(case(&[0, 1, 2, 3], label(a), cfg, Robots::All));
    }
    for alpha in ACCELERATIONS {
        let mut cfg = base(size);
        cfg.alpha_max = alpha;
        cases.push(case(&[4, 5, 6, 7], label(alpha), cfg, Robots::All));
    }
    Plan {
        title: format!(
            "A body with inertia: flock-2d ({}), its largest accelerations each limited alone",
            Size::robots(&base(size))
        ),
        panels: per_axis(&[("a_max", A_MAX), ("alpha_max", ALPHA_MAX)]),
        cases,
    }
}

/// The share of readings the loss study loses, and the mean bursts it loses them in (0: each
/// on its own).
pub(super) const LOSS: f64 = 0.3;
pub(super) const BURSTS: [f64; 3] = [0.0, 10.0, 100.0];

pub(super) fn loss(size: Size) -> Plan {
    let mut cases = vec![case(&[0, 1, 2], "no loss".into(), base(size), Robots::All)];
    for burst in BURSTS {
        let mut cfg = base(size);
        cfg.sensing = Sensing {
            loss: LOSS,
            loss_burst_steps: burst,
            ..Sensing::default()
        };
        let label = if burst == 0.0 {
            format!("{LOSS}, independent")
        } else {
            format!("{LOSS}, bursts of {burst}")
        };
        cases.push(case(&[0, 1, 2], label, cfg, Robots::All));
    }
    Plan {
        title: format!(
            "Lost readings, independent or in bursts: flock-2d ({}), {:.0}% of readings lost",
            Size::robots(&base(size)),
            100.0 * LOSS
        ),
        panels: vec![
            panel("BSRT", LOSSES, PERCENT, BSRT.to_vec()),
            panel(
                "closest approach",
                LOSSES,
                "closest approach (m)",
                vec![Quantity::MinSeparation],
            ),
            panel(
                "collisions",
                LOSSES,
                "collisions (count)",
                vec![Quantity::Collisions],
            ),
        ],
        cases,
    }
}

/// The ranges of the range study, metres (0: every peer seen): from beyond any start's spread
/// down to below `r_att` (25), where attraction to a peer out of sight never acts.
pub(super) const RANGES: [f64; 5] = [0.0, 60.0, 40.0, 30.0, 20.0];

pub(super) fn range(size: Size) -> Plan {
    let cases = RANGES
        .into_iter()
        .map(|r| {
            let mut cfg = base(size);
            cfg.sensing = Sensing {
                range_m: r,
                ..Sensing::default()
            };
            let label = if r == 0.0 {
                "unlimited".to_owned()
            } else {
                format!("{r}")
            };
            case(&[0, 1, 2, 3], label, cfg, Robots::All)
        })
        .collect();
    Plan {
        title: format!(
            "How far a robot sees: flock-2d ({}), r_rep 15, r_att 25",
            Size::robots(&base(size))
        ),
        panels: per_axis(&[("range", RANGE)]),
        cases,
    }
}

/// The hysteresis bands of the schedule study, metres: in repulsion `r_rep` grows by it, in
/// attraction `r_att` shrinks by it, so a robot leaves either only once it is that far past
/// the radius it entered by.
const HYSTERESIS: [f64; 4] = [0.0, 0.5, 1.0, 2.0];

/// Free action's `K1` in the schedule study, as a share of the swarm's.
const FREE_K1: [f64; 3] = [1.0, 0.5, 0.25];

/// Gain scheduling by behaviour (§5.1): a hysteresis band on the radii, against chattering, and
/// a slower free action, each alone.
pub(super) fn schedule(size: Size) -> Plan {
    use swarm_common::model::gains::Scheduled;
    let mut cases = Vec::new();
    for h in HYSTERESIS {
        let mut cfg = base(size);
        if h > 0.0 {
            cfg.schedule.repulsion = Some(Scheduled {
                r_rep: Some(cfg.gains.r_rep + h),
                ..Scheduled::default()
            });
            cfg.schedule.attraction = Some(Scheduled {
                r_att: Some(cfg.gains.r_att - h),
                ..Scheduled::default()
            });
        }
        cases.push(case(&[0, 1, 2], format!("{h}"), cfg, Robots::All));
    }
    for share in FREE_K1 {
        let mut cfg = base(size);
        if share < 1.0 {
            cfg.schedule.free = Some(Scheduled {
                k1: Some(share * cfg.gains.k1),
                ..Scheduled::default()
            });
        }
        cases.push(case(&[3, 4, 5], format!("{share} K1"), cfg, Robots::All));
    }
    let panels = against(
        &[
            ("hysteresis", HYSTERESIS_AXIS),
            ("free action's K1", FREE_K1_AXIS),
        ],
        &[
            BSRT_COLUMN,
            (
                "switches",
                "switches per robot (count)",
                &[Quantity::Switches],
            ),
            CLOSEST,
        ],
    );
    Plan {
        title: format!(
            "Gains and radii scheduled by behaviour: flock-2d ({}), r_rep 15, r_att 25",
            Size::robots(&base(size))
        ),
        panels,
        cases,
    }
}

/// The laws study's case of Lee's law with the original code's centre.
const ORIGINAL_CENTRE: &str = "lee (original centre)";

pub(super) fn laws(size: Size, extra: Option<&Arc<dyn ControlLaw>>) -> Plan {
    let mut cases = Vec::new();
    // The table's simulations at their own length, unless asked otherwise.
    for sim in ["flock-2a", "flock-2b", "flock-2c", "flock-2d"] {
        let cfg = size.apply(preset::by_name(sim).expect("preset exists"));
        let label = sim.trim_start_matches("flock-").to_owned();
        for law in Law::ALL {
            cases.push(Case {
                variant: Some(law.name().to_owned()),
                ..case(
                    &[0, 1],
                    label.clone(),
                    Config {
                        controller: law,
                        ..cfg.clone()
                    },
                    Robots::All,
                )
            });
        }
        // Lee's law with the original code's centre (which includes the robot itself), labelled
        // apart: the laws above differ from Lee's in the law alone.
        cases.push(Case {
            variant: Some(ORIGINAL_CENTRE.to_owned()),
            center: Some(CenterMode::Dissertation),
            ..case(&[0, 1], label.clone(), cfg.clone(), Robots::All)
        });
        // A user's law, on the same simulation and starts as the built-in ones.
        if let Some(law) = extra {
            cases.push(Case {
                variant: Some(law.name().to_owned()),
                law: Some(law.clone()),
                ..case(&[0, 1], label.clone(), cfg.clone(), Robots::All)
            });
        }
    }
    Plan {
        title: format!(
            "Control laws on Table 4.1's simulations ({})",
            Size::robots(&base(size))
        ),
        panels: vec![
            panel(
                "free action",
                TABLE_4_1,
                PERCENT,
                vec![Quantity::Bsrt(Behaviour::Free)],
            ),
            panel(
                "repulsion",
                TABLE_4_1,
                PERCENT,
                vec![Quantity::Bsrt(Behaviour::Repulsion)],
            ),
        ],
        cases,
    }
}
