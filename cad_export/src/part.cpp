#include "caustic/part.h"

#include <cmath>
#include <sstream>

#include "caustic/base/error.h"

namespace caustic {

namespace {

// Where the light comes from: +1 above the face, -1 below.
int lightSide(const Scene& scene, double zMidMm) {
    if (scene.light.type == LightType::Point) return scene.light.positionMm.z > zMidMm ? 1 : -1;
    // A directional light travelling downwards comes from above.
    return scene.light.direction.z <= 0 ? 1 : -1;
}

std::string mm(double v) {
    std::ostringstream os;
    os.precision(6);
    os << v << " mm";
    return os.str();
}

}  // namespace

const char* PartSpec::kind() const {
    if (material == MaterialType::Refractive)
        return back == BackKind::Flat ? "lens blank" : "lens shell";
    return back == BackKind::Flat ? "mirror block" : "mirror shell";
}

int materialSide(const Scene& scene, const SurfaceAnalysis& a) {
    const double zMid = 0.5 * (a.zMin.value + a.zMax.value);
    const int light = lightSide(scene, zMid);
    if (scene.material.type == MaterialType::Reflective) return -light;  // behind the mirror
    // An oriented receiver: the side its centre lies on.
    const int receiver = scene.receiver.centreMm().z < zMid ? -1 : 1;
    // `ior` is the receiver's side; the part is the denser medium.
    return scene.material.ior >= scene.material.iorOutside ? receiver : -receiver;
}

PartSpec resolvePart(const Scene& scene, const SurfaceAnalysis& a, const ExportOptions& o) {
    PartSpec p;
    p.material = scene.material.type;
    p.solidInBrep = o.solid;
    const bool piecewise = a.kind != SurfaceKind::BSpline;
    if (piecewise && o.back == BackKind::Shell)
        throw InputError(o.backFile, o.backKey,
                         std::string("expected the back \"flat\" for a ") +
                             surfaceKindName(a.kind) +
                             " surface (a shell, the offset of a faceted face, is not built), "
                             "got \"shell\"");
    p.back = o.back                                                  ? *o.back
             : (piecewise || p.material == MaterialType::Refractive) ? BackKind::Flat
                                                                     : BackKind::Shell;
    p.side = materialSide(scene, a);
    const double rangeMm = a.zMax.value - a.zMin.value;
    // Default: the thinnest part that keeps the minimum thickness (2 mm when that is 0).
    const double wallMm = o.minThicknessMm > 0 ? o.minThicknessMm : 2.0;
    auto fail = [&](const std::string& expected) {
        throw InputError(o.thicknessFile, o.thicknessKey, expected);
    };
    if (p.back == BackKind::Flat) {
        p.thicknessMm = o.thicknessMm ? *o.thicknessMm : rangeMm + wallMm;
        // The back plane lies thicknessMm behind the face's farthest point.
        p.backZMm = p.side < 0 ? a.zMax.value - p.thicknessMm : a.zMin.value + p.thicknessMm;
        p.minThicknessMm = p.thicknessMm - rangeMm;
        p.maxThicknessMm = p.thicknessMm;
        // The sampled range is exact to sampleBoundMm; a back inside it would cut the face.
        if (!(p.minThicknessMm > a.sampleBoundMm))
            fail("expected a thickness greater than the face's height range of " + mm(rangeMm) +
                 " (a flat back " + mm(p.thicknessMm) +
                 " behind its farthest point cuts through "
                 "the surface), got " +
                 mm(p.thicknessMm));
    } else {
        p.thicknessMm = o.thicknessMm ? *o.thicknessMm : wallMm;
        p.minThicknessMm = p.maxThicknessMm = p.thicknessMm;
        const SurfaceExtreme& k = p.side < 0 ? a.maxCurvatureDown : a.maxCurvatureUp;
        if (k.value * p.thicknessMm >= 1) {
            std::ostringstream os;
            os << "expected a shell thickness below the smallest radius of curvature on the "
                  "material side, "
               << mm(1 / k.value) << " at (" << k.xMm << ", " << k.yMm
               << ") mm (a thicker shell's back folds through itself), got " << mm(p.thicknessMm);
            fail(os.str());
        }
    }
    return p;
}

double partVolumeMm3(const Surface& s, const SurfaceAnalysis& a, const PartSpec& p) {
    if (p.back == BackKind::Flat) {
        const double backIntegral = p.backZMm * s.aperture().areaMm2();
        return p.side < 0 ? a.heightIntegralMm3 - backIntegral : backIntegral - a.heightIntegralMm3;
    }
    return shellVolumeMm3(s, p.thicknessMm, p.side);
}

}  // namespace caustic
