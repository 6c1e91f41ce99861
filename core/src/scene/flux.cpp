#include "caustic/scene/flux.h"

#include <algorithm>
#include <cmath>

namespace caustic {

namespace {
// Solid angle of the rectangle [0,a] x [0,b] seen from above its corner at height d, with
// signs so that inclusion-exclusion over the four corners works for any position.
double cornerSolidAngle(double a, double b, double d) {
    return std::atan2(a * b, d * std::sqrt(a * a + b * b + d * d));
}
}  // namespace

double rectangleSolidAngleSr(double x0, double x1, double y0, double y1, double px, double py,
                             double d) {
    const double ax0 = x0 - px, ax1 = x1 - px, by0 = y0 - py, by1 = y1 - py;
    return cornerSolidAngle(ax1, by1, d) - cornerSolidAngle(ax0, by1, d) -
           cornerSolidAngle(ax1, by0, d) + cornerSolidAngle(ax0, by0, d);
}

double flatApertureFluxW(const Scene& scene, double zMm) {
    const Aperture& a = scene.surface.aperture;
    if (scene.light.type == LightType::Point) {
        const Vec3d L = scene.light.positionMm;
        const double d = std::fabs(L.z - zMm);
        return scene.light.intensityWPerSr *
               rectangleSolidAngleSr(a.x0Mm, a.x1Mm, a.y0Mm, a.y1Mm, L.x, L.y, d);
    }
    return scene.light.irradianceWPerMm2 * std::fabs(scene.light.direction.z) * a.areaMm2();
}

double referenceFluxW(const Scene& scene, const SurfaceGrid& grid) {
    const double r = scene.material.type == MaterialType::Reflective
                         ? std::max(1.0, scene.material.reflectance)
                         : 1.0;
    if (scene.light.type != LightType::Point)
        return scene.light.irradianceWPerMm2 * scene.surface.aperture.areaMm2() * r;
    const double w = grid.x1Mm() - grid.x0Mm, h = grid.y1Mm() - grid.y0Mm;
    const double e = kReferenceHeightWidths * std::max(w, h);
    const double radius = std::sqrt(0.25 * w * w + 0.25 * h * h + e * e);
    const Vec3d c{0.5 * (grid.x0Mm + grid.x1Mm()), 0.5 * (grid.y0Mm + grid.y1Mm()), grid.zFrameMm};
    const double dist = length(scene.light.positionMm - c);
    double omega = 4.0 * kPi;
    if (dist > radius) {
        // The cap of a ball of radius R seen from distance D: 2 pi (1 - sqrt(1 - (R/D)^2)),
        // written without the cancellation for D >> R.
        const double s2 = (radius / dist) * (radius / dist);
        omega = std::min(omega, 2.0 * kPi * s2 / (1.0 + std::sqrt(1.0 - s2)));
    }
    return scene.light.intensityWPerSr * omega * r;
}

}  // namespace caustic
