// The CUDA renderer against the CPU renderer, and its own determinism. Every test skips when
// no CUDA device is present (CI builds this and runs no kernel).
#include "caustic/cuda_renderer.h"

#include <cuda_runtime.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <tuple>

#include "caustic/cuda_device.h"
#include "caustic/render/cpu_renderer.h"
#include "cuda_test_util.h"
#include "test_scenes.h"

namespace caustic {
namespace {

using caustic::test::wavy;

// The four light x material combinations, each with a caustic that is not flat.
Scene sceneFor(LightType light, MaterialType material) {
    Scene s;
    if (material == MaterialType::Refractive) {
        s = test::flatScene(material, light, 50, 12, 200, -100, 75, 128);
        s.material.ior = 1.33;
    } else {
        s = test::flatScene(material, light, 50, 12, 120, 500, 400, 128);
    }
    if (light == LightType::Directional) {
        const double x = 0.2, y = -0.1, z = -0.97, n = std::sqrt(x * x + y * y + z * z);
        s.light.direction = {x / n, y / n, z / n};
    }
    return s;
}

std::vector<double> concat(const std::vector<Surface>& ss) {
    std::vector<double> h;
    for (const Surface& s : ss) h.insert(h.end(), s.heightsMm().begin(), s.heightsMm().end());
    return h;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

using Case = std::tuple<LightType, MaterialType, SplatKind, Sampler>;

class CudaParity : public ::testing::TestWithParam<Case> {};

std::string caseName(const ::testing::TestParamInfo<Case>& info) {
    const auto [light, material, splat, sampler] = info.param;
    const char* samplers[] = {"hammersley", "random", "jittered"};
    return std::string(light == LightType::Point ? "point" : "directional") + "_" +
           (material == MaterialType::Refractive ? "refractive" : "reflective") + "_" +
           (splat == SplatKind::Nearest ? "nearest" : "bilinear") + "_" +
           samplers[static_cast<int>(sampler)];
}

TEST_P(CudaParity, ImageMatchesTheCpuRenderer) {
    SKIP_WITHOUT_GPU();
    const auto [light, material, splat, sampler] = GetParam();
    Scene scene = sceneFor(light, material);
    scene.render.splat = splat;
    scene.render.sampler = sampler;
    scene.render.samplesPerPatch = 1024;
    scene.render.seed = 17;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface s = wavy(scene, 0.5, 3);
    CpuRenderer cpu(scene, s.grid(), rs);
    CudaRenderer gpu(scene, s.grid(), rs);
    const std::int64_t px = scene.receiver.pixelCount();
    std::vector<double> a(px), b(px);
    cpu.render(s.heightsMm().data(), 1, a.data());
    gpu.render(s.heightsMm().data(), 1, b.data());
    double sumA = 0;
    for (double v : a) sumA += v;
    ASSERT_GT(sumA, 0.0) << "the scene must put light on the receiver";
    const double rel = test::relativeL2(b, a);
    RecordProperty("relative_l2", std::to_string(rel));
    std::printf("relative_l2 %.3e\n", rel);
    // Integer accumulation (no float atomics): the 1e-5 bound applies to both
    // splats, and identical per-sample arithmetic keeps nearest-splat pixels identical.
    EXPECT_LE(rel, 1e-5);
    // What remains is the rounding of counts (flux_quantum.h: at most 2^-30 N B per splat,
    // ~1e-6 of a sample's flux, measured 6e-8 to 6e-7 on an H100); per-sample arithmetic that
    // differed (FMA contraction on one side) would give ~1e-3 with the nearest splat.
    EXPECT_LE(rel, 2e-6);
}

INSTANTIATE_TEST_SUITE_P(
    AllFeatures, CudaParity,
    ::testing::Combine(::testing::Values(LightType::Point, LightType::Directional),
                       ::testing::Values(MaterialType::Refractive, MaterialType::Reflective),
                       ::testing::Values(SplatKind::Nearest, SplatKind::Bilinear),
                       ::testing::Values(Sampler::Hammersley, Sampler::Random, Sampler::Jittered)),
    caseName);

TEST(CudaRenderer, TiltedReceiverMatchesTheCpuRenderer) {
    // The oriented receiver (trace.h's receiverHit) in the kernels: planes tilted by 30 and
    // -55 degrees about x, each light, material and splat.
    SKIP_WITHOUT_GPU();
    for (LightType light : {LightType::Point, LightType::Directional})
        for (MaterialType material : {MaterialType::Refractive, MaterialType::Reflective})
            for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
                Scene scene = sceneFor(light, material);
                const Receiver& z = scene.receiver;
                const double half = 0.5 * (z.x1Mm - z.x0Mm);
                scene.receiver = test::tiltedReceiver(
                    {0, 20, z.zMm}, material == MaterialType::Refractive ? 30 : -55, half, 96);
                scene.render.splat = splat;
                scene.render.samplesPerPatch = 1024;
                const RenderSettings rs = RenderSettings::fromScene(scene.render);
                const Surface s = wavy(scene, 0.5, 3);
                CpuRenderer cpu(scene, s.grid(), rs);
                CudaRenderer gpu(scene, s.grid(), rs);
                const std::int64_t px = scene.receiver.pixelCount();
                std::vector<double> a(px), b(px);
                cpu.render(s.heightsMm().data(), 1, a.data());
                gpu.render(s.heightsMm().data(), 1, b.data());
                double sumA = 0;
                for (double v : a) sumA += v;
                ASSERT_GT(sumA, 0.0) << "the scene must put light on the receiver";
                // As ImageMatchesTheCpuRenderer: only the rounding of the integer counts.
                EXPECT_LE(test::relativeL2(b, a), 2e-6)
                    << int(light) << int(material) << int(splat);
            }
}

TEST(CudaRenderer, MeshAndFacetsMatchTheCpuRenderer) {
    // The other surfaces (surface.h): the mesh's triangle pairs and window ghosts, the facets'
    // windows four apart, for both materials and splats; renders and MSE batches.
    SKIP_WITHOUT_GPU();
    for (auto [kind, shading, n] : {std::tuple{SurfaceKind::Mesh, Shading::Flat, 10},
                                    std::tuple{SurfaceKind::Mesh, Shading::Smooth, 9},
                                    std::tuple{SurfaceKind::Facets, Shading::Flat, 8}})
        for (MaterialType material : {MaterialType::Refractive, MaterialType::Reflective})
            for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
                Scene scene = sceneFor(LightType::Point, material);
                scene.surface.kind = kind;
                scene.surface.shading = shading;
                scene.surface.nx = scene.surface.ny = n;
                scene.render.splat = splat;
                scene.render.samplesPerPatch = 1024;
                const RenderSettings rs = RenderSettings::fromScene(scene.render);
                const Surface s = wavy(scene, 0.5, 3), t = wavy(scene, 0.5, 4);
                CpuRenderer cpu(scene, s.grid(), rs);
                CudaRenderer gpu(scene, s.grid(), rs);
                const std::int64_t px = scene.receiver.pixelCount();
                std::vector<double> a(px), b(px);
                cpu.render(s.heightsMm().data(), 1, a.data());
                gpu.render(s.heightsMm().data(), 1, b.data());
                double sumA = 0;
                for (double v : a) sumA += v;
                ASSERT_GT(sumA, 0.0) << "the scene must put light on the receiver";
                const std::string what = std::string(surfaceKindName(kind)) + " " +
                                         shadingName(shading) + " " + std::to_string(int(splat));
                EXPECT_LE(test::relativeL2(b, a), 2e-6) << what;
                const std::vector<double> both = concat({s, t});
                std::vector<double> mc(2), mg(2);
                cpu.mse(both.data(), 2, a.data(), mc.data());
                gpu.mse(both.data(), 2, a.data(), mg.data());
                EXPECT_LE(mg[0], 1e-10 * mc[1]) << what;
                EXPECT_NEAR(mg[1], mc[1], 1e-4 * mc[1]) << what;
            }
}

TEST(CudaRenderer, ReseededPatternMatchesTheCpuAndResetsToTheBase) {
    SKIP_WITHOUT_GPU();
    for (Sampler sampler : {Sampler::Hammersley, Sampler::Random, Sampler::Jittered}) {
        Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
        scene.render.sampler = sampler;
        scene.render.samplesPerPatch = 512;
        scene.render.splat = SplatKind::Bilinear;
        const RenderSettings rs = RenderSettings::fromScene(scene.render);
        const Surface s = wavy(scene, 0.5, 5);
        CpuRenderer cpu(scene, s.grid(), rs);
        CudaRenderer gpu(scene, s.grid(), rs);
        const std::int64_t px = scene.receiver.pixelCount();
        std::vector<double> base(px), a(px), b(px), again(px);
        gpu.render(s.heightsMm().data(), 1, base.data());
        cpu.setSampleSeed(12345);
        gpu.setSampleSeed(12345);
        cpu.render(s.heightsMm().data(), 1, a.data());
        gpu.render(s.heightsMm().data(), 1, b.data());
        EXPECT_LE(test::relativeL2(b, a), 2e-6) << static_cast<int>(sampler);
        EXPECT_GT(test::relativeL2(b, base), 1e-4) << "the pattern did not change";
        gpu.setSampleSeed(0);
        gpu.render(s.heightsMm().data(), 1, again.data());
        EXPECT_TRUE(sameBits(again, base));
    }
}

TEST(CudaRenderer, BatchedEqualsOneByOneBitForBit) {
    SKIP_WITHOUT_GPU();
    Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
    scene.render.splat = SplatKind::Bilinear;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    std::vector<Surface> ss;
    for (unsigned i = 0; i < 7; ++i) ss.push_back(wavy(scene, 0.3 + 0.1 * i, 100 + i));
    const std::int64_t px = scene.receiver.pixelCount();
    CudaRenderer gpu(scene, ss[0].grid(), rs);
    std::vector<double> all(ss.size() * px);
    gpu.render(concat(ss).data(), static_cast<int>(ss.size()), all.data());
    for (std::size_t i = 0; i < ss.size(); ++i) {
        std::vector<double> one(px);
        gpu.render(ss[i].heightsMm().data(), 1, one.data());
        EXPECT_TRUE(
            sameBits(one, std::vector<double>(all.begin() + i * px, all.begin() + (i + 1) * px)))
            << "candidate " << i;
    }
}

// Renders with every tile size and window size (window 0: every splat straight into the
// image; 64: most tiles overflow the window) and checks that the bits never change.
void expectAllPathsAgree(Scene scene, int samplesPerPatch) {
    for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
        scene.render.splat = splat;
        scene.render.samplesPerPatch = samplesPerPatch;
        const RenderSettings rs = RenderSettings::fromScene(scene.render);
        const Surface s = wavy(scene, 1.0, 9);
        const std::int64_t px = scene.receiver.pixelCount();
        std::vector<double> ref(px);
        CudaRendererOptions plain;
        plain.overlapLaunches = false;
        CudaRenderer(scene, s.grid(), rs, plain).render(s.heightsMm().data(), 1, ref.data());
        double sum = 0;
        for (double v : ref) sum += v;
        ASSERT_GT(sum, 0.0);
        for (bool overlap : {false, true}) {
            for (int tile : {256, 512, 2048}) {
                for (int window : {0, 64, 8192, 65536}) {
                    CudaRendererOptions o;
                    o.tileSamples = tile;
                    o.windowPixels = window;
                    o.overlapLaunches = overlap;
                    std::vector<double> img(px);
                    CudaRenderer r(scene, s.grid(), rs, o);
                    r.render(s.heightsMm().data(), 1, img.data());
                    EXPECT_TRUE(sameBits(img, ref))
                        << "tile " << tile << " window " << window << " overlap " << overlap;
                    double mse = -1;
                    r.mse(s.heightsMm().data(), 1, ref.data(), &mse);
                    EXPECT_EQ(mse, 0.0);
                }
            }
        }
    }
}

TEST(CudaRenderer, TileSizeAndWindowDoNotChangeABit) {
    SKIP_WITHOUT_GPU();
    // 3000 samples per patch: a multiple of no tile size.
    expectAllPathsAgree(sceneFor(LightType::Point, MaterialType::Reflective), 3000);
}

// The same on a scene small enough for compute-sanitizer's racecheck (bench/run_device.sh).
TEST(CudaRenderer, SmallSceneAllPathsAgree) {
    SKIP_WITHOUT_GPU();
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 10, 6, 40, -20, 15, 24);
    expectAllPathsAgree(scene, 300);
}

// The launch shape the benchmark prints: one block per tile of each patch of each candidate,
// the tile the options ask for (or the automatic choice: 2048 once there are four such tiles
// per multiprocessor), and waves consistent with the occupancy it reports.
TEST(CudaRenderer, TraceLaunchShapeCountsTheBlocksItLaunches) {
    SKIP_WITHOUT_GPU();
    Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
    scene.render.samplesPerPatch = 3000;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface s = wavy(scene, 1.0, 9);
    const long long patches = s.grid().patchCount();
    for (int tile : {256, 512, 2048}) {
        CudaRendererOptions o;
        o.tileSamples = tile;
        o.windowPixels = 1000;
        const CudaRenderer r(scene, s.grid(), rs, o);
        const CudaTraceLaunchShape sh = r.traceLaunchShape(3);
        EXPECT_EQ(sh.tileSamples, tile);
        EXPECT_EQ(sh.blocks, 3 * patches * ((3000 + tile - 1) / tile)) << "tile " << tile;
        EXPECT_EQ(sh.threadsPerBlock, tile == 2048 ? 256 : 128);
        EXPECT_EQ(sh.windowPixels, 1000);
        EXPECT_GT(sh.registersPerThread, 16);
        EXPECT_LE(sh.registersPerThread, 255);
        EXPECT_GE(sh.residentBlocksPerMultiprocessor, 1);
        EXPECT_EQ(sh.multiprocessors, r.multiprocessors());
        EXPECT_NEAR(sh.waves * sh.residentBlocksPerMultiprocessor * sh.multiprocessors,
                    double(sh.blocks), 1e-6 * double(sh.blocks));
        // The kernels are built for compute capability 9.0, which has programmatic launches.
        EXPECT_TRUE(sh.overlapLaunches);
    }
    CudaRendererOptions plain;
    plain.overlapLaunches = false;
    EXPECT_FALSE(CudaRenderer(scene, s.grid(), rs, plain).traceLaunchShape(1).overlapLaunches);
    const CudaRenderer autoTile(scene, s.grid(), rs);
    const long long largeTilesPerCandidate = patches * 2;  // 3000 samples: two of 2048
    const int smallBatch = 1;
    const int largeBatch = static_cast<int>(
        (4LL * autoTile.multiprocessors() + largeTilesPerCandidate - 1) / largeTilesPerCandidate);
    if (largeTilesPerCandidate * smallBatch < 4LL * autoTile.multiprocessors()) {
        EXPECT_EQ(autoTile.traceLaunchShape(smallBatch).tileSamples, 256);
    }
    EXPECT_EQ(autoTile.traceLaunchShape(largeBatch).tileSamples, 2048);
    EXPECT_EQ(autoTile.traceLaunchShape(largeBatch).windowPixels, 8192);
}

TEST(CudaRenderer, SameInputSameBitsAcrossCallsAndRenderers) {
    SKIP_WITHOUT_GPU();
    Scene scene = sceneFor(LightType::Directional, MaterialType::Refractive);
    scene.render.sampler = Sampler::Random;
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface s = wavy(scene, 0.8, 4);
    const std::int64_t px = scene.receiver.pixelCount();
    CudaRenderer a(scene, s.grid(), rs), b(scene, s.grid(), rs);
    std::vector<double> x(px), y(px), z(px);
    a.render(s.heightsMm().data(), 1, x.data());
    a.render(s.heightsMm().data(), 1, y.data());  // buffers were cleared by the first call
    b.render(s.heightsMm().data(), 1, z.data());
    EXPECT_TRUE(sameBits(x, y));
    EXPECT_TRUE(sameBits(x, z));
}

TEST(CudaRenderer, MseMatchesTheCpuRendererForEveryCandidate) {
    SKIP_WITHOUT_GPU();
    for (SplatKind splat : {SplatKind::Nearest, SplatKind::Bilinear}) {
        Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
        scene.render.splat = splat;
        scene.render.samplesPerPatch = 512;
        const RenderSettings rs = RenderSettings::fromScene(scene.render);
        const Surface t = wavy(scene, 0.5, 1);
        std::vector<Surface> ss;
        for (unsigned i = 0; i < 5; ++i) ss.push_back(wavy(scene, 0.5, 200 + i));
        ss.push_back(t);  // the target's own surface
        CpuRenderer cpu(scene, t.grid(), rs);
        CudaRenderer gpu(scene, t.grid(), rs);
        const Image target = cpu.render(t);
        const std::vector<double> h = concat(ss);
        const int n = static_cast<int>(ss.size());
        std::vector<double> mc(n), mg(n), mgAgain(n);
        cpu.mse(h.data(), n, target.pixels.data(), mc.data());
        gpu.mse(h.data(), n, target.pixels.data(), mg.data());
        gpu.mse(h.data(), n, target.pixels.data(), mgAgain.data());
        for (int i = 0; i + 1 < n; ++i) {
            EXPECT_GT(mc[i], 0.0);
            EXPECT_NEAR(mg[i] / mc[i], 1.0, 1e-6) << "candidate " << i;
            EXPECT_EQ(mg[i], mgAgain[i]);
        }
        // The target's own surface: only the accumulation differences remain, far below the
        // distance between different surfaces.
        EXPECT_LT(mg[n - 1], 1e-10 * mc[0]);
        // Against the GPU's own image the error is exactly zero.
        std::vector<double> own(scene.receiver.pixelCount());
        gpu.render(t.heightsMm().data(), 1, own.data());
        double zero = -1;
        gpu.mse(t.heightsMm().data(), 1, own.data(), &zero);
        EXPECT_EQ(zero, 0.0);
    }
}

TEST(CudaRenderer, ConservesFluxLikeTheCpuOnALargeReceiver) {
    SKIP_WITHOUT_GPU();
    Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
    scene.receiver = {-100, -2000, 2000, -2000, 2000, 256, 256};
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface s = wavy(scene, 2.0, 9);
    CpuRenderer cpu(scene, s.grid(), rs);
    CudaRenderer gpu(scene, s.grid(), rs);
    std::vector<double> img(scene.receiver.pixelCount());
    gpu.render(s.heightsMm().data(), 1, img.data());
    double sum = 0;
    for (double v : img) sum += v;
    EXPECT_NEAR(sum * scene.receiver.pixelAreaMm2() / cpu.incidentFluxW(s.heightsMm().data()), 1.0,
                1e-6);
}

// Uploads heights, runs enqueueMse on the renderer's stream and reads the mse back.
std::vector<double> deviceRoundTripMse(CudaRenderer& r, const std::vector<double>& heights,
                                       const std::vector<double>& target) {
    r.setTarget(target.data());
    r.reserve(1);
    double *dh = nullptr, *dm = nullptr;
    EXPECT_EQ(cudaMalloc(reinterpret_cast<void**>(&dh), heights.size() * sizeof(double)),
              cudaSuccess);
    EXPECT_EQ(cudaMalloc(reinterpret_cast<void**>(&dm), sizeof(double)), cudaSuccess);
    // On the renderer's stream: its stream does not wait for the legacy default stream.
    const auto stream = static_cast<cudaStream_t>(r.stream());
    EXPECT_EQ(cudaMemcpyAsync(dh, heights.data(), heights.size() * sizeof(double),
                              cudaMemcpyHostToDevice, stream),
              cudaSuccess);
    r.enqueueMse(dh, 1, dm);
    std::vector<double> out(1, -1.0);
    EXPECT_EQ(cudaMemcpyAsync(out.data(), dm, sizeof(double), cudaMemcpyDeviceToHost, stream),
              cudaSuccess);
    EXPECT_EQ(cudaStreamSynchronize(stream), cudaSuccess);
    cudaFree(dh);
    cudaFree(dm);
    return out;
}

TEST(CudaRenderer, DeviceSideMseEqualsHostMse) {
    SKIP_WITHOUT_GPU();
    const Scene scene = sceneFor(LightType::Point, MaterialType::Refractive);
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    const Surface t = wavy(scene, 0.5, 1), c = wavy(scene, 0.5, 2);
    CudaRenderer gpu(scene, t.grid(), rs);
    std::vector<double> target(scene.receiver.pixelCount());
    gpu.render(t.heightsMm().data(), 1, target.data());
    double host = 0;
    gpu.mse(c.heightsMm().data(), 1, target.data(), &host);
    EXPECT_GT(host, 0.0);
    // enqueueMse reads heights already on the device and writes the mse there.
    std::vector<double> device = deviceRoundTripMse(gpu, c.heightsMm(), target);
    EXPECT_EQ(device[0], host);
}

TEST(CudaRenderer, JacobianGramEqualsTheHostProductOfItsImages) {
    // The device-side J^T J against the base class's, which multiplies the same CUDA images in
    // host memory: only the summation order differs. 1024^2 pixels make three launches of the
    // 36 control points' renders; 6 x 6 is no multiple of the 16-wide tiles.
    SKIP_WITHOUT_GPU();
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 10, 6, 40, -20, 15, 1024);
    scene.render.samplesPerPatch = 4096;
    const Surface s = wavy(scene, 0.3, 6);
    CudaRenderer r(scene, s.grid(), RenderSettings::fromScene(scene.render));
    const int p = s.controlCount();
    std::vector<double> device(std::size_t(p) * p), host(device.size());
    r.jacobianGram(s.heightsMm().data(), 1e-3, device.data());
    r.Renderer::jacobianGram(s.heightsMm().data(), 1e-3, host.data());
    double maxDiag = 0;
    for (int i = 0; i < p; ++i) maxDiag = std::max(maxDiag, host[std::size_t(i) * p + i]);
    ASSERT_GT(maxDiag, 0.0);
    for (int i = 0; i < p; ++i)
        for (int k = 0; k < p; ++k) {
            const std::size_t ik = std::size_t(i) * p + k;
            EXPECT_NEAR(device[ik], host[ik], 1e-12 * maxDiag) << i << "," << k;
            EXPECT_EQ(device[ik], device[std::size_t(k) * p + i]);
        }
    std::vector<double> again(device.size());
    r.jacobianGram(s.heightsMm().data(), 1e-3, again.data());
    EXPECT_TRUE(sameBits(device, again));
}

}  // namespace
}  // namespace caustic
