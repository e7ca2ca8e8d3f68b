//! `swarm-world experiment`: the lab's reproduction of a table, with its runs on the backend
//! the user asked for. With `--backend processes` every run is a real multi-process swarm (one
//! `swarm-agent` per robot, started by the world), so the table is the multi-process system's.

use std::time::Duration;

use swarm_common::run::config::Config;
use swarm_common::run::summary::RunSummary;
use swarm_ipc::wire::Topology;
use swarm_ipc::wire::service_names::SwarmName;
use swarm_lab::experiment::{self, ExperimentSpec, InProcess, Runner, TableResult};

use crate::cli::{Backend, ExperimentArgs, Table};
use crate::lockstep::{ProcessOptions, run_processes};

/// Every run as its own swarm of agent processes, one swarm at a time (a swarm already keeps
/// every core busy).
#[derive(Clone, Debug)]
pub struct Processes {
    /// How agents read their peers.
    pub topology: Topology,
}

impl Runner for Processes {
    fn name(&self) -> &'static str {
        "processes"
    }

    fn run_all(&self, cfgs: &[Config]) -> anyhow::Result<Vec<RunSummary>> {
        cfgs.iter()
            .enumerate()
            .map(|(i, cfg)| {
                let opts = ProcessOptions {
                    swarm: SwarmName::new(&format!("experiment-{}-{i}", std::process::id()))
                        .expect("an experiment's name is a swarm name"),
                    topology: self.topology,
                    spawn_agents: true,
                    agent_exe: None,
                    robot_exes: Vec::new(),
                    rate: None,
                    bounded: true,
                    tick_deadline: Duration::from_millis(250),
                    join_timeout: Duration::from_secs(60),
                    progress: false,
                    record: None,
                    checkpoint_every: 0,
                };
                run_processes(cfg, &opts)
            })
            .collect()
    }
}

/// The lab's description of what `args` asks for.
pub fn spec(args: &ExperimentArgs) -> ExperimentSpec {
    ExperimentSpec {
        table: match args.table {
            Table::Table2_2 => experiment::Table::Table2_2,
            Table::Table4_1 => experiment::Table::Table4_1,
        },
        runs: args.runs,
        seed0: args.seed0,
        rng: args.rng.into(),
        center: args.center.into(),
        controller: args.controller.into(),
    }
}

/// The runs of `backend`: in-process, or one relay swarm of agent processes per run.
pub fn runner(backend: Backend) -> Box<dyn Runner> {
    match backend {
        Backend::InProcess => Box::new(InProcess),
        Backend::Processes => Box::new(Processes {
            topology: Topology::Relay,
        }),
    }
}

/// Reproduces the table on the backend `args` names.
pub fn reproduce(args: &ExperimentArgs) -> anyhow::Result<TableResult> {
    experiment::reproduce(&spec(args), runner(args.backend).as_ref())
}
