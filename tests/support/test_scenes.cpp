#include "test_scenes.h"

#include <cmath>
#include <random>

#include "caustic/render/cpu_renderer.h"

namespace caustic::test {

Surface wavy(const Scene& scene, double amp, unsigned seed, double lift) {
    Surface s = makeInitialSurface(scene.surface);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-amp, amp);
    for (double& h : s.heightsMm()) h += u(rng) + lift;
    return s;
}

Scene flatScene(MaterialType material, LightType light, double a, int n, double h, double zr,
                double r, int res) {
    Scene s;
    s.path = "<test>";
    s.light.type = light;
    s.light.positionMm = {0, 0, h};
    s.light.intensityWPerSr = 10.0;
    s.light.direction = {0, 0, -1};
    s.light.irradianceWPerMm2 = 0.01;
    s.surface.aperture = {-a, a, -a, a};
    s.surface.nx = s.surface.ny = n;
    s.surface.init.kind = SurfaceInitKind::Plane;
    s.surface.init.zMm = 0;
    s.material.type = material;
    s.material.ior = 1.5;
    s.material.iorOutside = 1.0;
    s.material.reflectance = 0.9;
    s.receiver = {zr, -r, r, -r, r, res, res};
    return s;
}

Receiver tiltedReceiver(Vec3d originMm, double tiltDeg, double r, int res) {
    const double a = tiltDeg * kPi / 180, c = std::cos(a), s = std::sin(a);
    Receiver rc{0, -r, r, -r, r, res, res};
    rc.oriented = true;
    rc.plane.originMm = originMm;
    rc.plane.normal = {0, -s, c};
    rc.plane.u = {1, 0, 0};
    rc.plane.v = {0, c, s};
    return rc;
}

std::vector<double> renderFlux(const Scene& scene, const Surface& s, int samples, SplatKind splat) {
    RenderSettings rs;
    rs.sampler = makeSamplerParams(Sampler::Hammersley, samples, 0);
    rs.samplesPerPatch = samples;
    rs.splat = splat;
    CpuRenderer r(scene, s.grid(), rs);
    std::vector<double> f(scene.receiver.pixelCount());
    r.renderFlux(s.heightsMm().data(), f.data());
    return f;
}

double total(const std::vector<double>& f) {
    double t = 0;
    for (double v : f) t += v;
    return t;
}

double relativeL2(const std::vector<double>& a, const std::vector<double>& b) {
    double num = 0, den = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        num += (a[i] - b[i]) * (a[i] - b[i]);
        den += b[i] * b[i];
    }
    return std::sqrt(num / den);
}

}  // namespace caustic::test
