// The exact derivatives of the caustic (sample_derivative.h, Renderer::jacobianVector and
// jacobianTransposeVector, ImageFit) against central finite differences, on the paper's model,
// with every optional physics, and at the extremes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <type_traits>

#include "caustic/derivatives/sample_derivative.h"
#include "caustic/optimize/image_fit.h"
#include "caustic/optimize/least_squares.h"
#include "caustic/optimize/multires.h"
#include "caustic/optimize/subspace.h"
#include "caustic/render/cpu_renderer.h"
#include "test_scenes.h"
#include "test_vectors.h"

namespace caustic {
namespace {

using test::dotProduct;
using test::randomVector;

struct Case {
    std::string name;
    Scene scene;
    double amplitudeMm = 0.5;  // random height noise on the start
};

Scene refractor(LightType l) {
    Scene s = test::flatScene(MaterialType::Refractive, l, 30, 7, 120, -60, 45, 40);
    s.render.samplesPerPatch = 1024;
    s.render.splat = SplatKind::Bilinear;
    return s;
}
Scene reflector(LightType l) {
    // The mirror at z = 0 sends the light back up to a receiver at z = 60.
    Scene s = test::flatScene(MaterialType::Reflective, l, 30, 7, 120, 60, 60, 40);
    s.render.samplesPerPatch = 1024;
    s.render.splat = SplatKind::Bilinear;
    return s;
}

std::vector<Case> cases() {
    std::vector<Case> c;
    c.push_back({"refractor_point", refractor(LightType::Point)});
    c.push_back({"refractor_directional", refractor(LightType::Directional)});
    c.push_back({"reflector_point", reflector(LightType::Point)});
    c.push_back({"reflector_directional", reflector(LightType::Directional)});
    {
        Case k{"flat_refractor", refractor(LightType::Point), 0.0};
        c.push_back(k);
    }
    {
        // Slopes up to ~0.4: the caustic folds over itself.
        Case k{"steep_refractor", refractor(LightType::Point), 4.0};
        c.push_back(k);
    }
    {
        // Light at 75 degrees from the normal: grazing incidence on the mirror.
        Case k{"grazing_reflector", reflector(LightType::Directional)};
        k.scene.light.direction = {std::sin(75 * kPi / 180), 0, -std::cos(75 * kPi / 180)};
        k.scene.receiver = {60, -60, 320, -60, 60, 64, 24};
        c.push_back(k);
    }
    {
        // Light leaving glass into air at 40 degrees: beyond the critical angle (41.8) on the
        // steeper parts, total internal reflection drops those samples.
        Case k{"total_internal_reflection", refractor(LightType::Directional), 2.0};
        k.scene.material.ior = 1.0;
        k.scene.material.iorOutside = 1.5;
        k.scene.light.direction = {std::sin(40 * kPi / 180), 0, -std::cos(40 * kPi / 180)};
        k.scene.receiver = {-60, 60, 420, -60, 60, 64, 24};
        c.push_back(k);
    }
    {
        // A receiver smaller than the caustic: samples leave it over its border.
        Case k{"leaving_receiver", refractor(LightType::Point)};
        k.scene.receiver = {-60, -20, 20, -20, 20, 32, 32};
        c.push_back(k);
    }
    {
        // A receiver plane tilted by 35 degrees: the ray-plane intersection in every pixel
        // coordinate.
        Case k{"tilted_reflector", reflector(LightType::Point)};
        k.scene.receiver = test::tiltedReceiver({0, 10, 60}, 35, 60, 40);
        c.push_back(k);
    }
    {
        Case k{"tilted_refractor", refractor(LightType::Directional)};
        k.scene.light.direction = normalize(Vec3d{0.2, 0.1, -1});
        k.scene.receiver = test::tiltedReceiver({0, 0, -60}, -50, 60, 40);
        c.push_back(k);
    }
    {
        Case k{"fresnel_refractor", refractor(LightType::Point)};
        k.scene.material.fresnel = true;
        c.push_back(k);
    }
    {
        Case k{"fresnel_reflector", reflector(LightType::Point)};
        k.scene.material.fresnel = true;
        k.scene.material.ior = 1.5;
        c.push_back(k);
    }
    {
        Case k{"absorption", refractor(LightType::Point)};
        k.scene.material.absorptionPerMm = 0.01;
        c.push_back(k);
    }
    {
        Case k{"dispersion", refractor(LightType::Directional)};
        k.scene.material.cauchyBUm2 = 0.0042;
        k.scene.material.wavelengthsNm = {450, 550, 650};
        c.push_back(k);
    }
    {
        Case k{"extended_source", refractor(LightType::Point)};
        k.scene.light.radiusMm = 5;
        c.push_back(k);
    }
    // The other surfaces (surface.h): a triangle mesh, flat and smoothly shaded, and facets, on
    // both materials and lights; the noise makes the mesh's kinks and the facets' steps real.
    auto kind = [](Case k, const std::string& name, SurfaceKind sk, Shading shading, int n) {
        k.name = name;
        k.scene.surface.kind = sk;
        k.scene.surface.shading = shading;
        k.scene.surface.nx = k.scene.surface.ny = n;
        return k;
    };
    c.push_back(kind({"", refractor(LightType::Point)}, "mesh_flat_refractor", SurfaceKind::Mesh,
                     Shading::Flat, 6));
    c.push_back(kind({"", reflector(LightType::Directional)}, "mesh_flat_reflector",
                     SurfaceKind::Mesh, Shading::Flat, 5));
    c.push_back(kind({"", refractor(LightType::Directional)}, "mesh_smooth_refractor",
                     SurfaceKind::Mesh, Shading::Smooth, 6));
    c.push_back(kind({"", reflector(LightType::Point)}, "mesh_smooth_reflector", SurfaceKind::Mesh,
                     Shading::Smooth, 5));
    c.push_back(kind({"", refractor(LightType::Point), 0.2}, "facets_refractor",
                     SurfaceKind::Facets, Shading::Flat, 4));
    c.push_back(kind({"", reflector(LightType::Directional), 0.2}, "facets_reflector",
                     SurfaceKind::Facets, Shading::Flat, 3));
    {
        Case k = kind({"", refractor(LightType::Point)}, "mesh_smooth_absorption",
                      SurfaceKind::Mesh, Shading::Smooth, 5);
        k.scene.material.absorptionPerMm = 0.01;
        c.push_back(k);
    }
    {
        // A glass plate 10 mm thick (the surface at z = 0, its bottom face at -10) and the
        // receiver 50 mm below it.
        Case k{"slab", refractor(LightType::Point)};
        k.scene.material.slab = true;
        k.scene.material.slabBottomZMm = -10;
        c.push_back(k);
    }
    {
        // Oblique light, both faces' Fresnel, absorption in the glass.
        Case k{"slab_fresnel_absorption", refractor(LightType::Directional)};
        k.scene.light.direction = normalize(Vec3d{0.3, -0.2, -1});
        k.scene.material.slab = true;
        k.scene.material.slabBottomZMm = -20;
        k.scene.material.fresnel = true;
        k.scene.material.absorptionPerMm = 0.01;
        k.scene.receiver = {-60, -30, 70, -70, 30, 40, 40};
        c.push_back(k);
    }
    {
        // Three wavelengths, water below the glass: each wavelength's index at both faces.
        Case k{"slab_dispersion", refractor(LightType::Point)};
        k.scene.material.slab = true;
        k.scene.material.slabBottomZMm = -10;
        k.scene.material.iorBelow = 1.33;
        k.scene.material.cauchyBUm2 = 0.0042;
        k.scene.material.wavelengthsNm = {450, 550, 650};
        c.push_back(k);
    }
    {
        // Light at 60 degrees into a plate of index 2 (critical angle 30 degrees at its bottom,
        // the flat top's rays at 25.7): where the surface leans by more than about 6 degrees
        // (slopes of 0.1; up to 0.15 here) the bottom reflects the rays. The
        // receiver takes the rays that leave at up to about 70 degrees, not the grazing ones
        // beside the reflected (whose landing moves 10^4 mm per radian of slope). 15% are
        // reflected on the surface of TangentImageMatchesCentralDifferences.
        Case k{"slab_total_internal_reflection", refractor(LightType::Directional), 4.0};
        k.scene.material.ior = 2.0;
        k.scene.material.slab = true;
        k.scene.material.slabBottomZMm = -10;
        k.scene.light.direction = {std::sin(60 * kPi / 180), 0, -std::cos(60 * kPi / 180)};
        k.scene.receiver = {-60, 40, 100, -60, 60, 48, 48};
        c.push_back(k);
    }
    return c;
}

void PrintTo(const Case& c, std::ostream* os) {
    *os << c.name;
}

// The caustic in double precision throughout, the finite differences' reference: the
// renderers' sample function with T = double on spans in double, the renderer's sample points
// and physics random numbers, and the bilinear splat (trace.h's footprint) in double. W/mm^2.
std::vector<double> referenceImage(const Scene& scene, const SurfaceGrid& grid,
                                   const std::vector<double>& h) {
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const TraceParams p = makeTraceParams(scene, grid, rs.samplesPerPatch);
    const PhysicsParams x = makePhysicsParams(scene, grid);
    const int w = scene.receiver.width, ht = scene.receiver.height;
    std::vector<double> img(std::size_t(w) * ht, 0.0);
    auto splatD = [&](const HitT<double>& hit) {
        const double gx = hit.fx - 0.5, gy = hit.fy - 0.5;
        if (!(hit.fluxW > 0 && gx > -1 && gx < w && gy > -1 && gy < ht)) return;
        const int ix = static_cast<int>(std::floor(gx)), iy = static_cast<int>(std::floor(gy));
        const double tx = gx - ix, ty = gy - iy;
        const double wt[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
        for (int k = 0; k < 4; ++k) {
            const int cx = ix + (k & 1), cy = iy + (k >> 1);
            if (cx >= 0 && cx < w && cy >= 0 && cy < ht) img[cy * w + cx] += hit.fluxW * wt[k];
        }
    };
    std::vector<double> windows(grid.windowCount());
    expandWindows(grid, h.data(), windows.data());
    withPatchShape(grid.shape(), [&](auto sh) {
        constexpr PatchShape Sh = decltype(sh)::value;
        for (int patch = 0; patch < grid.patchCount(); ++patch) {
            const int pi = patch % grid.spansX(), pj = patch / grid.spansX();
            PatchForm<Sh, double> span;
            makePatchForm<Sh, double>(p, windows.data() + windowStart(p, pi, pj), p.zFrameMm, span);
            const std::uint32_t key = physicsKey(rs.sampler.seed, patch);
            for (int i = 0; i < rs.samplesPerPatch; ++i) {
                const SamplePoint sp = samplePoint(rs.sampler, patch, i);
                const double u = sp.u, v = sp.v;
                withSceneFeatures(
                    scene.light.type, scene.material.type, SplatKind::Bilinear,
                    [&](auto l, auto m, auto) {
                        constexpr LightType L = decltype(l)::value;
                        constexpr MaterialType M = decltype(m)::value;
                        if (!x.any()) {
                            splatD(tracePolySample<L, M, double, double>(p, span, pi, pj, u, v));
                            return;
                        }
                        auto trace = [&](auto slab) {
                            constexpr bool Slab = decltype(slab)::value;
                            double path = 0;
                            HitT<double> hit;
                            if (x.lightRadiusMm > 0)
                                hit = traceSamplePhysics<L, M, true, Slab, double, double>(
                                    p, x, span, pi, pj, u, v,
                                    physicsRandom(key, i, true, x.wavelengths > 0), path);
                            else
                                hit = traceSamplePhysics<L, M, false, Slab, double, double>(
                                    p, x, span, pi, pj, u, v, physicsRandom(key, i, false, true),
                                    path);
                            hit.fluxW = absorbed(x, hit.fluxW, path);
                            splatD(hit);
                        };
                        if (x.slab)
                            trace(std::true_type{});
                        else
                            trace(std::false_type{});
                    });
            }
        }
    });
    for (double& v : img) v /= scene.receiver.pixelAreaMm2();
    return img;
}

// ImageFit's objective on the reference caustic.
double referenceFit(const Scene& scene, const SurfaceGrid& grid, const std::vector<double>& h,
                    const Image& target, double blurSigmaPx = 0) {
    std::vector<double> img = referenceImage(scene, grid, h);
    for (std::size_t k = 0; k < img.size(); ++k) img[k] -= target.pixels[k];
    const GaussianFilter b(scene.receiver.width, scene.receiver.height, blurSigmaPx,
                           GaussianFilter::comparisonStep(blurSigmaPx));
    std::vector<double> r(b.outputCount());
    b.apply(img.data(), r.data());
    double acc = 0;
    for (double d : r) acc += d * d;
    return acc / static_cast<double>(r.size());
}

class DerivativeCase : public ::testing::TestWithParam<Case> {};

TEST_P(DerivativeCase, GradientMatchesCentralDifferences) {
    const Case& c = GetParam();
    const Surface s = test::wavy(c.scene, c.amplitudeMm, 3);
    CpuRenderer r(c.scene, s.grid(), RenderSettings::fromScene(c.scene.render));
    // A target some way from the surface's caustic: the caustic of other heights.
    const Surface other = test::wavy(c.scene, 0.5, 11);
    const Image target = r.render(other);
    ImageFit fit(r, target);
    const int p = fit.dimension();
    std::vector<double> g(p);
    const double f0 = fit.valueAndGradient(s.heightsMm().data(), g.data());
    ASSERT_GT(f0, 0);
    for (unsigned d = 0; d < 3; ++d) {
        const std::vector<double> v = randomVector(p, 100 + d);
        const double exact = dotProduct(g, v);
        // Central differences of the double-precision objective. The step moves the hits by
        // ~1e-8 pixel, so that hardly any crosses a kink of the bilinear splat (a pixel centre
        // or the receiver's edge); larger steps see the kinks (1e-3 relative at 1e-3 mm, and at
        // 1e-6 mm near the edge where grazing rays leave the receiver).
        auto central = [&](double h) {
            std::vector<double> a = s.heightsMm(), b = s.heightsMm();
            for (int i = 0; i < p; ++i) {
                a[i] += h * v[i];
                b[i] -= h * v[i];
            }
            return (referenceFit(c.scene, s.grid(), a, target) -
                    referenceFit(c.scene, s.grid(), b, target)) /
                   (2 * h);
        };
        const double fd = central(1e-8);
        EXPECT_NEAR(exact, fd, 1e-4 * std::fabs(fd)) << c.name << " direction " << d;
    }
}

TEST_P(DerivativeCase, TransposeIsTheAdjointOfTheTangent) {
    // <w, J v> = <J^T w, v> for any v, w: the two passes are the same linear map.
    const Case& c = GetParam();
    const Surface s = test::wavy(c.scene, c.amplitudeMm, 5);
    CpuRenderer r(c.scene, s.grid(), RenderSettings::fromScene(c.scene.render));
    const int p = s.controlCount();
    const std::int64_t px = c.scene.receiver.pixelCount();
    const std::vector<double> v = randomVector(p, 7), w = randomVector(static_cast<int>(px), 8);
    std::vector<double> jv(px), jtw(p);
    r.jacobianVector(s.heightsMm().data(), v.data(), jv.data());
    r.jacobianTransposeVector(s.heightsMm().data(), w.data(), jtw.data());
    const double a = dotProduct(w, jv), b = dotProduct(jtw, v);
    ASSERT_GT(std::fabs(a), 0) << c.name;
    // The two passes round in float, relative to the terms they add up, and with w's random
    // signs the sum of those can cancel to 1e-4 of their size: the tolerance is on the size,
    // |w_k (J v)_k| summed, of which rounding leaves some 1e-7.
    double terms = 0;
    for (std::int64_t k = 0; k < px; ++k) terms += std::fabs(w[k] * jv[k]);
    EXPECT_NEAR(a, b, 1e-6 * terms) << c.name;
}

TEST_P(DerivativeCase, TangentImageMatchesCentralDifferences) {
    const Case& c = GetParam();
    const Surface s = test::wavy(c.scene, c.amplitudeMm, 9);
    CpuRenderer r(c.scene, s.grid(), RenderSettings::fromScene(c.scene.render));
    const int p = s.controlCount();
    const std::int64_t px = c.scene.receiver.pixelCount();
    const std::vector<double> v = randomVector(p, 13);
    std::vector<double> jv(px), a(px), b(px), fd(px);
    r.jacobianVector(s.heightsMm().data(), v.data(), jv.data());
    const double h = 1e-8;  // as in GradientMatchesCentralDifferences, and in double
    std::vector<double> hp = s.heightsMm(), hm = s.heightsMm();
    for (int i = 0; i < p; ++i) {
        hp[i] += h * v[i];
        hm[i] -= h * v[i];
    }
    a = referenceImage(c.scene, s.grid(), hp);
    b = referenceImage(c.scene, s.grid(), hm);
    for (std::int64_t k = 0; k < px; ++k) fd[k] = (a[k] - b[k]) / (2 * h);
    // A sample whose float hit and double hit lie on two sides of a kink of the bilinear splat
    // (a pixel centre line: they differ by ~1e-6 pixel) takes another tent slope in J v than in
    // the differences: its 2 x 2 footprint differs by a share of one sample's flux. With ~1e4
    // samples that happens on about one surface in three. So the 16 pixels that differ most (up
    // to four such footprints) are left out, and every other pixel agrees to 1e-4 relative, as a
    // wrong derivative could not.
    std::vector<std::int64_t> order(px);
    for (std::int64_t k = 0; k < px; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::int64_t x, std::int64_t y) {
        return std::fabs(jv[x] - fd[x]) > std::fabs(jv[y] - fd[y]);
    });
    std::vector<double> jvKept, fdKept;
    for (std::int64_t k = 16; k < px; ++k) {
        jvKept.push_back(jv[order[k]]);
        fdKept.push_back(fd[order[k]]);
    }
    EXPECT_LT(test::relativeL2(jvKept, fdKept), 1e-4) << c.name;
}

INSTANTIATE_TEST_SUITE_P(Scenes, DerivativeCase, ::testing::ValuesIn(cases()),
                         [](const auto& param) { return param.param.name; });

TEST(Derivative, DualValuesAreTheTracesBits) {
    // The derivative pass computes its hits with the renderers' own function: the values of
    // the dual numbers are tracePolySample's, bit for bit.
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> h(-2.0, 2.0);
    std::uniform_real_distribution<float> uv(0.0f, 1.0f);
    for (const Case& c : cases()) {
        if (!optionalPhysics(c.scene).empty() || c.scene.surface.kind != SurfaceKind::BSpline)
            continue;
        const Surface s = test::wavy(c.scene, 1.0, 4);
        const TraceParams p = makeTraceParams(c.scene, s.grid(), 64);
        for (int t = 0; t < 200; ++t) {
            const int pi = t % s.grid().spansX(), pj = (t / 7) % s.grid().spansY();
            SpanPoly<float> span;
            makeSpanPoly(s.heightsMm().data() + pj * s.nx() + pi, s.nx(), p.zFrameMm, span);
            const float u = uv(rng), v = uv(rng);
            withSceneFeatures(c.scene.light.type, c.scene.material.type, SplatKind::Bilinear,
                              [&](auto l, auto m, auto) {
                                  constexpr LightType L = decltype(l)::value;
                                  constexpr MaterialType M = decltype(m)::value;
                                  const Hit plain = tracePolySample<L, M>(p, span, pi, pj, u, v);
                                  const Hit dual =
                                      hitValue(traceSampleDerivative<L, M>(p, span, pi, pj, u, v));
                                  EXPECT_EQ(std::memcmp(&plain, &dual, sizeof plain), 0) << c.name;
                              });
        }
    }
}

TEST(Derivative, SameBitsForAnyThreadCount) {
    const Scene scene = refractor(LightType::Point);
    const Surface s = test::wavy(scene, 0.5, 2);
    const int p = s.controlCount();
    const std::int64_t px = scene.receiver.pixelCount();
    const std::vector<double> v = randomVector(p, 3), w = randomVector(static_cast<int>(px), 4);
    std::vector<double> jv1(px), jv2(px), jtw1(p), jtw2(p);
    CpuRenderer one(scene, s.grid(), RenderSettings::fromScene(scene.render), 1);
    CpuRenderer two(scene, s.grid(), RenderSettings::fromScene(scene.render), 2);
    one.jacobianVector(s.heightsMm().data(), v.data(), jv1.data());
    two.jacobianVector(s.heightsMm().data(), v.data(), jv2.data());
    one.jacobianTransposeVector(s.heightsMm().data(), w.data(), jtw1.data());
    two.jacobianTransposeVector(s.heightsMm().data(), w.data(), jtw2.data());
    EXPECT_EQ(jv1, jv2);
    EXPECT_EQ(jtw1, jtw2);
}

// The gradient of f = |D B (I - T)|^2 / N against central differences of the double-precision
// reference at a blur of sigmaPx (D keeps every comparisonStep(sigma)-th pixel), on a target
// unlike the caustic (a uniform glow at half its mean), so that the residual is of the
// caustic's own size and the float and double caustics' 1e-7 difference stays negligible.
void expectBlurredFitGradient(double sigmaPx, unsigned seed) {
    const Scene scene = refractor(LightType::Point);
    const Surface s = test::wavy(scene, 0.5, 6);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image caustic = r.render(s);
    const Image target(caustic.width, caustic.height,
                       0.5 * caustic.sum() / static_cast<double>(caustic.size()));
    ImageFit fit(r, target, sigmaPx);
    const int step = GaussianFilter::comparisonStep(sigmaPx);
    const int w = scene.receiver.width, h0 = scene.receiver.height;
    EXPECT_EQ(fit.residualCount(), std::int64_t((w + step - 1) / step) * ((h0 + step - 1) / step));
    const int p = fit.dimension();
    std::vector<double> g(p);
    fit.valueAndGradient(s.heightsMm().data(), g.data());
    const std::vector<double> v = randomVector(p, seed);
    std::vector<double> a = s.heightsMm(), b = s.heightsMm();
    const double h = 1e-8;
    for (int i = 0; i < p; ++i) {
        a[i] += h * v[i];
        b[i] -= h * v[i];
    }
    const double fd = (referenceFit(scene, s.grid(), a, target, sigmaPx) -
                       referenceFit(scene, s.grid(), b, target, sigmaPx)) /
                      (2 * h);
    EXPECT_NEAR(dotProduct(g, v), fd, 1e-4 * std::fabs(fd));
}

TEST(Derivative, BlurredFitGradientMatchesCentralDifferences) {
    // f = |B (I - T)|^2 / N: the adjoint runs the residual through the same (symmetric) blur.
    expectBlurredFitGradient(3.0, 17);
}

TEST(Derivative, WideBlurFitGradientMatchesCentralDifferences) {
    // A blur of 6 px compares every third pixel (D B): the gradient is J^T B D^T r.
    ASSERT_EQ(GaussianFilter::comparisonStep(6.0), 3);
    expectBlurredFitGradient(6.0, 23);
}

TEST(Derivative, DecimatedBlurKeepsTheFullBlursValuesAndItsTransposeIsExact) {
    const int w = 41, h = 29;  // neither a multiple of the step: the last samples are clamped
    const double sigma = 8.5;
    const int step = GaussianFilter::comparisonStep(sigma);
    ASSERT_EQ(step, 4);
    const GaussianFilter full(w, h, sigma), kept(w, h, sigma, step);
    ASSERT_EQ(kept.outputWidth(), 11);
    ASSERT_EQ(kept.outputHeight(), 8);
    const std::vector<double> x = randomVector(w * h, 5);
    std::vector<double> bx(w * h), dbx(kept.outputCount());
    full.apply(x.data(), bx.data());
    kept.apply(x.data(), dbx.data());
    // D B x holds B x at the pixels s*i + s/2 (the last column and row clamped), to the bit:
    // the same sums in the same order.
    for (int j = 0; j < kept.outputHeight(); ++j)
        for (int i = 0; i < kept.outputWidth(); ++i) {
            const int px = std::min(step * i + step / 2, w - 1);
            const int py = std::min(step * j + step / 2, h - 1);
            EXPECT_EQ(dbx[std::size_t(j) * kept.outputWidth() + i], bx[std::size_t(py) * w + px]);
        }
    // <D B x, y> = <x, (D B)^T y>: what lets the adjoint pass scatter the residual back.
    const std::vector<double> y = randomVector(kept.outputCount(), 6);
    std::vector<double> ty(w * h);
    kept.applyTranspose(y.data(), ty.data());
    EXPECT_NEAR(dotProduct(dbx, y), dotProduct(x, ty), 1e-12 * std::fabs(dotProduct(dbx, y)));
    // Below sigma 4 nothing is left out.
    EXPECT_EQ(GaussianFilter::comparisonStep(3.9), 1);
    EXPECT_EQ(GaussianFilter::comparisonStep(0), 1);
}

// Gauss-Newton's matrix times v in one call (the renderer's fused normal product, which a GPU
// runs on the device): the bits of the tangent, the filter, its transpose and the adjoint
// called in turn, for no blur, a blur that keeps every pixel and one that keeps every fourth;
// through ImageFit and through FitProblem's coarse subspace and mean-height projection.
TEST(Derivative, NormalProductIsTheTangentThenTheAdjoint) {
    const Scene scene = refractor(LightType::Point);
    const Surface s = test::wavy(scene, 0.5, 6);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image caustic = r.render(s);
    const std::vector<double> h = s.heightsMm();
    const int p = static_cast<int>(h.size());
    for (double sigma : {0.0, 1.5, 8.5}) {
        SCOPED_TRACE(sigma);
        ImageFit fit(r, caustic, sigma);
        const std::vector<double> v = randomVector(p, 31);
        std::vector<double> jv(fit.residualCount()), split(p), fused(p);
        fit.residualJacobianVector(h.data(), v.data(), jv.data());
        fit.residualJacobianTransposeVector(h.data(), jv.data(), split.data());
        const std::int64_t passes = fit.derivativePasses();
        fit.residualNormalProduct(h.data(), v.data(), fused.data());
        EXPECT_EQ(fused, split);
        EXPECT_EQ(fit.derivativePasses(), passes + 2);
        // <v, J^T F^T F J v> = |F J v|^2: what makes CG's curvature positive (to the float
        // per-sample arithmetic of the two passes, as TransposeIsTheAdjointOfTheTangent).
        EXPECT_NEAR(dotProduct(v, fused), dotProduct(jv, jv), 1e-6 * dotProduct(jv, jv));
        EXPECT_GT(dotProduct(jv, jv), 0);
        // The renderer's own fused product (the sequence a device renderer reproduces).
        GaussianFilter filter(scene.receiver.width, scene.receiver.height, sigma,
                              GaussianFilter::comparisonStep(sigma));
        std::vector<double> own(p);
        r.jacobianNormalProduct(h.data(), v.data(), filter, own.data());
        EXPECT_EQ(own, split);

        const int nx = s.nx(), ny = s.ny();
        FitProblem problem(fit, h, std::make_shared<CoarseSubspace>(nx, ny, 4, 4),
                           meanHeightWeights(s.grid()));
        const std::vector<double> u(problem.dimension(), 0.01), vu = randomVector(u.size(), 32);
        std::vector<double> jvu(problem.residualCount()), a(u.size()), b(u.size());
        problem.jacobianVector(u.data(), vu.data(), jvu.data());
        problem.jacobianTransposeVector(u.data(), jvu.data(), a.data());
        problem.normalProduct(u.data(), vu.data(), b.data());
        EXPECT_EQ(a, b);
    }
}

TEST(Derivative, GaussianFilterIsSymmetric) {
    // <B x, y> = <x, B y>: what lets the adjoint reuse the blur.
    const int w = 23, h = 17;
    GaussianFilter b(w, h, 2.5);
    const std::vector<double> x = randomVector(w * h, 1), y = randomVector(w * h, 2);
    std::vector<double> bx(w * h), by(w * h);
    b.apply(x.data(), bx.data());
    b.apply(y.data(), by.data());
    EXPECT_NEAR(dotProduct(bx, y), dotProduct(x, by), 1e-12 * std::fabs(dotProduct(bx, y)));
    // And it blurs: a point spreads, its total kept away from the borders.
    std::vector<double> point(w * h, 0.0), spread(w * h);
    point[8 * w + 11] = 1;
    b.apply(point.data(), spread.data());
    double total = 0;
    for (double v : spread) total += v;
    EXPECT_NEAR(total, 1.0, 1e-3);
    EXPECT_LT(spread[8 * w + 11], 0.1);
}

}  // namespace
}  // namespace caustic
