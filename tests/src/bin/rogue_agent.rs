//! A fixture: an agent that joins and steps like any other, then publishes a rogue pose.
//! `rogue_agent --swarm NAME --id I nan|wrong-step STEP`.

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = || {
        eprintln!("usage: rogue_agent --swarm NAME --id I nan|wrong-step STEP");
        ExitCode::from(2)
    };
    let (Some(swarm), Some(id), Some(kind), Some(step)) =
        (args.get(2), args.get(4), args.get(5), args.get(6))
    else {
        return usage();
    };
    let (Ok(id), Ok(step)) = (id.parse(), step.parse()) else {
        return usage();
    };
    let fault = match kind.as_str() {
        "nan" => swarm_agent::Fault::NanAt(step),
        "wrong-step" => swarm_agent::Fault::WrongStepAt(step),
        _ => return usage(),
    };
    let args = swarm_agent::AgentArgs {
        swarm: swarm.clone(),
        id,
        domain: None,
    };
    match swarm_agent::run_with_fault(&args, Some(fault)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rogue_agent {id}: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
