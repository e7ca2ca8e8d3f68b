#!/usr/bin/env bash
# One swarm split over two "hosts" on this machine: two iceoryx2 domains that share no memory,
# joined by two swarm-bridge processes over TCP on 127.0.0.1, as two real machines would be.
#
#   scripts/two-hosts.sh [-n N] [--port P] [--swarm NAME] [--debug] [-- world args…]
#
#   -n N            robots (default 4): host A runs the world and robots 1..⌈N/2⌉, host B the rest
#   --port P        the TCP port of host A's bridge (default 17447)
#   --swarm NAME    swarm name (default two-hosts)
#   --debug         use the debug build instead of the release build
#   -- …            more `swarm-world run` flags, e.g. -- --steps 600 --json
#                   (without --steps or --tmax the swarm runs until Ctrl-C)
#
# Prints what the world prints (so `-- --steps 600 --json` ends with the world's JSON) and exits
# with the world's exit code. The bridges' and agents' output goes to
# ${TMPDIR:-/tmp}/two-hosts-NAME.log. Ctrl-C stops everything and leaves nothing behind in
# either domain. Builds what is missing first.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }

n=4
port=17447
swarm=two-hosts
profile=release
while [[ $# -gt 0 ]]; do
    case "$1" in
        -n) n=${2:?-n needs a number}; shift 2 ;;
        --port) port=${2:?--port needs a number}; shift 2 ;;
        --swarm) swarm=${2:?--swarm needs a name}; shift 2 ;;
        --debug) profile=debug; shift ;;
        -h|--help) usage; exit 0 ;;
        --) shift; break ;;
        *) echo "two-hosts.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    esac
done
if ! [[ "$n" =~ ^[0-9]+$ ]] || (( n < 2 )); then
    echo "two-hosts.sh: -n $n: two hosts need at least 2 robots" >&2
    exit 2
fi
if ! [[ "$port" =~ ^[0-9]+$ ]] || (( port < 1 || port > 65535 )); then
    echo "two-hosts.sh: --port $port: expected 1 to 65535" >&2
    exit 2
fi

root=$(cd "$(dirname "$0")/.." && pwd)
bin="${CARGO_TARGET_DIR:-$root/target}/$profile"
[[ -x "$bin/swarm-bridge" ]] ||
    echo "two-hosts.sh: building the swarm ($profile); the first build takes a few minutes" >&2
debug=(); [[ "$profile" == debug ]] && debug=(--debug)
"$root/scripts/build.sh" "${debug[@]}" swarm-world swarm-agent swarm-bridge

# Host A is this machine's default domain; host B its own.
domain_b="two-hosts-b"
half=$(( (n + 1) / 2 ))
log="${TMPDIR:-/tmp}/two-hosts-$swarm.log"
: > "$log"

world_args=(run --backend processes --swarm "$swarm" --robots "$n" --topology relay)
"$bin/swarm-world" "${world_args[@]}" "$@" --print-config >/dev/null

pids=()
stop_all() {
    trap - INT TERM EXIT
    # Every background job too: a signal that lands between starting a process and noting its
    # pid must not leave that process behind.
    local job
    for job in $(jobs -p); do pids+=("$job"); done
    kill -TERM "${pids[@]}" 2>/dev/null || true
    for _ in $(seq 40); do
        alive=0
        for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
        (( alive )) || break
        sleep 0.05
    done
    kill -KILL "${pids[@]}" 2>/dev/null || true
    wait 2>/dev/null || true
    "$bin/swarm-world" clean --swarm "$swarm" >/dev/null 2>&1 || true
    "$bin/swarm-world" clean --swarm "$swarm" --domain "$domain_b" >/dev/null 2>&1 || true
}
trap 'stop_all; exit 130' INT TERM
trap stop_all EXIT

# Host A: the world, its bridge (listening), robots 1..half.
"$bin/swarm-world" "${world_args[@]}" "$@" &
world=$!
pids+=("$world")
"$bin/swarm-bridge" --swarm "$swarm" --listen "tcp/127.0.0.1:$port" 2>>"$log" &
pids+=("$!")
for ((i = 1; i <= half; i++)); do
    "$bin/swarm-agent" --swarm "$swarm" --id "$i" 2>>"$log" &
    pids+=("$!")
done
# Host B: its bridge (connecting), robots half+1..n.
"$bin/swarm-bridge" --swarm "$swarm" --connect "tcp/127.0.0.1:$port" \
    --robots "$((half + 1))-$n" --domain "$domain_b" --host host-b 2>>"$log" &
pids+=("$!")
for ((i = half + 1; i <= n; i++)); do
    "$bin/swarm-agent" --swarm "$swarm" --id "$i" --domain "$domain_b" 2>>"$log" &
    pids+=("$!")
done

status=0
wait "$world" || status=$?
exit "$status"
