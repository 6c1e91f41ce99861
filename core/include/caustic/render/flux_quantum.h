// Exact accumulation of sample flux for a backend whose additions run in any order (the
// CUDA renderer): every splat is rounded once to an integer count of a power-of-two unit, and
// counts are added as integers, so the image does not depend on the order of the additions,
// on the tiling of the work or on the batch size.
//
// Two units:
//  - the global unit 2^-G W of the image (64-bit counts). G is fixed per renderer from a
//    reference flux F_ref (the most a scene could physically send: 4 pi I for a point light,
//    E * aperture area for a directional one, times the reflectance) so that 2^16 * F_ref
//    still fits in 2^62 units;
//  - the unit 2^-e W of one patch (32-bit counts in a shared-memory window), e <= G, chosen
//    from an upper bound B on the flux of any sample of that patch (sampleFluxBoundW) so that
//    all N samples of the patch together stay below 2^29 units. A patch count c is worth
//    c << (G - e) global units: the shift is exact, so a splat adds the same integer whether
//    it went through a window or straight into the image.
//
// Error: each splat is rounded to the nearest unit of its patch, 2^-e <= 2^-28 * N * B, i.e.
// at most 2^-29 N B W per splat. With B within a small factor of the actual sample flux this
// is ~1e-6 of a sample's flux, about 1e-8 of the image in relative L2 (the CPU renderer sums
// float fluxes in double; tests/cuda bound the difference). Patches whose bound is infinite
// (a point light inside the patch's bounding box) are counted in global units, per splat.
#pragma once

#include <cmath>
#include <cstdint>

#include "caustic/base/config.h"
#include "caustic/scene/trace.h"

namespace caustic {

// What the flux bound needs of a span's 16 control heights (in the frame): their range and
// the largest difference between neighbours along u (du) and along v (dv). Minima, maxima and
// absolute differences are exact, so any order of evaluation gives the same four floats (the
// CUDA kernel reduces them across a warp).
struct SpanHeightExtent {
    float zMin, zMax, du, dv;
};

template <typename H>
CAUSTIC_CPU_GPU inline SpanHeightExtent spanHeightExtent(const H* span, int stride) {
    float zMin = static_cast<float>(span[0]), zMax = zMin, du = 0.0f, dv = 0.0f;
    for (int b = 0; b < 4; ++b) {
        for (int a = 0; a < 4; ++a) {
            const float h = static_cast<float>(span[b * stride + a]);
            zMin = h < zMin ? h : zMin;
            zMax = h > zMax ? h : zMax;
            if (a < 3) {
                const float d = std::fabs(static_cast<float>(span[b * stride + a + 1]) - h);
                du = d > du ? d : du;
            }
            if (b < 3) {
                const float d = std::fabs(static_cast<float>(span[(b + 1) * stride + a]) - h);
                dv = d > dv ? d : dv;
            }
        }
    }
    return {zMin, zMax, du, dv};
}

// The two steps of that reduction across a warp: the extent of one height h with its right and
// lower neighbours (each counted only where the span has it), and the extent of two parts.
CAUSTIC_CPU_GPU inline SpanHeightExtent heightExtent(float h, float right, bool hasRight,
                                                     float below, bool hasBelow) {
    return {h, h, hasRight ? std::fabs(right - h) : 0.0f, hasBelow ? std::fabs(below - h) : 0.0f};
}
CAUSTIC_CPU_GPU inline SpanHeightExtent mergeExtents(const SpanHeightExtent& a,
                                                     const SpanHeightExtent& b) {
    return {b.zMin < a.zMin ? b.zMin : a.zMin, b.zMax > a.zMax ? b.zMax : a.zMax,
            b.du > a.du ? b.du : a.du, b.dv > a.dv ? b.dv : a.dv};
}

// Upper bound in W on the flux any sample of patch (pi, pj) carries to the receiver (after the
// reflectance, before the splat weights), from the extent of the span's 16 control heights.
// Infinite when no finite bound follows (the light is inside, or within 1e-3 of a pitch of,
// the patch's bounding box).
//
// Why it holds: the derivative of a uniform cubic B-spline is a convex combination of control
// differences (Abel summation of the basis derivatives: weights s^2/2, (1+2t-2t^2)/2, t^2/2),
// so |zu| <= max |c[b][a+1] - c[b][a]| and |zv| <= max |c[b+1][a] - c[b][a]|; the surface lies
// in the convex hull of its control heights, so a point light is at least the distance to the
// box [x range] x [y range] x [min c, max c] away; and |n . d| <= |n|. The factor 1.01 covers
// float rounding in both computations (a few ulps each).
template <LightType L, MaterialType M>
CAUSTIC_CPU_GPU inline float sampleFluxBoundW(const TraceParams& p, const SpanHeightExtent& e,
                                              int pi, int pj) {
    const float nx = p.hyMm * e.du, ny = p.hxMm * e.dv, nz = p.hxMm * p.hyMm;
    const float nLen = std::sqrt(nx * nx + ny * ny + nz * nz);
    float bound;
    if constexpr (L == LightType::Point) {
        const float x0 = p.x0Mm + static_cast<float>(pi) * p.hxMm, x1 = x0 + p.hxMm;
        const float y0 = p.y0Mm + static_cast<float>(pj) * p.hyMm, y1 = y0 + p.hyMm;
        auto gap = [](float lo, float hi, float c) {
            return c < lo ? lo - c : (c > hi ? c - hi : 0.0f);
        };
        const float gx = gap(x0, x1, p.lightPosMm.x), gy = gap(y0, y1, p.lightPosMm.y);
        const float gz = gap(e.zMin, e.zMax, p.lightPosMm.z);
        const float r2 = gx * gx + gy * gy + gz * gz;
        const float tooClose = 1e-3f * (p.hxMm + p.hyMm);
        if (!(r2 > tooClose * tooClose)) return INFINITY;
        bound = p.intensityWPerSr * nLen / r2 * p.invSamples;
    } else {
        bound = p.irradianceWPerMm2 * nLen * p.invSamples;
    }
    if constexpr (M == MaterialType::Reflective) bound *= p.reflectance;
    return 1.01f * bound;
}

// The same from the span's 16 control heights (`span`, `stride` as for illuminateSpan).
template <LightType L, MaterialType M, typename H>
CAUSTIC_CPU_GPU inline float sampleFluxBoundW(const TraceParams& p, const H* span, int stride,
                                              int pi, int pj) {
    return sampleFluxBoundW<L, M>(p, spanHeightExtent(span, stride), pi, pj);
}

// The global exponent G for a reference flux F_ref in W (see the top of this file).
inline int globalFluxExponent(double referenceFluxW) {
    if (!(referenceFluxW > 0.0) || !std::isfinite(referenceFluxW)) referenceFluxW = 1.0;
    int ex = 0;
    std::frexp(referenceFluxW, &ex);  // F_ref < 2^ex
    return 46 - ex;                   // 2^16 * F_ref * 2^G < 2^62
}

// The largest G - e for which a patch's at most 2^30 counts, shifted to global units, leave
// room for all `patches` patches in 2^62: 2^(30 + G - e) * patches <= 2^62.
inline int maxPatchShift(int patches) {
    int lg = 0;
    while ((std::int64_t(1) << lg) < patches) ++lg;
    return 32 - lg;
}

// The unit of one patch: counts are in 2^-exponent W.
struct FluxQuantum {
    int exponent;     // e <= G
    bool bounded;     // false: count every splat in global units (e == G), 64-bit
    bool outOfRange;  // the patch could overflow the image's 64-bit counts
};

CAUSTIC_CPU_GPU inline FluxQuantum patchQuantum(float sampleBoundW, int samplesPerPatch,
                                                int globalExp, int maxShift) {
    const float total = sampleBoundW * static_cast<float>(samplesPerPatch);
    if (!(total <= 3.0e38f)) return {globalExp, false, false};  // infinite or NaN
    if (!(total > 0.0f)) return {globalExp, true, false};       // nothing can be added
    int ex = 0;
    std::frexp(total, &ex);  // total < 2^ex
    int e = 29 - ex;         // N * B * 2^e < 2^29
    e = e < globalExp ? e : globalExp;
    return {e, true, globalExp - e > maxShift};
}

// 2^k as a double, for |k| < 1023.
CAUSTIC_CPU_GPU inline double exp2i(int k) {
    return std::ldexp(1.0, k);
}

// A splat's flux as a count of units of `unitsPerW` (= 2^e), rounded to nearest even.
CAUSTIC_CPU_GPU inline std::uint32_t fluxCount32(float fluxW, double unitsPerW) {
#if CAUSTIC_IS_GPU_CODE
    return __double2uint_rn(static_cast<double>(fluxW) * unitsPerW);
#else
    return static_cast<std::uint32_t>(std::nearbyint(static_cast<double>(fluxW) * unitsPerW));
#endif
}

// The same count with the scale as a float: identical whenever unitsPerW = 2^e with
// -126 <= e <= 127 (the product is then exact, or below 2^-126 and counted as 0 either way).
CAUSTIC_CPU_GPU inline std::uint32_t fluxCount32(float fluxW, float unitsPerW) {
#if CAUSTIC_IS_GPU_CODE
    return __float2uint_rn(fluxW * unitsPerW);
#else
    return static_cast<std::uint32_t>(std::nearbyint(fluxW * unitsPerW));
#endif
}

CAUSTIC_CPU_GPU inline std::uint64_t fluxCount64(float fluxW, double unitsPerW) {
#if CAUSTIC_IS_GPU_CODE
    return __double2ull_rn(static_cast<double>(fluxW) * unitsPerW);
#else
    return static_cast<std::uint64_t>(std::nearbyint(static_cast<double>(fluxW) * unitsPerW));
#endif
}

}  // namespace caustic
