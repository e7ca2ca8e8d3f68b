//! `report.md`: the dissertation's tables in the layout of its output file C.3, then the
//! events and the figures. One function per section, in the order a reader reads them.

use std::fmt::Write as _;

use swarm_common::model::state::Behaviour;
use swarm_common::run::config::Config;
use swarm_common::run::event::EventKind;
use swarm_common::run::metrics::{BsrtCounts, BsrtPercent};
use swarm_common::run::record::Record;
use swarm_common::run::sim::model_behaviours;
use swarm_common::run::summary::RunSummary;

/// The whole document.
pub(super) fn markdown(
    rec: &Record,
    cfg: &Config,
    s: &RunSummary,
    figures: &[(String, String)],
) -> String {
    let mut md = String::new();
    header(&mut md, rec, cfg, s);
    state_tables(&mut md, cfg, s);
    if cfg.model.is_interacting() {
        separations(&mut md, cfg, s);
        flocking(&mut md, s);
    }
    events(&mut md, rec);
    let _ = writeln!(md, "\n## Figures\n");
    for (file, title) in figures {
        let _ = writeln!(md, "### {title}\n\n![{title}]({file})\n");
    }
    md
}

fn header(md: &mut String, rec: &Record, cfg: &Config, s: &RunSummary) {
    let _ = writeln!(
        md,
        "# Swarm run report: {} ({})\n",
        cfg.preset,
        cfg.model.name()
    );
    let _ = writeln!(
        md,
        "{} robots, {} steps of {} s, seed {}, rng {}, centre {}. Trajectory digest `{}`. Record: {}.\n",
        s.robots,
        s.steps,
        cfg.dt_s,
        cfg.seed,
        cfg.rng.name(),
        cfg.center.name(),
        s.trajectory_digest,
        rec.ending()
    );
    let _ = writeln!(
        md,
        "Gains K1 = {}, K2 = {}, K3 = {}, K_random = {}; r_rep = {}, r_att = {}; controller {}.\n",
        cfg.gains.k1,
        cfg.gains.k2,
        cfg.gains.k3,
        cfg.gains.k_random,
        cfg.gains.r_rep,
        cfg.gains.r_att,
        cfg.controller.name()
    );
    body_and_sensing(md, cfg);
}

/// The robots' limits and what they perceive, where they are not the dissertation's.
fn body_and_sensing(md: &mut String, cfg: &Config) {
    let limits: Vec<String> = [
        ("v_max", cfg.v_max, "m/s"),
        ("omega_max", cfg.omega_max, "rad/s"),
        ("wheel_base_m", cfg.wheel_base_m, "m"),
        ("wheel_speed_max", cfg.wheel_speed_max, "m/s"),
        ("tau_s", cfg.tau_s, "s"),
        ("a_max", cfg.a_max, "m/s²"),
        ("alpha_max", cfg.alpha_max, "rad/s²"),
    ]
    .iter()
    .filter(|(_, v, _)| *v > 0.0)
    .map(|(name, v, unit)| format!("{name} = {v} {unit}"))
    .collect();
    if !limits.is_empty() {
        let _ = writeln!(md, "Body: {}.\n", limits.join(", "));
    }
    if !cfg.sensing.is_ideal() {
        let p = cfg.sensing;
        let range = if p.range_m > 0.0 {
            format!("{} m", p.range_m)
        } else {
            "unlimited".to_owned()
        };
        let _ = writeln!(
            md,
            "Sensing: range {range}, noise sd {} m per axis, delay {} steps, loss {} %.\n",
            p.noise_sd_m,
            p.delay_steps,
            100.0 * p.loss
        );
    }
}

/// The flocking metrics of the run, as the summary gives them.
fn flocking(md: &mut String, s: &RunSummary) {
    let Some(f) = &s.flocking else {
        return;
    };
    let _ = writeln!(
        md,
        "\n## Flocking\n\n| order parameter mean | order parameter min | polarisation mean | collisions | min separation (m) | components max | components mean | largest cluster (min share) | λ₂ mean | λ₂ min |\n|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n| {} | {} | {:.4} | {} | {} | {} | {:.3} | {:.3} | {} | {} |\n\nThe order parameter is the mean pairwise cosine of the moving robots' velocity directions (Vásárhelyi et al. 2018); the polarisation is that of their headings. Collisions are contacts that began between robots of radius {} m; components are those of the graph of pairs within {} m, and λ₂ is its algebraic connectivity (0 when split, small when about to split), measured at {} steps.\n",
        four(f.order_parameter_mean),
        four(f.order_parameter_min),
        f.polarisation_mean,
        f.collisions,
        f.min_separation
            .map_or_else(|| "–".to_owned(), |d| format!("{d:.4}")),
        f.components_max,
        f.components_mean,
        f.largest_cluster_fraction_min,
        four(f.algebraic_connectivity_mean),
        four(f.algebraic_connectivity_min),
        f.robot_radius_m,
        f.link_radius_m,
        f.algebraic_connectivity_steps
    );
}

/// `v` to four decimals, or a dash when there is none.
fn four(v: Option<f64>) -> String {
    v.map_or_else(|| "–".to_owned(), |v| format!("{v:.4}"))
}

fn percent_of(b: &BsrtPercent, of: Behaviour) -> Option<f64> {
    match of {
        Behaviour::Repulsion => b.repulsion,
        Behaviour::Attraction => b.attraction,
        Behaviour::Convergence => b.convergence,
        Behaviour::Free => b.free,
    }
}

fn count_of(b: &BsrtCounts, of: Behaviour) -> Option<u64> {
    match of {
        Behaviour::Repulsion => b.repulsion,
        Behaviour::Attraction => b.attraction,
        Behaviour::Convergence => b.convergence,
        Behaviour::Free => b.free,
    }
}

/// A heterogeneous swarm's robots and the parameters each stepped with, beside its BSRT.
fn robot_parameters(md: &mut String, cfg: &Config, s: &RunSummary) {
    if !cfg.is_heterogeneous() {
        return;
    }
    let _ = writeln!(
        md,
        "## Robot parameters (a heterogeneous swarm)\n\n| robot | K1 | K2 | K3 | K_random | r_rep | r_att | controller | repulsion % | attraction % | free % |\n|---|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"
    );
    for r in &s.per_robot {
        let p = cfg.params_of(r.id);
        let b =
            |of| percent_of(&r.bsrt_percent, of).map_or_else(|| "–".into(), |v| format!("{v:.2}"));
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.id,
            p.gains.k1,
            p.gains.k2,
            p.gains.k3,
            p.gains.k_random,
            p.gains.r_rep,
            p.gains.r_att,
            p.law.name(),
            b(Behaviour::Repulsion),
            b(Behaviour::Attraction),
            b(Behaviour::Free)
        );
    }
    let _ = writeln!(md);
}

/// C.3's "State Time" and "State Count" tables.
fn state_tables(md: &mut String, cfg: &Config, s: &RunSummary) {
    robot_parameters(md, cfg, s);
    let behaviours = model_behaviours(cfg.model);
    let names: Vec<&str> = behaviours.iter().map(|b| b.name()).collect();
    let _ = writeln!(md, "## State Time ({}), per cent\n", names.join("—"));
    let _ = writeln!(md, "| robot | {} |", names.join(" | "));
    let _ = writeln!(md, "|---|{}", "---:|".repeat(names.len()));
    for r in &s.per_robot {
        let cells: Vec<String> = behaviours
            .iter()
            .map(|&b| format!("{:.4}", percent_of(&r.bsrt_percent, b).unwrap_or(0.0)))
            .collect();
        let _ = writeln!(md, "| {} | {} |", r.id, cells.join(" | "));
    }
    let _ = writeln!(md, "\n## State Count ({})\n", names.join("—"));
    let _ = writeln!(md, "| robot | {} | switches |", names.join(" | "));
    let _ = writeln!(md, "|---|{}---:|", "---:|".repeat(names.len()));
    for r in &s.per_robot {
        let cells: Vec<String> = behaviours
            .iter()
            .map(|&b| count_of(&r.bsrt_counts, b).unwrap_or(0).to_string())
            .collect();
        let _ = writeln!(md, "| {} | {} | {} |", r.id, cells.join(" | "), r.switches);
    }
}

/// C.3's `r_ik` table and the swarm radius.
fn separations(md: &mut String, cfg: &Config, s: &RunSummary) {
    let f = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |x| format!("{x:.4}"));
    let _ = writeln!(md, "\n## r_ik (min, delay_min, delay_max, max), metres\n");
    let _ = writeln!(
        md,
        "Ratt = {:.2}, Rrep = {:.2}. The delay window is C.1's: from the last robot's first free action.\n",
        cfg.gains.r_att, cfg.gains.r_rep
    );
    let _ = writeln!(
        md,
        "| robot | min | delay min | delay max | max | min after own first free | max after own first free |"
    );
    let _ = writeln!(md, "|---|---:|---:|---:|---:|---:|---:|");
    for r in &s.per_robot {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} |",
            r.id,
            f(r.r_min),
            f(r.r_min_post),
            f(r.r_max_post),
            f(r.r_max),
            f(r.r_min_own_post),
            f(r.r_max_own_post)
        );
    }
    if let Some(c) = &s.cohesion {
        let _ = writeln!(
            md,
            "\nSwarm radius: max {:.3} m, mean {:.3} m, final {:.3} m against r_conv = {:.3} m; all robots within r_conv on {:.1}% of the steps.",
            c.max_radius,
            c.mean_radius,
            c.final_radius,
            c.r_conv,
            100.0 * c.fraction_within_r_conv
        );
    }
}

/// Every event but the joins, which every run has.
fn events(md: &mut String, rec: &Record) {
    let events: Vec<_> = rec
        .events()
        .filter(|e| e.kind != EventKind::Joined)
        .collect();
    if events.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "\n## Events\n\n| tick | robot | kind | detail |\n|---:|---:|---|---|"
    );
    for e in events {
        let _ = writeln!(md, "| {} | {} | {} | {} |", e.tick, e.id, e.kind, e.detail);
    }
}
