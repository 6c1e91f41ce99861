#include "caustic/render/scene_check.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "caustic/base/error.h"
#include "caustic/render/cpu_renderer.h"

namespace caustic {

std::int64_t cpuRendererBytes(const Scene& scene, const SurfaceGrid& grid) {
    return CpuRenderer::bytesFor(grid.patchCount(), scene.receiver.pixelCount());
}

double minimumLightDistanceMm(const Scene& scene, const SurfaceGrid& grid, int samplesPerPatch) {
    if (scene.light.type != LightType::Point) return 0.0;
    return kLightDistanceInSpacings * std::sqrt(grid.hxMm * grid.hyMm / samplesPerPatch);
}

double lightToSurfaceDistanceMm(const Scene& scene, const Surface& surface) {
    const Vec3d L = scene.light.positionMm;
    const Aperture& a = surface.aperture();
    const auto& h = surface.heightsMm();
    const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
    auto gap = [](double v, double v0, double v1) {
        return v < v0 ? v0 - v : (v > v1 ? v - v1 : 0.0);
    };
    const double gx = gap(L.x, a.x0Mm, a.x1Mm), gy = gap(L.y, a.y0Mm, a.y1Mm);
    const double gz = gap(L.z, *lo, *hi);
    if (gx > 0 || gy > 0 || gz > 0) return std::sqrt(gx * gx + gy * gy + gz * gz);
    return std::fabs(L.z - surface.heightAt(L.x, L.y));
}

void checkSceneWithSurface(const Scene& scene, const Surface& surface) {
    const auto& h = surface.heightsMm();
    const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
    const Receiver& rc = scene.receiver;
    if (!rc.oriented) {
        const double zr = rc.zMm;
        if (zr >= *lo && zr <= *hi) {
            std::ostringstream os;
            os << "expected a receiver plane clear of the surface, whose heights span [" << *lo
               << ", " << *hi << "] mm; got z = " << zr;
            throw InputError(scene.path, "/receiver/z", os.str());
        }
    } else {
        // The box of the aperture and the control heights (which bound the surface) must lie
        // on one side of the plane: its eight corners' signed distances share a sign.
        const ReceiverAxes ax = rc.axes();
        const Aperture& ap = surface.aperture();
        double dMin = 1e300, dMax = -1e300;
        for (double x : {ap.x0Mm, ap.x1Mm})
            for (double y : {ap.y0Mm, ap.y1Mm})
                for (double z : {*lo, *hi}) {
                    const double d = dot(Vec3d{x, y, z} - ax.originMm, ax.normal);
                    dMin = std::min(dMin, d);
                    dMax = std::max(dMax, d);
                }
        if (!(dMin > 0 || dMax < 0)) {
            std::ostringstream os;
            os << "expected a receiver plane clear of the surface (the box of its aperture and "
                  "heights ["
               << *lo << ", " << *hi << "] mm lies " << dMin << " to " << dMax
               << " mm from the plane along its normal)";
            throw InputError(scene.path, "/receiver/origin", os.str());
        }
    }
    if (scene.material.type == MaterialType::Refractive && scene.material.slab) {
        // The control heights bound the surface: above the face, all of it is.
        const double b = scene.material.slabBottomZMm;
        if (!(b < *lo)) {
            std::ostringstream os;
            os << "expected a bottom face below the surface, whose heights span [" << *lo << ", "
               << *hi << "] mm; got bottom_z = " << b;
            throw InputError(scene.path, "/material/slab/bottom_z", os.str());
        }
    }
    if (scene.light.type == LightType::Point) {
        const double d = lightToSurfaceDistanceMm(scene, surface);
        const int n = scene.render.samplesPerPatch;
        // A glowing ball must stay clear of the surface by its radius as well.
        const double dMin = minimumLightDistanceMm(scene, surface.grid(), n) + scene.light.radiusMm;
        if (!(d >= dMin)) {
            std::ostringstream os;
            os.precision(3);
            os << "expected a light at least " << dMin << " mm from the surface (" << n
               << " samples per patch resolve the light's footprint down to that distance; more "
                  "samples per patch or a finer control grid bring it closer), got "
               << d << " mm";
            throw InputError(scene.path, "/light/position", os.str());
        }
    }

    const std::int64_t need = cpuRendererBytes(scene, surface.grid());
    const std::int64_t have = std::int64_t(::sysconf(_SC_PHYS_PAGES)) * ::sysconf(_SC_PAGE_SIZE);
    if (have > 0 && need > have / 2) {
        std::ostringstream os;
        os.precision(3);
        os << "expected a receiver that fits in memory: " << scene.receiver.width << " x "
           << scene.receiver.height << " pixels need " << double(need) / (1 << 30)
           << " GiB, half of this machine's " << double(have) / (1 << 30) << " GiB is the limit";
        throw InputError(scene.path, "/receiver/resolution", os.str());
    }

    RenderSettings quick = RenderSettings::fromScene(scene.render);
    quick.sampler = makeSamplerParams(Sampler::Hammersley, 16, 0);
    quick.samplesPerPatch = 16;
    CpuRenderer r(scene, surface.grid(), quick);
    std::vector<double> flux(scene.receiver.pixelCount());
    r.renderFlux(surface.heightsMm().data(), flux.data());
    double total = 0;
    for (double f : flux) total += f;
    if (!(total > 0)) {
        throw InputError(scene.path, "/receiver",
                         "expected a receiver that light reaches: no light from the surface lands "
                         "on it (check its z, x and y against the light and the material)");
    }
}

}  // namespace caustic
