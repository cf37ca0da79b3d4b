#!/usr/bin/env bash
# The droplet at several CFL numbers: steps, wall time, and what changes in the results.
#
#   bash bench/cfl_study.sh [PRESET] [CFLS] [REFERENCE_PROBE] [OUT_DIR] [-- ARGS]
#        (defaults: coarser, "0.3 0.4 0.5", runs/finer/probe_line.csv, runs/cfl)
#
# Each run is `laserdrop run scenes/droplet.toml --preset PRESET --no-render --set time.cfl=X`, from a
# frozen worktree of HEAD (the source must not change while Taichi compiles from it).  Then
# `python bench/cfl_compare.py` writes OUT_DIR/cfl.md: steps, wall, the 9 ns probe's L1 pressure
# difference against REFERENCE_PROBE (a finer run), and the largest timeline difference of each
# column against the first CFL of the list, as a fraction of that column's largest value.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-coarser}"; cfls="${2:-0.3 0.4 0.5}"; ref="${3:-runs/finer/probe_line.csv}"; out="${4:-runs/cfl}"
shift $(( $# < 4 ? $# : 4 )); [ "${1:-}" = "--" ] && shift
[ -x /usr/bin/time ] || { echo "bench/cfl_study.sh: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
mkdir -p "$out"; out="$(realpath "$out")"; ref="$(realpath "$ref")"
tmp="$(mktemp -d)"
trap 'git worktree remove --force "$tmp/wt" 2>/dev/null || true; rm -rf "$tmp"' EXIT
git worktree add -q --detach "$tmp/wt" HEAD
runs=()
for c in $cfls; do
  run="$out/${preset}_cfl=$c"
  (cd "$tmp/wt" && PYTHONPATH="$tmp/wt" /usr/bin/time -v python3 -m laserdrop run scenes/droplet.toml --preset "$preset" \
     --no-render --set "time.cfl=$c" --out "$run" --overwrite "$@" > "$run.log" 2> "$run.time")
  tail -1 "$run.log"
  runs+=("$run")
done
python3 bench/cfl_compare.py "$ref" "$out/cfl.md" "${runs[@]}"
