#!/usr/bin/env bash
# Remakes the study figures in docs/figures/ (and their tables beside them) with the release
# build: every figure the README shows of a study, from one command.
#
#   scripts/figures.sh [--seeds S]   S seeds per case (default: the studies' own, 30)
#   scripts/figures.sh --sizes-only   only the tables of the larger swarms (below)
#   scripts/figures.sh --help        this text
#
# Writes docs/figures/study-NAME.png and study-NAME.md for sensing, heterogeneity, speed, f3,
# dynamics, loss, range, schedule and laws, and study-boids-sensing: the sensing study asked of boids
# (examples/boids), a flock with an order to lose. Every study is also run at 16 and 64 robots
# (random starts scaled with √N): their tables are docs/figures/study-NAME-n16.md and -n64.md. (docs/figures/monitor.png is a screenshot of the live monitor, not remade here.)
set -euo pipefail
usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
seeds=()
sizes_only=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seeds) [[ $# -ge 2 ]] || { echo "figures.sh: --seeds needs a number" >&2; exit 2; }
                 seeds=(--seeds "$2"); shift 2 ;;
        --sizes-only) sizes_only=1; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "figures.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    esac
done
cd "$(dirname "$0")/.."
scripts/build.sh swarm-world swarm-boids
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
studies="sensing heterogeneity speed f3 dynamics loss range schedule laws"
if [[ $sizes_only == 0 ]]; then
    for study in $studies; do
        target/release/swarm-world study "$study" "${seeds[@]}" --out "$work"
        cp "$work/$study.png" "docs/figures/study-$study.png"
        # The table names its figure beside it.
        sed "s/($study.png)/(study-$study.png)/" "$work/$study.md" > "docs/figures/study-$study.md"
    done
    target/release/swarm-boids study sensing "${seeds[@]}" --out "$work/boids"
    cp "$work/boids/sensing.png" docs/figures/study-boids-sensing.png
    sed "s/(sensing.png)/(study-boids-sensing.png)/" "$work/boids/sensing.md" > docs/figures/study-boids-sensing.md
fi
for n in 16 64; do
    for study in $studies; do
        target/release/swarm-world study "$study" --robots "$n" "${seeds[@]}" --out "$work/n$n"
        # Only the table is kept: its figure is one command away.
        sed "s|^!\[.*($study.png)\$|(The figure: \`swarm-world study $study --robots $n --out DIR\`.)|" \
            "$work/n$n/$study.md" > "docs/figures/study-$study-n$n.md"
    done
done
echo "figures.sh: docs/figures/study-*.{png,md} remade"
