// The sample loops' lane type (lanes.h): a sample traced in a lane is the float trace of that
// sample, bit for bit, for the hit and for its derivatives.
#include "caustic/render/lanes.h"

#include <gtest/gtest.h>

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
