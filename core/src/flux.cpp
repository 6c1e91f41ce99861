#include "caustic/flux.h"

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

}  // namespace caustic
