#!/usr/bin/env bash
# One pass on a GPU machine: build, CUDA tests, compute-sanitizer (memcheck, racecheck), the
# benchmarks (caustic bench, Google Benchmark), the PyTorch peer in the same session, and the
# cost of exact arithmetic (a second build with FMA contraction). Logs go to $OUT/logs.tgz;
# the summary is printed last.
#
#   COMMIT=<hash> [PEER=torch_peer.py] [NCU=0] [BENCH_BACKEND=cuda] [BENCH_MIN_TIME=s] [BUDGET=s] \
#     [BASE=<source tree>] [AB_ROUNDS=2] [TARGETS="<cmake targets>"] bench/run_device.sh [stage...]
#       stages: build test ab tiles sanitize bench peer fma spsa e2e reconstruct tolerance accuracy
#       design cpubench (default: all but ab, tiles, design and cpubench; bench runs the tile
#       sweep among the rest)
# cpubench: the host CPU's renderer and derivative passes against the plain peer
# (caustic_bench), in build/ (-march=native) and in build-generic/ (CAUSTIC_NATIVE=OFF: plain
# x86-64 with the run-time dispatch), built beside build/.
# design: caustic_design_bench (a generated letter, docs/benchmarks.md "Design time against
# size") at DESIGN_SIZES (grid:receiver pairs) on the GPU and at DESIGN_CPU_SIZES on the host's
# CPU, then the smooth water reconstruction on both; with BASE (built by ab) the same on it.
# ab: BASE (another checkout, e.g. `git archive <commit> | tar -x -C .devwork/base`) is built
# beside build/ and the two are timed alternately (caustic bench, the device SPSA loop), so
# that a change is judged against its base on the same card in the same call.
# The machine needs CMake, a C++20 compiler, nvcc, Eigen, nlohmann-json, CLI11, GoogleTest
# and Google Benchmark; OpenImageIO, OpenCASCADE and OpenMesh are not used.
set -u -o pipefail
OUT=${OUT:-/tmp/caustic-device-out}
LOG=/tmp/caustic-logs
mkdir -p "$OUT" "$LOG"
export NCCL_NVLS_ENABLE=0 TORCH_SYMM_MEM_DISABLE_MULTICAST=1 NVSHMEM_DISABLE_NVLS=1
STAGES=${*:-build test bench peer spsa e2e reconstruct tolerance accuracy sanitize fma}
has() { [[ " $STAGES " == *" $1 "* ]]; }
JOBS=$(nproc)
# Written as the stages run, so that a call cut off at its limit still brings it back.
SUMMARY=$OUT/summary.txt
: >"$SUMMARY"
note() { echo "$*" >>"$SUMMARY"; }
# Stages past this many seconds are skipped, so that the call ends inside its limit.
BUDGET=${BUDGET:-540}
late() { [ $SECONDS -gt $((BUDGET - ${1:-0})) ] && { note "skipped $2: out of time"; return 0; }; return 1; }
finish() {
  tar czf "$OUT/logs.tgz" -C "$LOG" . 2>/dev/null
  for f in "$LOG"/*.json; do [ -f "$f" ] && cp "$f" "$OUT/"; done
  echo "===== summary"
  cat "$SUMMARY"
}
trap finish EXIT

note "commit ${COMMIT:-unknown}; $(date -u +%FT%TZ)"
note "gpu: $(nvidia-smi --query-gpu=name,driver_version,memory.total,clocks.max.sm --format=csv,noheader 2>&1)"
note "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $(nproc); $(grep -m1 -o -w -E 'avx512f|avx2' /proc/cpuinfo | sort -u | tr '\n' ' ')"
{ nvidia-smi; nvcc --version; cmake --version; g++ --version; } >"$LOG/env.txt" 2>&1

CONFIG=(-DCAUSTIC_WITH_OPENIMAGEIO=OFF -DCAUSTIC_WITH_CAD=OFF -DCAUSTIC_WITH_PYTHON=OFF
        -DCAUSTIC_WITH_CUDA=ON -DCMAKE_BUILD_TYPE=Release)
GEN=()
command -v ninja >/dev/null && GEN=(-G Ninja)
BASE=${BASE:-}
if has ab && [ -n "$BASE" ]; then  # the base builds while build/ does
  (cd "$BASE" && cmake -S . -B build "${GEN[@]}" "${CONFIG[@]}" >"$LOG/build_base.txt" 2>&1 &&
   cmake --build build -j"$((JOBS / 2))" --target ${BASE_TARGETS:-caustic caustic_spsa_bench} \
     >>"$LOG/build_base.txt" 2>&1) &
  BASE_PID=$!
fi
if has cpubench; then  # the generic build builds while build/ does
  (cmake -S . -B build-generic "${GEN[@]}" -DCAUSTIC_NATIVE=OFF -DCAUSTIC_WITH_CUDA=OFF \
     -DCAUSTIC_WITH_OPENIMAGEIO=OFF -DCAUSTIC_WITH_CAD=OFF -DCAUSTIC_WITH_PYTHON=OFF \
     -DCMAKE_BUILD_TYPE=Release >"$LOG/build_generic.txt" 2>&1 &&
   cmake --build build-generic -j"$((JOBS / 2))" --target caustic_bench >>"$LOG/build_generic.txt" 2>&1) &
  GENERIC_PID=$!
fi
if has build; then
  t0=$SECONDS
  if cmake -S . -B build "${GEN[@]}" "${CONFIG[@]}" >"$LOG/build.txt" 2>&1 &&
     cmake --build build -j"$JOBS" --target ${TARGETS:-caustic caustic_cuda_tests \
       caustic_backend_tests caustic_bench caustic_spsa_bench caustic_reconstruct \
       caustic_bench_tolerance caustic_speed_accuracy caustic_design_bench caustic_npy_tests} >>"$LOG/build.txt" 2>&1; then
    note "build: ok ($((SECONDS - t0)) s)"
  else
    note "build: FAILED"; tail -40 "$LOG/build.txt"; exit 1
  fi
  grep -E "registers|spill" "$LOG/build.txt" | head -5 >/dev/null
fi

if has test; then
  (cd build && ctest -j"$JOBS" --output-on-failure -R "CudaParity|CudaRenderer|CudaSpsa|CudaExtremes|CudaDerivative|Backend|FluxQuantum|Npy\." \
     >"$LOG/ctest_cuda.txt" 2>&1)
  note "cuda tests: $(grep -E 'tests passed|tests failed' "$LOG/ctest_cuda.txt")"
  grep -E "Failed|\*\*\*" "$LOG/ctest_cuda.txt" | head -20 | tee -a "$SUMMARY"
  ./build/tests/cuda/caustic_cuda_tests --gtest_filter='AllFeatures*' 2>&1 |
    grep -E "relative_l2|OK|FAILED" | head -60 >"$LOG/parity.txt"
fi

if has ab && [ -n "$BASE" ]; then
  if wait "$BASE_PID"; then
    note "ab: base $BASE built; alternated, us/eval device (call)"
    for round in $(seq "${AB_ROUNDS:-2}"); do
      for t in base new; do
        d=build; [ $t = base ] && d=$BASE/build
        ./$d/bin/caustic bench --backend cuda --config water --min-time 0.3 --max-call 3 2>&1 |
          grep -E "^cuda|launch:" | sed "s|^|$t $round |" | tee -a "$LOG/ab.txt" >>"$SUMMARY"
        [ "$round" -gt 1 ] && continue  # the reflector and the SPSA loop once
        ./$d/bin/caustic bench --backend cuda --config reflector --min-time 0.3 --max-call 3 2>&1 |
          grep -E "^cuda|launch:" | sed "s|^|$t $round |" | tee -a "$LOG/ab.txt" >>"$SUMMARY"
        timeout 60 ./$d/bin/caustic_spsa_bench --truth samples/reconstruction/smooth_truth.json \
          2>&1 | grep -E "loop" | sed "s|^|$t $round |" | tee -a "$LOG/ab.txt" >>"$SUMMARY"
      done
    done
  else
    note "ab: base build FAILED"; tail -20 "$LOG/build_base.txt" >>"$SUMMARY"
  fi
fi

if has design && ! late 60 design; then
  for d in build ${BASE:+$BASE/build}; do
    [ -x "$d/bin/caustic_design_bench" ] || { note "design: no $d/bin/caustic_design_bench"; continue; }
    tag=new; [ "$d" != build ] && tag=base
    sizes=${DESIGN_SIZES:-64:256 128:512 256:1024}
    [ "$tag" = base ] && sizes=${DESIGN_BASE_SIZES:-$sizes}
    for size in $sizes; do
      for b in cuda cpu; do
        if [ $b = cpu ] && [[ " ${DESIGN_CPU_SIZES:-64:256} " != *" $size "* ]]; then continue; fi
        late 30 "design $tag $b $size" && continue
        g=${size%:*}; r=${size#*:}
        timeout "${DESIGN_TIMEOUT:-240}" "$d/bin/caustic_design_bench" --grid "$g" --receiver "$r" \
          --backend $b --json "$LOG/design_${tag}_${b}_${g}_${r}.json" >"$LOG/design_${tag}_${b}_${g}_${r}.txt" 2>&1
        note "design $tag $b: exit $? $(tail -1 "$LOG/design_${tag}_${b}_${g}_${r}.txt")"
      done
    done
    for b in cuda cpu; do
      late 20 "reconstruction $tag $b" && continue
      timeout 120 "$d/bin/caustic_reconstruct" samples/reconstruction/smooth.json \
        --truth samples/reconstruction/smooth_truth.json -o "$LOG/water_${tag}_$b" --backend $b \
        >"$LOG/water_${tag}_$b.txt" 2>&1
      note "water 12x12 $tag $b: exit $? $(tail -1 "$LOG/water_${tag}_$b.txt")"
    done
  done
fi

if has cpubench && ! late 60 cpubench; then
  wait "$GENERIC_PID" || note "cpubench: generic build FAILED"
  for d in build build-generic; do
    [ -x "$d/bin/caustic_bench" ] || { note "cpubench: no $d/bin/caustic_bench"; continue; }
    late 40 "cpubench $d" && continue
    timeout 200 "$d/bin/caustic_bench" --benchmark_min_time=${CPUBENCH_MIN_TIME:-0.3}s \
      --benchmark_filter='BM_CpuRender/(water|reflector)|BM_PlainPeer/(water|reflector)|BM_CpuDerivative/(water|reflector)' \
      >"$LOG/cpubench_${d}.txt" 2>&1
    note "cpubench $d: exit $? (wall time per evaluation)"
    grep -E "^BM_" "$LOG/cpubench_${d}.txt" | awk '{print $1, $2, $3}' | sed 's|/real_time||' >>"$SUMMARY"
  done
fi

# The tile sweep of the water configuration: every tile size and window at each batch size,
# the data behind CudaRendererOptions' automatic tile choice; then overlapped launches on and
# off, per evaluation and per device SPSA iteration (with the tile sizes of small batches).
if has tiles && ! late 60 tiles && [ -x build/bin/caustic_bench ]; then
  timeout 150 ./build/bin/caustic_bench \
    --benchmark_filter='CudaMseTiles/water|CudaMseOverlap/water|CudaSpsaIteration/water' >"$LOG/tiles.txt" 2>&1
  note "tiles: exit $? (us per evaluation or SPSA iteration, device time)"
  grep -E "^BM_" "$LOG/tiles.txt" |
    sed -E 's/ +/ /g; s|BM_Cuda||; s|/water/| |; s|/iterations:3/manual_time||' | cut -c1-110 >>"$SUMMARY"
fi

if has bench; then
  ./build/bin/caustic bench --backend "${BENCH_BACKEND:-all}" --min-time "${BENCH_MIN_TIME:-1}" --max-call 10 \
    --json "$LOG/bench_caustic.json" 2>&1 | tee "$LOG/bench_caustic.txt" | tail -40 >>"$SUMMARY"
  ./build/bin/caustic_bench --benchmark_filter='Cuda' --benchmark_min_time=0.5s \
    --benchmark_format=console --benchmark_out="$LOG/gbench.json" \
    --benchmark_out_format=json >"$LOG/gbench.txt" 2>&1 ||
  ./build/bin/caustic_bench --benchmark_filter='Cuda' --benchmark_min_time=0.5 \
    --benchmark_out="$LOG/gbench.json" --benchmark_out_format=json >"$LOG/gbench.txt" 2>&1
  grep -E "^BM_" "$LOG/gbench.txt" | sed -E 's/ +/ /g' | cut -c1-150 >>"$SUMMARY"
  if command -v cuobjdump >/dev/null; then
    cuobjdump -sass build/core/cuda/libcaustic_cuda.a >"$LOG/sass.txt" 2>&1
    note "sass lines: $(wc -l <"$LOG/sass.txt")"
  fi
  if [ "${NCU:-1}" = 1 ] && command -v ncu >/dev/null; then
    timeout 180 ncu --kernel-name regex:traceTiles --launch-skip 5 --launch-count 2 \
      --section SpeedOfLight --section Occupancy --section LaunchStats --section WarpStateStats \
      ./build/bin/caustic bench --backend cuda --config water --batch 512 --min-time 0.1 \
      >"$LOG/ncu_water512.txt" 2>&1
    grep -E "Compute \(SM\) Throughput|Memory Throughput|Achieved Occupancy|Duration|Registers Per" \
      "$LOG/ncu_water512.txt" | head -12 >>"$SUMMARY"
    # Small batches are latency-bound: the duration of each kernel of one evaluation.
    timeout 120 ncu --kernel-name regex:'traceTiles|finishImages' --launch-skip 10 --launch-count 4 \
      --section SpeedOfLight --section LaunchStats --section Occupancy \
      ./build/bin/caustic bench --backend cuda --config water --batch 2 --min-time 0.1 \
      >"$LOG/ncu_water2.txt" 2>&1
    grep -E "traceTiles|finishImages|Duration|Achieved Occupancy" "$LOG/ncu_water2.txt" |
      sed -E 's/ +/ /g' | cut -c1-120 | head -16 >>"$SUMMARY"
  fi
fi

if has peer && ! late 60 peer; then
  PEER=${PEER:-torch_peer.py}
  if [ -f "$PEER" ]; then
    PYTHONUNBUFFERED=1 timeout 300 python3 "$PEER" >"$LOG/torch_peer.json" 2>"$LOG/torch_peer.err"
    note "torch peer (same session): $(tr -d '\n ' <"$LOG/torch_peer.json")"
    tail -3 "$LOG/torch_peer.err" >>"$SUMMARY"
  else
    note "torch peer: $PEER not found"
  fi
fi

# The sanitizers come before the longer stages, so that a short call still runs them.
if has sanitize && ! late 150 sanitize; then
  CS=$(command -v compute-sanitizer || echo /usr/local/cuda/bin/compute-sanitizer)
  T=./build/tests/cuda/caustic_cuda_tests
  timeout 120 "$CS" --tool memcheck --leak-check full --error-exitcode 9 $T \
    --gtest_filter='CudaRenderer.*:*point_refractive_nearest_hammersley:*directional_reflective_bilinear_random:CudaSpsa.SmallLoop*:*CudaDerivative.ProductsMatchTheCpu/point_refractive' \
    >"$LOG/memcheck.txt" 2>&1
  note "memcheck: exit $? ($(grep -E 'ERROR SUMMARY' "$LOG/memcheck.txt" | tail -1))"
  timeout 90 "$CS" --tool racecheck --racecheck-report all --error-exitcode 9 $T \
    --gtest_filter='CudaRenderer.SmallScene*:CudaSpsa.Small*:*CudaDerivative.SameBitsOnEveryRun/point_refractive' \
    >"$LOG/racecheck.txt" 2>&1
  note "racecheck: exit $? ($(grep -E 'RACECHECK SUMMARY|ERROR SUMMARY' "$LOG/racecheck.txt" | tail -1))"
  timeout 45 "$CS" --tool synccheck --error-exitcode 9 $T \
    --gtest_filter='CudaRenderer.SmallScene*' >"$LOG/synccheck.txt" 2>&1
  note "synccheck: exit $? ($(grep -E 'ERROR SUMMARY' "$LOG/synccheck.txt" | tail -1))"
fi

if has spsa && ! late 30 spsa && [ -x build/bin/caustic_spsa_bench ]; then
  TRUTH=()
  [ -f samples/reconstruction/smooth_truth.json ] && TRUTH=(--truth samples/reconstruction/smooth_truth.json)
  ./build/bin/caustic_spsa_bench "${TRUTH[@]}" --json "$LOG/spsa.json" 2>&1 | tee "$LOG/spsa.txt" | tail -30 >>"$SUMMARY"
fi

# The smooth water reconstruction end to end (issue of the CUDA backend's goals): one run of
# samples/reconstruction/smooth.json, its seconds, where they go, and the time to 0.005 mm.
if has e2e && ! late 30 e2e && [ -x build/bin/caustic_reconstruct ]; then
  for rep in 1 2; do
    timeout 60 ./build/bin/caustic_reconstruct samples/reconstruction/smooth.json \
      --truth samples/reconstruction/smooth_truth.json -o "$LOG/e2e$rep" --backend cuda \
      >"$LOG/e2e$rep.txt" 2>&1
    note "e2e $rep: $(tail -1 "$LOG/e2e$rep.txt")"
    python3 - "$LOG/e2e$rep" <<'PY' >>"$SUMMARY" 2>&1
import csv, json, sys
d = sys.argv[1]
j = json.load(open(d + "/summary.json"))
# A gradient run (the default method) records no calibration: null in summary.json.
log = (j.get("calibration") or {}).get("preconditioner", [])
r = sum(x.get("gram_seconds", 0) for x in log); a = sum(x.get("solve_seconds", 0) for x in log)
first = next((row for row in csv.DictReader(open(d + "/convergence.csv"))
              if float(row["geometry_rms_mm"]) < 0.005), None)
method = (j.get("method") or {}).get("chosen", "?")
print(f"  {method}: seconds {j['seconds']:.3f}; {len(log)} preconditioner refreshes: J^T J {r:.3f} s, "
      f"solve {a:.3f} s; first below 0.005 mm: "
      + (f"{first['seconds']} s, {first['evaluations']} evaluations" if first else "never"))
PY
  done
fi

# The paper's reconstruction experiment (docs/reconstruction.md): the three cases at the water
# level over seeds, the paper's free variants once; SPSA and annealing at equal evaluations.
# The page is written elsewhere with --docs-from.
if has reconstruct && ! late 120 reconstruct; then
  t0=$SECONDS
  R=(python3 scripts/reconstruction.py --backend cuda --out "$OUT/reconstruction" --no-docs)
  { timeout 200 "${R[@]}" --seeds "${RECONSTRUCT_SEEDS:-1,2}" &&
    timeout 150 "${R[@]}" --cases smooth_free,rough_free,very_rough_free --seeds 1; } \
    >"$LOG/reconstruction.txt" 2>&1
  note "reconstruction: exit $? ($((SECONDS - t0)) s)"
  tail -12 "$LOG/reconstruction.txt" >>"$SUMMARY"
  (cd "$OUT" && tar czf reconstruction.tgz reconstruction && rm -rf reconstruction)
fi

# The tolerance study on the GPU (docs/benchmarks.md): 200 trials and their render-only peer.
if has tolerance && ! late 60 tolerance && [ -x build/bin/caustic_bench_tolerance ]; then
  timeout 120 ./build/bin/caustic_bench_tolerance --benchmark_filter='cuda' \
    --benchmark_out="$LOG/tolerance.json" --benchmark_out_format=json >"$LOG/tolerance.txt" 2>&1
  note "tolerance: exit $?"
  grep -E "^BM_" "$LOG/tolerance.txt" | sed -E 's/ +/ /g' | cut -c1-200 >>"$SUMMARY"
fi

# Speed against accuracy on the GPU (docs/speed-accuracy.md).
if has accuracy && ! late 120 accuracy; then
  t0=$SECONDS
  timeout $((BUDGET - SECONDS > 60 ? BUDGET - SECONDS - 20 : 30)) bench/run_speed_accuracy_device.sh \
    >"$LOG/speed_accuracy.txt" 2>&1
  note "speed-accuracy: exit $? ($((SECONDS - t0)) s)"
  tail -70 "$LOG/speed_accuracy.txt" >>"$SUMMARY"
fi


if has fma && ! late 150 fma; then
  t0=$SECONDS
  if cmake -S . -B build-fma "${GEN[@]}" "${CONFIG[@]}" -DCAUSTIC_EXACT_ARITHMETIC=OFF \
       -DCAUSTIC_BUILD_TESTS=OFF >"$LOG/build_fma.txt" 2>&1 &&
     cmake --build build-fma -j"$JOBS" --target caustic >>"$LOG/build_fma.txt" 2>&1; then
    note "fma build: ok ($((SECONDS - t0)) s); same session, exact vs fused:"
    for b in build build-fma; do
      ./$b/bin/caustic bench --backend all --batch 2,512 --min-time 1 --max-call 3 2>&1 | grep -E "^(cuda|cpu) " |
        sed "s|^|$b |" >>"$SUMMARY"
    done
  else
    note "fma build: FAILED"
  fi
fi
