#!/usr/bin/env bash
# A tolerance study shared by 1 and 2 MPI processes writes the same report, byte for byte, as
# one process without mpiexec; a 2-process study stopped by SIGTERM and resumed under
# mpiexec ends with it too (docs/scale-out.md).
#
# usage: mpi_same_report.sh CAUSTIC MPIEXEC DESIGN_FOLDER WORK_FOLDER
set -euo pipefail
caustic=$1 mpiexec=$2 design=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
cd "$work"
# Open MPI refuses root unless told (CI runs as root); 2 processes on fewer cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_WAIT_POLICY=passive
study=(tolerance "$design" --sweep-trials 4 --sensitivity-regions 2 --noise-floor 1
       --samples 64 --no-progress)
"$caustic" "${study[@]}" --trials 16 -o plain >plain.log
"$mpiexec" -n 1 "$caustic" "${study[@]}" --trials 16 -o n1 >n1.log
"$mpiexec" -n 2 --oversubscribe "$caustic" "${study[@]}" --trials 16 -o n2 >n2.log
diff -r plain n1
diff -r plain n2
# Stopped by SIGTERM during its trials, after its first checkpoint (every batch: interval 0),
# then resumed.
"$mpiexec" -n 2 --oversubscribe "$caustic" "${study[@]}" --trials 2000 --checkpoint-interval 0 \
  -o stopped >stopped.log 2>&1 &
launcher=$!
for _ in $(seq 600); do
  [ -f stopped/checkpoint.bin ] && break
  sleep 0.05
done
kill -TERM "$launcher"
status=0
wait "$launcher" || status=$?
if [ ! -f stopped/checkpoint.bin ] || [ -f stopped/report.json ]; then
  echo "mpi_same_report.sh: the study was not stopped with a checkpoint (exit $status)" >&2
  cat stopped.log >&2
  exit 1
fi
"$mpiexec" -n 2 --oversubscribe "$caustic" "${study[@]}" --trials 2000 --resume -o stopped \
  >resumed.log
"$caustic" "${study[@]}" --trials 2000 -o plain2000 >plain2000.log
diff -r plain2000 stopped
echo "mpi_same_report.sh: 1 and 2 processes, and a stopped and resumed 2-process study, wrote the one-process reports"
