// The manufacturability math of a mesh or a facet grid (surface_analysis.h): every piece is
// planar, so heights, slopes, integrals and areas are sums over the pieces, exact.
#include <algorithm>
#include <cmath>

#include "caustic/base/error.h"
#include "caustic/surface_analysis.h"

namespace caustic {

namespace {

constexpr double kDeg = 180.0 / kPi;

// A plane z = z0 + gx (x - x0) + gy (y - y0).
struct Plane {
    double x0, y0, z0, gx, gy;
    double at(double x, double y) const { return z0 + gx * (x - x0) + gy * (y - y0); }
    Vec3d normal() const { return normalize(Vec3d{-gx, -gy, 1.0}); }
};

void keepMax(SurfaceExtreme& e, double v, double x, double y) {
    if (v > e.value) e = {v, x, y};
}

void keepHeight(SurfaceAnalysis& a, double z, double x, double y) {
    if (z < a.zMin.value) a.zMin = {z, x, y};
    if (z > a.zMax.value) a.zMax = {z, x, y};
}

// The slope, area and height integral of a planar piece of xy area `areaMm2` whose mean
// height is `meanZ`, centred at (cx, cy).
void addPiece(SurfaceAnalysis& a, const Plane& p, double areaMm2, double meanZ, double cx,
              double cy) {
    const double g = std::hypot(p.gx, p.gy);
    keepMax(a.maxSlopeDeg, std::atan(g) * kDeg, cx, cy);
    a.areaMm2 += areaMm2 * std::sqrt(1 + g * g);
    a.heightIntegralMm3 += areaMm2 * meanZ;
}

// The crease between triangles t1 and t2 sharing an edge with midpoint (mx, my); (ox, oy, oz)
// is t2's vertex off the edge.
void addCrease(CreaseAnalysis& c, const Plane& t1, const Plane& t2, double ox, double oy, double oz,
               double mx, double my) {
    const Vec3d n1 = t1.normal(), n2 = t2.normal();
    const double angle = std::atan2(length(cross(n1, n2)), dot(n1, n2));
    ++c.edges;
    keepMax(c.maxDeg, angle * kDeg, mx, my);
    if (!(angle > 1e-9)) return;
    // t2 rising above t1's plane: the surface bends up across the edge.
    if (oz > t1.at(ox, oy)) {
        ++c.valleysUp;
        keepMax(c.maxValleyUpDeg, angle * kDeg, mx, my);
    } else {
        ++c.valleysDown;
        keepMax(c.maxValleyDownDeg, angle * kDeg, mx, my);
    }
}

SurfaceAnalysis analyseMesh(const Surface& s) {
    const SurfaceGrid& g = s.grid();
    const int nx = s.nx(), ny = s.ny();
    const double hx = g.hxMm, hy = g.hyMm;
    auto X = [&](int i) { return g.controlXMm(i); };
    auto Y = [&](int j) { return g.controlYMm(j); };
    auto h = [&](int i, int j) { return s.heightMm(i, j); };
    // The lower triangle {00, 10, 01} and the upper {11, 01, 10} of quad (i, j).
    auto lower = [&](int i, int j) {
        return Plane{X(i), Y(j), h(i, j), (h(i + 1, j) - h(i, j)) / hx,
                     (h(i, j + 1) - h(i, j)) / hy};
    };
    auto upper = [&](int i, int j) {
        return Plane{X(i + 1), Y(j + 1), h(i + 1, j + 1), (h(i + 1, j + 1) - h(i, j + 1)) / hx,
                     (h(i + 1, j + 1) - h(i + 1, j)) / hy};
    };
    SurfaceAnalysis a;
    a.kind = s.kind();
    a.zMin.value = INFINITY;
    a.zMax.value = -INFINITY;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) keepHeight(a, h(i, j), X(i), Y(j));
    CreaseAnalysis c;
    const double half = 0.5 * hx * hy;
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            const Plane lo = lower(i, j), up = upper(i, j);
            addPiece(a, lo, half, (h(i, j) + h(i + 1, j) + h(i, j + 1)) / 3, X(i) + hx / 3,
                     Y(j) + hy / 3);
            addPiece(a, up, half, (h(i + 1, j + 1) + h(i, j + 1) + h(i + 1, j)) / 3,
                     X(i) + 2 * hx / 3, Y(j) + 2 * hy / 3);
            // The diagonal (i+1, j)-(i, j+1); the upper triangle's far vertex is (i+1, j+1).
            addCrease(c, lo, up, X(i + 1), Y(j + 1), h(i + 1, j + 1), X(i) + hx / 2, Y(j) + hy / 2);
            // The bottom edge (i, j)-(i+1, j), against the upper triangle of the quad below;
            // this lower triangle's far vertex is (i, j+1).
            if (j > 0)
                addCrease(c, upper(i, j - 1), lo, X(i), Y(j + 1), h(i, j + 1), X(i) + hx / 2, Y(j));
            // The left edge (i, j)-(i, j+1), against the upper triangle of the quad to the
            // left; the far vertex is (i+1, j).
            if (i > 0)
                addCrease(c, upper(i - 1, j), lo, X(i + 1), Y(j), h(i + 1, j), X(i), Y(j) + hy / 2);
        }
    a.creases = c;
    a.samples = static_cast<std::int64_t>(nx) * ny;
    return a;
}

SurfaceAnalysis analyseFacets(const Surface& s) {
    const SurfaceGrid& g = s.grid();
    const int nx = s.nx(), ny = s.ny();
    const std::size_t n = std::size_t(nx) * ny;
    const std::vector<double>& p = s.heightsMm();
    const double hx = g.hxMm, hy = g.hyMm;
    // Corner (a, b) in {0, 1}^2 of facet (i, j): h + rx (a - 1/2) + ry (b - 1/2).
    auto corner = [&](int i, int j, int a, int b) {
        const std::size_t f = std::size_t(j) * nx + i;
        return p[f] + p[n + f] * (a - 0.5) + p[2 * n + f] * (b - 0.5);
    };
    auto X = [&](int i) { return g.x0Mm + i * hx; };
    auto Y = [&](int j) { return g.y0Mm + j * hy; };
    SurfaceAnalysis a;
    a.kind = s.kind();
    a.zMin.value = INFINITY;
    a.zMax.value = -INFINITY;
    StepAnalysis st;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const std::size_t f = std::size_t(j) * nx + i;
            for (int b = 0; b < 2; ++b)
                for (int c = 0; c < 2; ++c) keepHeight(a, corner(i, j, c, b), X(i + c), Y(j + b));
            const Plane pl{X(i) + hx / 2, Y(j) + hy / 2, p[f], p[n + f] / hx, p[2 * n + f] / hy};
            addPiece(a, pl, hx * hy, p[f], pl.x0, pl.y0);
            // The shared edges on the facet's left (x = X(i)) and bottom (y = Y(j)).
            if (i > 0) {
                ++st.sharedEdges;
                for (int b = 0; b < 2; ++b)
                    keepMax(st.maxStepMm, std::fabs(corner(i - 1, j, 1, b) - corner(i, j, 0, b)),
                            X(i), Y(j + b));
            }
            if (j > 0) {
                ++st.sharedEdges;
                for (int c = 0; c < 2; ++c)
                    keepMax(st.maxStepMm, std::fabs(corner(i, j - 1, c, 1) - corner(i, j, c, 0)),
                            X(i + c), Y(j));
            }
        }
    a.steps = st;
    a.samples = static_cast<std::int64_t>(n);
    return a;
}

}  // namespace

SurfaceAnalysis analysePiecewise(const Surface& s) {
    CAUSTIC_CHECK(s.kind() == SurfaceKind::Mesh || s.kind() == SurfaceKind::Facets);
    return s.kind() == SurfaceKind::Mesh ? analyseMesh(s) : analyseFacets(s);
}

}  // namespace caustic
