//! The lab's commands (`experiment`, `export`, `report`, `sweep`, `study`), dispatched by the world's
//! CLI. A world built without the `lab` feature is the clock alone, with no plotting or MCAP
//! code in it, and refuses these commands in one line.

use crate::cli::LabCommand as Command;
#[cfg(feature = "lab")]
use crate::out;

/// Runs one of the lab's commands.
#[cfg(feature = "lab")]
pub fn dispatch(cmd: &Command) -> anyhow::Result<()> {
    match cmd {
        Command::Experiment(args) => {
            let result = crate::experiment::reproduce(args)?;
            if let Some(dir) = &args.report {
                swarm_lab::experiment_report::write(&result, dir)?;
            }
            if args.json {
                out::sayln!("{}", serde_json::to_string(&result)?)?;
            } else {
                out::say!("{}", result.to_text())?;
            }
            Ok(())
        }
        Command::Export { record, csv, mcap } => {
            // Where it goes is checked before anything is read or said.
            for (path, what) in [(csv, "CSV export"), (mcap, "MCAP export")] {
                if let Some(p) = path {
                    swarm_common::usage::check_output_file(p, what)?;
                }
            }
            let rec = crate::recorder::read(record)?;
            swarm_common::eline!("swarm-world: {}: {}", record.display(), rec.ending());
            if let Some(csv) = csv {
                let digest = swarm_lab::export::export_csv(&rec, csv)?;
                let rows: usize = rec.steps().map(|(_, r)| r.len()).sum();
                out::sayln!(
                    "{rows} rows written to {}; trajectory digest {digest}",
                    csv.display()
                )?;
            }
            if let Some(path) = mcap {
                let mut scene =
                    swarm_viz::export::SceneChannels::new(swarm_viz::export::TRAIL_POINTS);
                let n = swarm_lab::export::export_mcap(&rec, path, Some(&mut scene))?;
                out::sayln!("{n} messages written to {}", path.display())?;
            }
            Ok(())
        }
        Command::Report { record, out } => {
            let rec = crate::recorder::read(record)?;
            let files = swarm_lab::report::write(&rec, out)?;
            out::sayln!("report written to {}: {}", out.display(), files.join(", "))?;
            Ok(())
        }
        Command::Sweep {
            preset,
            param,
            seeds,
            steps,
            out,
        } => {
            let axes = param
                .iter()
                .map(|p| swarm_lab::sweep::parse_axis(p))
                .collect::<Result<Vec<_>, _>>()?;
            out::sayln!(
                "{}",
                swarm_lab::sweep::run(preset, &axes, *seeds, *steps, out)?
            )?;
            Ok(())
        }
        Command::Study {
            name,
            seeds,
            steps,
            robots,
            center,
            start,
            backend,
            out,
        } => {
            let study = study_of(*name);
            let runner = crate::experiment::runner(*backend);
            out::sayln!(
                "{}",
                swarm_lab::study::run(
                    study,
                    &swarm_lab::study::Options {
                        seeds: *seeds,
                        steps: *steps,
                        robots: *robots,
                        center: (*center).into(),
                        start: match start {
                            crate::cli::StartArg::Random => swarm_lab::study::Start::Random,
                            crate::cli::StartArg::Preset => swarm_lab::study::Start::Preset,
                        },
                    },
                    out,
                    runner.as_ref()
                )?
            )?;
            Ok(())
        }
    }
}

/// Refuses the lab's commands: this build has no lab.
#[cfg(not(feature = "lab"))]
pub fn dispatch(_: &Command) -> anyhow::Result<()> {
    Err(no_lab())
}

#[cfg(not(feature = "lab"))]
fn no_lab() -> anyhow::Error {
    crate::UsageError(
        "this swarm-world was built without the lab (experiment, export, report, sweep, study); build it with the default features".into(),
    )
    .into()
}

/// Fails unless this build has the lab (`run --report` needs it).
#[allow(clippy::unnecessary_wraps)] // it fails in the build without the lab
pub fn require() -> anyhow::Result<()> {
    #[cfg(not(feature = "lab"))]
    return Err(no_lab());
    #[cfg(feature = "lab")]
    Ok(())
}

/// Writes the report of `rec` into `dir` (`run --report`).
#[cfg(feature = "lab")]
pub fn report(
    rec: &swarm_common::run::record::Record,
    dir: &std::path::Path,
) -> anyhow::Result<()> {
    let files = swarm_lab::report::write(rec, dir)?;
    swarm_common::eline!(
        "swarm-world: report written to {}: {}",
        dir.display(),
        files.join(", ")
    );
    Ok(())
}

/// Without the lab there is no report; [`require`] refused the run before it started.
#[cfg(not(feature = "lab"))]
pub fn report(_: &swarm_common::run::record::Record, _: &std::path::Path) -> anyhow::Result<()> {
    Err(no_lab())
}

/// The lab's study of a name on the command line.
#[cfg(feature = "lab")]
fn study_of(name: crate::cli::StudyName) -> swarm_lab::study::Study {
    use crate::cli::StudyName;
    use swarm_lab::study::Study;
    match name {
        StudyName::Sensing => Study::Sensing,
        StudyName::Heterogeneity => Study::Heterogeneity,
        StudyName::Speed => Study::Speed,
        StudyName::F3 => Study::F3,
        StudyName::Dynamics => Study::Dynamics,
        StudyName::Loss => Study::Loss,
        StudyName::Range => Study::Range,
        StudyName::Schedule => Study::Schedule,
        StudyName::Laws => Study::Laws,
    }
}
