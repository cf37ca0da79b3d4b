#!/usr/bin/env bash
# The droplet with the frames written by the worker process and in the run's own process
# (output.background = true / false), alternating so that the machine's drift hits both alike.
# Run it on a quiet machine: nothing else running.
#
#   bash bench/background_ab.sh PRESET [ROUNDS] [ORDER] [-- EXTRA RUN ARGS...]
#        (defaults: ROUNDS = 2, ORDER = "true false"; e.g. bash bench/background_ab.sh finer 1 "false true" -- --no-render)
#
# HEAD is checked out into a temporary git worktree (the source must not change while Taichi
# compiles from it).  Writes runs/background_ab/background_ab.jsonl, one line per run: wall time
# and peak memory (/usr/bin/time -v), the stepping / output split of summary.json, the worker's
# busy time and both processes' peak memory.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="$1"; rounds="${2:-2}"; order="${3:-true false}"
shift $(( $# < 3 ? $# : 3 ))
[ "${1:-}" = "--" ] && shift
[ -x /usr/bin/time ] || { echo "bench/background_ab.sh: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
out="$(realpath -m runs/background_ab)"
mkdir -p "$out"
tmp="$(mktemp -d)"
trap 'git worktree remove --force "$tmp/wt" 2>/dev/null || true; rm -rf "$tmp"' EXIT
git worktree add -q --detach "$tmp/wt" HEAD
for k in $(seq 1 "$rounds"); do
  for bg in $order; do
    run="$out/run_${preset}_$bg"
    (cd "$tmp/wt" && PYTHONPATH="$tmp/wt" /usr/bin/time -v python3 -m laserdrop run scenes/droplet.toml \
       --preset "$preset" --out "$run" --overwrite --quiet --set "output.background=$bg" "$@" \
       > "$out/${preset}_${bg}_$k.log" 2> "$out/${preset}_${bg}_$k.time")
    python3 - "$out" "$preset" "$bg" "$k" "$(git rev-parse --short HEAD)" "$*" <<'PY'
import json, re, sys
out, preset, bg, k, commit, extra = sys.argv[1:]
s = json.load(open(f"{out}/run_{preset}_{bg}/summary.json"))
t = open(f"{out}/{preset}_{bg}_{k}.time").read()
h, m, sec = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", t).group(1).split(":"))[-3:]
row = {"preset": preset, "background": bg == "true", "extra": extra, "commit": commit, "round": int(k),
       "wall_s": round(int(h) * 3600 + int(m) * 60 + float(sec), 1), "steps": s["steps"],
       "step_s": round(s["step_time"], 1), "output_s": round(s["output_time"], 1),
       "worker_s": round(s.get("output_worker_time", 0.0), 1), "wait_s": round(s.get("output_wait_time", 0.0), 1),
       "peak_MB": round(s["peak_MB"]), "worker_peak_MB": round(s.get("output_worker_peak_MB", 0.0))}
print(json.dumps(row))
open(f"{out}/background_ab.jsonl", "a").write(json.dumps(row) + "\n")
PY
  done
done
