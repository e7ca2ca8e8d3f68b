#!/usr/bin/env bash
# Builds the swarm's binaries: the one build every script uses. The workspace resolves one
# feature set for any package set (hack/Cargo.toml), so whatever this, another script or
# `cargo build --release --workspace` built is reused, never built again.
#
#   scripts/build.sh [--debug] [PACKAGE…]
#
#   PACKAGE…   packages to build, e.g. swarm-world swarm-agent (default: the whole workspace)
#   --debug    the debug profile, which `cargo test --workspace` shares, instead of release
#
# cargo's own progress shows on the terminal while it builds; exit code 1 if the build fails.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }

profile=(--release)
packages=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --debug) profile=(); shift ;;
        -h|--help) usage; exit 0 ;;
        -*) echo "build.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
        *) packages+=(-p "$1"); shift ;;
    esac
done
(( ${#packages[@]} )) || packages=(--workspace)
root=$(cd "$(dirname "$0")/.." && pwd)
cargo build "${profile[@]}" --manifest-path "$root/Cargo.toml" "${packages[@]}" ||
    { echo "build.sh: the build failed" >&2; exit 1; }
