// How target files are decoded (docs/scene-format.md, "Encoding"): 8-bit is sRGB, 16-bit and
// float are linear, target.encoding overrides; colour becomes the luminance of the decoded
// channels; and the PNGs caustic writes read back as the EXRs beside them. The expected
// values come from the sRGB formula written out here in double, not from the code under test.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/image_io.h"
#include "caustic/target_io.h"
#include "command.h"
#include "test_scenes.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

// IEC 61966-2-1: the linear light of an sRGB value in [0, 1], and back.
double srgbToLinear(double e) {
    return e <= 0.04045 ? e / 12.92 : std::pow((e + 0.055) / 1.055, 2.4);
}
double linearToSrgb(double l) {
    return l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1 / 2.4) - 0.055;
}

OIIO::TypeDesc memoryType(const std::vector<unsigned char>&) {
    return OIIO::TypeDesc::UINT8;
}
OIIO::TypeDesc memoryType(const std::vector<unsigned short>&) {
    return OIIO::TypeDesc::UINT16;
}
OIIO::TypeDesc memoryType(const std::vector<float>&) {
    return OIIO::TypeDesc::FLOAT;
}

class TargetEncoding : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = caustic::test::freshTestDir("caustic_target_encoding_"); }
    void TearDown() override { fs::remove_all(dir_); }

    // Writes `values` (w * h * nch) as samples of `type` with OpenImageIO, as another program
    // would; returns the path.
    template <class T>
    std::string write(const std::string& name, int w, int h, int nch, OIIO::TypeDesc type,
                      const std::vector<T>& values) {
        const std::string path = (dir_ / name).string();
        auto out = OIIO::ImageOutput::create(path);
        EXPECT_TRUE(out) << OIIO::geterror();
        OIIO::ImageSpec spec(w, h, nch, type);
        EXPECT_TRUE(out->open(path, spec)) << out->geterror();
        EXPECT_TRUE(out->write_image(memoryType(values), values.data())) << out->geterror();
        EXPECT_TRUE(out->close());
        return path;
    }

    // A 16 x 16 grey ramp of every 8-bit code, 0 to 255.
    std::string codeRamp(const std::string& name) {
        std::vector<unsigned char> codes(256);
        for (int c = 0; c < 256; ++c) codes[c] = static_cast<unsigned char>(c);
        return write(name, 16, 16, 1, OIIO::TypeDesc::UINT8, codes);
    }

    // A 32 x 32 receiver scene whose target is `path`.
    Scene sceneWith(const std::string& path) {
        Scene s =
            test::flatScene(MaterialType::Refractive, LightType::Point, 50, 8, 200, -100, 75, 32);
        s.path = (dir_ / "scene.json").string();
        s.target.present = true;
        s.target.imagePath = path;
        return s;
    }

    fs::path dir_;
};

TEST_F(TargetEncoding, EightBitPngAndTiffAreDecodedFromSrgb) {
    for (const char* name : {"ramp.png", "ramp.tif"}) {
        const LinearImage r = readImageLuminance(codeRamp(name));
        EXPECT_EQ(r.encoding, ImageEncoding::Srgb) << name;
        EXPECT_EQ(sampleFormatName(r), "8-bit") << name;
        for (int c = 0; c < 256; ++c)
            EXPECT_NEAR(r.image.pixels[c], srgbToLinear(c / 255.0), 1e-6) << name << " code " << c;
        // A logo's dark grey background (20 of 255) asks for under 1% of the peak, not 8%.
        EXPECT_LT(r.image.pixels[20], 0.01) << name;
    }
}

TEST_F(TargetEncoding, JpegIsDecodedFromSrgb) {
    // JPEG is lossy; flat 8 x 8 blocks of one code come back as that code.
    std::vector<unsigned char> px(64 * 8, 0);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 64; ++x) px[y * 64 + x] = x < 32 ? 64 : 192;
    const LinearImage r =
        readImageLuminance(write("flat.jpg", 64, 8, 1, OIIO::TypeDesc::UINT8, px));
    EXPECT_EQ(r.encoding, ImageEncoding::Srgb);
    EXPECT_NEAR(r.image.at(4, 4), srgbToLinear(64 / 255.0), 2e-3);
    EXPECT_NEAR(r.image.at(60, 4), srgbToLinear(192 / 255.0), 5e-3);
}

TEST_F(TargetEncoding, SixteenBitAndFloatAreLinear) {
    std::vector<unsigned short> u16(256);
    std::vector<float> f32(256);
    for (int i = 0; i < 256; ++i) {
        u16[i] = static_cast<unsigned short>(257 * i);
        f32[i] = float(i) / 255.0f * 3.0f;  // float files may exceed 1
    }
    for (const char* name : {"ramp16.png", "ramp16.tif"}) {
        const LinearImage r =
            readImageLuminance(write(name, 16, 16, 1, OIIO::TypeDesc::UINT16, u16));
        EXPECT_EQ(r.encoding, ImageEncoding::Linear) << name;
        EXPECT_EQ(sampleFormatName(r), "16-bit") << name;
        for (int i = 0; i < 256; ++i) EXPECT_NEAR(r.image.pixels[i], i / 255.0, 1e-6) << name;
    }
    for (const char* name : {"ramp.exr", "rampf.tif"}) {
        const LinearImage r =
            readImageLuminance(write(name, 16, 16, 1, OIIO::TypeDesc::FLOAT, f32));
        EXPECT_EQ(r.encoding, ImageEncoding::Linear) << name;
        EXPECT_EQ(sampleFormatName(r), "32-bit float") << name;
        for (int i = 0; i < 256; ++i) EXPECT_NEAR(r.image.pixels[i], f32[i], 1e-6) << name;
    }
    const LinearImage half =
        readImageLuminance(write("half.exr", 16, 16, 1, OIIO::TypeDesc::HALF, f32));
    EXPECT_EQ(half.encoding, ImageEncoding::Linear);
    EXPECT_EQ(sampleFormatName(half), "16-bit float");
}

TEST_F(TargetEncoding, SceneEncodingOverridesTheRule) {
    const std::string ramp8 = codeRamp("ramp.png");
    std::vector<unsigned short> u16(256);
    for (int i = 0; i < 256; ++i) u16[i] = static_cast<unsigned short>(257 * i);
    const std::string ramp16 = write("ramp16.png", 16, 16, 1, OIIO::TypeDesc::UINT16, u16);
    const LinearImage asLinear = readImageLuminance(ramp8, ImageEncoding::Linear);
    const LinearImage asSrgb = readImageLuminance(ramp16, ImageEncoding::Srgb);
    EXPECT_EQ(asLinear.encoding, ImageEncoding::Linear);
    EXPECT_EQ(asSrgb.encoding, ImageEncoding::Srgb);
    for (int c = 0; c < 256; ++c) {
        EXPECT_NEAR(asLinear.image.pixels[c], c / 255.0, 1e-6);
        EXPECT_NEAR(asSrgb.image.pixels[c], srgbToLinear(c / 255.0), 1e-6);
    }
    // Through the scene: loadTarget says what it applied and where the choice came from.
    Scene s = sceneWith(ramp8);
    const LoadedTarget byRule = loadTarget(s);
    EXPECT_EQ(byRule.encoding, ImageEncoding::Srgb);
    EXPECT_FALSE(byRule.encodingFromScene);
    EXPECT_EQ(describeEncoding(byRule), "srgb (8-bit image)");
    s.target.encoding = ImageEncoding::Linear;
    const LoadedTarget overridden = loadTarget(s);
    EXPECT_EQ(overridden.encoding, ImageEncoding::Linear);
    EXPECT_TRUE(overridden.encodingFromScene);
    EXPECT_EQ(describeEncoding(overridden), "linear (target.encoding; 8-bit image)");
    EXPECT_GT(overridden.image.sum(), 1.5 * byRule.image.sum());  // the codes are brighter
}

TEST_F(TargetEncoding, ColourIsTheLuminanceOfTheDecodedChannels) {
    // Magenta and mid green: the luminance of the decoded channels differs from the decoded
    // luminance of the codes by a factor of 1.5 to 4.
    const std::vector<unsigned char> rgb = {255, 0, 255, 0, 128, 0, 128, 128, 128};
    for (const char* name : {"rgb.png", "rgb.tif"}) {
        const LinearImage r = readImageLuminance(write(name, 3, 1, 3, OIIO::TypeDesc::UINT8, rgb));
        EXPECT_NEAR(r.image.pixels[0], 0.2126 + 0.0722, 1e-6) << name;
        EXPECT_NEAR(r.image.pixels[1], 0.7152 * srgbToLinear(128 / 255.0), 1e-6) << name;
        EXPECT_NEAR(r.image.pixels[2], srgbToLinear(128 / 255.0), 1e-6) << name;
    }
    // Alpha is ignored: grey + alpha and RGBA decode their colour only.
    const LinearImage ga = readImageLuminance(
        write("ga.png", 1, 1, 2, OIIO::TypeDesc::UINT8, std::vector<unsigned char>{128, 255}));
    EXPECT_NEAR(ga.image.pixels[0], srgbToLinear(128 / 255.0), 1e-6);
}

TEST_F(TargetEncoding, AnEightBitImageCannotHoldIrradiance) {
    Scene s = sceneWith(codeRamp("ramp.png"));
    s.target.irradiance = true;
    try {
        loadTarget(s);
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/target/values");
    }
    s.target.encoding = ImageEncoding::Linear;  // nor as linear codes
    EXPECT_THROW(loadTarget(s), InputError);
    // A float image is irradiance as stored.
    Image img(32, 32, 0.25);
    writeExr((dir_ / "irr.exr").string(), img);
    s.target.imagePath = (dir_ / "irr.exr").string();
    s.target.encoding = ImageEncoding::ByFormat;
    const LoadedTarget t = loadTarget(s);
    EXPECT_NEAR(t.image.at(7, 9), 0.25, 1e-12);
}

// A caustic-like pattern: a smooth ramp under bright spots and a ring, every value in
// [0, peak] taken somewhere, peak = 0.037 W/mm^2 (not 1: the white scale matters).
Image causticLike(int n) {
    Image img(n, n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double u = (x + 0.5) / n - 0.5, v = (y + 0.5) / n - 0.5;
            const double r = std::hypot(u, v);
            img.at(x, y) = 0.2 * (x + n * y) / double(n * n) + std::exp(-r * r / 0.01) +
                           0.6 * std::exp(-std::pow((r - 0.35) / 0.03, 2));
        }
    double peak = 0;
    for (double p : img.pixels) peak = std::max(peak, p);
    for (double& p : img.pixels) p *= 0.037 / peak;
    return img;
}

TEST_F(TargetEncoding, ViewablePngReadsBackAsTheExrBesideIt) {
    // EXR -> caustic's 8-bit PNG -> target: the target read from the PNG is the EXR's pattern
    // divided by the PNG's white, to within 8-bit sRGB quantisation. Rounding to the nearest
    // code errs by at most the linear width of half a code; that is under 1/255 of the white
    // below 80% of it and at most 1 - sRGB^-1(254.5/255) = 1.14/255 just below the white,
    // where the sRGB codes are furthest apart.
    const Image exr = causticLike(128);
    const std::string exrPath = (dir_ / "caustic.exr").string();
    const std::string pngPath = (dir_ / "caustic.png").string();
    writeExr(exrPath, exr);
    double peak = 0;
    for (double p : exr.pixels) peak = std::max(peak, p);
    ASSERT_EQ(writeViewablePng(pngPath, exr, peak), peak);

    Scene s = sceneWith(exrPath);
    s.receiver.width = s.receiver.height = 128;  // no resampling: pixel for pixel
    const LoadedTarget fromExr = loadTarget(s);
    s.target.imagePath = pngPath;
    const LoadedTarget fromPng = loadTarget(s);
    EXPECT_EQ(fromPng.encoding, ImageEncoding::Srgb);
    const double worstNearWhite = 1 - srgbToLinear(254.5 / 255);
    EXPECT_NEAR(worstNearWhite * 255, 1.136, 1e-3);
    double maxErr = 0, maxErrBelow80 = 0;
    for (std::size_t i = 0; i < exr.pixels.size(); ++i) {
        const double want = fromExr.image.pixels[i] / peak;
        const double err = std::fabs(fromPng.image.pixels[i] - want);
        // This pixel's own bound: half a code around its sRGB value, in linear light.
        const double e = 255 * linearToSrgb(want);
        const double bound = std::max(srgbToLinear(std::min(e + 0.5, 255.0) / 255) - want,
                                      want - srgbToLinear(std::max(e - 0.5, 0.0) / 255));
        ASSERT_LE(err, bound + 1e-6) << "pixel " << i << " value " << want;
        maxErr = std::max(maxErr, err);
        if (want < 0.8) maxErrBelow80 = std::max(maxErrBelow80, err);
    }
    EXPECT_LE(maxErr, worstNearWhite + 1e-6);
    EXPECT_LE(maxErrBelow80, 1.0 / 255);
    std::printf(
        "[ figures  ] PNG round trip: max error %.3f/255 of the white, %.3f/255 below "
        "80%% of it\n",
        255 * maxErr, 255 * maxErrBelow80);

    // Read as the codes themselves (the old reading), the same file is off by the gamma.
    s.target.encoding = ImageEncoding::Linear;
    const LoadedTarget asCodes = loadTarget(s);
    double worstAsCodes = 0;
    for (std::size_t i = 0; i < exr.pixels.size(); ++i)
        worstAsCodes = std::max(
            worstAsCodes, std::fabs(asCodes.image.pixels[i] - fromExr.image.pixels[i] / peak));
    EXPECT_GT(worstAsCodes, 0.2);
}

TEST_F(TargetEncoding, ViewablePngClipsAtItsWhite) {
    // Values above the white read back as the white (the contract's min(value / white, 1)).
    Image img(4, 1);
    img.pixels = {0.0, 0.5, 1.0, 3.0};
    const std::string path = (dir_ / "clip.png").string();
    writeViewablePng(path, img, 1.0);
    const LinearImage r = readImageLuminance(path);
    EXPECT_NEAR(r.image.pixels[0], 0.0, 1e-9);
    EXPECT_NEAR(r.image.pixels[1], 0.5, 1.0 / 255);  // half a code at 0.5
    EXPECT_NEAR(r.image.pixels[2], 1.0, 1e-6);
    EXPECT_NEAR(r.image.pixels[3], 1.0, 1e-6);
}

}  // namespace
}  // namespace caustic
