#include "plain_peer.h"

#include <cmath>
#include <cstdint>
#include <thread>

namespace caustic::bench {

namespace {
double vdc(std::uint32_t i) {
    std::uint32_t r = 0;
    for (int b = 0; b < 32; ++b) r |= ((i >> b) & 1u) << (31 - b);
    return r / 4294967296.0;
}
void basis(double t, double b[4], double d[4]) {
    b[0] = (1 - t) * (1 - t) * (1 - t) / 6;
    b[1] = (3 * t * t * t - 6 * t * t + 4) / 6;
    b[2] = (-3 * t * t * t + 3 * t * t + 3 * t + 1) / 6;
    b[3] = t * t * t / 6;
    d[0] = -(1 - t) * (1 - t) / 2;
    d[1] = (3 * t * t - 4 * t) / 2;
    d[2] = (-3 * t * t + 2 * t + 1) / 2;
    d[3] = t * t / 2;
}
}  // namespace

void plainRender(const Scene& scene, const SurfaceGrid& g, const double* c, int n, int threads,
                 std::vector<double>* fluxW) {
    const Receiver& rc = scene.receiver;
    const int W = rc.width, H = rc.height;
    std::vector<std::vector<double>> img(threads, std::vector<double>(std::size_t(W) * H, 0.0));
    const int patches = g.patchCount();
    auto work = [&](int t) {
        std::vector<double>& out = img[t];
        for (int p = t; p < patches; p += threads) {
            const int pi = p % g.spansX(), pj = p / g.spansX();
            for (int i = 0; i < n; ++i) {
                const double u = (i + 0.5) / n, v = vdc(static_cast<std::uint32_t>(i));
                double bu[4], du[4], bv[4], dv[4];
                basis(u, bu, du);
                basis(v, bv, dv);
                double z = 0, zu = 0, zv = 0;
                for (int b = 0; b < 4; ++b)
                    for (int a = 0; a < 4; ++a) {
                        const double h = c[(pj + b) * g.nx + pi + a];
                        z += bu[a] * bv[b] * h;
                        zu += du[a] * bv[b] * h;
                        zv += bu[a] * dv[b] * h;
                    }
                const double x = g.x0Mm + (pi + u) * g.hxMm, y = g.y0Mm + (pj + v) * g.hyMm;
                double nx = -g.hyMm * zu, ny = -g.hxMm * zv, nz = g.hxMm * g.hyMm;
                const double nl = std::sqrt(nx * nx + ny * ny + nz * nz);
                const auto& L = scene.light.positionMm;
                double dx = x - L.x, dy = y - L.y, dz = z - L.z;
                const double r2 = dx * dx + dy * dy + dz * dz, r = std::sqrt(r2);
                dx /= r;
                dy /= r;
                dz /= r;
                double flux =
                    scene.light.intensityWPerSr * std::fabs(nx * dx + ny * dy + nz * dz) / r2 / n;
                nx /= nl;
                ny /= nl;
                nz /= nl;
                double ox, oy, oz;
                if (scene.material.type == MaterialType::Reflective) {
                    const double dn = dx * nx + dy * ny + dz * nz;
                    ox = dx - 2 * dn * nx;
                    oy = dy - 2 * dn * ny;
                    oz = dz - 2 * dn * nz;
                    flux *= scene.material.reflectance;
                } else {
                    double cosi = -(nx * dx + ny * dy + nz * dz);
                    if (cosi < 0) {
                        nx = -nx;
                        ny = -ny;
                        nz = -nz;
                        cosi = -cosi;
                    }
                    const double eta = scene.material.iorOutside / scene.material.ior;
                    const double k = 1 - eta * eta * (1 - cosi * cosi);
                    if (k < 0) continue;
                    const double s = eta * cosi - std::sqrt(k);
                    ox = eta * dx + s * nx;
                    oy = eta * dy + s * ny;
                    oz = eta * dz + s * nz;
                }
                const double t = (rc.zMm - z) / oz;
                if (!(t > 0)) continue;
                const double px = x + t * ox, py = y + t * oy;
                const double fx = (px - rc.x0Mm) / rc.pixelWidthMm(),
                             fy = (rc.y1Mm - py) / rc.pixelHeightMm();
                if (!(fx >= 0 && fx < W && fy >= 0 && fy < H)) continue;
                out[std::size_t(fy) * W + std::size_t(fx)] += flux;
            }
        }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
    for (auto& th : pool) th.join();
    fluxW->assign(std::size_t(W) * H, 0.0);
    for (int t = 0; t < threads; ++t)
        for (std::size_t i = 0; i < fluxW->size(); ++i) (*fluxW)[i] += img[t][i];
}

}  // namespace caustic::bench
