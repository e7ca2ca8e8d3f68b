#!/usr/bin/env bash
# Benchmarks of the project, printing ratios measured in the same run.
#   scripts/bench.sh              all benchmarks
#   scripts/bench.sh in_process   the in-process simulator against the original's speed
#   scripts/bench.sh scale [N..]  the in-process simulator at 64 to 100,000 robots (or N): grid, threads
#   scripts/bench.sh lockstep     multi-process ticks/s against a bare iceoryx2 barrier
#   scripts/bench.sh monitor      the monitor's frame time with 4, 64 and 256 robots
#   scripts/bench.sh two_hosts    one relay swarm in one domain against two domains and bridges
#   scripts/bench.sh --help       this text
set -euo pipefail
if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
    sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
fi
cd "$(dirname "$0")/.."
which=${1:-all}
shift || true
if [[ $# -gt 0 && "$which" != scale ]]; then
    echo "bench.sh: only 'scale' takes swarm sizes (see --help)" >&2
    exit 2
fi
case "$which" in
    all|in_process|scale|lockstep|monitor|two_hosts) ;;
    *) echo "bench.sh: unknown benchmark '$which' (see --help)" >&2; exit 2 ;;
esac
if [[ "$which" == all || "$which" == in_process ]]; then
    cargo bench -p swarm-lab --bench in_process
fi
if [[ "$which" == all || "$which" == scale ]]; then
    cargo bench -p swarm-lab --bench scale -- "$@"
fi
if [[ "$which" == all || "$which" == lockstep ]]; then
    # The lockstep bench runs the release binaries as separate processes.
    scripts/build.sh swarm-world swarm-agent
    cargo bench -p swarm-tests --bench lockstep
fi
if [[ "$which" == all || "$which" == two_hosts ]]; then
    scripts/build.sh swarm-world swarm-agent swarm-bridge
    cargo bench -p swarm-tests --bench two_hosts
fi
if [[ "$which" == all || "$which" == monitor ]]; then
    cargo bench -p swarm-monitor --bench frame
fi
