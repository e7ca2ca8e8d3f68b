//! Trust against what shares the machine: processes of other users (run under `setpriv`), and
//! processes of the swarm's own user that overwrite what the swarm shares with them. Every
//! test uses its own swarm name and uids of its own, reaps every process it starts and removes
//! what it made in `/dev/shm`.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use swarm_tests::{
    ChildGuard, LONG_RUN, Tmux, assert_swarm_clean, bin, events_of, in_process_digest,
    spawned_run_args, spawned_world, summary, unique_swarm, wait_until,
};

/// `program args…` run as uid and gid `uid`, with no supplementary groups.
fn as_user(uid: u32, program: &Path, args: &[&str]) -> Command {
    let mut cmd = Command::new("setpriv");
    cmd.arg(format!("--reuid={uid}"))
        .arg(format!("--regid={uid}"))
        .arg("--clear-groups")
        .arg(program)
        .args(args);
    cmd
}

/// Removes every `/dev/shm/swarm-<uid>…` directory and every segment the test's other users
/// own in `/dev/shm`, however the test ends (a test that fails kills their processes, which
/// then clean nothing up).
struct UserDirs(Vec<u32>);

impl UserDirs {
    fn of(uid: u32) -> Vec<PathBuf> {
        let stem = format!("swarm-{uid}");
        std::fs::read_dir("/dev/shm")
            .unwrap()
            .filter_map(Result::ok)
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n == stem || n.starts_with(&format!("{stem}."))
            })
            .map(|e| e.path())
            .collect()
    }
}

impl Drop for UserDirs {
    fn drop(&mut self) {
        use std::os::unix::fs::MetadataExt as _;
        for &uid in &self.0 {
            for dir in Self::of(uid) {
                let _ = std::fs::remove_dir_all(dir);
            }
        }
        for entry in std::fs::read_dir("/dev/shm")
            .unwrap()
            .filter_map(Result::ok)
        {
            let owned = entry
                .metadata()
                .is_ok_and(|m| m.is_file() && self.0.contains(&m.uid()));
            if owned {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

fn chmod(path: &Path, mode: u32) {
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// The world claim of `owner`'s one swarm, in a directory of the owner's other than `squat`,
/// once every process of the swarm (the world and flock-2d's 4 robots) has claimed its name:
/// none is left to start later and close the directory again (a process of the owner's makes
/// a directory of the owner's private when it first looks at it).
fn owner_claim(owner: u32, squat: &Path) -> Option<PathBuf> {
    let dir = UserDirs::of(owner).into_iter().find(|d| d != squat)?;
    std::fs::read_dir(&dir)
        .ok()?
        .filter_map(Result::ok)
        .map(|s| s.path().join("claims"))
        .find(|claims| {
            ["world", "agent-1", "agent-2", "agent-3", "agent-4"]
                .iter()
                .all(|n| claims.join(n).exists())
        })
        .map(|claims| claims.join("world"))
}

#[test]
fn issue_21_another_user_gets_nothing_from_a_swarm_and_blocks_none_of_its_names() {
    if !rustix::process::geteuid().is_root() {
        eprintln!("skipped: only root can run the swarm and its intruders as other users");
        return;
    }
    // The swarm's user, a squatter and an intruder, each a uid of this test's own.
    let (owner, squatter, intruder) = (65_531, 65_532, 65_534);
    let _cleanup = UserDirs(vec![owner, squatter]);
    // The squatter takes the owner's directory name first, open to all.
    let squat = Path::new("/dev/shm").join(format!("swarm-{owner}"));
    let status = as_user(
        squatter,
        Path::new("mkdir"),
        &["-m", "0777", squat.to_str().unwrap()],
    )
    .status()
    .unwrap();
    assert!(
        status.success(),
        "the squatter could not make {}",
        squat.display()
    );

    let swarm = unique_swarm("users");
    let args = [
        "--preset", "flock-2d", "--steps", "600", "--seed", "9", "--rate", "150",
    ];
    let run = spawned_run_args(&swarm, &args);
    let world = ChildGuard::spawn(as_user(owner, &bin("swarm-world"), &run), "world");
    // The owner's swarm went to a directory of the owner's own, past the squatter's.
    let mut claim = PathBuf::new();
    let found = wait_until(Duration::from_secs(60), || {
        owner_claim(owner, &squat).is_some_and(|c| {
            claim = c;
            true
        })
    });
    assert!(
        found,
        "no world claim of uid {owner}: {}",
        world.stderr_so_far()
    );
    let private = claim.ancestors().nth(3).unwrap().to_owned();
    assert_eq!(
        private,
        Path::new("/dev/shm").join(format!("swarm-{owner}.1"))
    );
    let mode = std::fs::metadata(&private).unwrap().permissions().mode();
    assert_eq!(mode & 0o777, 0o700, "{}", private.display());

    let steal = |what: &str| {
        let out = as_user(
            intruder,
            &bin("intruder"),
            &["steal", claim.to_str().unwrap()],
        )
        .output()
        .unwrap();
        let said = String::from_utf8_lossy(&out.stdout).trim().to_owned();
        (out.status.code(), format!("{what}: {said}"))
    };
    // The user's directory keeps the intruder from the name.
    let (code, said) = steal("through the directory");
    assert_eq!(code, Some(3), "{said}");
    assert!(said.contains("refused"), "{said}");
    // With every directory on the way opened, the holder itself refuses by credentials, and
    // hands nothing over.
    let swarm_dir = claim.parent().unwrap().parent().unwrap();
    for (path, mode) in [
        (private.as_path(), 0o711),
        (swarm_dir, 0o751),
        (claim.parent().unwrap(), 0o711),
        (claim.as_path(), 0o777),
    ] {
        chmod(path, mode);
    }
    let (code, said) = steal("to the holder");
    assert_eq!(code, Some(4), "{said}");
    chmod(&private, 0o700);

    let out = world.wait(LONG_RUN);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains(&format!("uid {intruder}")) && stderr.contains("refused"),
        "the world did not say whom it refused: {stderr}"
    );
    let s = summary(&out);
    assert_eq!(s["trajectory_digest"], in_process_digest(&args).as_str());
    assert!(events_of(&s, "hung").is_empty(), "{s}");
}

/// `uid`'s node counters of `swarm` in `/dev/shm` (the one file there whose name iceoryx2
/// derives from the prefix alone), with their permission bits.
fn node_counters(uid: u32, swarm: &str) -> Vec<(String, u32)> {
    use std::os::unix::fs::MetadataExt as _;
    let mark = format!("-{swarm}_");
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let meta = e.metadata().ok()?;
            (meta.uid() == uid && name.contains(&mark) && name.ends_with(".global_mgmt"))
                .then(|| (name, meta.mode() & 0o777))
        })
        .collect()
}

#[test]
fn issue_21_a_name_another_user_saw_in_dev_shm_blocks_no_later_run() {
    if !rustix::process::geteuid().is_root() {
        eprintln!("skipped: only root can run the swarm and its squatter as other users");
        return;
    }
    // Root opens any file whatever its mode, so the swarm runs as a user of its own.
    let (owner, squatter) = (65_529, 65_530);
    let _cleanup = UserDirs(vec![owner, squatter]);
    let swarm = unique_swarm("squat");
    let args = [
        "--preset", "flock-2d", "--steps", "300", "--seed", "6", "--rate", "150",
    ];
    let run = |what: &str| {
        let all = spawned_run_args(&swarm, &args);
        let world = ChildGuard::spawn(as_user(owner, &bin("swarm-world"), &all), what);
        // What another user sees while the swarm runs: its node counter, closed to others once
        // the world holds its node.
        let mut seen = Vec::new();
        let closed = wait_until(Duration::from_secs(60), || {
            seen = node_counters(owner, &swarm);
            !seen.is_empty() && seen.iter().all(|(_, mode)| *mode == 0o600)
        });
        assert!(
            closed,
            "{what}: node counters {seen:?}: {}",
            world.stderr_so_far()
        );
        let s = summary(&world.wait(LONG_RUN));
        assert_eq!(
            s["trajectory_digest"],
            in_process_digest(&args).as_str(),
            "{what}"
        );
        seen.into_iter().map(|(name, _)| name).collect::<Vec<_>>()
    };
    let first = run("first run");
    // The squatter takes every name it saw, closed to everyone else, once the run is over and
    // its files are gone (the sticky bit of /dev/shm keeps the swarm's user from removing them).
    let paths: Vec<String> = first.iter().map(|n| format!("/dev/shm/{n}")).collect();
    assert!(wait_until(Duration::from_secs(30), || paths
        .iter()
        .all(|p| !Path::new(p).exists())));
    let mut touch: Vec<&str> = vec!["-c", "umask 077 && touch \"$@\"", "squat"];
    touch.extend(paths.iter().map(String::as_str));
    let status = as_user(squatter, Path::new("sh"), &touch).status().unwrap();
    assert!(status.success());
    assert!(paths.iter().all(|p| Path::new(p).exists()));
    // The next run draws a new generation: the names are new, and the run is whole.
    let second = run("second run");
    assert!(
        second.iter().all(|n| !first.contains(n)),
        "{first:?} {second:?}"
    );
}

#[test]
fn issue_21_a_doorbell_overwritten_by_the_swarms_own_user_costs_no_robot() {
    // The intruder is handed the page like any agent, and writes junk over the expected
    // answers and the spin hint for as long as the run lasts: the world may take longer for a
    // tick, never wait for good, and evict nobody.
    let swarm = unique_swarm("tamper");
    let args = ["--preset", "flock-2d", "--steps", "3000", "--seed", "4"];
    let mut cmd = Command::new(bin("intruder"));
    cmd.args(["tamper", &swarm, "600"]);
    let tamperer = ChildGuard::spawn(cmd, "intruder");
    let s = summary(&spawned_world(&swarm, &args).wait(LONG_RUN));
    // It stops once the world is gone, and says how many times it wrote.
    let out = tamperer.wait(Duration::from_secs(30));
    let writes: u64 = String::from_utf8_lossy(&out.stdout)
        .trim()
        .parse()
        .unwrap_or(0);
    assert!(writes > 100, "the intruder wrote {writes} times: {out:?}");
    assert_eq!(s["trajectory_digest"], in_process_digest(&args).as_str());
    for kind in ["hung", "quarantined", "evicted", "died"] {
        assert!(events_of(&s, kind).is_empty(), "{kind}: {s}");
    }
    assert_swarm_clean(&swarm);
}

/// The swarm's segments in `/dev/shm` whose names end in `suffix`.
fn segments(swarm: &str, suffix: &str) -> Vec<PathBuf> {
    let prefix = swarm_ipc::domain::file_prefix(&swarm_tests::swarm_name(swarm));
    std::fs::read_dir("/dev/shm")
        .unwrap()
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with(&prefix) && n.ends_with(suffix)
        })
        .collect()
}

/// Sends SIGKILL to every process of `swarm` there is now.
fn kill_every_process_of(swarm: &str) {
    for pid in swarm_tests::processes_of(swarm) {
        let _ = Command::new("kill")
            .args(["-KILL", &pid.to_string()])
            .status();
    }
}

/// Runs `swarm-world clean --swarm SWARM`, which must succeed and leave nothing.
fn cleaned_by_clean(swarm: &str) {
    let out = swarm_tests::world(&["clean", "--swarm", swarm])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_swarm_clean(swarm);
}

/// Kills every process of `swarm` (`world` among them) with SIGKILL, so that none cleans up,
/// and waits until all are gone. The kill is repeated until none is left: a world killed while
/// it starts its agents may have started one more after the first look.
fn kill_outright(swarm: &str, world: ChildGuard) {
    let kill_all = || kill_every_process_of(swarm);
    kill_all();
    let _ = world.wait(Duration::from_secs(30));
    assert!(
        wait_until(Duration::from_secs(30), || {
            kill_all();
            swarm_tests::processes_of(swarm).is_empty()
        }),
        "processes of {swarm} outlived SIGKILL: {:?}",
        swarm_tests::processes_of(swarm)
    );
}

#[test]
fn issue_21_what_a_killed_swarm_left_damaged_is_removed_by_the_next_world_and_by_clean() {
    for healer in ["world", "clean"] {
        let swarm = unique_swarm("damaged");
        let mut live = spawned_world(&swarm, &["--robots", "4", "--live", "--rate", "100"]);
        swarm_tests::wait_for_tick(&swarm, 5, &mut live);
        // Killed outright, every process of it: nothing cleaned up.
        kill_outright(&swarm, live);
        // Then damaged: service files cut short, connections filled with junk.
        let dynamic = segments(&swarm, ".dynamic");
        assert!(!dynamic.is_empty(), "no .dynamic file of {swarm}");
        for f in &dynamic {
            std::fs::OpenOptions::new()
                .write(true)
                .open(f)
                .unwrap()
                .set_len(10)
                .unwrap();
        }
        for f in segments(&swarm, ".connection") {
            let len = std::fs::metadata(&f).unwrap().len();
            let junk: Vec<u8> = (0..len).map(|i| (i * 131 + 7).to_le_bytes()[0]).collect();
            std::fs::write(&f, junk).unwrap();
        }
        if healer == "clean" {
            cleaned_by_clean(&swarm);
        }
        let args = ["--preset", "flock-2d", "--steps", "300", "--seed", "2"];
        let mut run = spawned_world(&swarm, &args);
        assert!(
            wait_until(LONG_RUN, || !run.is_running()),
            "{healer}: the next world never ended: {}",
            run.stderr_so_far()
        );
        let s = summary(&run.wait(Duration::from_secs(10)));
        assert_eq!(
            s["trajectory_digest"],
            in_process_digest(&args).as_str(),
            "{healer}"
        );
        assert_swarm_clean(&swarm);
    }
}

/// Kills what is left of a swarm and removes its files when dropped.
struct CleanedAtEnd(String);

impl Drop for CleanedAtEnd {
    fn drop(&mut self) {
        kill_every_process_of(&self.0);
        let _ = wait_until(Duration::from_secs(20), || {
            swarm_tests::processes_of(&self.0).is_empty()
        });
        let _ = swarm_tests::world(&["clean", "--swarm", &self.0]).output();
    }
}

/// Damages a live 4-robot swarm under its monitor with `damage` (given the swarm's name) and
/// checks how it ends: the world with exit 1, every process's last words in one line each and
/// no panic's backtrace, the monitor with its terminal as it found it, and nothing left once
/// `clean` has run. Gives the world's standard error (which its agents share).
fn damaged_under_its_monitor(name: &str, damage: &dyn Fn(&str)) -> String {
    let swarm = unique_swarm(name);
    // Whatever the damage left goes however the test ends (a failed check included).
    let _cleaned = CleanedAtEnd(swarm.clone());
    let live = spawned_world(&swarm, &["--robots", "4", "--live", "--rate", "50"]);
    // The monitor's exit code and the terminal's mode are shown once it has gone.
    let monitor = bin("swarm-monitor");
    let tmux = in_terminal_then_status(&format!("{} --swarm {swarm}", monitor.display()));
    assert!(
        wait_until(Duration::from_secs(60), || tmux
            .screen()
            .contains("robots 4/4")),
        "{}",
        tmux.screen()
    );
    damage(&swarm);
    let out = live.wait(Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    for line in err.lines().filter(|l| !l.trim().is_empty()) {
        assert!(
            line.starts_with("swarm-") && !line.contains("panicked"),
            "not one line of ours: {line}\n{err}"
        );
    }
    // The monitor either met the damage too, or saw its world go; either way it leaves the
    // terminal as it found it.
    let ended = |s: &str| s.contains("exit ");
    if !wait_until(Duration::from_secs(20), || ended(&tmux.screen())) {
        tmux.keys(&["q"]);
    }
    let mut screen = String::new();
    assert!(
        wait_until(Duration::from_secs(20), || {
            screen = tmux.screen();
            ended(&screen) && screen.lines().any(|l| l.trim() == "icanon")
        }),
        "the monitor did not end with its terminal in cooked mode:\n{screen}"
    );
    assert!(
        screen.contains("exit 0") || screen.contains("exit 1"),
        "{screen}"
    );
    assert!(!screen.contains("panicked"), "{screen}");
    drop(tmux);
    assert!(wait_until(Duration::from_secs(20), || {
        swarm_tests::processes_of(&swarm).is_empty()
    }));
    cleaned_by_clean(&swarm);
    err
}

#[test]
fn issue_21_segments_cut_short_under_a_live_swarm_end_each_process_in_one_line() {
    // Every data segment cut to nothing: the next access to one is a SIGBUS in whoever maps it.
    let err = damaged_under_its_monitor("cut", &|swarm| {
        let data = segments(swarm, ".data");
        assert!(!data.is_empty(), "no .data file of {swarm}");
        for f in &data {
            std::fs::OpenOptions::new()
                .write(true)
                .open(f)
                .unwrap()
                .set_len(0)
                .unwrap();
        }
    });
    assert!(
        err.contains("swarm-world: a shared-memory file of the swarm was cut short"),
        "{err}"
    );
}

#[test]
fn issue_21_junk_in_a_live_swarms_connections_ends_each_process_in_one_line() {
    // Every connection between ports overwritten: iceoryx2 reads wild offsets and lengths, and
    // panics or faults inside itself.
    damaged_under_its_monitor("junk", &|swarm| {
        let connections = segments(swarm, ".connection");
        assert!(!connections.is_empty(), "no .connection file of {swarm}");
        for f in &connections {
            let len = std::fs::metadata(f).unwrap().len();
            let junk: Vec<u8> = (0..len)
                .map(|i| (i.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> 56).to_le_bytes()[0])
                .collect();
            std::fs::write(f, junk).unwrap();
        }
    });
}

/// `program` run in a terminal through a shell that then shows its exit code and whether the
/// terminal is back in cooked mode.
fn in_terminal_then_status(program: &str) -> Tmux {
    Tmux::start(
        &format!(
            "sh -c '{program}; echo exit $?; stty -a | tr -s \"; \" \"\\n\" | grep -x -e -icanon -e icanon; sleep 600'"
        ),
        160,
        40,
    )
}

#[test]
fn issue_21_a_segment_cut_short_under_a_process_in_raw_mode_gives_one_line_and_the_terminal_back() {
    let tmux = in_terminal_then_status(&bin("cut_short").display().to_string());
    let mut screen = String::new();
    assert!(
        wait_until(Duration::from_secs(30), || {
            screen = tmux.screen();
            screen.contains("exit ") && screen.lines().any(|l| l.trim().ends_with("icanon"))
        }),
        "{screen}"
    );
    assert!(screen.contains("exit 1"), "{screen}");
    assert!(
        screen.contains("cut-short: a shared-memory file of the swarm was cut short"),
        "{screen}"
    );
    assert!(
        screen.lines().any(|l| l.trim() == "icanon"),
        "raw mode was left on:\n{screen}"
    );
    // Out of the alternate screen: what the shell printed is on the normal one.
    assert!(
        !screen.contains("raw mode on the alternate screen"),
        "{screen}"
    );
}

#[test]
fn issue_21_clean_all_heals_a_domain_whose_swarms_died_damaged() {
    let domain = format!("t-heal-{}", std::process::id());
    let in_domain = |mut cmd: Command| {
        cmd.env("SWARM_DOMAIN", &domain);
        cmd
    };
    let swarm = unique_swarm("heal");
    let mut cmd = swarm_tests::processes_world(
        &swarm,
        &["--spawn-agents", "--robots", "3", "--live", "--rate", "100"],
    );
    cmd.env("SWARM_DOMAIN", &domain);
    let live = ChildGuard::spawn(cmd, "world");
    // Its segments carry the swarm's name; wait for them, then kill every process outright.
    let marker = format!("-{swarm}_");
    let files = || -> Vec<PathBuf> {
        std::fs::read_dir("/dev/shm")
            .unwrap()
            .filter_map(Result::ok)
            .map(|e| e.path())
            .filter(|p| p.to_string_lossy().contains(&marker))
            .collect()
    };
    assert!(wait_until(LONG_RUN, || files()
        .iter()
        .any(|f| f.to_string_lossy().ends_with(".dynamic"))));
    kill_outright(&swarm, live);
    for f in files()
        .iter()
        .filter(|f| f.to_string_lossy().ends_with(".dynamic"))
    {
        std::fs::OpenOptions::new()
            .write(true)
            .open(f)
            .unwrap()
            .set_len(10)
            .unwrap();
    }
    let out = in_domain(swarm_tests::world(&["clean", "--all"]))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // It says what it removed: the killed processes' nodes and files.
    let line = said
        .lines()
        .find(|l| l.starts_with(&format!("swarm '{swarm}': removed ")))
        .unwrap_or_else(|| panic!("{said}"));
    assert!(line.ends_with("; nothing left in shared memory"), "{said}");
    assert!(!line.contains(" and 0 files"), "{said}");
    assert!(files().is_empty(), "{:?}", files());
    let out = in_domain(swarm_tests::world(&["clean", "--all"]))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("no swarm of yours"));
}
