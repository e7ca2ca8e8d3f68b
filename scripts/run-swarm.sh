#!/usr/bin/env bash
# Starts a live swarm: the world, N agents (one OS process per robot) and the monitor.
#
#   scripts/run-swarm.sh [-n N] [--preset NAME] [--swarm NAME] [--agent-exe PATH] [--debug] [--no-monitor] [-- world args…]
#   scripts/run-swarm.sh --resume RECORD [--swarm NAME] [--agent-exe PATH] [--debug] [--no-monitor] [-- world args…]
#
#   -n N            robots (default 4; 2 for the pair presets)
#   --preset NAME   a preset of `swarm-world presets` (default demo)
#   --swarm NAME    swarm name, so a monitor can attach (default swarm, or $SWARM_NAME)
#   --domain NAME   iceoryx2 domain (default the host's single one, or $SWARM_DOMAIN)
#   --agent-exe P   start P for every robot instead of swarm-agent (a robot of your own, or the
#                   agent under a wrapper); it is given --swarm NAME --id I
#   --debug         use the debug build instead of the release build
#   --no-monitor    no monitor: the world prints a status line every second
#   --resume REC    go on with the run recorded in REC from its last checkpoint, on the same swarm
#                   name: agents still waiting for it join, the world starts the others. The run
#                   must have been started with a length and a record (-- --steps N --record REC;
#                   it checkpoints every 1000 steps unless --checkpoint-every says otherwise).
#   -- …            more `swarm-world run` flags, e.g. -- --rate 0 --steps 6000
#                   (without --steps or --tmax the swarm runs until stopped, in real time
#                   unless --rate says otherwise: 0 is as fast as it goes). With
#                   -- --config FILE the file says the swarm: its robots (-n overrides the
#                   count), its length (add -- --live to run until stopped), and the program
#                   a [[robots]] entry names with agent = "PATH"; the world starts the agents.
#
# With the monitor, q asks whether to stop the swarm (y) or leave it running (n); the world's and
# agents' output goes to ${TMPDIR:-/tmp}/run-swarm-NAME.log.
#
# Ctrl-C (in the monitor too) stops everything within a second and leaves no process and no
# shared-memory file of the swarm behind. A swarm left running survives its terminal. Builds
# what is missing first (scripts/build.sh; the first build takes a few minutes).
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }

n=""
preset=""
swarm=${SWARM_NAME:-swarm}
profile=release
monitor=yes
agent_exe=""
resume=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        -n) n=${2:?-n needs a number}; shift 2 ;;
        --preset) preset=${2:?--preset needs a name}; shift 2 ;;
        --swarm) swarm=${2:?--swarm needs a name}; shift 2 ;;
        --domain) export SWARM_DOMAIN=${2:?--domain needs a name}; shift 2 ;;
        --agent-exe) agent_exe=${2:?--agent-exe needs a path}; shift 2 ;;
        --debug) profile=debug; shift ;;
        --no-monitor) monitor=no; shift ;;
        --resume) resume=${2:?--resume needs a record}; shift 2 ;;
        -h|--help) usage; exit 0 ;;
        --) shift; break ;;
        *) echo "run-swarm.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    esac
done
# A configuration file given to the world says what the swarm is.
config=no
for arg in "$@"; do
    case "$arg" in --config|--config=*) config=yes ;; esac
done
if [[ "$config" == yes && -n "$preset" ]]; then
    echo "run-swarm.sh: --preset $preset and -- --config: the configuration names its own preset" >&2
    exit 2
fi
given_n=$n
preset=${preset:-demo}
if [[ -z "$n" ]]; then
    case "$preset" in pair-*) n=2 ;; *) n=4 ;; esac
fi
if ! [[ "$n" =~ ^[0-9]+$ ]] || (( n < 1 )); then
    echo "run-swarm.sh: -n $n: the number of robots must be a whole number of at least 1" >&2
    exit 2
fi

if [[ -n "$resume" ]] && ! [[ -f "$resume" && -r "$resume" ]]; then
    echo "run-swarm.sh: --resume $resume: not a readable file" >&2
    exit 2
fi
if [[ -n "$agent_exe" ]] && ! [[ -f "$agent_exe" && -x "$agent_exe" ]]; then
    echo "run-swarm.sh: --agent-exe $agent_exe: not an executable file" >&2
    exit 2
fi
root=$(cd "$(dirname "$0")/.." && pwd)
packages=(swarm-world swarm-agent)
[[ -d "$root/monitor" ]] || monitor=no
[[ "$monitor" == yes ]] && packages+=(swarm-monitor)
bin="${CARGO_TARGET_DIR:-$root/target}/$profile"
[[ -x "$bin/swarm-world" ]] ||
    echo "run-swarm.sh: building the swarm ($profile); the first build takes a few minutes" >&2
debug=(); [[ "$profile" == debug ]] && debug=(--debug)
"$root/scripts/build.sh" "${debug[@]}" "${packages[@]}"

pids=()
stop_all() {
    trap - INT TERM EXIT
    # Every background job too: a signal that lands between starting a process and noting its
    # pid must not leave that process behind.
    local job
    for job in $(jobs -p); do pids+=("$job"); done
    # And every process that names this swarm: a pid noted wrong, or a process started as the
    # signal came, is found by what it runs, not by what this script remembers.
    # Builtins only: a fork per process of the machine took seconds on a loaded one.
    local proc argv
    for proc in /proc/[0-9]*; do
        # A process may end between the glob and the read: say nothing of it.
        { mapfile -d '' -t argv < "$proc/cmdline"; } 2>/dev/null || continue
        case " ${argv[*]} " in
            " $bin/swarm-"*" --swarm $swarm "*) pids+=("${proc#/proc/}") ;;
            *" --swarm $swarm --id "*) [[ -n "$agent_exe" || "$config" == yes ]] && pids+=("${proc#/proc/}") ;;
        esac
    done
    kill -TERM "${pids[@]}" 2>/dev/null || true
    # Every process exits on SIGTERM at its next check (at most 200 ms); give them a second.
    for _ in $(seq 20); do
        alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        (( alive )) || break
        sleep 0.05
    done
    kill -KILL "${pids[@]}" 2>/dev/null || true
    wait 2>/dev/null || true
    # Removes what a killed process could not remove itself.
    "$bin/swarm-world" clean --swarm "$swarm" >/dev/null 2>&1 || true
}
trap 'stop_all; exit 130' INT TERM
trap stop_all EXIT

# With the monitor on the terminal, the other processes write to a log instead.
log=/dev/stderr
if [[ "$monitor" == yes ]]; then
    log="${TMPDIR:-/tmp}/run-swarm-$swarm.log"
    : > "$log"
fi

if [[ -n "$resume" ]]; then
    # The record says what the run is; the world starts the agents that are not waiting for it.
    world_args=(run --backend processes --swarm "$swarm" --resume "$resume" --spawn-agents)
    [[ -n "$agent_exe" ]] && world_args+=(--agent-exe "$agent_exe")
    n=0
elif [[ "$config" == yes ]]; then
    # The configuration's robots, each with the program its entry names (or --agent-exe, or
    # swarm-agent): the world starts them, as it does for a resumed run.
    world_args=(run --backend processes --swarm "$swarm" --spawn-agents)
    [[ -n "$given_n" ]] && world_args+=(--robots "$given_n")
    [[ -n "$agent_exe" ]] && world_args+=(--agent-exe "$agent_exe")
    n=0
else
    world_args=(run --backend processes --swarm "$swarm" --preset "$preset" --robots "$n")
    # The original code's subswarm centre (the robot itself plus its peers, divided by the number of
    # peers) reproduces the dissertation's four-robot tables, but drags a larger flock onto one
    # point (every robot stacked within centimetres). A flock of another size than four gets the
    # equations' centre (the mean of the peers), which flocks, unless the world args choose.
    case "$preset $*" in
        pair-*|apf-*|*--center*) ;;
        *) if (( n != 4 )); then
               world_args+=(--center peers)
               echo "run-swarm.sh: $n robots flock with --center peers (the original code's centre collapses a flock of more than four; pass --center dissertation to see it)" >&2
           fi ;;
    esac
fi
if [[ -z "$resume" ]]; then
    # The world checks its arguments before anything starts: a bad preset or flag is its own
    # one-line error on this terminal, with its exit code, not a log line behind a monitor.
    check=0
    "$bin/swarm-world" "${world_args[@]}" "$@" --print-config >/dev/null || check=$?
    (( check == 0 )) || exit "$check"
    # A live swarm runs until stopped, unless the world args give it a length (a configuration
    # file always does: its steps, or its preset's).
    if [[ "$config" == no ]]; then
        case " $* " in
            *" --steps "*|*" --tmax "*|*" --steps="*|*" --tmax="*) ;;
            # Live, it runs in real time (T = 0.01 s) unless told a pace; + and - change it.
            *" --rate "*|*" --rate="*) world_args+=(--live) ;;
            *) world_args+=(--live --rate 100) ;;
        esac
    fi
fi
[[ "$monitor" == yes ]] || world_args+=(--progress)
# The swarm's processes get a session of their own, so closing the terminal (SIGHUP) does not
# kill a swarm the user left running; Ctrl-C still reaches them through this script's trap.
detach=(); command -v setsid >/dev/null && detach=(setsid)
if [[ "$monitor" == yes ]]; then
    "${detach[@]}" "$bin/swarm-world" "${world_args[@]}" "$@" >>"$log" 2>&1 &
else
    "${detach[@]}" "$bin/swarm-world" "${world_args[@]}" "$@" &
fi
world=$!
pids+=("$world")
for ((i = 1; i <= n; i++)); do
    "${detach[@]}" "${agent_exe:-$bin/swarm-agent}" --swarm "$swarm" --id "$i" 2>>"$log" &
    pids+=("$!")
done

status=0
if [[ "$monitor" == yes ]]; then
    "$bin/swarm-monitor" --swarm "$swarm" || status=$?
    if (( status == 10 )); then
        # q, then "leave it running": hand the processes over and go.
        trap - INT TERM EXIT
        disown -a
        echo "run-swarm.sh: swarm '$swarm' left running (pids ${pids[*]}); watch it with" \
             "'$bin/swarm-monitor --swarm $swarm', logs in $log"
        exit 0
    fi
    # The monitor asked the world to stop; give it a moment to print its summary.
    for _ in $(seq 40); do kill -0 "$world" 2>/dev/null || break; sleep 0.05; done
    echo "run-swarm.sh: swarm '$swarm' stopped; its log and summary are in $log"
else
    wait "$world" || status=$?
fi
exit "$status"
