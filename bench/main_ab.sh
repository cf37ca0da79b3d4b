#!/usr/bin/env bash
# Before/after wall time of the main job (the README's command), alternating between two commits so
# that the machine's drift hits both alike.  Run it on a quiet machine: nothing else running.
#
#   bash bench/main_ab.sh BEFORE_COMMIT [AFTER_COMMIT] [ROUNDS] [OUT_DIR]
#        (defaults: AFTER_COMMIT = HEAD, ROUNDS = 2, OUT_DIR = runs/main_ab)
#
# Each commit is checked out into a temporary git worktree (the source must not change while Taichi
# compiles from it) and run with PYTHONPATH pointing there.  Writes OUT_DIR/main_ab.jsonl, one line
# per run: wall time and peak memory (/usr/bin/time -v), steps and the set-up / stepping / output
# split of the run's summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
before="$1"; after="${2:-HEAD}"; rounds="${3:-2}"; out="${4:-runs/main_ab}"
[ -x /usr/bin/time ] || { echo "bench/main_ab.sh: /usr/bin/time is missing (apt-get install time)" >&2; exit 2; }
mkdir -p "$out"
out="$(realpath "$out")"
tmp="$(mktemp -d)"
trap 'for t in before after; do git worktree remove --force "$tmp/$t" 2>/dev/null || true; done; rm -rf "$tmp"' EXIT
git worktree add -q --detach "$tmp/before" "$before"
git worktree add -q --detach "$tmp/after" "$after"
for k in $(seq 1 "$rounds"); do
  for tag in before after; do
    run="$out/run_$tag"
    (cd "$tmp/$tag" && PYTHONPATH="$tmp/$tag" /usr/bin/time -v python3 -m laserdrop run scenes/droplet.toml \
       --out "$run" --overwrite > "$out/${tag}_$k.log" 2> "$out/${tag}_$k.time")
    python3 - "$out" "$tag" "$k" "$(git rev-parse --short "$(eval echo \$$tag)")" <<'PY'
import json, re, sys
out, tag, k, commit = sys.argv[1:]
s = json.load(open(f"{out}/run_{tag}/summary.json"))
t = open(f"{out}/{tag}_{k}.time").read()
h, m, sec = (["0"] + re.search(r"Elapsed \(wall clock\) time.*: (\S+)", t).group(1).split(":"))[-3:]
row = {"version": tag, "commit": commit, "round": int(k), "wall_s": round(int(h) * 3600 + int(m) * 60 + float(sec), 1),
       "rss_MB": round(int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", t).group(1)) / 1024),
       "steps": s["steps"], "setup_s": round(s["setup_time"], 1), "step_s": round(s["step_time"], 1),
       "output_s": round(s["output_time"], 1), "render_s": round(s.get("render_time", 0.0), 1)}
print(json.dumps(row))
open(f"{out}/main_ab.jsonl", "a").write(json.dumps(row) + "\n")
PY
  done
done
