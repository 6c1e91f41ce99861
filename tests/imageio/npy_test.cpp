// NumPy .npy targets (core/include/caustic/base/npy.h), in every build: arrays written by NumPy
// itself read back exactly, row 0 is the top row as in the other formats, bad files are one
// line, and a design runs from an .npy target (also in a build without OpenImageIO, as on the
// GPU machine).
#include "caustic/base/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "caustic/base/error.h"
#include "caustic/design/design.h"
#include "caustic/image_io.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/target_io.h"
#include "command.h"
#include "test_scenes.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

// The value the tests' arrays hold at (row, col): no two alike, not symmetric in anything.
double valueAt(int row, int col) {
    return 0.25 + 0.5 * row + 0.0625 * col * col + 0.001 * row * col;
}

// An .npy file as bytes: the given header text (padded as NumPy pads it) after the preamble
// of `major`.0, then `data`.
std::string npyBytes(const std::string& dict, const std::string& data, int major = 1) {
    const std::size_t pre = major == 1 ? 10 : 12;
    std::string header = dict;
    const std::size_t padded = (pre + header.size() + 1 + 63) / 64 * 64 - pre;
    header.append(padded - header.size() - 1, ' ');
    header += '\n';
    std::string out("\x93NUMPY", 6);
    out += static_cast<char>(major);
    out += '\0';
    for (std::size_t b = 0; b < pre - 8; ++b)
        out += static_cast<char>((header.size() >> (8 * b)) & 0xff);
    return out + header + data;
}

// rows x cols values valueAt as little-endian float64 (C order).
std::string f8Data(int rows, int cols) {
    std::string s;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const double v = valueAt(r, c);
            char b[8];
            std::memcpy(b, &v, 8);  // the test machines are little-endian
            s.append(b, 8);
        }
    return s;
}

std::string dictOf(const std::string& descr, const std::string& fortran, const std::string& shape) {
    return "{'descr': '" + descr + "', 'fortran_order': " + fortran + ", 'shape': " + shape + ", }";
}

class Npy : public ::testing::Test {
  protected:
    void SetUp() override { dir_ = test::freshTestDir("caustic_npy_"); }
    void TearDown() override { fs::remove_all(dir_); }

    std::string write(const std::string& name, const std::string& bytes) {
        const fs::path p = dir_ / name;
        std::ofstream(p, std::ios::binary) << bytes;
        return p.string();
    }

    // Whether /usr/bin/python3 has NumPy (the tests that need it are skipped otherwise).
    bool haveNumpy() {
        return test::runCommand("/usr/bin/python3 -c 'import numpy'", dir_).code == 0;
    }
    // Runs a Python snippet with NumPy as `np` in the test folder; true when it succeeded.
    bool numpy(const std::string& code) {
        const std::string py = (dir_ / "make.py").string();
        std::ofstream(py) << "import numpy as np\n" << code;
        const test::CommandResult r =
            test::runCommand("cd '" + dir_.string() + "' && /usr/bin/python3 " + py, dir_);
        EXPECT_EQ(r.code, 0) << r.err;
        return r.code == 0;
    }

    // The message of the InputError that reading `path` raises ("" when none).
    static std::string errorOf(const std::string& path) {
        try {
            readNpy(path);
        } catch (const InputError& e) {
            return e.what();
        }
        return "";
    }

    // A 32 x 32 receiver scene whose target is the file at `path`.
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

TEST_F(Npy, NumpyFloat32AndFloat64ArraysReadBackExactly) {
    // np.save writes version 1.0; write_array writes the others on request (NumPy chooses
    // 2.0 by itself only for headers longer than 65535 bytes).
    if (!haveNumpy()) GTEST_SKIP() << "/usr/bin/python3 has no NumPy";
    ASSERT_TRUE(
        numpy("r, c = np.mgrid[0:5, 0:7].astype(np.float64)\n"
              "a = 0.25 + 0.5 * r + 0.0625 * c * c + 0.001 * r * c\n"
              "np.save('f8.npy', a)\n"
              "np.save('f4.npy', a.astype(np.float32))\n"
              "for v in (2, 3):\n"
              "    with open('f8_v%d.npy' % v, 'wb') as f:\n"
              "        np.lib.format.write_array(f, a, version=(v, 0))\n"
              "    with open('f4_v%d.npy' % v, 'wb') as f:\n"
              "        np.lib.format.write_array(f, a.astype(np.float32), version=(v, 0))\n"));
    for (const char* name :
         {"f8.npy", "f4.npy", "f8_v2.npy", "f4_v2.npy", "f8_v3.npy", "f4_v3.npy"}) {
        SCOPED_TRACE(name);
        NpyHeader h;
        const Image img = readNpy((dir_ / name).string(), &h);
        const bool f4 = name[1] == '4';
        EXPECT_EQ(h.majorVersion, name[2] == '_' ? name[4] - '0' : 1);
        EXPECT_EQ(h.bytesPerValue, f4 ? 4 : 8);
        ASSERT_EQ(img.width, 7);
        ASSERT_EQ(img.height, 5);
        for (int r = 0; r < 5; ++r)
            for (int c = 0; c < 7; ++c) {
                const double want = f4 ? double(float(valueAt(r, c))) : valueAt(r, c);
                ASSERT_EQ(img.at(c, r), want) << "row " << r << " col " << c;
            }
        // Through the image reader: linear by the format rule, and the sample format named.
        const LinearImage li = readImageLuminance((dir_ / name).string());
        EXPECT_EQ(li.encoding, ImageEncoding::Linear);
        EXPECT_EQ(sampleFormatName(li), f4 ? "32-bit float" : "64-bit float");
        EXPECT_TRUE(li.image.pixels == img.pixels);
        EXPECT_EQ(readImageHeader((dir_ / name).string()).format, "npy");
    }
}

TEST_F(Npy, FortranOrderIsTheSameArray) {
    if (!haveNumpy()) GTEST_SKIP() << "/usr/bin/python3 has no NumPy";
    ASSERT_TRUE(
        numpy("r, c = np.mgrid[0:4, 0:6].astype(np.float64)\n"
              "a = 0.25 + 0.5 * r + 0.0625 * c * c + 0.001 * r * c\n"
              "np.save('c.npy', a)\n"
              "np.save('f.npy', np.asfortranarray(a))\n"
              "assert open('f.npy', 'rb').read().find(b\"'fortran_order': True\") > 0\n"));
    NpyHeader hc, hf;
    const Image c = readNpy((dir_ / "c.npy").string(), &hc);
    const Image f = readNpy((dir_ / "f.npy").string(), &hf);
    EXPECT_FALSE(hc.fortranOrder);
    EXPECT_TRUE(hf.fortranOrder);
    EXPECT_EQ(f.width, 6);
    EXPECT_EQ(f.height, 4);
    EXPECT_TRUE(c.pixels == f.pixels);
    EXPECT_EQ(f.at(5, 0), valueAt(0, 5));
}

TEST_F(Npy, WrittenFilesAreWhatNumpyLoads) {
    Image img(5, 3);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 5; ++c) img.at(c, r) = valueAt(r, c);
    writeNpy((dir_ / "w.npy").string(), img);
    EXPECT_TRUE(readNpy((dir_ / "w.npy").string()).pixels == img.pixels);
    if (!haveNumpy()) GTEST_SKIP() << "/usr/bin/python3 has no NumPy";
    ASSERT_TRUE(
        numpy("a = np.load('w.npy')\n"
              "r, c = np.mgrid[0:3, 0:5].astype(np.float64)\n"
              "assert a.dtype == np.float64 and a.shape == (3, 5), (a.dtype, a.shape)\n"
              "assert (a == 0.25 + 0.5 * r + 0.0625 * c * c + 0.001 * r * c).all()\n"));
}

TEST_F(Npy, RowZeroIsTheTargetsTopRow) {
    // An asymmetric 32 x 32 target: one bright pixel in row 0 (the +y edge), column 3 (near
    // -x), on a ramp that rises towards the bottom right. As a target (no resampling, no
    // blur) it is the array as stored: row 0 of the image is a[0].
    Image a(32, 32);
    for (int r = 0; r < 32; ++r)
        for (int c = 0; c < 32; ++c) a.at(c, r) = 0.001 * (r + 2 * c);
    a.at(3, 0) = 5;
    const std::string path = (dir_ / "asym.npy").string();
    writeNpy(path, a);
    const LoadedTarget t = loadTarget(sceneWith(path));
    ASSERT_EQ(t.image.width, 32);
    ASSERT_EQ(t.image.height, 32);
    EXPECT_EQ(t.image.at(3, 0), 5.0);
    EXPECT_TRUE(t.image.pixels == a.pixels);
    EXPECT_EQ(describeEncoding(t), "linear (64-bit float image)");
    if (!imageIoAvailable()) return;
    // The same values as an EXR (float32: the values above are written exactly as floats
    // round them; the npy holds the same float32 values): the same target, pixel for pixel.
    Image f = a;
    for (double& v : f.pixels) v = double(float(v));
    writeNpy(path, f);
    const std::string exr = (dir_ / "asym.exr").string();
    writeExr(exr, f);
    const Image fromNpy = loadTarget(sceneWith(path)).image;
    const Image fromExr = loadTarget(sceneWith(exr)).image;
    EXPECT_TRUE(fromNpy.pixels == fromExr.pixels);
    // And resampled to another receiver the same way too.
    Scene s = sceneWith(path);
    s.receiver.width = s.receiver.height = 16;
    Scene e = s;
    e.target.imagePath = exr;
    EXPECT_TRUE(loadTarget(s).image.pixels == loadTarget(e).image.pixels);
}

TEST_F(Npy, SrgbEncodingIsUndoneWhenTheSceneAsksForIt) {
    Image a(32, 32, 0.5);
    a.at(0, 0) = 1;
    a.at(1, 0) = 0.02;
    const std::string path = (dir_ / "codes.npy").string();
    writeNpy(path, a);
    Scene s = sceneWith(path);
    s.target.encoding = ImageEncoding::Srgb;
    const LoadedTarget t = loadTarget(s);
    EXPECT_EQ(t.encoding, ImageEncoding::Srgb);
    EXPECT_DOUBLE_EQ(t.image.at(0, 0), 1.0);
    EXPECT_NEAR(t.image.at(2, 0), 0.21404, 1e-5);  // sRGB code 0.5: 21.4% of the light
    EXPECT_DOUBLE_EQ(t.image.at(1, 0), 0.02 / 12.92);
}

TEST_F(Npy, BadFilesAreOneLineNamingWhatWasExpected) {
    const std::string data = f8Data(2, 3);
    const std::string ok = dictOf("<f8", "False", "(2, 3)");
    ASSERT_EQ(errorOf(write("ok.npy", npyBytes(ok, data))), "");
    struct Bad {
        const char* name;
        std::string bytes;
        const char* needle;
    };
    std::string wrongMagic = npyBytes(ok, data);
    wrongMagic[1] = 'M';
    std::string version4 = npyBytes(ok, data);
    version4[6] = 4;
    std::string claimsHugeHeader = npyBytes(ok, data, 2);
    claimsHugeHeader[11] = 0x40;  // 1 GiB
    const std::vector<Bad> cases = {
        {"empty.npy", "", "\\x93NUMPY"},
        {"magic.npy", wrongMagic, "\\x93NUMPY"},
        {"magic_only.npy", "\x93NUMPY", "format version"},
        {"version.npy", version4, "format version 1.0, 2.0 or 3.0, got 4.0"},
        {"huge_header.npy", claimsHugeHeader, "a header of at most 65536 bytes"},
        {"header_cut.npy", npyBytes(ok, data).substr(0, 40), "ends inside it (truncated)"},
        {"list.npy", npyBytes("[1, 2]", data), "Python dict literal, got a list"},
        {"garbage_header.npy", npyBytes("{'descr': <f8}", data), "not a literal"},
        {"unclosed.npy", npyBytes("{'descr': '<f8', 'shape': (2, 3)", data), "no ',' or '}'"},
        {"no_shape.npy", npyBytes("{'descr': '<f8', 'fortran_order': False}", data),
         "none named 'shape'"},
        {"extra_key.npy",
         npyBytes("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), "
                  "'x': 1}",
                  data),
         "'descr', 'fortran_order' and 'shape' only, got 'x'"},
        {"twice.npy",
         npyBytes("{'descr': '<f8', 'descr': '<f8', 'fortran_order': False, "
                  "'shape': (2, 3)}",
                  data),
         "'descr' twice"},
        {"big_endian.npy", npyBytes(dictOf(">f8", "False", "(2, 3)"), data), "big-endian"},
        {"int.npy", npyBytes(dictOf("<i8", "False", "(2, 3)"), data), "integers"},
        {"complex.npy", npyBytes(dictOf("<c16", "False", "(1, 3)"), data), "complex"},
        {"object.npy", npyBytes(dictOf("|O", "False", "(2, 3)"), data), "Python objects"},
        {"half.npy", npyBytes(dictOf("<f2", "False", "(2, 3)"), data), "another size"},
        {"structured.npy",
         npyBytes("{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (2, 3)}", data),
         "structured dtype"},
        {"fortran_string.npy", npyBytes(dictOf("<f8", "'no'", "(2, 3)"), data),
         "'fortran_order' True or False"},
        {"one_d.npy", npyBytes(dictOf("<f8", "False", "(6,)"), data), "got shape (6,)"},
        {"three_d.npy", npyBytes(dictOf("<f8", "False", "(1, 2, 3)"), data), "got shape (1, 2, 3)"},
        {"scalar.npy", npyBytes(dictOf("<f8", "False", "()"), data), "got shape ()"},
        {"shape_list.npy", npyBytes(dictOf("<f8", "False", "[2, 3]"), data), "a tuple"},
        {"negative.npy", npyBytes(dictOf("<f8", "False", "(-2, 3)"), data), "non-negative"},
        {"zero_rows.npy", npyBytes(dictOf("<f8", "False", "(0, 3)"), ""), "with pixels"},
        {"wide.npy", npyBytes(dictOf("<f8", "False", "(1, 70000)"), data), "65536 pixels a side"},
        {"huge.npy", npyBytes(dictOf("<f8", "False", "(100000, 100000)"), data),
         "65536 pixels a side"},
        {"many.npy", npyBytes(dictOf("<f4", "False", "(16384, 8192)"), data), "67108864 pixels"},
        {"truncated.npy", npyBytes(ok, data.substr(0, 40)), "got 40 (truncated)"},
        {"no_data.npy", npyBytes(ok, ""), "got 0 (truncated)"},
        {"trailing.npy", npyBytes(ok, data + "x"), "48 bytes of values after the header"},
        {"shape_mismatch.npy", npyBytes(dictOf("<f8", "False", "(3, 3)"), data),
         "72 bytes of values"},
    };
    for (const Bad& b : cases) {
        SCOPED_TRACE(b.name);
        const std::string path = write(b.name, b.bytes);
        const std::string e = errorOf(path);
        EXPECT_EQ(e.rfind(path + ": ", 0), 0u) << e;
        EXPECT_NE(e.find(b.needle), std::string::npos) << e;
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
    }
    // The header alone is refused too (the limits are checked before any pixel memory).
    EXPECT_THROW(readNpyHeader((dir_ / "huge.npy").string()), InputError);
    EXPECT_EQ(readNpyHeader((dir_ / "ok.npy").string()).dataOffset, 128u);  // padded as NumPy
}

TEST_F(Npy, NonFiniteAndNegativeValuesAreRefusedAsInOtherFormats) {
    std::string data = f8Data(2, 3);
    const double nan = std::nan(""), inf = HUGE_VAL;
    std::memcpy(&data[8 * 4], &nan, 8);  // row 1, column 1
    const std::string withNan = write("nan.npy", npyBytes(dictOf("<f8", "False", "(2, 3)"), data));
    EXPECT_NE(errorOf(withNan).find("NaN or Inf at pixel (1, 1)"), std::string::npos);
    std::memcpy(&data[8 * 4], &inf, 8);
    const std::string withInf = write("inf.npy", npyBytes(dictOf("<f8", "False", "(2, 3)"), data));
    EXPECT_NE(errorOf(withInf).find("NaN or Inf at pixel (1, 1)"), std::string::npos);

    Image a(32, 32, 1.0);
    a.at(4, 2) = -0.5;
    const std::string negative = (dir_ / "negative.npy").string();
    writeNpy(negative, a);
    EXPECT_EQ(readNpy(negative).at(4, 2), -0.5);  // as stored; the target refuses it
    try {
        loadTarget(sceneWith(negative));
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/target/image");
        EXPECT_NE(std::string(e.what()).find("negative"), std::string::npos) << e.what();
    }
    const std::string black = (dir_ / "black.npy").string();
    writeNpy(black, Image(32, 32, 0.0));
    EXPECT_THROW(loadTarget(sceneWith(black)), InputError);
}

TEST_F(Npy, OtherFormatsWithoutOpenImageIoAreRefusedByName) {
    if (imageIoAvailable()) GTEST_SKIP() << "built with OpenImageIO";
    const std::string png = write("t.png", std::string("\x89PNG\r\n\x1a\n", 8) + "rest");
    try {
        readImageLuminance(png);
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("expected a NumPy .npy file"), std::string::npos)
            << e.what();
    }
    // Without a resampler, an .npy target of another size than the receiver's says so.
    const std::string small = (dir_ / "small.npy").string();
    writeNpy(small, Image(16, 16, 1.0));
    try {
        loadTarget(sceneWith(small));
        ADD_FAILURE() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_EQ(e.pointer(), "/target/image");
        EXPECT_NE(std::string(e.what()).find("receiver's 32 x 32 pixels"), std::string::npos)
            << e.what();
    }
}

TEST_F(Npy, DesignFromAnNpyTargetReachesIt) {
    // The target is the caustic of a known surface, saved as .npy and loaded as a scene's
    // target is; a short Gauss-Newton design from the flat start must come much closer to it.
    Scene scene =
        test::flatScene(MaterialType::Refractive, LightType::Point, 30, 7, 120, -60, 45, 24);
    scene.material.ior = 1.33;
    scene.render.samplesPerPatch = 256;
    scene.render.splat = SplatKind::Bilinear;
    const Surface flat = makeInitialSurface(scene.surface);
    Surface truth = flat;
    truth.fitFunction([](double x, double y) {
        return 0.8 * std::sin(0.08 * x + 0.3) * std::cos(0.06 * y - 0.2);
    });
    CpuRenderer r(scene, flat.grid(), RenderSettings::fromScene(scene.render));
    const std::string path = (dir_ / "target.npy").string();
    writeNpy(path, r.render(truth));
    scene.path = (dir_ / "scene.json").string();
    scene.target.present = true;
    scene.target.imagePath = path;
    const LoadedTarget target = loadTarget(scene);
    EXPECT_TRUE(target.image.pixels == r.render(truth).pixels);
    DesignConfig config;
    config.method = OptimizerMethod::GaussNewton;
    config.gradient.gaussNewton.iterations = 6;
    const DesignOutcome out = runDesign(scene, flat, target.image, r, config, {});
    EXPECT_LT(out.result.bestMse, 0.1 * out.initialMse)
        << "initial " << out.initialMse << " best " << out.result.bestMse;
}

}  // namespace
}  // namespace caustic
