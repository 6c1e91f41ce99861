// The sample loops' lane type (lanes.h): a sample traced in a lane is the float trace of that
// sample, bit for bit, for the hit and for its derivatives.
#include "caustic/render/lanes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "caustic/derivatives/sample_derivative.h"
#include "caustic/scene/scene.h"
#include "test_scenes.h"

namespace caustic {
namespace {

bool sameBits(float a, float b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

template <LightType L, MaterialType M>
void expectLanesTraceAsFloats(const Scene& scene, const Surface& s) {
    const SurfaceGrid& g = s.grid();
    const TraceParams p = makeTraceParams(scene, g, 64);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    int dropped = 0, landed = 0;
    for (int patch = 0; patch < g.patchCount(); ++patch) {
        const int pi = patch % g.spansX(), pj = patch / g.spansX();
        SpanPoly<float> span;
        makeSpanPoly(s.heightsMm().data() + pj * g.nx + pi, g.nx, p.zFrameMm, span);
        float u[kLanes], v[kLanes];
        for (int i = 0; i < kLanes; ++i) {
            u[i] = unit(rng);
            v[i] = unit(rng);
        }
        const HitT<FloatLanes> h = tracePolySample<L, M, FloatLanes, FloatLanes>(
            p, span, pi, pj, FloatLanes::load(u), FloatLanes::load(v));
        using DualLanes = Dual<FloatLanes, 3>;
        const HitT<DualLanes> d = tracePolySample<L, M, DualLanes, FloatLanes>(
            p, span, pi, pj, FloatLanes::load(u), FloatLanes::load(v));
        for (int i = 0; i < kLanes; ++i) {
            const Hit f = tracePolySample<L, M>(p, span, pi, pj, u[i], v[i]);
            const HitDerivative fd = traceSampleDerivative<L, M>(p, span, pi, pj, u[i], v[i]);
            EXPECT_TRUE(sameBits(h.fx.lane(i), f.fx)) << patch << " " << i;
            EXPECT_TRUE(sameBits(h.fy.lane(i), f.fy)) << patch << " " << i;
            EXPECT_TRUE(sameBits(h.fluxW.lane(i), f.fluxW)) << patch << " " << i;
            EXPECT_TRUE(sameBits(d.fluxW.v.lane(i), f.fluxW)) << patch << " " << i;
            if (f.fluxW > 0.0f) {
                ++landed;
                for (int c = 0; c < 3; ++c) {
                    EXPECT_TRUE(sameBits(d.fx.d[c].lane(i), fd.fx.d[c])) << patch << " " << c;
                    EXPECT_TRUE(sameBits(d.fy.d[c].lane(i), fd.fy.d[c])) << patch << " " << c;
                    EXPECT_TRUE(sameBits(d.fluxW.d[c].lane(i), fd.fluxW.d[c])) << patch;
                }
            } else {
                ++dropped;
            }
        }
    }
    EXPECT_GT(landed, 0);
    (void)dropped;
}

template <LightType L, MaterialType M>
void expectLanesTraceAsFloats(const Scene& scene) {
    expectLanesTraceAsFloats<L, M>(scene, test::wavy(scene, 2.0, 5));
}

TEST(Lanes, RefractorSamplesTraceAsFloats) {
    Scene s =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 64);
    s.material.ior = 1.5;
    expectLanesTraceAsFloats<LightType::Point, MaterialType::Refractive>(s);
}

TEST(Lanes, MirrorSamplesUnderADirectionalLightTraceAsFloats) {
    const Scene s =
        test::flatScene(MaterialType::Reflective, LightType::Directional, 50, 12, 200, 300, 75, 64);
    expectLanesTraceAsFloats<LightType::Directional, MaterialType::Reflective>(s);
}

TEST(Lanes, MirrorSamplesUnderAPointLightTraceAsFloats) {
    const Scene s =
        test::flatScene(MaterialType::Reflective, LightType::Point, 50, 12, 200, 300, 75, 64);
    expectLanesTraceAsFloats<LightType::Point, MaterialType::Reflective>(s);
}

TEST(Lanes, ParaboloidMirrorSamplesTraceAsFloats) {
    Scene s = test::flatScene(MaterialType::Reflective, LightType::Point, 40, 16, 50, 200, 50, 50);
    s.surface.init.kind = SurfaceInitKind::Paraboloid;
    s.surface.init.vertexZMm = 0;
    s.surface.init.focalLengthMm = 50;
    expectLanesTraceAsFloats<LightType::Point, MaterialType::Reflective>(
        s, makeInitialSurface(s.surface));
}

// The splat's footprints over lanes (footprintLanes) against footprint<S> and
// splatFootprint's weighted fluxes, bit for bit: hits inside, on and off the border of a 13 x 7
// receiver, without flux, and not numbers.
TEST(Lanes, FootprintsAreTheScalarSplats) {
    constexpr int w = 13, h = 7, n = 64 * kLanes;
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> px(-2.0f, w + 2.0f), py(-2.0f, h + 2.0f);
    std::uniform_real_distribution<float> flux(0.0f, 1.0f);
    float fx[n], fy[n], fl[n];
    for (int i = 0; i < n; ++i) {
        fx[i] = px(rng);
        fy[i] = py(rng);
        const float f = flux(rng);
        fl[i] = f < 0.2f ? 0.0f : f;
    }
    // Whole and half pixels, the edges, and what no hit should be.
    const float specials[] = {0.0f, 0.5f,          1.0f,     -0.5f,     -1.0f, 12.5f, 13.0f, 6.5f,
                              7.0f, std::nanf(""), INFINITY, -INFINITY, -0.0f, 1e30f, -1e30f};
    int i = 0;
    for (float a : specials)
        for (float b : specials) {
            fx[i] = a;
            fy[i] = b;
            fl[i] = 0.75f;
            ++i;
        }
    fl[i++] = std::nanf("");
    fl[i++] = -1.0f;
    auto check = [&](auto kind) {
        constexpr SplatKind S = decltype(kind)::value;
        int ix[n], iy[n];
        float fw[n], a[4 * n];
        footprintLanes<S, n>(fx, fy, fl, n, w, h, ix, iy, fw, a);
        int landed = 0;
        for (int k = 0; k < n; ++k) {
            const Footprint f = footprint<S>(Hit{fx[k], fy[k], fl[k]}, w, h);
            EXPECT_TRUE(sameBits(fw[k], f.fluxW)) << k;
            if (!(f.fluxW > 0.0f)) continue;
            ++landed;
            EXPECT_EQ(ix[k], f.ix) << k;
            EXPECT_EQ(iy[k], f.iy) << k;
            if constexpr (S == SplatKind::Bilinear) {
                // What splatFootprint adds to each of the four pixels it reaches.
                const int base = f.iy * w + f.ix;
                const int offset[4] = {0, 1, w, w + 1};
                splatFootprint<S>(f, w, h, [&](int idx, float v) {
                    int c = 0;
                    while (c < 3 && idx - base != offset[c]) ++c;
                    EXPECT_EQ(idx - base, offset[c]) << k;
                    EXPECT_TRUE(sameBits(a[c * n + k], v)) << k << " " << c;
                });
            }
        }
        EXPECT_GT(landed, n / 4);
    };
    check(std::integral_constant<SplatKind, SplatKind::Nearest>{});
    check(std::integral_constant<SplatKind, SplatKind::Bilinear>{});
}

TEST(Lanes, MaskSelectsPerLane) {
    float a[kLanes], b[kLanes];
    for (int i = 0; i < kLanes; ++i) {
        a[i] = static_cast<float>(i) - 3.5f;
        b[i] = -0.0f;
    }
    const FloatLanes x = FloatLanes::load(a);
    const FloatLanes r = gselect(x > 0.0f, x, FloatLanes::load(b));
    for (int i = 0; i < kLanes; ++i) {
        EXPECT_TRUE(sameBits(r.lane(i), a[i] > 0.0f ? a[i] : -0.0f)) << i;
        EXPECT_TRUE(sameBits(FloatLanes(-0.0f).lane(i), -0.0f));
        EXPECT_EQ(gabs(x).lane(i), std::fabs(a[i]));
    }
}

}  // namespace
}  // namespace caustic
