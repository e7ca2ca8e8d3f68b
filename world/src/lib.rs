//! The swarm's world: the clock of a run, its experiments and its summaries. This crate runs
//! the in-process reference backend; it is *not* the model, which lives in `swarm-common`.
//!
//! ```no_run
//! # fn main() -> anyhow::Result<()> {
//! use clap::Parser;
//! let cli = swarm_world::cli::Cli::parse_from(["swarm-world", "run", "--preset", "flock-2d", "--json"]);
//! swarm_world::dispatch(&cli)?;
//! # Ok(())
//! # }
//! ```

pub mod clean;
pub mod cli;
#[cfg(feature = "lab")]
pub mod experiment;
mod lab;
pub mod lockstep;
mod out;
pub mod pace;
pub mod recorder;
pub mod replay;
pub mod run;
pub mod spawn;

use std::process::ExitCode;

pub use swarm_common::usage::UsageError;

/// A transport error as the world reports it: the user's (a swarm name in use, a bad name) as
/// a [`UsageError`], anything else as a runtime failure with its cause kept.
pub fn ipc_error(e: swarm_ipc::IpcError) -> anyhow::Error {
    if e.is_usage() {
        UsageError(e.to_string()).into()
    } else {
        e.into()
    }
}

/// Runs one parsed command line.
pub fn dispatch(cli: &cli::Cli) -> anyhow::Result<()> {
    match &cli.command {
        cli::Command::Run(args) => run::run(args),
        cli::Command::Lab(cmd) => lab::dispatch(cmd),
        cli::Command::Clean {
            swarm,
            all,
            dry_run,
            json,
        } => match (swarm, all) {
            (Some(swarm), false) => clean::command(swarm, *dry_run, *json),
            _ => clean::all(*dry_run, *json),
        },
        cli::Command::Replay {
            record,
            swarm,
            rate,
            paused,
        } => {
            pace::check_rate("--rate", *rate).map_err(UsageError)?;
            let shown = replay::replay(record, swarm, *rate, *paused)?;
            swarm_common::eline!(
                "swarm-world: replayed {} up to step {shown} on swarm '{swarm}'",
                record.display()
            );
            Ok(())
        }
        cli::Command::Diff { a, b } => {
            use swarm_common::run::record::diff::{Parting, config_difference, first_parting};
            let (ra, rb) = (recorder::read(a)?, recorder::read(b)?);
            let parting = first_parting(&ra, &rb);
            out::sayln!("{parting}")?;
            if let Some(why) = config_difference(&ra, &rb) {
                out::sayln!("{why}")?;
            }
            if matches!(parting, Parting::Identical { .. }) {
                Ok(())
            } else {
                Err(anyhow::anyhow!(
                    "{} and {} differ",
                    a.display(),
                    b.display()
                ))
            }
        }
        cli::Command::Presets => {
            for name in swarm_common::run::preset::NAMES {
                out::sayln!("{name:<12} {}", swarm_common::run::preset::describe(name))?;
            }
            Ok(())
        }
    }
}

/// The whole `swarm-world` program: parse, dispatch, map errors to exit codes.
pub fn main_entry() -> ExitCode {
    const ME: &str = "swarm-world";
    let cli: cli::Cli = match swarm_entry::parse(ME) {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    swarm_ipc::start(ME);
    if let Err(e) = swarm_ipc::domain::select(cli.domain.as_deref()) {
        return swarm_entry::fail(ME, &e.to_string(), swarm_entry::USAGE);
    }
    match dispatch(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<out::StdoutClosed>().is_some() => ExitCode::SUCCESS,
        Err(e) if e.downcast_ref::<UsageError>().is_some() => {
            swarm_entry::fail(ME, &e.to_string(), swarm_entry::USAGE)
        }
        Err(e) => swarm_entry::fail(ME, &format!("{e:#}"), swarm_entry::FAILURE),
    }
}
