#!/usr/bin/env bash
# The GPU benchmark in one device call: the droplet presets of scenes/droplet.toml (the mirrored quarter)
# to their 9 ns probe plus timed steps, the ~2-million-particle quarter for the pair rate, `finer` to
# 70 ns (within a budget of stepping: beyond it the wall time is extrapolated, and the row says so), on
# cuda (f32, the default, and f64) and the same cases on the cpu where they fit.
#
#   bash bench/gpu.sh [OUT_DIR]      (default: $OUT when set, as on the lent device machine, else runs/bench_gpu)
#
# Every case runs in its own process under `timeout`: a case that fails, hangs or crashes becomes a
# FAILED row and the script goes on; past GPU_BENCH_DEADLINE seconds (default 390) the remaining cases
# are SKIPPED rows, so that the whole script ends inside 8 minutes (the expected total is about 5;
# per case below).  Progress goes to stdout, everything else to OUT_DIR/gpu_log.txt.
# OUT_DIR gets at most 7 files (what a device call brings back): bench.md, bench.csv, bench.json,
# backends.md (cuda against the cpu: wall ratio and density difference, same precision and at each
# backend's default precision), speed_vs_error_droplet.png, gpu_log.txt, rows.tar.gz (the rows, written
# after every case: if the call is cut short, `tar xzf rows.tar.gz; python -m laserdrop.app.bench_worker
# report .` makes the tables from what was done).
#
# Environment: an installed laserdrop (pip install -e .) is used as it is; else taichi, dill and tomli-w
# from wheels in .whl/ (no internet on the device: download them here with `pip download --no-deps
# --only-binary=:all: --python-version 3.12 ... -d .whl taichi==1.7.4 dill tomli_w`, carry .whl), else
# pip install -e . (120 s at most).  The repository's own laserdrop is always the one imported.
# Targets on one H100: finer to 70 ns in at most 5 s; at least 3e10 pair interactions/s on the big case.
set -uo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
res="${1:-${OUT:-runs/bench_gpu}}"
mkdir -p "$res"
res=$(cd "$res" && pwd)
work=$(mktemp -d /tmp/bench_gpu.XXXXXX)  # the rows, tarred into $res/rows.tar.gz after every case
mkdir -p "$work/rows"
log="$res/gpu_log.txt"
: >"$log"
t0=$SECONDS
deadline=${GPU_BENCH_DEADLINE:-390}
py=${PYTHON:-python3}
export PYTHONUNBUFFERED=1 MPLBACKEND=Agg TI_DEVICE_MEMORY_GB=${TI_DEVICE_MEMORY_GB:-8}
say() { echo "[gpu.sh $((SECONDS - t0)) s] $*" | tee -a "$log"; }

# 1. environment
if ! $py -c "import taichi, tomli_w" >/dev/null 2>&1; then
  if ls .whl/*.whl >/dev/null 2>&1; then
    say "installing $(ls .whl | tr '\n' ' ')from .whl/ into /tmp/site"
    $py -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target /tmp/site .whl/*.whl \
      >>"$log" 2>&1 && export PYTHONPATH=/tmp/site${PYTHONPATH:+:$PYTHONPATH}
  else
    say "pip install -e . (taichi is not installed and there is no .whl/)"
    timeout 120 $py -m pip install -q -e . >>"$log" 2>&1 || say "pip install failed (see gpu_log.txt)"
  fi
fi
export PYTHONPATH="$root${PYTHONPATH:+:$PYTHONPATH}"
if ! $py -c "import taichi, laserdrop.app.bench_worker" >>"$log" 2>&1; then
  say "taichi or laserdrop cannot be imported; nothing run"; exit 2
fi
archs="cuda cpu"
if ! nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >>"$log" 2>&1; then
  say "no NVIDIA GPU (nvidia-smi failed): cpu rows only"; archs="cpu"
fi
say "$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1) / $(nproc) cpu cores / $($py --version)"

failed() {  # failed ARCH PRECISION REASON KIND ARG...
  $py -m laserdrop.app.bench_worker failed "$work" "$@" >>"$log" 2>&1
}

case_() {  # case_ TIMEOUT ARCH PRECISION KIND ARG...
  local tmo=$1 arch=$2 prec=$3; shift 3
  if [[ " $archs " != *" $arch "* ]]; then return; fi
  local left=$((deadline - (SECONDS - t0)))
  if ((left < 25)); then
    say "SKIPPED $arch $prec $*: the deadline (${deadline} s) is reached"
    failed "$arch" "$prec" "skipped: gpu.sh deadline ${deadline} s reached" "$@"; return
  fi
  ((tmo > left)) && tmo=$left
  say "$arch $prec $* (timeout $tmo s)"
  local s=$SECONDS
  timeout -k 10 "$tmo" $py -m laserdrop.app.bench_worker case "$work" "$arch" "$prec" "$@" >>"$log" 2>&1
  local rc=$?
  if ((rc != 0)); then
    local why="exit code $rc"
    ((rc == 124 || rc == 137)) && why="timeout after $tmo s"
    say "FAILED $arch $prec $*: $why"
    failed "$arch" "$prec" "$why (gpu_log.txt)" "$@"
  else
    say "done in $((SECONDS - s)) s: $(tail -1 "$log")"
  fi
  tar -C "$work" -czf "$res/rows.tar.gz" rows  # what is done comes back even if the call is cut short
}

# 2. the cases, most important first (expected seconds on an H100 machine with 16 cores, set-up and
#    compilation included: ~15 per preset, ~25 big, ~15-70 finer to 70 ns)
case_ 90 cuda f32 preset coarser 30
case_ 90 cuda f32 preset coarse 30
case_ 90 cuda f32 preset fine 30
case_ 100 cuda f32 preset finer 30
case_ 150 cuda f32 big 10
case_ 120 cuda f32 to_end finer 60
case_ 90 cpu f64 preset coarser 30
case_ 120 cpu f64 preset finer 30
case_ 100 cpu f64 to_end finer 45
case_ 100 cuda f64 preset finer 30
case_ 150 cuda f64 big 10
case_ 90 cpu f32 preset finer 30
case_ 150 cpu f64 big 3

# 3. the tables
say "report"
timeout 120 $py -m laserdrop.app.bench_worker report "$work" $archs >>"$log" 2>&1 || say "report FAILED (gpu_log.txt)"
for f in bench.md bench.csv bench.json backends.md speed_vs_error_droplet.png; do
  [[ -f "$work/$f" ]] && mv "$work/$f" "$res/$f"
done
tar -C "$work" -czf "$res/rows.tar.gz" rows && rm -rf "$work"
say "tables in $res: $(ls "$res" | tr '\n' ' ')"
[[ -f "$res/bench.md" ]] && cat "$res/bench.md"
exit 0
