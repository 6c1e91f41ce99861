#!/usr/bin/env bash
# A robust design whose perturbations are shared by 1, 2 (and, given a fifth argument, 4) MPI
# processes writes the same surface, byte for byte, as one process without mpiexec; a
# 2-process design stopped by SIGTERM after a checkpoint and resumed under mpiexec ends with
# it too (docs/design.md, "Robust design").
#
# usage: mpi_robust_design.sh CAUSTIC MPIEXEC SCENE WORK_FOLDER [MAX_PROCESSES]
set -euo pipefail
caustic=$1 mpiexec=$2 scene=$3 work=$4 most=${5:-2}
rm -rf "$work" && mkdir -p "$work"
cd "$work"
# Open MPI refuses root unless told (CI runs as root); several processes on fewer cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_WAIT_POLICY=passive
design=(design "$scene" --robust --perturbations 6 --samples 64 --quiet)
"$caustic" "${design[@]}" --iterations 2 -o plain >plain.log
for n in 1 2 4; do
  [ "$n" -le "$most" ] || continue
  "$mpiexec" -n "$n" --oversubscribe --bind-to none "$caustic" "${design[@]}" --iterations 2 \
    -o "n$n" >"n$n.log"
  cmp plain/surface.json "n$n/surface.json"
  # The record of the run, timings aside, is the same too.
  python3 - plain/summary.json "n$n/summary.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for k in ("robust", "best_mse", "initial_mse", "evaluations", "iterations"):
    assert a[k] == b[k], (k, a[k], b[k])
PY
done
# Every other design refuses to run under mpirun (each process would do all of it).
if "$mpiexec" -n 2 --oversubscribe --bind-to none "$caustic" design "$scene" --samples 64 \
    --iterations 1 --quiet -o refused >refused.log 2>&1; then
  echo "mpi_robust_design.sh: a nominal design ran under mpiexec" >&2
  exit 1
fi
grep -q "/optimizer/robust" refused.log
# Stopped by SIGTERM after its first checkpoint (every step: interval 0), then resumed.
"$mpiexec" -n 2 --oversubscribe --bind-to none "$caustic" "${design[@]}" --iterations 6 \
  --checkpoint-interval 0 -o stopped >stopped.log 2>&1 &
launcher=$!
for _ in $(seq 1200); do
  [ -f stopped/checkpoint.bin ] && break
  sleep 0.05
done
sleep 0.5
kill -TERM "$launcher"
status=0
wait "$launcher" || status=$?
if [ ! -f stopped/checkpoint.bin ]; then
  echo "mpi_robust_design.sh: the design was not stopped with a checkpoint (exit $status)" >&2
  cat stopped.log >&2
  exit 1
fi
"$mpiexec" -n 2 --oversubscribe --bind-to none "$caustic" "${design[@]}" --iterations 6 --resume \
  -o stopped >resumed.log
"$caustic" "${design[@]}" --iterations 6 -o plain6 >plain6.log
cmp plain6/surface.json stopped/surface.json
echo "mpi_robust_design.sh: 1 to $most processes, and a stopped and resumed 2-process design, wrote the one-process surface"
