#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <type_traits>
#include <vector>

#include "caustic/render/cpu_renderer.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

Scene waterLike() {
    Scene s =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 12, 200, -100, 75, 128);
    s.material.ior = 1.33;
    return s;
}

TEST(Renderer, ThreadCountDoesNotChangeTheImage) {
    for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
        Scene scene = waterLike();
        scene.render.splat = splat;
        const Surface s = wavy(scene, 1.0, 4);
        const RenderSettings rs = RenderSettings::fromScene(scene.render);
        CpuRenderer one(scene, s.grid(), rs, 1);
        const Image ref = one.render(s);
        for (int threads : {2, 3, 7}) {
            CpuRenderer many(scene, s.grid(), rs, threads);
            const Image img = many.render(s);
            ASSERT_EQ(img.pixels.size(), ref.pixels.size());
            EXPECT_EQ(std::memcmp(img.pixels.data(), ref.pixels.data(),
                                  ref.pixels.size() * sizeof(double)),
                      0)
                << threads << " threads";
        }
        // Rendering again with the same renderer gives the same bits (buffers are cleared).
        const Image again = one.render(s);
        EXPECT_EQ(
            std::memcmp(again.pixels.data(), ref.pixels.data(), ref.pixels.size() * sizeof(double)),
            0);
    }
}

TEST(Renderer, SameSeedSameImageOtherSeedOtherImage) {
    Scene scene = waterLike();
    scene.render.sampler = Sampler::Random;
    scene.render.samplesPerPatch = 512;
    const Surface s = wavy(scene, 1.0, 4);
    auto renderWith = [&](unsigned seed) {
        scene.render.seed = seed;
        CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
        return r.render(s).pixels;
    };
    EXPECT_EQ(renderWith(3), renderWith(3));
    EXPECT_NE(renderWith(3), renderWith(4));
}

TEST(Renderer, BatchEqualsOneByOne) {
    const Scene scene = waterLike();
    const Surface a = wavy(scene, 1.0, 1), b = wavy(scene, 1.0, 2);
    CpuRenderer r(scene, a.grid(), RenderSettings::fromScene(scene.render));
    std::vector<double> both(a.heightsMm());
    both.insert(both.end(), b.heightsMm().begin(), b.heightsMm().end());
    const std::int64_t px = scene.receiver.pixelCount();
    std::vector<double> out(2 * px);
    r.render(both.data(), 2, out.data());
    const Image ia = r.render(a), ib = r.render(b);
    EXPECT_TRUE(std::equal(ia.pixels.begin(), ia.pixels.end(), out.begin()));
    EXPECT_TRUE(std::equal(ib.pixels.begin(), ib.pixels.end(), out.begin() + px));
    std::vector<double> mse(2);
    r.mse(both.data(), 2, ia.pixels.data(), mse.data());
    EXPECT_EQ(mse[0], 0.0);
    EXPECT_GT(mse[1], 0.0);
}

TEST(Renderer, BilinearImageIsContinuousInTheHeights) {
    // With the tent splat, the image change is proportional to a small height change; with
    // the nearest splat it is a sum of whole-sample jumps.
    Scene scene = waterLike();
    scene.render.splat = SplatKind::Bilinear;
    Surface s = wavy(scene, 1.0, 8);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const Image base = r.render(s);
    auto changePerMm = [&](double dh) {
        Surface t = s;
        t.heightsMm()[5 * 12 + 6] += dh;
        const Image img = r.render(t);
        double l1 = 0;
        for (std::size_t i = 0; i < img.pixels.size(); ++i)
            l1 += std::fabs(img.pixels[i] - base.pixels[i]);
        return l1 / dh;
    };
    const double big = changePerMm(1e-2), small = changePerMm(1e-3);
    EXPECT_GT(small, 0);
    EXPECT_NEAR(small / big, 1.0, 0.25);
}

TEST(Renderer, NonFlatSurfaceConservesFluxOnALargeReceiver) {
    Scene scene = waterLike();
    scene.receiver = {-100, -2000, 2000, -2000, 2000, 256, 256};
    const Surface s = wavy(scene, 2.0, 9);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const double received = r.render(s).sum() * scene.receiver.pixelAreaMm2();
    EXPECT_NEAR(received / r.incidentFluxW(s.heightsMm().data()), 1.0, 1e-6);
}

TEST(Renderer, JacobianGramIsTheProductOfRenderedCentralDifferences) {
    // Entries of J^T J / N against images rendered one by one, for a grid whose control count
    // (7 x 7 = 49) is no multiple of any block size.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 10, 7, 40, -20, 15, 32);
    scene.render.samplesPerPatch = 256;
    const Surface s = wavy(scene, 0.3, 5);
    CpuRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render), 1);
    const int p = s.controlCount();
    const double h = 1e-3;
    std::vector<double> g(std::size_t(p) * p);
    r.jacobianGram(s.heightsMm().data(), h, g.data());
    const std::int64_t px = scene.receiver.pixelCount();
    auto column = [&](int i) {
        std::vector<double> plus = s.heightsMm(), minus = s.heightsMm(), a(px), b(px);
        plus[i] += h;
        minus[i] -= h;
        r.render(plus.data(), 1, a.data());
        r.render(minus.data(), 1, b.data());
        for (std::int64_t q = 0; q < px; ++q) a[q] = (a[q] - b[q]) / (2 * h);
        return a;
    };
    for (auto [i, k] : {std::pair{0, 0}, {3, 17}, {24, 24}, {48, 5}, {30, 31}}) {
        const std::vector<double> ci = column(i), ck = column(k);
        double dot = 0;
        for (std::int64_t q = 0; q < px; ++q) dot += ci[q] * ck[q];
        dot /= static_cast<double>(px);
        EXPECT_NEAR(g[std::size_t(i) * p + k], dot, 1e-12 * std::fabs(dot) + 1e-300)
            << i << "," << k;
        EXPECT_EQ(g[std::size_t(i) * p + k], g[std::size_t(k) * p + i]);
    }
    EXPECT_GT(g[24 * p + 24], 0.0);  // an inner control point moves the caustic
}

// The CUDA kernel splats a tile into a shared buffer over the tile's pixel box and adds the
// buffer to the image afterwards (trace.h, PixelBox). Against splats straight into the image,
// for both kernels and hits on, off and over the border of a 13 x 7 receiver: the same sums
// in every pixel, every buffer index inside the box, and the box no larger than the pixels
// the splats reach.
TEST(Splat, APixelBoxBufferAddsWhatTheImageGets) {
    constexpr int w = 13, h = 7;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> fx(-2.0f, w + 2.0f), fy(-2.0f, h + 2.0f);
    std::uniform_real_distribution<float> flux(0.0f, 1.0f);
    auto run = [&](auto kind, int hits) {
        constexpr SplatKind S = decltype(kind)::value;
        std::vector<Footprint> fs;
        PixelBox box;
        for (int i = 0; i < hits; ++i) {
            const float f = flux(rng);
            const Footprint fp = footprint<S>(Hit{fx(rng), fy(rng), f < 0.2f ? 0.0f : f}, w, h);
            growPixelBox<S>(box, fp, w, h);
            fs.push_back(fp);
        }
        std::vector<double> direct(w * h, 0.0), viaBox(w * h, 0.0);
        PixelBox reached;
        for (const Footprint& fp : fs)
            splatFootprint<S>(fp, w, h, [&](int idx, float f) {
                direct[idx] += f;
                reached.x0 = std::min(reached.x0, idx % w);
                reached.x1 = std::max(reached.x1, idx % w);
                reached.y0 = std::min(reached.y0, idx / w);
                reached.y1 = std::max(reached.y1, idx / w);
            });
        EXPECT_EQ(box.empty(), reached.empty());
        if (box.empty()) return;
        EXPECT_EQ(box.x0, reached.x0);
        EXPECT_EQ(box.x1, reached.x1);
        EXPECT_EQ(box.y0, reached.y0);
        EXPECT_EQ(box.y1, reached.y1);
        std::vector<double> buffer(box.pixels(), 0.0);
        for (const Footprint& fp : fs)
            splatFootprint<S>(inBox(fp, box), box.columns(), box.rows(), [&](int j, float f) {
                ASSERT_GE(j, 0);
                ASSERT_LT(j, box.pixels());
                buffer[j] += f;
            });
        for (int j = 0; j < box.pixels(); ++j)
            viaBox[(box.y0 + j / box.columns()) * w + box.x0 + j % box.columns()] = buffer[j];
        EXPECT_EQ(direct, viaBox);
    };
    for (int trial = 0; trial < 200; ++trial) {
        const int hits = 1 + trial % 9;
        run(std::integral_constant<SplatKind, SplatKind::Nearest>{}, hits);
        run(std::integral_constant<SplatKind, SplatKind::Bilinear>{}, hits);
    }
}

}  // namespace
}  // namespace caustic
