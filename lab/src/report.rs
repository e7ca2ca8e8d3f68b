//! `swarm-world report RECORD --out DIR` (and `run --report DIR`): a Markdown report with the
//! dissertation's tables, in the layout of its output file C.3, and PNG figures: trajectories in
//! the inertial frame, all robots relative to the swarm centre with the `r_conv` circle
//! (Fig. 4.3), the others relative to robot 1 with `r_rep` and `r_att` (Fig. 4.2), the
//! swarm-centre path (Fig. 2.6) and BSRT bars. Drawing uses an embedded font, so it needs no
//! system library.

use std::path::Path;

use anyhow::Context as _;
use swarm_common::model::id::{IdVec, RobotId};
use swarm_common::model::potential::Separation;
use swarm_common::model::state::{Behaviour, Pose};
use swarm_common::run::config::{Config, Model};
use swarm_common::run::extremes::separations;
use swarm_common::run::metrics::{Observation, SwarmMetrics};
use swarm_common::run::record::{Record, RobotRecord};
use swarm_common::run::summary::RunSummary;
use swarm_common::usage::UsageError;

mod markdown;
mod plots;

use self::markdown::markdown;
use self::plots::{
    bsrt_bars, centre_path, f3_curve, relative_to_centre, relative_to_robot, star, trajectories,
};

/// Per robot, its positions at every recorded step (`None` while absent).
pub(crate) struct Tracks {
    pub(crate) steps: Vec<u64>,
    /// `tracks[id][s]`: robot `id` at the s-th recorded step.
    pub(crate) tracks: IdVec<Vec<Option<(f64, f64)>>>,
}

/// Bytes a report's tracks take per robot and recorded step.
const TRACK_CELL_BYTES: u64 = 24;
/// Most memory a report's tracks may take.
const MAX_TRACK_BYTES: u64 = 1 << 30;

fn tracks(rec: &Record, n: usize) -> Tracks {
    let mut t = Tracks {
        steps: Vec::new(),
        tracks: IdVec::filled(n, Vec::new()),
    };
    for (step, robots) in rec.steps() {
        t.steps.push(step);
        for track in t.tracks.values_mut() {
            track.push(None);
        }
        for r in robots {
            if let Some(track) = t.tracks.get_mut(r.id) {
                *track.last_mut().expect("pushed above") = Some((r.x, r.y));
            }
        }
    }
    t
}

/// The metrics of a recorded run, recomputed from its poses exactly as a run computes them.
pub fn metrics(rec: &Record, cfg: &Config) -> SwarmMetrics {
    let n = cfg.robots.len();
    let mut m = cfg.swarm_metrics();
    let steps: Vec<(u64, &[RobotRecord])> = rec.steps().collect();
    // Each step's robots by id, in one pass (looking each robot up in the step's list was
    // O(N²) a step on top of the separations).
    let index = |robots: &[RobotRecord], into: &mut IdVec<Option<RobotRecord>>| {
        into.fill(None);
        for r in robots {
            if let Some(slot) = into.get_mut(r.id) {
                *slot = Some(*r);
            }
        }
    };
    let (mut now_by_id, mut next_by_id) = (IdVec::filled(n, None), IdVec::filled(n, None));
    let mut separation_of: IdVec<Option<Separation>> = IdVec::filled(n, None);
    let mut positions = Vec::with_capacity(n);
    for w in steps.windows(2) {
        let ((k, now), (_, next)) = (w[0], w[1]);
        index(now, &mut now_by_id);
        index(next, &mut next_by_id);
        if cfg.model.is_interacting() {
            // Every robot's nearest and farthest at once, without measuring every pair.
            positions.clear();
            positions.extend(now.iter().map(RobotRecord::position));
            separation_of.fill(None);
            for (r, s) in now.iter().zip(separations(&positions)) {
                if let Some(slot) = separation_of.get_mut(r.id) {
                    *slot = s;
                }
            }
        }
        let obs = IdVec::from_fn(n, |id: RobotId| {
            let (me, moved) = (now_by_id[id]?, next_by_id[id]?);
            let separation = separation_of[id];
            Some(Observation {
                pose: Pose {
                    x: me.x,
                    y: me.y,
                    theta: me.theta,
                },
                separation,
                behaviour: Behaviour::from_index(moved.behaviour).unwrap_or(Behaviour::Free),
                // A record keeps poses, not the commands behind them.
                commanded_v: None,
            })
        });
        m.observe_partial(k, &obs);
    }
    m
}

/// Writes `report.md` and the figures into `dir`.
pub fn write(rec: &Record, dir: &Path) -> anyhow::Result<Vec<String>> {
    let cfg: Config = rec.validate().map_err(|e| UsageError(e.to_string()))?;
    swarm_common::usage::check_output_dir(dir, "report")?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    crate::figures::register_font()?;
    let n = cfg.robots.len();
    // The tracks hold every robot at every step, 24 bytes each: bounded before they are made
    // (a 0.7 MB record naming 4,096 robots and 40,000 empty steps asked for 3.9 GB).
    let cells = (n as u64).saturating_mul(rec.steps().count() as u64);
    if cells.saturating_mul(TRACK_CELL_BYTES) > MAX_TRACK_BYTES {
        return Err(UsageError(format!(
            "a report of {n} robots over {} recorded steps needs {:.1} GiB for its tracks (robots × steps × {TRACK_CELL_BYTES} bytes); at most {} GiB: export the record to CSV instead",
            rec.steps().count(),
            (cells * TRACK_CELL_BYTES) as f64 / f64::from(1u32 << 30),
            MAX_TRACK_BYTES >> 30
        ))
        .into());
    }
    let t = tracks(rec, n);
    let m = metrics(rec, &cfg);
    let steps = t.steps.last().copied().unwrap_or(0);
    let summary = RunSummary::from_metrics(
        &cfg,
        steps,
        rec.digest(),
        &m,
        swarm_common::run::summary::Backend::Record,
        0.0,
    );
    let mut files = vec!["report.md".to_owned()];
    let mut figures = Vec::new();
    let mut fig = |name: &str,
                   title: &str,
                   draw: &dyn Fn(&Path) -> anyhow::Result<()>|
     -> anyhow::Result<()> {
        draw(&dir.join(name)).with_context(|| format!("cannot draw {name}"))?;
        figures.push((name.to_owned(), title.to_owned()));
        Ok(())
    };
    fig(
        "trajectories.png",
        "Trajectories in the inertial frame",
        &|p| trajectories(p, &t),
    )?;
    if cfg.model.is_interacting() {
        fig(
            "centre.png",
            "All robots relative to the swarm centre (Fig. 4.3)",
            &|p| relative_to_centre(p, &t, cfg.r_conv()),
        )?;
        let (inner, outer) = cfg.bands();
        fig(
            "robot1.png",
            "The other robots relative to robot 1 (Fig. 4.2)",
            &|p| relative_to_robot(p, &t, RobotId::FIRST, (inner, outer), band_names(cfg.model)),
        )?;
        fig(
            "centre_path.png",
            "Path of the swarm centre (Fig. 2.6)",
            &|p| centre_path(p, &t),
        )?;
    }
    if !cfg.model.is_interacting() {
        let title = "Ideal (dashed) against actual (solid) paths from every start (Fig. 3.2/3.4)";
        fig("star.png", title, &|p| star(p, rec, &t))?;
        if cfg.model == Model::ApfRepulse {
            let title = "The repulsive function f3 (Fig. 3.3, code B.3)";
            fig("f3.png", title, &|p| {
                f3_curve(p, cfg.gains.k3, cfg.gains.r_rep)
            })?;
        }
    }
    fig(
        "bsrt.png",
        "Behavioural state residency time per robot",
        &|p| bsrt_bars(p, &summary, &cfg),
    )?;
    let md = markdown(rec, &cfg, &summary, &figures);
    std::fs::write(dir.join("report.md"), md)
        .with_context(|| format!("cannot write {}", dir.join("report.md").display()))?;
    files.extend(figures.into_iter().map(|(f, _)| f));
    Ok(files)
}

/// What the two band circles are called: `r_rep`/`r_att`, or `r_d ∓ ε` for the pair model.
fn band_names(model: Model) -> (&'static str, &'static str) {
    if model == Model::Pair {
        ("r_d − ε", "r_d + ε")
    } else {
        ("r_rep", "r_att")
    }
}
