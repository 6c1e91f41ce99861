#!/usr/bin/env bash
# The GPU half of docs/speed-accuracy.md, on a CUDA machine: builds the engine, the CUDA backend
# and caustic_speed_accuracy (no OpenImageIO, OpenCASCADE or OpenMesh needed), then measures
# render error against the 2^20-samples-per-patch reference and seconds per evaluation on the
# GPU (batch 1 and 512: one SPSA step's renders in one call), over samples per patch, samplers
# and receiver resolution, on the same scene and surface as the CPU tables. The CPU rows of the
# same run are the peer. JSON lines go to $OUT/speed_accuracy_gpu.jsonl and
# $OUT/speed_accuracy_cpu_peer.jsonl; a table is printed last.
#
#   COMMIT=<hash> bench/run_speed_accuracy_device.sh
set -u -o pipefail
OUT=${OUT:-/tmp/caustic-device-out}
mkdir -p "$OUT"
export NCCL_NVLS_ENABLE=0
JOBS=$(nproc)
SCENE=samples/water/scene.json
SURF=samples/water/ripple_surface.json
{
  echo "commit ${COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}; $(date -u +%FT%TZ)"
  echo "gpu: $(nvidia-smi --query-gpu=name,driver_version --format=csv,noheader 2>&1)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2) x $JOBS"
} | tee "$OUT/speed_accuracy_env.txt"

cmake -S . -B build -DCAUSTIC_WITH_OPENIMAGEIO=OFF -DCAUSTIC_WITH_CAD=OFF -DCAUSTIC_WITH_PYTHON=OFF \
  -DCAUSTIC_WITH_CUDA=ON -DCMAKE_BUILD_TYPE=Release >"$OUT/speed_accuracy_build.txt" 2>&1 &&
  cmake --build build -j"$JOBS" --target caustic_speed_accuracy >>"$OUT/speed_accuracy_build.txt" 2>&1 ||
  { echo "build FAILED"; tail -30 "$OUT/speed_accuracy_build.txt"; exit 1; }

SA=./build/bin/caustic_speed_accuracy
SAMPLES=64,256,1024,4096,16384,32768
: >"$OUT/speed_accuracy_gpu.jsonl"
for batch in 1 512; do
  # The CUDA backend sums exact integers: the accumulation axis does not apply there.
  $SA render $SCENE $SURF --backend cuda --samples $SAMPLES --samplers hammersley,random,jittered \
    --accumulation double --seeds 2 --batch $batch --min-time 0.5 >>"$OUT/speed_accuracy_gpu.jsonl"
done
$SA render $SCENE $SURF --backend cuda --samples $SAMPLES --samplers hammersley --accumulation double \
  --resolutions 64,256,512 --seeds 2 --batch 512 --min-time 0.5 >>"$OUT/speed_accuracy_gpu.jsonl"
# The CPU of this machine as the peer (double and float accumulation, Hammersley).
$SA render $SCENE $SURF --backend cpu --samples 1024,4096,16384 --samplers hammersley \
  --accumulation double,float --seeds 2 --min-time 0.5 >"$OUT/speed_accuracy_cpu_peer.jsonl"

# Design quality against wall time on the GPU (part (c)): the smooth water reconstruction at the
# optimizer's samples per patch, and the E reflector from its parabolic start, its target the
# caustic of samples/e_reflector/design/surface.json (the letter E; no image file is read here),
# judged by the relative RMS of the final caustic to that target. The E rows at draft samples
# also on the CPU of this machine, as the peer.
: >"$OUT/design_gpu.jsonl"
for n in 256 1024 2048 8192; do
  timeout 60 $SA design samples/reconstruction/smooth.json --backend cuda --samples $n \
    --target-surface samples/reconstruction/smooth_truth.json --splat bilinear >>"$OUT/design_gpu.jsonl"
done
E=(samples/e_reflector/scene.json --target-surface samples/e_reflector/design/surface.json
   --splat nearest --iterations 6000)
for n in 256 1024 2048 4096 16384; do
  timeout 90 $SA design "${E[@]}" --backend cuda --samples $n >>"$OUT/design_gpu.jsonl"
done
timeout 120 $SA design "${E[@]}" --backend cpu --samples 256 >>"$OUT/design_gpu.jsonl"

/usr/bin/env python3 - "$OUT"/design_gpu.jsonl <<'PY'
import json, sys
print(f"{'backend':8} {'scene':40} {'spp':>6} {'seconds':>8} {'geometry mm':>12} {'relrms':>10}")
for line in open(sys.argv[1]):
    j = json.loads(line)
    print(f"{j['backend']:8} {j['scene']:40} {j['samples_per_patch']:>6} {j['seconds']:8.2f} "
          f"{j.get('geometry_rms_mm', float('nan')):12.5f} {j['relative_rms_to_target']:10.3e}")
PY

/usr/bin/env python3 - "$OUT"/speed_accuracy_gpu.jsonl "$OUT"/speed_accuracy_cpu_peer.jsonl <<'PY'
import json, sys
print(f"{'backend':8} {'res':>9} {'sampler':10} {'acc':7} {'batch':>5} {'spp':>6} {'rel L2':>10} {'ms/eval':>10}")
for path in sys.argv[1:]:
    for line in open(path):
        j = json.loads(line)
        res = "x".join(map(str, j["resolution"]))
        print(f"{j['backend']:8} {res:>9} {j['sampler']:10} {j['accumulation']:7} {j['batch']:>5} "
              f"{j['samples_per_patch']:>6} {j['relative_l2']:10.3e} {1e3*j['seconds_per_evaluation']:10.4f}")
PY
