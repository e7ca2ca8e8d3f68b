#!/usr/bin/env bash
# Benchmarks of the project, printing ratios measured in the same run.
#   scripts/bench.sh            all benchmarks
#   scripts/bench.sh --help     this text
set -euo pipefail
if [[ "${1:-}" == "--help" || "${1:-}" == "-h" ]]; then
    sed -n '2,4p' "$0" | sed 's/^# \{0,1\}//'
    exit 0
fi
cd "$(dirname "$0")/.."
cargo bench -p swarm-world --bench in_process
