//! The swarm's lab: offline analysis of runs. It reproduces the dissertation's tables over many
//! seeds ([`experiment`]), writes reports with the dissertation's tables and figures
//! ([`report`]), sweeps parameter grids ([`sweep`]) and exports records as CSV and MCAP
//! ([`export`]).
//!
//! It is *not* the clock and never touches the transport: it reads records and runs the
//! in-process simulator. A multi-process experiment hands its runs to a [`experiment::Runner`]
//! that the world provides.
//!
//! ```
//! use swarm_lab::experiment::{ExperimentSpec, InProcess, Table, reproduce};
//! let spec = ExperimentSpec { runs: 1, ..ExperimentSpec::new(Table::Table2_2) };
//! let table = reproduce(&spec, &InProcess).unwrap();
//! assert_eq!(table.columns.len(), 5); // simulations 1a–1e
//! ```

pub mod experiment;
pub mod experiment_report;
pub mod export;
pub mod figures;
pub mod pool;
pub mod report;
pub mod stats;
pub mod study;
pub mod sweep;
