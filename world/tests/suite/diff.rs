//! `swarm-world diff A.rec B.rec`: where two runs part.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::path::Path;
use std::process::{Command, Output};

fn world(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarm-world"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the configuration `toml` in-process with a record at `rec`.
fn recorded(dir: &Path, name: &str, toml: &str) -> String {
    let cfg = dir.join(format!("{name}.toml"));
    std::fs::write(&cfg, toml).unwrap();
    let rec = dir.join(format!("{name}.rec"));
    let out = world(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--record",
        rec.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    rec.to_str().unwrap().to_owned()
}

/// The first (step, id) at which two CSV exports of records differ.
fn first_csv_difference(dir: &Path, a: &str, b: &str) -> (u64, u32) {
    let csv = |rec: &str, name: &str| {
        let path = dir.join(name);
        let out = world(&["export", rec, "--csv", path.to_str().unwrap()]);
        assert!(out.status.success());
        std::fs::read_to_string(path).unwrap()
    };
    let (ca, cb) = (csv(a, "a.csv"), csv(b, "b.csv"));
    let (la, lb) = (
        ca.lines().collect::<Vec<_>>(),
        cb.lines().collect::<Vec<_>>(),
    );
    let row = la.iter().zip(&lb).position(|(x, y)| x != y).unwrap();
    let mut fields = la[row].split(',');
    (
        fields.next().unwrap().parse().unwrap(),
        fields.next().unwrap().parse().unwrap(),
    )
}

#[test]
fn issue_22_diff_names_the_robot_and_step_where_two_runs_part() {
    let dir = tempfile::tempdir().unwrap();
    let printed = world(&["run", "--robots", "4", "--steps", "300", "--print-config"]);
    let toml = String::from_utf8(printed.stdout).unwrap();
    // B differs from A in robot 3's k1 alone.
    let third = toml.match_indices("[[robots]]").nth(2).unwrap().0;
    let mut other = toml.clone();
    other.insert_str(third + "[[robots]]\n".len(), "k1 = 2.5\n");
    let a = recorded(dir.path(), "a", &toml);
    let again = recorded(dir.path(), "again", &toml);
    let b = recorded(dir.path(), "b", &other);

    let same = world(&["diff", &a, &again]);
    assert!(
        same.status.success(),
        "{}",
        String::from_utf8_lossy(&same.stderr)
    );
    let said = String::from_utf8_lossy(&same.stdout);
    assert!(said.starts_with("identical: 301 steps"), "{said}");
    assert!(!said.contains("configurations differ"), "{said}");

    let apart = world(&["diff", &a, &b]);
    let said = String::from_utf8_lossy(&apart.stdout);
    assert_eq!(apart.status.code(), Some(1), "{said}");
    let (step, id) = first_csv_difference(dir.path(), &a, &b);
    assert_eq!(id, 3, "the CSVs first differ in robot {id}");
    assert!(step > 0);
    assert!(
        said.starts_with(&format!("first difference at step {step}, robot 3, ")),
        "{said}"
    );
    // Only robot 3 has moved differently by then: the others follow one step later.
    assert!(!said.contains("robots differing at that step"), "{said}");
    // And the configurations are shown apart where robot 3's gain was added.
    assert!(
        said.contains("the configurations differ, first at line")
            && said.contains("`k1 = 2.5` in B"),
        "{said}"
    );

    // A record that is not one, or is not there, is bad input.
    let junk = dir.path().join("junk.rec");
    std::fs::write(&junk, b"not a record").unwrap();
    for bad in [junk.to_str().unwrap(), "/nonexistent/x.rec"] {
        let out = world(&["diff", &a, bad]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}
