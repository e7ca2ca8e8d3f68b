//! `swarm-foxglove`: see the crate docs of `swarm_viz`.

fn main() -> std::process::ExitCode {
    swarm_viz::main_entry()
}
