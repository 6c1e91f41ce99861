// Extreme targets: all zero, a single bright pixel, NaN or Inf values. NaN cannot be written
// in JSON, so these come as EXR files, as a user's would.
#include "caustic/target_io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "caustic/base/error.h"
#include "caustic/image_io.h"
#include "test_scenes.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

class TargetExtremes : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ =
            fs::temp_directory_path() / ("caustic_target_extremes_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }

    // A 32 x 32 receiver scene whose target is `img`, written as an EXR.
    Scene sceneWith(const Image& img, double blur = 0) {
        const std::string path = (dir_ / "target.exr").string();
        writeExr(path, img);
        Scene s =
            test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 32);
        s.path = (dir_ / "scene.json").string();
        s.target.present = true;
        s.target.imagePath = path;
        s.target.blurSigmaPx = blur;
        return s;
    }

    fs::path dir_;
};

void expectUsable(const Image& t) {
    double sum = 0;
    for (double v : t.pixels) {
        EXPECT_TRUE(std::isfinite(v));
        EXPECT_GE(v, 0.0);
        sum += v;
    }
    EXPECT_GT(sum, 0.0);
}

TEST_F(TargetExtremes, AllZeroIsAnInputError) {
    try {
        loadTarget(sceneWith(Image(64, 64, 0.0)));
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/target/image");
    }
}

TEST_F(TargetExtremes, NaNAndInfAreInputErrors) {
    for (double bad : {double(NAN), double(INFINITY), -double(INFINITY)}) {
        Image img(64, 64, 1.0);
        img.at(5, 7) = bad;
        try {
            loadTarget(sceneWith(img));
            ADD_FAILURE() << "expected an InputError for " << bad;
        } catch (const InputError& e) {
            EXPECT_EQ(e.pointer(), "/target/image");
            EXPECT_NE(std::string(e.what()).find("(5, 7)"), std::string::npos) << e.what();
        }
    }
}

TEST_F(TargetExtremes, SingleBrightPixelSurvivesResamplingAndBlur) {
    // Shrunk 512 -> 32, kept at 32, enlarged 4 -> 32; with and without blur: the light stays,
    // nothing turns negative or non-finite.
    for (int size : {512, 32, 4}) {
        for (double blur : {0.0, 1.0}) {
            Image img(size, size, 0.0);
            img.at(size / 2 + (size > 4 ? 1 : 0), size / 3) = 1.0;
            const Image t = loadTarget(sceneWith(img, blur)).image;
            ASSERT_EQ(t.width, 32);
            ASSERT_EQ(t.height, 32);
            expectUsable(t);
        }
    }
}

}  // namespace
}  // namespace caustic
