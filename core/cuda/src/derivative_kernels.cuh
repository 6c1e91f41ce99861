// Device half of Renderer::jacobianVector and jacobianTransposeVector: the derivative of one
// sample (sample_derivative.h, the CPU's functions) in one thread per sample, one block per
// tile of kDerivBlock samples of a patch. Deterministic:
//   J^T w: each block reduces its samples' 16 span values in a fixed tree and writes them to
//          its own slot; a second kernel adds the slots onto the heights in patch and tile
//          order (no atomics, the same bits on every run);
//   J v:   a first pass finds the largest contribution of any sample to any pixel, which fixes
//          a fixed-point unit; the second adds each contribution as a 64-bit integer count of
//          that unit (integer atomics commute), so the image does not depend on the order.
#pragma once

#include <cuda_runtime.h>

#include "caustic/derivatives/sample_derivative.h"
#include "caustic/scene/sampling.h"
#include "caustic/scene/trace.h"

namespace caustic::cuda {

constexpr int kDerivBlock = 256;

struct DerivativeLaunch {
    TraceParams p;
    SamplerParams sampler;
    const float2* uv;            // samplePoint for every patch (Hammersley), or null
    const double* heights;       // the window grid (SurfaceGrid::windowCount), x fastest
    const double* dir;           // J v: the direction's window grid
    const double* weights;       // J^T w: pixels
    double* partial;             // J^T w: patches * tilesPerPatch * 16
    unsigned int* maxBits;       // J v pass 1: the largest |contribution| (float bits)
    unsigned long long* counts;  // J v pass 2: pixels, counts of `unit` (two's complement)
    double samples;              // J v pass 2: samples of the evaluation (patches x per patch)
    int spansX;
    int samplesPerPatch;
    int tilesPerPatch;
};

// The sample this thread traces, with the patch's forms in shared memory. Returns false
// for threads past the patch's samples.
template <PatchShape Sh, LightType L, MaterialType M>
__device__ inline bool deriveSample(const DerivativeLaunch& a, const float* sPoly, int patch,
                                    int pi, int pj, int i, HitDerivative& h, float2& uv) {
    if (i >= a.samplesPerPatch) return false;
    if (a.uv) {
        uv = a.uv[i];
    } else {
        const SamplePoint sp = samplePoint(a.sampler, patch, i);
        uv = make_float2(sp.u, sp.v);
    }
    PatchForm<Sh> span;
    patchFormFromCoefficients<Sh>(sPoly, span);
    h = traceSampleDerivative<L, M>(a.p, span, pi, pj, uv.x, uv.y);
    return true;
}

// Block (x: span column * tiles + tile, y: span row). The first K threads build the heights'
// patch form (K coefficients: 28 for a span, 18 for a mesh patch), the next K the direction's
// (J v only).
template <PatchShape Sh>
__device__ inline void loadPowerForms(const DerivativeLaunch& a, int pi, int pj, bool tangent,
                                      float* sPoly, float* sTangent) {
    constexpr int K = kPatchCoefficients<Sh>;
    const int first = windowStart(a.p, pi, pj);
    const int t = static_cast<int>(threadIdx.x);
    if (t < K)
        sPoly[t] = patchCoefficient<Sh, float>(a.p, a.heights + first, a.p.zFrameMm, t);
    else if (tangent && t < 2 * K)
        sTangent[t - K] = patchCoefficient<Sh, float>(a.p, a.dir + first, 0.0, t - K);
    __syncthreads();
}

// J v's fixed-point unit from pass 1's largest contribution: every pixel sums at most one
// contribution per sample, each at most `largest`, so the counts stay below 2^62. 0 when
// nothing moves, and NaN for a non-finite derivative (which the sum would carry anyway).
__device__ inline double tangentUnit(unsigned int maxBits, double samples) {
    const float largest = __uint_as_float(maxBits);
    if (!isfinite(largest)) return NAN;
    if (!(largest > 0.0f)) return 0.0;
    return static_cast<double>(largest) * samples * 0x1p-62;
}

// J v. Pass 1 (Accumulate false): the largest |contribution| into *maxBits. Pass 2: the counts
// of the unit that pass 1's result fixes (read on the device: no round trip to the host).
template <PatchShape Sh, LightType L, MaterialType M, bool Accumulate>
__global__ void __launch_bounds__(kDerivBlock) tangentSamples(const DerivativeLaunch a) {
    __shared__ float sPoly[kSpanPolyCoefficients];
    __shared__ float sTangent[kSpanPolyCoefficients];
    __shared__ float sMax[kDerivBlock / 32];
    double invUnit = 0;
    if constexpr (Accumulate) {
        const double unit = tangentUnit(*a.maxBits, a.samples);
        if (!(unit > 0)) return;  // the same for every thread: tangentImage fills the image
        invUnit = 1.0 / unit;
    }
    const int pj = blockIdx.y;
    const int pi = static_cast<int>(blockIdx.x) / a.tilesPerPatch;
    const int tile = static_cast<int>(blockIdx.x) - pi * a.tilesPerPatch;
    const int patch = pj * a.spansX + pi;
    loadPowerForms<Sh>(a, pi, pj, true, sPoly, sTangent);
    HitDerivative h;
    float2 uv;
    float largest = 0.0f;
    const int width = a.p.width, height = a.p.height;
    if (deriveSample<Sh, L, M>(a, sPoly, patch, pi, pj, tile * kDerivBlock + threadIdx.x, h, uv)) {
        PatchForm<Sh> tangent;
        patchFormFromCoefficients<Sh>(sTangent, tangent);
        const SpanSample<float> d = evalSpanPoly(tangent, uv.x, uv.y);
        const float dloc[3] = {d.z, d.zu, d.zv};
        const Footprint f = footprint<SplatKind::Bilinear>(hitValue(h), width, height);
        splatFootprintTangent(f, hitTangent(h, dloc), width, height, [&](int idx, float c) {
            if constexpr (Accumulate) {
                const long long q = __double2ll_rn(static_cast<double>(c) * invUnit);
                atomicAdd(a.counts + idx, static_cast<unsigned long long>(q));
            } else {
                largest = fmaxf(largest, fabsf(c));
            }
        });
    }
    if constexpr (!Accumulate) {
#pragma unroll
        for (int off = 16; off > 0; off >>= 1)
            largest = fmaxf(largest, __shfl_xor_sync(0xffffffffu, largest, off));
        if ((threadIdx.x & 31) == 0) sMax[threadIdx.x >> 5] = largest;
        __syncthreads();
        if (threadIdx.x == 0) {
            float m = sMax[0];
#pragma unroll
            for (int w = 1; w < kDerivBlock / 32; ++w) m = fmaxf(m, sMax[w]);
            // Non-negative floats order as their bit patterns.
            atomicMax(a.maxBits, __float_as_uint(m));
        }
    }
}

// jv[k] = counts[k] * unit / pixelArea (0 everywhere when nothing moves, NaN for a non-finite
// derivative), and the counts cleared for the next call.
__global__ void tangentImage(unsigned long long* counts, long long pixels,
                             const unsigned int* maxBits, double samples, double pixelAreaMm2,
                             double* jv) {
    const double unit = tangentUnit(*maxBits, samples);
    const bool counted = unit > 0;
    const double unitPerArea = unit / pixelAreaMm2;
    for (long long k = blockIdx.x * static_cast<long long>(blockDim.x) + threadIdx.x; k < pixels;
         k += static_cast<long long>(gridDim.x) * blockDim.x) {
        jv[k] =
            counted ? static_cast<double>(static_cast<long long>(counts[k])) * unitPerArea : unit;
        counts[k] = 0ull;
    }
}

// J^T w: each block's 16 window values, reduced in a fixed tree, into its slot of a.partial.
template <PatchShape Sh, LightType L, MaterialType M>
__global__ void __launch_bounds__(kDerivBlock) adjointSamples(const DerivativeLaunch a) {
    __shared__ float sPoly[kSpanPolyCoefficients];
    __shared__ float sAcc[16][kDerivBlock / 32];
    const int pj = blockIdx.y;
    const int pi = static_cast<int>(blockIdx.x) / a.tilesPerPatch;
    const int tile = static_cast<int>(blockIdx.x) - pi * a.tilesPerPatch;
    const int patch = pj * a.spansX + pi;
    loadPowerForms<Sh>(a, pi, pj, false, sPoly, nullptr);
    float acc[16] = {};
    HitDerivative h;
    float2 uv;
    const int width = a.p.width, height = a.p.height;
    if (deriveSample<Sh, L, M>(a, sPoly, patch, pi, pj, tile * kDerivBlock + threadIdx.x, h, uv) &&
        h.fluxW.v > 0.0f) {  // a dropped sample pulls nothing back (its derivatives may be inf)
        const Footprint f = footprint<SplatKind::Bilinear>(hitValue(h), width, height);
        const HitAdjoint adj =
            gatherFootprintAdjoint(f, width, height, [&](int idx) { return a.weights[idx]; });
        float aLoc[3];
        localAdjoint(h, adj, aLoc);
        scatterToWindow<Sh>(a.p, uv.x, uv.y, aLoc, acc);
    }
#pragma unroll
    for (int k = 0; k < 16; ++k) {
        float v = acc[k];
#pragma unroll
        for (int off = 16; off > 0; off >>= 1) v += __shfl_xor_sync(0xffffffffu, v, off);
        if ((threadIdx.x & 31) == 0) sAcc[k][threadIdx.x >> 5] = v;
    }
    __syncthreads();
    if (threadIdx.x < 16) {
        double s = 0.0;
#pragma unroll
        for (int w = 0; w < kDerivBlock / 32; ++w) s += static_cast<double>(sAcc[threadIdx.x][w]);
        a.partial[(static_cast<long long>(patch) * a.tilesPerPatch + tile) * 16 + threadIdx.x] = s;
    }
}

// The first patch index p whose window (step * p .. step * p + 3) holds window cell c >= 0.
__device__ inline int firstWindowOver(int c, int step) {
    return c > 3 ? (c - 3 + step - 1) / step : 0;
}

// jtw[(j, i)] = scale * sum over the patches (pi, pj) whose window holds cell (i, j) of the
// window grid (nx x ny, patch windows `step` apart: SurfaceGrid), in patch order, of their
// tiles' slots in tile order. A B-spline's window grid is its control grid.
__global__ void adjointToHeights(const double* partial, int nx, int ny, int step, int spansX,
                                 int spansY, int tilesPerPatch, double scale, double* jtw) {
    const int c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= nx * ny) return;
    const int i = c % nx, j = c / nx;
    double s = 0.0;
    for (int pj = firstWindowOver(j, step); pj <= min(spansY - 1, j / step); ++pj)
        for (int pi = firstWindowOver(i, step); pi <= min(spansX - 1, i / step); ++pi) {
            const int slot = 4 * (j - step * pj) + (i - step * pi);
            const long long patch = static_cast<long long>(pj) * spansX + pi;
            for (int t = 0; t < tilesPerPatch; ++t)
                s += partial[(patch * tilesPerPatch + t) * 16 + slot];
        }
    jtw[c] = s * scale;
}

}  // namespace caustic::cuda
