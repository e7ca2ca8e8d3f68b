//! A fixture: an agent that joins and steps like any other, then publishes a rogue pose, or
//! whose own law fails. `rogue_agent --swarm NAME --id I nan|wrong-step|law-panics|law-nan
//! STEP`: the pose for step STEP is the rogue one (the law fails deciding it).

use std::process::ExitCode;

use swarm_tests::failing::Failing;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let usage = || {
        eprintln!("usage: rogue_agent --swarm NAME --id I nan|wrong-step|law-panics|law-nan STEP");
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
    let args = swarm_agent::AgentArgs {
        swarm: swarm_tests::swarm_name(swarm),
        id,
        domain: None,
    };
    let Some(who) = swarm_common::model::id::RobotId::new(id) else {
        return usage();
    };
    let law = |panics| Failing {
        who,
        at: step,
        panics,
    };
    let result = match kind.as_str() {
        "nan" => swarm_agent::run_with_fault(&args, Some(swarm_agent::Fault::NanAt(step))),
        "wrong-step" => {
            swarm_agent::run_with_fault(&args, Some(swarm_agent::Fault::WrongStepAt(step)))
        }
        "law-panics" => swarm_agent::run_with_law(&args, law(true)),
        "law-nan" => swarm_agent::run_with_law(&args, law(false)),
        _ => return usage(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rogue_agent {id}: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
