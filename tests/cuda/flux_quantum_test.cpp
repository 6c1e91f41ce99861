// The fixed-point flux accumulation of the CUDA renderer (flux_quantum.h), checked on the CPU:
// the per-patch flux bound really bounds every sample, and the patch units keep their counts
// inside 32 bits with exact shifts to the image's unit.
#include "caustic/render/flux_quantum.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "caustic/scene/sampling.h"
#include "caustic/scene/trace.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

struct BoundStats {
    double worstRatio = 0;  // max over patches of max sample flux / bound (must be <= 1)
    double loosest = 0;     // max over patches of bound / max sample flux
};

template <LightType L, MaterialType M>
BoundStats checkBound(const Scene& scene, const Surface& s, int n) {
    const SurfaceGrid& g = s.grid();
    const TraceParams p = makeTraceParams(scene, g, n);
    const SamplerParams sp = makeSamplerParams(Sampler::Random, n, 5);
    std::vector<float> h(s.heightsMm().begin(), s.heightsMm().end());
    BoundStats st;
    for (int pj = 0; pj < g.spansY(); ++pj) {
        for (int pi = 0; pi < g.spansX(); ++pi) {
            const float* span = h.data() + pj * g.nx + pi;
            const float bound = sampleFluxBoundW<L, M>(p, span, g.nx, pi, pj);
            float maxFlux = 0;
            for (int i = 0; i < n; ++i) {
                const SamplePoint q = samplePoint(sp, pj * g.spansX() + pi, i);
                const Hit hit = traceSpanSample<L, M>(p, span, g.nx, pi, pj, q.u, q.v);
                // Refraction may drop a sample; its incident flux is bounded all the same.
                const Incidence in = illuminateSpan<L>(p, span, g.nx, pi, pj, q.u, q.v);
                maxFlux =
                    std::max({maxFlux, hit.fluxW,
                              in.fluxW * (M == MaterialType::Reflective ? p.reflectance : 1.0f)});
            }
            st.worstRatio = std::max(st.worstRatio, double(maxFlux) / bound);
            st.loosest = std::max(st.loosest, bound / double(maxFlux));
        }
    }
    return st;
}

TEST(FluxQuantum, SampleBoundHoldsForEverySampleOfEveryPatch) {
    for (double amp : {0.0, 0.5, 3.0, 20.0}) {
        Scene refr =
            test::flatScene(MaterialType::Refractive, LightType::Point, 50, 10, 120, -100, 75, 64);
        Scene refl =
            test::flatScene(MaterialType::Reflective, LightType::Point, 50, 10, 60, 400, 300, 64);
        Scene dir = test::flatScene(MaterialType::Refractive, LightType::Directional, 50, 10, 60,
                                    -100, 75, 64);
        dir.light.direction = {0.28, -0.14, -0.95};
        const double len = std::sqrt(0.28 * 0.28 + 0.14 * 0.14 + 0.95 * 0.95);
        dir.light.direction = {0.28 / len, -0.14 / len, -0.95 / len};
        Scene dirRefl = dir;
        dirRefl.material.type = MaterialType::Reflective;
        const BoundStats a =
            checkBound<LightType::Point, MaterialType::Refractive>(refr, wavy(refr, amp, 1), 512);
        const BoundStats b =
            checkBound<LightType::Point, MaterialType::Reflective>(refl, wavy(refl, amp, 2), 512);
        const BoundStats c = checkBound<LightType::Directional, MaterialType::Refractive>(
            dir, wavy(dir, amp, 3), 512);
        const BoundStats d = checkBound<LightType::Directional, MaterialType::Reflective>(
            dirRefl, wavy(dirRefl, amp, 4), 512);
        for (const BoundStats& st : {a, b, c, d}) {
            EXPECT_LE(st.worstRatio, 1.0) << "amplitude " << amp;
            // Not vacuous: within a small factor of the brightest sample for gentle surfaces.
            if (amp <= 3.0) {
                EXPECT_LT(st.loosest, 4.0) << "amplitude " << amp;
            }
        }
    }
}

TEST(FluxQuantum, BoundIsInfiniteWhenThePointLightTouchesThePatch) {
    Scene scene =
        test::flatScene(MaterialType::Reflective, LightType::Point, 10, 6, 0.0, 100, 50, 16);
    const Surface s = makeInitialSurface(scene.surface);  // z = 0, light at z = 0
    const TraceParams p = makeTraceParams(scene, s.grid(), 64);
    std::vector<float> h(s.heightsMm().begin(), s.heightsMm().end());
    // The light at the origin lies on the middle patch (1, 1); patch (0, 0) is 4.7 mm away.
    EXPECT_TRUE(std::isinf(sampleFluxBoundW<LightType::Point, MaterialType::Reflective>(
        p, h.data() + 1 * 6 + 1, 6, 1, 1)));
    EXPECT_TRUE(std::isfinite(
        sampleFluxBoundW<LightType::Point, MaterialType::Reflective>(p, h.data(), 6, 0, 0)));
    EXPECT_FALSE(patchQuantum(INFINITY, 64, 40, 20).bounded);
}

TEST(FluxQuantum, PatchUnitsKeepCountsIn32BitsAndShiftExactly) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> logB(-40.0, 20.0);
    const int patches = 3721;
    const int maxShift = maxPatchShift(patches);
    EXPECT_EQ(maxShift, 32 - 12);  // 2^12 = 4096 >= 3721
    for (double fRef : {1e-6, 1.0, 12566.0, 1e9}) {
        const int G = globalFluxExponent(fRef);
        // 2^16 * F_ref in units of 2^-G stays below 2^62.
        EXPECT_LT(std::ldexp(fRef * 65536.0, G), std::ldexp(1.0, 62));
        EXPECT_GT(std::ldexp(fRef * 65536.0, G), std::ldexp(1.0, 60));
        for (int t = 0; t < 2000; ++t) {
            const float bound = static_cast<float>(fRef * std::pow(2.0, logB(rng)) / 2048);
            for (int n : {1, 256, 2048, 1 << 20}) {
                const FluxQuantum q = patchQuantum(bound, n, G, maxShift);
                ASSERT_TRUE(q.bounded);
                ASSERT_LE(q.exponent, G);
                // All n samples at the bound, rounded up, with 4 splats each: below 2^30.
                const double worst = std::ldexp(double(bound) * n, q.exponent) + 2.0 * n;
                ASSERT_LT(worst, std::ldexp(1.0, 30)) << bound << " " << n;
                // Not wasteful: unless capped by G, the patch uses at least 2^27 of 2^29.
                if (q.exponent < G) {
                    ASSERT_GE(std::ldexp(double(bound) * n, q.exponent), std::ldexp(1.0, 27));
                }
                if (!q.outOfRange) {
                    ASSERT_LE(G - q.exponent, maxShift);
                    // A full patch of counts, shifted, times the patch count, fits in 2^62.
                    ASSERT_LE(std::ldexp(double(patches), 30 + G - q.exponent),
                              std::ldexp(1.0, 62));
                }
            }
        }
    }
}

// The CUDA kernel reduces a span's extent across a warp (trace_kernels.cuh): lane l holds
// height (l & 3, (l >> 2) & 3), takes its right and lower neighbours by shuffling down 1 and 4
// (a lane past the end gets its own value) and combines with a butterfly, through the same
// heightExtent and mergeExtents as here; on spans with repeated heights and signed zeros, the
// result is the serial loop's four floats.
TEST(FluxQuantum, SpanExtentOfAWarpReductionEqualsTheSerialOne) {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> pick(0, 5);
    const float values[] = {-0.0f, 0.0f, 1.5f, -2.25f, 1e-30f, 7.0f};
    for (int t = 0; t < 2000; ++t) {
        float span[16];
        for (float& h : span) h = values[pick(rng)] * (t % 3 == 0 ? 1.0f : 0.37f * float(t % 7));
        const SpanHeightExtent serial = spanHeightExtent(span, 4);
        SpanHeightExtent lane[32];
        float h[32];
        for (int l = 0; l < 32; ++l) h[l] = span[((l >> 2) & 3) * 4 + (l & 3)];
        for (int l = 0; l < 32; ++l) {
            const int col = l & 3, row = (l >> 2) & 3;
            const float right = l + 1 < 32 ? h[l + 1] : h[l];
            const float below = l + 4 < 32 ? h[l + 4] : h[l];
            lane[l] = heightExtent(h[l], right, col < 3, below, row < 3);
        }
        for (int off = 16; off > 0; off >>= 1) {
            SpanHeightExtent next[32];
            for (int l = 0; l < 32; ++l) next[l] = mergeExtents(lane[l], lane[l ^ off]);
            std::copy(next, next + 32, lane);
        }
        // Zeros may differ in sign, which the bound cannot see (gap() of +-0 is the same).
        EXPECT_EQ(lane[0].zMin, serial.zMin) << t;
        EXPECT_EQ(lane[0].zMax, serial.zMax) << t;
        EXPECT_EQ(lane[0].du, serial.du) << t;
        EXPECT_EQ(lane[0].dv, serial.dv) << t;
        TraceParams p{};
        p.hxMm = 2.0f;
        p.hyMm = 3.0f;
        p.lightPosMm = {1.0f, 1.0f, 50.0f};
        p.intensityWPerSr = 1.0f;
        p.invSamples = 1.0f / 256.0f;
        EXPECT_EQ((sampleFluxBoundW<LightType::Point, MaterialType::Refractive>(p, lane[0], 3, 1)),
                  (sampleFluxBoundW<LightType::Point, MaterialType::Refractive>(p, span, 4, 3, 1)))
            << t;
    }
}

TEST(FluxQuantum, CountsRoundToTheNearestUnit) {
    const double unitsPerW = std::ldexp(1.0, 20);
    for (float f : {0.0f, 1e-9f, 0.25f, 1.0f, 3.14159f, 1000.0f}) {
        const double exact = double(f) * unitsPerW;
        EXPECT_LE(std::fabs(double(fluxCount32(f, unitsPerW)) - exact), 0.5) << f;
        EXPECT_LE(std::fabs(double(fluxCount64(f, unitsPerW)) - exact), 0.5) << f;
    }
    EXPECT_EQ(fluxCount32(2.5f, 1.0), 2u);  // half to even, as __double2uint_rn
    EXPECT_EQ(fluxCount32(3.5f, 1.0f), 4u);
    // The float-scale count equals the double-scale one for every power of two in float range.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> mant(0.5f, 1.0f);
    for (int t = 0; t < 20000; ++t) {
        const int e = static_cast<int>(rng() % 254) - 126;
        const float f = std::ldexp(mant(rng), -e + static_cast<int>(rng() % 30));  // f 2^e < 2^30
        if (!std::isfinite(f)) continue;  // 2^(-e + k) beyond float for e near -126: no splat
        ASSERT_EQ(fluxCount32(f, std::ldexp(1.0f, e)), fluxCount32(f, std::ldexp(1.0, e)))
            << f << " " << e;
    }
    EXPECT_EQ(fluxCount32(3.5f, 1.0), 4u);
}

}  // namespace
}  // namespace caustic
