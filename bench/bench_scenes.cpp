#include "bench_scenes.h"

#include <random>

namespace caustic::bench {

Scene waterScene() {
    Scene s;
    s.path = "<water>";
    s.light.type = LightType::Point;
    s.light.positionMm = {0, 0, 200};
    s.light.intensityWPerSr = 1000;
    s.surface.aperture = {-50, 50, -50, 50};
    s.surface.nx = s.surface.ny = 12;
    s.surface.init.kind = SurfaceInitKind::Plane;
    s.material.type = MaterialType::Refractive;
    s.material.ior = 1.33;
    s.material.iorOutside = 1.0;
    s.receiver = {-100, -75, 75, -75, 75, 128, 128};
    s.render.samplesPerPatch = 2048;
    return s;
}

Scene reflectorScene() {
    Scene s;
    s.path = "<reflector>";
    s.light.type = LightType::Point;
    s.light.positionMm = {0, 0, 50};
    s.light.intensityWPerSr = 1000;
    s.surface.aperture = {-60, 60, -60, 60};
    s.surface.nx = s.surface.ny = 64;
    s.surface.init.kind = SurfaceInitKind::Paraboloid;
    s.surface.init.vertexZMm = 0;
    s.surface.init.focalLengthMm = 50;
    s.material.type = MaterialType::Reflective;
    s.material.reflectance = 1.0;
    s.receiver = {1000, -400, 400, -400, 400, 256, 256};
    s.render.samplesPerPatch = 2048;
    return s;
}

Surface wavySurface(const Scene& scene, double amplitudeMm, std::uint32_t seed) {
    Surface s = makeInitialSurface(scene.surface);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-amplitudeMm, amplitudeMm);
    for (double& h : s.heightsMm()) h += u(rng);
    return s;
}

}  // namespace caustic::bench
