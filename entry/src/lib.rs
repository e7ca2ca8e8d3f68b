//! How every binary of the workspace starts and ends, in one place: its command line parsed
//! with one clear line on standard error for bad usage (exit 2), `--help` and `--version` on
//! standard output (exit 0), and a failure as one line naming the program, its causes joined
//! with `: `, and the failure's own exit code (1, or 2 for bad input found later).
//!
//! ```no_run
//! use clap::Parser;
//!
//! #[derive(Parser)]
//! struct Args {
//!     #[arg(long)]
//!     swarm: String,
//! }
//!
//! fn main() -> std::process::ExitCode {
//!     let args: Args = match swarm_entry::parse("swarm-example") {
//!         Ok(a) => a,
//!         Err(code) => return code,
//!     };
//!     let run = || -> Result<(), std::io::Error> { Ok(()) };
//!     swarm_entry::finish("swarm-example", run().map_err(|e| (e, 1)))
//! }
//! ```

use std::process::ExitCode;

/// Exit code of bad usage.
pub const USAGE: u8 = 2;

/// Exit code of a failure at run time.
pub const FAILURE: u8 = 1;

/// The command line of `program`, parsed as `A`; or, when there is nothing to run, the exit code
/// the binary should end with (help and version printed: 0; bad usage said in one line: 2; no
/// arguments at all where a subcommand is needed: the help on stderr, 2).
pub fn parse<A: clap::Parser>(program: &str) -> Result<A, ExitCode> {
    parse_from(program, std::env::args_os())
}

/// [`parse`] of the arguments `args` (the program's name first).
pub fn parse_from<A: clap::Parser, I, T>(program: &str, args: I) -> Result<A, ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    A::try_parse_from(args).map_err(|e| refusal(program, &e))
}

/// What a refused command line prints, and the code it ends with.
fn refusal(program: &str, e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        // A bare command that needs a subcommand: what it can do, not a one-line complaint.
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            swarm_common::eline!("{}", e.render().to_string().trim_end());
            ExitCode::from(USAGE)
        }
        _ if e.use_stderr() => {
            swarm_common::eline!(
                "{program}: {}",
                swarm_common::usage::one_line(&e.to_string())
            );
            ExitCode::from(USAGE)
        }
        _ => {
            let _ = e.print();
            ExitCode::SUCCESS
        }
    }
}

/// `error` and every cause under it, on one line.
pub fn one_line(error: &dyn std::error::Error) -> String {
    let mut line = error.to_string();
    let mut cause = error.source();
    while let Some(c) = cause {
        let more = c.to_string();
        // anyhow and thiserror's `transparent` repeat a cause in the message above it.
        if !line.ends_with(&more) {
            line = format!("{line}: {more}");
        }
        cause = c.source();
    }
    line
}

/// How `program` ends after it ran: 0, or its failure in one line (see [`one_line`]) with the
/// failure's exit code.
pub fn finish<E: std::error::Error>(program: &str, result: Result<(), (E, u8)>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err((e, code)) => fail(program, &one_line(&e), code),
    }
}

/// Says `message` as `program`'s one line on standard error and gives `code` to end with.
pub fn fail(program: &str, message: &str, code: u8) -> ExitCode {
    swarm_common::eline!("{program}: {message}");
    ExitCode::from(code)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    #[command(name = "t", version)]
    struct Args {
        #[arg(long)]
        n: u32,
    }

    #[test]
    fn bad_usage_is_refused_with_2_and_help_ends_with_0() {
        assert!(parse_from::<Args, _, _>("t", ["t", "--n", "3"]).is_ok());
        for bad in [&["t"][..], &["t", "--n", "x"], &["t", "--nope"]] {
            let code = parse_from::<Args, _, _>("t", bad.iter().copied()).unwrap_err();
            assert_eq!(code, ExitCode::from(USAGE), "{bad:?}");
        }
        for ok in [&["t", "--help"][..], &["t", "--version"]] {
            let code = parse_from::<Args, _, _>("t", ok.iter().copied()).unwrap_err();
            assert_eq!(code, ExitCode::SUCCESS, "{ok:?}");
        }
    }

    #[derive(Debug)]
    struct Outer(std::io::Error);

    impl std::fmt::Display for Outer {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("cannot start")
        }
    }

    impl std::error::Error for Outer {
        fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
            Some(&self.0)
        }
    }

    #[test]
    fn a_failure_is_one_line_with_its_causes() {
        let e = Outer(std::io::Error::other("no such file"));
        assert_eq!(one_line(&e), "cannot start: no such file");
    }
}
