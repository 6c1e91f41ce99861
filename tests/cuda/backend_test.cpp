#include "caustic/design/backend.h"

#include <gtest/gtest.h>

#include <string>
#include <utility>

#include "caustic/base/error.h"
#include "test_scenes.h"

namespace caustic {
namespace {

TEST(Backend, ParsesTheThreeNamesAndRejectsOthers) {
    EXPECT_EQ(parseBackend("cpu"), Backend::Cpu);
    EXPECT_EQ(parseBackend("cuda"), Backend::Cuda);
    EXPECT_EQ(parseBackend("auto"), Backend::Auto);
    for (Backend b : {Backend::Cpu, Backend::Cuda, Backend::Auto})
        EXPECT_EQ(parseBackend(backendName(b)), b);
    try {
        parseBackend("gpu");
        FAIL() << "gpu accepted";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "--backend");
    }
}

TEST(Backend, BuildFlagMatchesTheBuild) {
    EXPECT_EQ(cudaBackendBuilt(), bool(CAUSTIC_TEST_HAVE_CUDA));
    if (!cudaBackendBuilt()) {
        EXPECT_FALSE(cudaBackendUsable());
    }
}

TEST(Backend, AutoIsCudaExactlyWhenADeviceIsUsable) {
    const bool usable = cudaBackendUsable();
    EXPECT_EQ(resolveBackend(Backend::Auto), usable ? Backend::Cuda : Backend::Cpu);
    EXPECT_EQ(resolveBackend(Backend::Cpu), Backend::Cpu);
    if (usable) {
        EXPECT_EQ(resolveBackend(Backend::Cuda), Backend::Cuda);
    } else {
        EXPECT_THROW(resolveBackend(Backend::Cuda), InputError);
    }
}

TEST(Backend, FactoryBuildsTheRendererItNames) {
    const Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 10, 6, 50, -20, 20, 16);
    const Surface s = makeInitialSurface(scene.surface);
    const RenderSettings rs = RenderSettings::fromScene(scene.render);
    EXPECT_EQ(makeRenderer(scene, s.grid(), rs, Backend::Cpu)->name(), "cpu");
    auto autoRenderer = makeRenderer(scene, s.grid(), rs, Backend::Auto);
    EXPECT_EQ(autoRenderer->name(), cudaBackendUsable() ? "cuda" : "cpu");
    EXPECT_EQ(autoRenderer->samplesPerEvaluation(), 9LL * rs.samplesPerPatch);
    if (!cudaBackendUsable()) {
        EXPECT_THROW(makeRenderer(scene, s.grid(), rs, Backend::Cuda), InputError);
    }
}

// The CUDA renderer runs the paper's model only (physics.h): it refuses optional physics,
// naming it.
TEST(Backend, CudaRefusesOptionalPhysicsAndAutoPicksTheCpu) {
    Scene absorbing =
        test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 16);
    absorbing.material.absorptionPerMm = 0.01;
    Scene slab = absorbing;
    slab.material.absorptionPerMm = 0;
    slab.material.slab = true;
    slab.material.slabBottomZMm = -10;
    for (const auto& [scene, name] :
         {std::pair{absorbing, "absorption"}, std::pair{slab, "slab"}}) {
        const Surface s = makeInitialSurface(scene.surface);
        const RenderSettings rs = RenderSettings::fromScene(scene.render);
        try {
            makeRenderer(scene, s.grid(), rs, Backend::Cuda);
            ADD_FAILURE() << "expected an InputError for " << name;
        } catch (const InputError& e) {
            EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
        }
        EXPECT_EQ(makeRenderer(scene, s.grid(), rs, Backend::Auto)->name(), "cpu") << name;
    }
}

}  // namespace
}  // namespace caustic
