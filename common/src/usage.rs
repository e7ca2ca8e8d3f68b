//! The one-line form of a command-line error. clap renders several lines (the error, usage, a
//! hint); the contract of every binary here is one clear line on stderr.

/// Bad input from the user: reported in one line with exit code 2. Every binary and library of
/// the workspace raises this one type, so a `main` tells usage from failure by type alone.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// The first line of `rendered` without clap's `error: ` prefix; when that line ends in ':'
/// (clap then lists the missing arguments below it), the next line is joined to it.
pub fn one_line(rendered: &str) -> String {
    let mut lines = rendered.lines().map(str::trim).filter(|l| !l.is_empty());
    let mut first = lines
        .next()
        .unwrap_or("bad usage")
        .trim_start_matches("error: ")
        .to_owned();
    if first.ends_with(':')
        && let Some(next) = lines.next()
    {
        first = format!("{first} {next}");
    }
    first
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_error_and_joins_a_list_that_follows_a_colon() {
        assert_eq!(
            one_line("error: unexpected argument '--x' found\n\nUsage: a"),
            "unexpected argument '--x' found"
        );
        assert_eq!(
            one_line(
                "error: the following required arguments were not provided:\n  --out <DIR>\n\nUsage: …"
            ),
            "the following required arguments were not provided: --out <DIR>"
        );
        assert_eq!(one_line(""), "bad usage");
    }
}
