#!/usr/bin/env bash
# A bounded chaos soak of a live swarm: random kills, hangs and restarts of agents for a set
# number of ticks; then it stops by itself and prints faults injected and detected, detection
# and rejoin latency, ticks lost (must be 0) and files left (must be 0).
#
#   scripts/chaos.sh [--robots N] [--ticks T] [--rate HZ] [--seed S] [--every MS] [--far F] [--world-kills K]
#
# --far F puts the last F robots on a second "host" (their own domain, behind a bridge pair)
# and adds host losses (the far bridge is killed and comes back) and link cuts of 1-3 s, after
# which the far robots must rejoin by themselves. As root the two hosts are network namespaces
# joined by a veth pair, cut with `ip link set … down`; elsewhere, loopback through a relay.
#
# --world-kills K records the run with checkpoints and kills its world K times (SIGKILL); each
# time the soak resumes it (run --resume) and the waiting agents join the resumed run. With
# --every 0 (no agent faults) the run must end with the uninterrupted run's digest.
#
# Defaults: 8 robots, 6000 ticks at 200 Hz (30 s), a fault every ~400 ms, seed 1.
# Exit code 0 when every fault was detected, no tick was lost and nothing was left behind.
set -euo pipefail
if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
    sed -n '2,18p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
fi
cd "$(dirname "$0")/.."
scripts/build.sh swarm-world swarm-agent swarm-bridge swarm-tests
exec target/release/chaos "$@"
