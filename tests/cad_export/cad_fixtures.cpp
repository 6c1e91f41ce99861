#include "cad_fixtures.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace caustic::test {

namespace fs = std::filesystem;

std::string sourcePath(const std::string& relative) {
    return std::string(CAUSTIC_SOURCE_DIR) + "/" + relative;
}

LoadedScene waterScene() {
    return loadScene(sourcePath("samples/water/scene.json"));
}
Surface waterSurface() {
    return loadSurface(sourcePath("samples/water/ripple_surface.json"));
}
LoadedScene reflectorScene() {
    return loadScene(sourcePath("samples/reflector/scene.json"));
}
Surface reflectorSurface() {
    return loadSurface(sourcePath("samples/reflector/surface.json"));
}

Surface paraboloid(double a, int n, double focalMm, double z0Mm) {
    Surface s({-a, a, -a, a}, n, n, {});
    s.fitFunction([&](double x, double y) { return z0Mm + (x * x + y * y) / (4 * focalMm); });
    return s;
}

fs::path freshDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const fs::path d =
        fs::temp_directory_path() / ("caustic_cad_" + std::string(info->test_suite_name()) + "_" +
                                     info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

Run runCommand(const std::string& command, const fs::path& dir) {
    const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
    const std::string cmd = command + " >" + out.string() + " 2>" + err.string();
    const int status = std::system(cmd.c_str());
    Run r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
    fs::remove(out);
    fs::remove(err);
    return r;
}

}  // namespace caustic::test
