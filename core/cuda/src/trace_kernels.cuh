// The CUDA renderer's kernels: launch and memory code around the shared physics of trace.h,
// sampling.h, flux_quantum.h and spsa.h (habit 1: no second copy of the math).
#pragma once

#include <climits>
#include <cstdint>
#include <type_traits>

#include "caustic/optimize/spsa.h"
#include "caustic/render/flux_quantum.h"
#include "caustic/scene/sampling.h"
#include "caustic/scene/trace.h"

namespace caustic::cuda {

enum StatusBits : unsigned int {
    kStatusOutOfRange = 1u,     // counts could overflow: mse = inf, image NaN
    kStatusBoundViolated = 2u,  // a sample exceeded sampleFluxBoundW: a bug
};

// Everything the trace kernel reads. Plain data, passed by value (habit 2).
struct TraceLaunch {
    TraceParams p;
    SamplerParams sampler;
    const float2* uv;           // samplePoint(sampler, *, i) for i < N when it does not depend
                                // on the patch (Hammersley), else null
    const double* heights;      // batch * controls: window grids (surface.h), x fastest
    unsigned long long* image;  // batch * pixels counts of 2^-G W
    unsigned int* status;       // batch
    long long pixels;
    int controls;  // SurfaceGrid::windowCount
    int spansX;
    int samplesPerPatch;
    int tilesPerPatch;
    int windowPixels;                   // shared window capacity; 0: always the image
    int globalExp;                      // G
    int maxShift;                       // maxPatchShift(patches)
    unsigned long long unboundedLimit;  // largest count of one splat of an unbounded patch
};

// Programmatic dependent launch (compute capability 9.0; CudaRendererOptions::overlapLaunches):
// a kernel launched with cudaLaunchAttributeProgrammaticStreamSerialization may start while the
// kernel before it in the stream still runs. Its threads call waitForPrecedingKernel before they
// read or write anything that kernel touches: it returns once that kernel has completed and its
// memory is visible. allowNextKernel lets the next kernel start once every block of this one
// has called it. Both do nothing in a kernel launched without the attribute.
__device__ inline void waitForPrecedingKernel() {
    cudaGridDependencySynchronize();
}
__device__ inline void allowNextKernel() {
    cudaTriggerProgrammaticLaunchCompletion();
}

// The maximum of each of N values over the block; every thread gets all N. One barrier.
template <int BLOCK, int N>
__device__ inline void blockMax(int (&v)[N], int (*sMax)[BLOCK / 32]) {
#pragma unroll
    for (int off = 16; off > 0; off >>= 1)
#pragma unroll
        for (int n = 0; n < N; ++n) v[n] = max(v[n], __shfl_xor_sync(0xffffffffu, v[n], off));
    const int warp = threadIdx.x >> 5;
    if ((threadIdx.x & 31) == 0)
#pragma unroll
        for (int n = 0; n < N; ++n) sMax[n][warp] = v[n];
    __syncthreads();
#pragma unroll
    for (int n = 0; n < N; ++n) {
        v[n] = sMax[n][0];
#pragma unroll
        for (int w = 1; w < BLOCK / 32; ++w) v[n] = max(v[n], sMax[n][w]);
    }
}

// What phase 1 of traceTiles keeps of a sample for phase 2. Nearest: its pixel, packed as
// iy << 16 | ix (receivers are at most 16384 pixels wide), and flux, 2 registers. Bilinear:
// the hit, 3 registers (its footprint has 5), placed again in phase 2.
template <SplatKind S>
struct KeptSample {
    Hit hit;
    __device__ void keep(const Hit& h, int, int) { hit = h; }
    __device__ Footprint footprint(int width, int height) const {
        return caustic::footprint<S>(hit, width, height);
    }
};
template <>
struct KeptSample<SplatKind::Nearest> {
    int packed;
    float fluxW;
    __device__ void keep(const Hit& h, int width, int height) {
        const Footprint f = caustic::footprint<SplatKind::Nearest>(h, width, height);
        packed = f.iy << 16 | f.ix;
        fluxW = f.fluxW;
    }
    __device__ Footprint footprint(int, int) const {
        return {packed & 0xffff, packed >> 16, 0.0f, 0.0f, fluxW};
    }
};

// One block: tile blockIdx.x % tilesPerPatch of span column blockIdx.x / tilesPerPatch, span
// row blockIdx.y, candidate blockIdx.z; BLOCK threads, K samples each (sample i =
// tile*BLOCK*K + k*BLOCK + thread). The first 28 threads put the span's power form in shared
// memory (makeSpanPoly's coefficients, one each), then every thread keeps it in registers;
// meanwhile the second warp works out the patch's unit. Phase 1 traces the K samples and finds
// the pixel box they splat into; phase 2 adds their counts to a shared window over that box
// (trace.h, PixelBox; straight into the image when it does not fit) and adds the window's
// non-zero counts to the image.
template <PatchShape Sh, LightType L, MaterialType M, SplatKind S, int BLOCK, int K>
__global__ void __launch_bounds__(BLOCK) traceTiles(const TraceLaunch a) {
    static_assert(BLOCK >= 64, "the second warp works out the patch's unit");
    extern __shared__ unsigned int window[];
    __shared__ int sBox[4][BLOCK / 32];
    __shared__ float sPoly[kSpanPolyCoefficients];
    __shared__ float sBound;
    __shared__ FluxQuantum sQuantum;

    const int b = blockIdx.z;
    const int pj = blockIdx.y;
    // Uniform: no integer division in the common case of one tile per patch.
    const int pi = a.tilesPerPatch == 1 ? static_cast<int>(blockIdx.x)
                                        : static_cast<int>(blockIdx.x) / a.tilesPerPatch;
    const int tile = static_cast<int>(blockIdx.x) - pi * a.tilesPerPatch;
    const int patch = pj * a.spansX + pi;
    const int i0 = tile * BLOCK * K + static_cast<int>(threadIdx.x);
    auto samplePointOf = [&](int k) {
        const int i = i0 + k * BLOCK;
        if (i >= a.samplesPerPatch) return make_float2(0.0f, 0.0f);
        if (a.uv) return a.uv[i];
        const SamplePoint sp = samplePoint(a.sampler, patch, i);
        return make_float2(sp.u, sp.v);
    };
    // Small tiles load their sample points before the barrier, so that the latency overlaps
    // the power form's (at small batches a block is little more than its chain of memory round
    // trips); large ones load each in the loop (held across the barrier, 2K more registers).
    constexpr bool kEarly = K <= 2;
    float2 uv[kEarly ? K : 1];
    if constexpr (kEarly) {
#pragma unroll
        for (int k = 0; k < K; ++k) uv[k] = samplePointOf(k);
    }
    // The sample points are the renderer's own; the heights, the image and the status may still
    // be written by the kernel before this one (an SPSA update, the finish kernel's clearing).
    waitForPrecedingKernel();
    allowNextKernel();
    // Warp 0: the power form, from the heights in the frame (trace.h). Warp 1 meanwhile: the
    // patch's unit, from the extent of the same 16 heights reduced across the warp (lanes 16-31
    // repeat lanes 0-15), so that no thread works it out alone after its samples.
    const double* c = a.heights + static_cast<long long>(b) * a.controls + windowStart(a.p, pi, pj);
    if (threadIdx.x < kPatchCoefficients<Sh>) {
        sPoly[threadIdx.x] =
            patchCoefficient<Sh, float>(a.p, c, a.p.zFrameMm, static_cast<int>(threadIdx.x));
    } else if (threadIdx.x >= 32 && threadIdx.x < 64) {
        const int col = threadIdx.x & 3, row = (threadIdx.x >> 2) & 3;
        const float h = heightInFrame(a.p, c[row * a.p.nx + col]);
        const float right = __shfl_down_sync(0xffffffffu, h, 1);
        const float below = __shfl_down_sync(0xffffffffu, h, 4);
        SpanHeightExtent e = heightExtent(h, right, col < 3, below, row < 3);
#pragma unroll
        for (int off = 16; off > 0; off >>= 1) {
            const SpanHeightExtent o{__shfl_xor_sync(0xffffffffu, e.zMin, off),
                                     __shfl_xor_sync(0xffffffffu, e.zMax, off),
                                     __shfl_xor_sync(0xffffffffu, e.du, off),
                                     __shfl_xor_sync(0xffffffffu, e.dv, off)};
            e = mergeExtents(e, o);
        }
        if (threadIdx.x == 32) {
            sBound = sampleFluxBoundW<L, M>(a.p, e, pi, pj);
            sQuantum = patchQuantum(sBound, a.samplesPerPatch, a.globalExp, a.maxShift);
        }
    }
    __syncthreads();
    PatchForm<Sh> span;
    patchFormFromCoefficients<Sh>(sPoly, span);

    const int width = a.p.width, height = a.p.height;
    KeptSample<S> kept[K];
    PixelBox box;
    float maxFlux = 0.0f;
#pragma unroll
    for (int k = 0; k < K; ++k) {
        Hit h{0.0f, 0.0f, 0.0f};
        if (i0 + k * BLOCK < a.samplesPerPatch) {
            float2 t;
            if constexpr (kEarly)
                t = uv[k];
            else
                t = samplePointOf(k);
            h = tracePolySample<L, M>(a.p, span, pi, pj, t.x, t.y);
        }
        maxFlux = fmaxf(maxFlux, h.fluxW);
        kept[k].keep(h, width, height);
        growPixelBox<S>(box, kept[k].footprint(width, height), width, height);
    }
    int corners[4] = {-box.x0, box.x1, -box.y0, box.y1};  // all maxima
    blockMax<BLOCK>(corners, sBox);
    const PixelBox px{-corners[0], corners[1], -corners[2], corners[3]};
    const float bound = sBound;
    const FluxQuantum qn = sQuantum;
    unsigned int* status = a.status + b;
    if (maxFlux > bound) atomicOr(status, kStatusBoundViolated);
    if (qn.outOfRange) {  // uniform over the block, as everything below that returns early
        if (threadIdx.x == 0) atomicOr(status, kStatusOutOfRange);
        return;
    }
    if (px.empty()) return;  // nothing of this tile reaches the receiver

    unsigned long long* image = a.image + static_cast<long long>(b) * a.pixels;
    if (!qn.bounded) {  // global units per splat, 64-bit
        const double unitsPerW = exp2i(qn.exponent);
        bool overflow = false;
#pragma unroll
        for (int k = 0; k < K; ++k)
            splatFootprint<S>(kept[k].footprint(width, height), width, height,
                              [&](int idx, float f) {
                                  const unsigned long long n = fluxCount64(f, unitsPerW);
                                  if (n > a.unboundedLimit)
                                      overflow = true;
                                  else if (n != 0ull)
                                      atomicAdd(image + idx, n);
                              });
        if (overflow) atomicOr(status, kStatusOutOfRange);
        return;
    }
    // 2^e as a float when it is one (flux_quantum.h: the counts are then the same).
    const bool floatScale = qn.exponent >= -126 && qn.exponent <= 127;
    const float unitsPerWf = floatScale ? __int_as_float((qn.exponent + 127) << 23) : 0.0f;
    const double unitsPerW = exp2i(qn.exponent);
    auto count = [&](float f) {
        return floatScale ? fluxCount32(f, unitsPerWf) : fluxCount32(f, unitsPerW);
    };
    const int shift = a.globalExp - qn.exponent;
    const int extent = px.pixels();
    if (extent > a.windowPixels) {  // too wide for the window: the same counts, unbuffered
#pragma unroll
        for (int k = 0; k < K; ++k)
            splatFootprint<S>(
                kept[k].footprint(width, height), width, height, [&](int idx, float f) {
                    const unsigned int n = count(f);
                    if (n != 0u)
                        atomicAdd(image + idx, static_cast<unsigned long long>(n) << shift);
                });
        return;
    }
    for (int j = threadIdx.x; j < extent; j += BLOCK) window[j] = 0u;
    __syncthreads();
    const int columns = px.columns(), rows = px.rows();
#pragma unroll
    for (int k = 0; k < K; ++k)
        splatFootprint<S>(inBox(kept[k].footprint(width, height), px), columns, rows,
                          [&](int j, float f) {
                              const unsigned int n = count(f);
                              if (n != 0u) atomicAdd(window + j, n);
                          });
    __syncthreads();
    unsigned long long* corner = image + static_cast<long long>(px.y0) * width + px.x0;
    for (int j = threadIdx.x; j < extent; j += BLOCK) {
        const unsigned int n = window[j];
        if (n == 0u) continue;
        const int r = j / columns;
        atomicAdd(corner + r * width + (j - r * columns), static_cast<unsigned long long>(n)
                                                              << shift);
    }
}

// The SPSA update of the iteration whose 2q probes were just scored (spsa.h, Eq. 1 and 2), run
// by the finish kernel's last block, exactly as the CPU loop: th_i = spsaUpdate(...), the box,
// and the next iteration's candidates written for the next trace kernel (spsaProbe: row 2j is
// th + c_k D_kj, row 2j+1 is th - c_k D_kj, row 2q is th itself).
struct SpsaStepLaunch {
    double* theta;
    double* batch;  // (2q + 1) * controls: the candidates of the next iteration
    const double* akByIteration;
    const double* ckByIteration;  // up to the last iteration + 1
    int* iteration;               // k; advanced here
    double* snapshot;             // theta before the update, when the batch scores it (2q + 1)
    std::uint32_t seed;
    int q;
    int controls;
    double loMm, hiMm;  // box on the heights when lo < hi
};
constexpr int kMaxSpsaQ = 64;

struct NoStep {};

__device__ inline void writeSpsaCandidates(const SpsaStepLaunch& s, int k, double ck, int i,
                                           double theta) {
    for (int j = 0; j < s.q; ++j) {
        s.batch[static_cast<long long>(2 * j) * s.controls + i] =
            spsaProbe(theta, +1.0, s.seed, k, j, i, ck);
        s.batch[static_cast<long long>(2 * j + 1) * s.controls + i] =
            spsaProbe(theta, -1.0, s.seed, k, j, i, ck);
    }
    s.batch[static_cast<long long>(2 * s.q) * s.controls + i] = theta;
}

struct FinishLaunch {
    unsigned long long* image;  // batch * pixels counts; cleared here
    const double* target;       // pixels, or null
    double* irradiance;         // batch * pixels W/mm^2, or null
    double* partial;            // batch * chunks
    unsigned int* counter;      // one: blocks finished in this launch; zero between launches
    unsigned int* status;       // batch, cleared here
    unsigned int* statusOut;    // batch: the status of this evaluation
    double* mse;                // batch, or null
    long long pixels;
    int chunkPixels;
    int chunks;
    double wattsPerCount;  // 2^-G
    double invPixelAreaMm2;
};

// One block per (chunk of chunkPixels pixels, candidate): irradiance and squared error of its
// pixels, summed in a fixed order (thread strides, then a shuffle tree, then warps in order).
// The last block of the launch (one ticket for all) adds each candidate's chunk sums in chunk
// order, one thread per candidate, so the sum does not depend on the batch size or on which
// block finishes first; with an SPSA step it then updates theta from those values. One
// ticket rather than one per candidate: the step waits for two round trips to memory after
// the last chunk instead of four.
template <int BLOCK, class Step>
__global__ void __launch_bounds__(BLOCK) finishImages(const FinishLaunch f, const Step step) {
    constexpr bool kStep = !std::is_same_v<Step, NoStep>;
    __shared__ double sWarp[BLOCK / 32];
    __shared__ bool sLast;
    __shared__ double sPlus[kMaxSpsaQ], sMinus[kMaxSpsaQ];
    waitForPrecedingKernel();  // the trace kernel's counts and status
    allowNextKernel();
    const int b = blockIdx.y;
    const int chunk = blockIdx.x;
    const long long begin = static_cast<long long>(chunk) * f.chunkPixels;
    const long long end = min(f.pixels, begin + f.chunkPixels);
    unsigned long long* img = f.image + b * f.pixels;
    const bool bad = (f.status[b] & kStatusOutOfRange) != 0u;
    // Loads first, then stores: the pixels of one thread are independent round trips to L2,
    // which matters at small batches where few blocks run.
    constexpr int kPer = 4;
    double acc = 0.0;
    for (long long i0 = begin + threadIdx.x; i0 < end; i0 += BLOCK * kPer) {
        unsigned long long n[kPer];
        double t[kPer];
#pragma unroll
        for (int r = 0; r < kPer; ++r) {
            const long long i = i0 + r * BLOCK;
            n[r] = i < end ? img[i] : 0ull;
            t[r] = (f.target && i < end) ? f.target[i] : 0.0;
        }
#pragma unroll
        for (int r = 0; r < kPer; ++r) {
            const long long i = i0 + r * BLOCK;
            if (i >= end) break;
            img[i] = 0ull;
            const double irr = static_cast<double>(n[r]) * f.wattsPerCount * f.invPixelAreaMm2;
            if (f.irradiance)
                f.irradiance[b * f.pixels + i] =
                    bad ? __longlong_as_double(0x7ff8000000000000ll) : irr;
            if (f.target) {
                const double d = irr - t[r];
                acc += d * d;
            }
        }
    }
#pragma unroll
    for (int off = 16; off > 0; off >>= 1) acc += __shfl_down_sync(0xffffffffu, acc, off);
    if ((threadIdx.x & 31) == 0) sWarp[threadIdx.x >> 5] = acc;
    __syncthreads();
    if (threadIdx.x == 0) {
        double s = 0.0;
#pragma unroll
        for (int w = 0; w < BLOCK / 32; ++w) s += sWarp[w];
        f.partial[static_cast<long long>(b) * f.chunks + chunk] = s;
        __threadfence();
        const unsigned int ticket = atomicAdd(f.counter, 1u);
        sLast = ticket == gridDim.x * gridDim.y - 1u;
    }
    __syncthreads();
    if (!sLast) return;
    __threadfence();
    // The step's inputs are loaded before the sums, so that their round trips overlap.
    int k = 0;
    double ak = 0.0, ck = 0.0, ckNext = 0.0, theta0 = 0.0;
    if constexpr (kStep) {
        k = *step.iteration;
        ak = step.akByIteration[k];
        ck = step.ckByIteration[k];
        ckNext = step.ckByIteration[k + 1];
        if (static_cast<int>(threadIdx.x) < step.controls) theta0 = step.theta[threadIdx.x];
    }
    const int batch = static_cast<int>(gridDim.y);
    for (int c = threadIdx.x; c < batch; c += BLOCK) {
        const volatile double* part = f.partial + static_cast<long long>(c) * f.chunks;
        double s = 0.0;
        for (int j = 0; j < f.chunks; ++j) s += part[j];
        const unsigned int status = f.status[c];
        const double mse = (status & kStatusOutOfRange) != 0u
                               ? __longlong_as_double(0x7ff0000000000000ll)
                               : s / static_cast<double>(f.pixels);
        if (f.mse) f.mse[c] = mse;
        f.statusOut[c] = status;
        f.status[c] = 0u;
        if constexpr (kStep) {
            if (c < 2 * step.q) (c % 2 == 0 ? sPlus : sMinus)[c / 2] = mse;
        }
    }
    if (threadIdx.x == 0) *f.counter = 0u;
    if constexpr (kStep) {
        __syncthreads();
        const bool box = step.loMm < step.hiMm;
        for (int i = threadIdx.x; i < step.controls; i += BLOCK) {
            const double th = i < BLOCK ? theta0 : step.theta[i];
            if (batch > 2 * step.q) step.snapshot[i] = th;  // a report iteration
            double t = spsaUpdate(th, sPlus, sMinus, step.q, step.seed, k, i, ak, ck);
            if (box) t = t < step.loMm ? step.loMm : (step.hiMm < t ? step.hiMm : t);
            step.theta[i] = t;
            writeSpsaCandidates(step, k + 1, ckNext, i, t);
        }
        __syncthreads();
        if (threadIdx.x == 0) *step.iteration = k + 1;
    }
}

}  // namespace caustic::cuda
