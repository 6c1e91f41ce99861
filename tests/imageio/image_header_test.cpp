// Image headers (image_io.h): a hostile header is refused before any pixel memory exists,
// the format is told by the bytes and not the name, and a truncated file is an InputError.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "caustic/base/error.h"
#include "caustic/exr_header.h"
#include "caustic/image_io.h"
#include "command.h"

namespace caustic {
namespace {

namespace fs = std::filesystem;

// A grey 8-bit PNG whose header claims width x height; its one IDAT chunk holds a few rows.
std::string pngClaiming(std::uint32_t width, std::uint32_t height);

std::uint32_t crc32(const std::string& bytes) {
    std::uint32_t c = 0xFFFFFFFFu;
    for (unsigned char b : bytes) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}
std::string be32(std::uint32_t v) {
    return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}
std::string chunk(const std::string& type, const std::string& data) {
    return be32(std::uint32_t(data.size())) + type + data + be32(crc32(type + data));
}
std::string pngClaiming(std::uint32_t width, std::uint32_t height) {
    const std::string ihdr = be32(width) + be32(height) + std::string("\x08\x00\x00\x00\x00", 5);
    // zlib stream of one stored block of 4 zero bytes.
    const std::string idat("\x78\x01\x01\x04\x00\xfb\xff\x00\x00\x00\x00\x00\x04\x00\x01", 15);
    return std::string("\x89PNG\r\n\x1a\n", 8) + chunk("IHDR", ihdr) + chunk("IDAT", idat) +
           chunk("IEND", "");
}

class ImageHeaders : public ::testing::Test {
  protected:
    void SetUp() override {
        if (!imageIoAvailable()) GTEST_SKIP() << "built without OpenImageIO";
        dir_ = fs::temp_directory_path() / ("caustic_image_header_" + std::to_string(::getpid()));
        fs::create_directories(dir_);
    }
    void TearDown() override { fs::remove_all(dir_); }
    std::string write(const std::string& name, const std::string& bytes) {
        std::ofstream(dir_ / name, std::ios::binary) << bytes;
        return (dir_ / name).string();
    }
    static std::string errorOf(const std::string& path) {
        try {
            readImageLuminance(path);
        } catch (const InputError& e) {
            EXPECT_EQ(e.file(), path);
            EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
            return e.expected();
        }
        ADD_FAILURE() << path << ": read without an InputError";
        return "";
    }
    fs::path dir_;
};

TEST_F(ImageHeaders, AbsurdSizesAreRefusedBeforeDecoding) {
    // 10^10 pixels would be 40 GB of floats: refused from the header alone.
    const std::string huge = write("huge.png", pngClaiming(100000, 100000));
    EXPECT_NE(errorOf(huge).find("got 100000 x 100000"), std::string::npos) << errorOf(huge);
    EXPECT_NE(errorOf(write("wide.png", pngClaiming(kMaxImageSidePx + 1, 1))).find("a side"),
              std::string::npos);
    EXPECT_NE(errorOf(write("many.png", pngClaiming(16384, 8192))).find("pixels in all"),
              std::string::npos);
    // At the limits the header passes (the pixels are then found missing).
    const ImageHeader h = readImageHeader(write("edge.png", pngClaiming(kMaxImageSidePx, 1)));
    EXPECT_EQ(h.width, kMaxImageSidePx);
    EXPECT_EQ(h.format, "png");
}

TEST_F(ImageHeaders, FormatIsToldByTheBytesNotTheName) {
    Image img(8, 4, 0.5);
    const std::string png = (dir_ / "a.png").string();
    writeViewablePng(png, img, 1.0);
    fs::copy_file(png, dir_ / "misnamed.exr");
    EXPECT_EQ(readImageHeader((dir_ / "misnamed.exr").string()).format, "png");
    EXPECT_EQ(readImageLuminance((dir_ / "misnamed.exr").string()).image.width, 8);
    for (const char* bytes : {"not a png at all", "", "GIF89a", "\x89PNX"})
        EXPECT_NE(errorOf(write("x.png", bytes)).find("expected a PNG, JPEG"), std::string::npos)
            << bytes;
}

TEST_F(ImageHeaders, ExrAttributesClaimingMoreThanTheFileAreRefusedBeforeOpenExrReadsThem) {
    Image img(8, 8, 0.25);
    const std::string path = (dir_ / "ok.exr").string();
    writeExr(path, img);
    const std::string good = test::slurp(path);
    EXPECT_EQ(exrHeaderProblem(good, good.size()), "");
    EXPECT_EQ(readImageHeader(path).format, "openexr");
    for (const char* sample :
         {"/samples/reconstruction/smooth_target.exr", "/tests/corpus/base/design/target.exr"}) {
        const std::string bytes = test::slurp(std::string(CAUSTIC_SOURCE_DIR) + sample);
        EXPECT_EQ(exrHeaderProblem(bytes, bytes.size()), "") << sample;
    }
    // OpenEXR 3.1 would allocate the 2 GiB a string attribute claims before reading it.
    const std::string attribute("capDate\0string\0", 15);
    const std::size_t at = good.find(attribute) + attribute.size();
    ASSERT_NE(at, std::string::npos + attribute.size());
    std::string huge = good;
    huge.replace(at, 4, std::string("\xf0\xff\xff\x7f", 4));
    const std::string expected = errorOf(write("huge_attribute.exr", huge));
    EXPECT_NE(expected.find("capDate claims 2147483632 bytes"), std::string::npos) << expected;
    std::string negative = good;
    negative.replace(at, 4, std::string("\xff\xff\xff\xff", 4));
    EXPECT_NE(errorOf(write("negative_attribute.exr", negative)).find("claims -1"),
              std::string::npos);
    // Cut inside the header: every attribute still ends inside the bytes at hand, or says not.
    for (std::size_t n = 8; n < at + 40; n += 7)
        EXPECT_NE(exrHeaderProblem(good.substr(0, n), n), "") << n;
}

TEST_F(ImageHeaders, TruncatedFilesAreInputErrors) {
    Image img(64, 64);
    for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = double(i % 97) / 97;
    for (const char* ext : {".png", ".exr"}) {
        const std::string path = (dir_ / (std::string("full") + ext)).string();
        if (ext == std::string(".png"))
            writeViewablePng(path, img, 1.0);
        else
            writeExr(path, img);
        const std::string bytes = test::slurp(path);
        // Cut in the signature, the header and the pixel data.
        for (std::size_t n : {std::size_t(8), std::size_t(33), bytes.size() / 2})
            errorOf(write(std::string("cut") + ext, bytes.substr(0, n)));
    }
}

}  // namespace
}  // namespace caustic
