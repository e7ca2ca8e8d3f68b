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
    // A closed set's choices belong on the line that refuses a value outside it.
    if let Some(values) = lines.find_map(|l| {
        l.strip_prefix("[possible values: ")
            .and_then(|v| v.strip_suffix(']'))
    }) {
        first = format!("{first} (one of: {values})");
    }
    first
}

/// A number as a message shows it: the shortest digits that read back as the same value,
/// whole numbers without a fraction, and an exponent once the digits would run long
/// (`1e300`, not three hundred digits; `18446744073709551615` for 2⁶⁴ − 1 read as a float is
/// `1.8446744073709552e19`, which is what the value is).
pub fn number(v: f64) -> String {
    let a = v.abs();
    if v.is_finite() && a != 0.0 && !(1e-6..1e15).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// What kind of file `meta` is, for a message.
fn kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_char_device() || t.is_block_device() {
        "a device"
    } else {
        "not a regular file"
    }
}

/// Checks an output path before it is opened: it must not exist yet or be a regular file
/// (a FIFO would block the open until some reader came, a device or a directory is not a place
/// for a `what`).
pub fn check_output_file(path: &std::path::Path, what: &str) -> Result<(), UsageError> {
    match std::fs::metadata(path) {
        Ok(meta) if !meta.is_file() => Err(UsageError(format!(
            "{} is {}: give a regular file for the {what}",
            path.display(),
            kind(&meta)
        ))),
        _ => Ok(()),
    }
}

/// Checks an output directory before anything is written in it: it must not exist yet or be
/// a directory.
pub fn check_output_dir(path: &std::path::Path, what: &str) -> Result<(), UsageError> {
    match std::fs::metadata(path) {
        Ok(meta) if !meta.is_dir() => Err(UsageError(format!(
            "{} is {}: give a directory for the {what}",
            path.display(),
            kind(&meta)
        ))),
        _ => Ok(()),
    }
}

/// `eprintln!` in one write. The swarm's processes share a standard error (a world and the
/// agents it starts, a script's whole swarm), and `eprintln!` writes a line in pieces, so lines
/// printed at once by several of them came out cut into each other.
#[macro_export]
macro_rules! eline {
    ($($arg:tt)*) => {
        $crate::usage::write_line_to_stderr(&::std::format!($($arg)*))
    };
}

/// Writes `line` and a newline to standard error in one write; see [`eline!`].
pub fn write_line_to_stderr(line: &str) {
    let mut bytes = String::with_capacity(line.len() + 1);
    bytes.push_str(line);
    bytes.push('\n');
    let _ = std::io::Write::write_all(&mut std::io::stderr(), bytes.as_bytes());
}

/// What a panic said: its message, when it gave one as text.
pub fn panic_text(payload: &(dyn std::any::Any + Send)) -> &str {
    payload
        .downcast_ref::<&str>()
        .copied()
        .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("a panic")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short_and_exact() {
        assert_eq!(number(1e300), "1e300");
        assert_eq!(number(1.7e308), "1.7e308");
        assert_eq!(
            number(18_446_744_073_709_551_615_u64 as f64),
            "1.8446744073709552e19"
        );
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(3600.0), "3600");
        assert_eq!(number(-2e-9), "-2e-9");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(0.0), "0");
    }

    #[test]
    fn output_paths_that_are_not_files_or_directories_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("fifo");
        assert!(
            std::process::Command::new("mkfifo")
                .arg(&fifo)
                .status()
                .unwrap()
                .success()
        );
        let file = dir.path().join("file");
        std::fs::write(&file, b"x").unwrap();
        let absent = dir.path().join("absent");
        for ok in [&file, &absent] {
            assert!(check_output_file(ok, "record").is_ok());
        }
        for (bad, said) in [
            (fifo.as_path(), "a FIFO"),
            (std::path::Path::new("/dev/null"), "a device"),
            (dir.path(), "a directory"),
        ] {
            let e = check_output_file(bad, "record").unwrap_err().0;
            assert!(e.contains(said) && e.contains("record"), "{e}");
        }
        assert!(check_output_dir(dir.path(), "report").is_ok());
        assert!(check_output_dir(&absent, "report").is_ok());
        let e = check_output_dir(&fifo, "report").unwrap_err().0;
        assert!(e.contains("a FIFO"), "{e}");
    }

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
        assert_eq!(
            one_line(
                "error: invalid value 'x' for '--rng <RNG>'\n  [possible values: dissertation, per-robot]\n\nFor more information, try '--help'."
            ),
            "invalid value 'x' for '--rng <RNG>' (one of: dissertation, per-robot)"
        );
    }
}
