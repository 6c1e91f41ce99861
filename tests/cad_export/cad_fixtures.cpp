#include "cad_fixtures.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <random>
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

Surface noisyMesh() {
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> noise(-0.4, 0.4);
    Surface s(SurfaceKind::Mesh, Shading::Flat, {-20, 25, -15, 15}, 9, 7, {});
    for (int j = 0; j < s.ny(); ++j)
        for (int i = 0; i < s.nx(); ++i)
            s.heightsMm()[j * s.nx() + i] =
                0.05 * s.grid().controlXMm(i) - 0.03 * s.grid().controlYMm(j) + noise(rng);
    return s;
}

Surface randomFacets() {
    std::mt19937 rng(23);
    std::uniform_real_distribution<double> h(-1, 1), rise(-1.5, 1.5);
    const int nx = 6, ny = 5, n = nx * ny;
    std::vector<double> p(3 * n);
    for (int k = 0; k < n; ++k) p[k] = h(rng);
    for (int k = n; k < 3 * n; ++k) p[k] = rise(rng);
    return Surface(SurfaceKind::Facets, Shading::Flat, {-15, 15, -10, 15}, nx, ny, p);
}

Scene sceneFor(const Surface& s, Scene base) {
    base.surface.kind = s.kind();
    base.surface.shading = s.grid().shading;
    base.surface.aperture = s.aperture();
    base.surface.nx = s.nx();
    base.surface.ny = s.ny();
    return base;
}

double analyticVolume(const Surface& s, double backZMm, int side) {
    const double hx = s.grid().hxMm, hy = s.grid().hyMm;
    double v = 0;
    if (s.kind() == SurfaceKind::Mesh) {
        for (int j = 0; j + 1 < s.ny(); ++j)
            for (int i = 0; i + 1 < s.nx(); ++i) {
                const double lo =
                    (s.heightMm(i, j) + s.heightMm(i + 1, j) + s.heightMm(i, j + 1)) / 3;
                const double up =
                    (s.heightMm(i + 1, j + 1) + s.heightMm(i, j + 1) + s.heightMm(i + 1, j)) / 3;
                v += 0.5 * hx * hy * (lo - backZMm) + 0.5 * hx * hy * (up - backZMm);
            }
    } else {
        for (int k = 0; k < s.nx() * s.ny(); ++k) v += hx * hy * (s.heightsMm()[k] - backZMm);
    }
    return side < 0 ? v : -v;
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
