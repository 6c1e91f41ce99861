#include "caustic/part_mesh.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "caustic/base/error.h"

namespace caustic {

namespace {

using Tri = std::array<std::int32_t, 3>;

// Parameters of a vertex on the curved part of the surface: (x, y) on the aperture and the
// depth lambda in [0, 1] into the shell (0: the face, 1: the offset back).
struct Param {
    double xMm, yMm, lambda;
};

// The exact point of the part for parameters p: the face point moved lambda * t along the
// normal, towards the material.
Vec3d exactPoint(const Surface& s, const PartSpec& part, const Param& p) {
    const HeightDerivatives d = s.evaluate(p.xMm, p.yMm);
    const Vec3d face{p.xMm, p.yMm, d.z};
    if (p.lambda == 0) return face;
    const Vec3d up = normalize(Vec3d{-d.zx, -d.zy, 1.0});
    return face + (part.side * p.lambda * part.thicknessMm) * up;
}

// What a triangle approximates: planar faces are exact; the others are measured.
enum Chart : char { kPlanar = 0, kFace = 1, kBack = 2, kWall = 3 };

struct Builder {
    std::vector<Vec3d> vertices;
    std::vector<Param> params;  // per vertex (meaningful for curved triangles)
    std::vector<Tri> triangles;
    std::vector<char> chart;  // per triangle

    std::int32_t add(Vec3d p, Param q) {
        vertices.push_back(p);
        params.push_back(q);
        return static_cast<std::int32_t>(vertices.size() - 1);
    }
    void tri(std::int32_t a, std::int32_t b, std::int32_t c, Chart k) {
        triangles.push_back({a, b, c});
        chart.push_back(k);
    }
};

// Largest measured deviation per chart.
struct Deviation {
    double face = 0, back = 0, wall = 0;
    double max() const { return std::max({face, back, wall}); }
};

// The boundary nodes (i, j) of an NX x NY grid, counter-clockwise seen from +z.
std::vector<std::pair<int, int>> ring(int nx, int ny) {
    std::vector<std::pair<int, int>> r;
    for (int i = 0; i < nx - 1; ++i) r.push_back({i, 0});
    for (int j = 0; j < ny - 1; ++j) r.push_back({nx - 1, j});
    for (int i = nx - 1; i > 0; --i) r.push_back({i, ny - 1});
    for (int j = ny - 1; j > 0; --j) r.push_back({0, j});
    return r;
}

Deviation measureDeviation(const Surface& s, const PartSpec& part, const Builder& b) {
    static const double kBary[7][3] = {{0.5, 0.5, 0},
                                       {0, 0.5, 0.5},
                                       {0.5, 0, 0.5},
                                       {1.0 / 3, 1.0 / 3, 1.0 / 3},
                                       {2.0 / 3, 1.0 / 6, 1.0 / 6},
                                       {1.0 / 6, 2.0 / 3, 1.0 / 6},
                                       {1.0 / 6, 1.0 / 6, 2.0 / 3}};
    const long long n = static_cast<long long>(b.triangles.size());
    double face = 0, back = 0, wall = 0;
#pragma omp parallel for schedule(static) reduction(max : face, back, wall)
    for (long long t = 0; t < n; ++t) {
        if (b.chart[t] == kPlanar) continue;
        const Tri& tr = b.triangles[t];
        double worst = 0;
        for (const auto& w : kBary) {
            Param q{0, 0, 0};
            Vec3d m{0, 0, 0};
            for (int k = 0; k < 3; ++k) {
                const Param& p = b.params[tr[k]];
                q.xMm += w[k] * p.xMm;
                q.yMm += w[k] * p.yMm;
                q.lambda += w[k] * p.lambda;
                m = m + w[k] * b.vertices[tr[k]];
            }
            worst = std::max(worst, length(m - exactPoint(s, part, q)));
        }
        if (b.chart[t] == kFace) face = std::max(face, worst);
        if (b.chart[t] == kBack) back = std::max(back, worst);
        if (b.chart[t] == kWall) wall = std::max(wall, worst);
    }
    return {face, back, wall};
}

// wallRows: rows of triangles across a shell's wall (its rulings follow the normals, which
// turn along the boundary; the twist of each quad shrinks with the row height).
Builder build(const Surface& s, const PartSpec& part, const TessellationGrid& g, int wallRows) {
    const int nx = static_cast<int>(g.xsMm.size()), ny = static_cast<int>(g.ysMm.size());
    const bool shell = part.back == BackKind::Shell;
    Builder b;
    b.vertices.reserve(std::size_t(nx) * ny * (shell ? 2 : 1) + 2 * (nx + ny));
    // The face.
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const double x = g.xsMm[i], y = g.ysMm[j];
            b.add({x, y, s.heightAt(x, y)}, {x, y, 0});
        }
    auto top = [nx](int i, int j) { return static_cast<std::int32_t>(j * nx + i); };
    // Triangles are built for the material below the face (outward = up on the face) and
    // reversed at the end when it lies above.
    for (int j = 0; j + 1 < ny; ++j)
        for (int i = 0; i + 1 < nx; ++i) {
            b.tri(top(i, j), top(i + 1, j), top(i + 1, j + 1), kFace);
            b.tri(top(i, j), top(i + 1, j + 1), top(i, j + 1), kFace);
        }
    const auto r = ring(nx, ny);
    std::vector<std::int32_t> back(r.size());
    if (shell) {
        const std::int32_t base = static_cast<std::int32_t>(b.vertices.size());
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const Param q{g.xsMm[i], g.ysMm[j], 1};
                b.add(exactPoint(s, part, q), q);
            }
        auto bk = [&](int i, int j) { return base + top(i, j); };
        for (int j = 0; j + 1 < ny; ++j)
            for (int i = 0; i + 1 < nx; ++i) {
                b.tri(bk(i, j), bk(i + 1, j + 1), bk(i + 1, j), kBack);
                b.tri(bk(i, j), bk(i, j + 1), bk(i + 1, j + 1), kBack);
            }
        for (std::size_t k = 0; k < r.size(); ++k) back[k] = bk(r[k].first, r[k].second);
    } else {
        // A flat back: the boundary ring at the back plane, fanned from its centre (no
        // three consecutive fan vertices are collinear, so no triangle is degenerate).
        for (std::size_t k = 0; k < r.size(); ++k) {
            const double x = g.xsMm[r[k].first], y = g.ysMm[r[k].second];
            back[k] = b.add({x, y, part.backZMm}, {x, y, 0});
        }
        const Aperture& ap = s.aperture();
        const double cx = 0.5 * (ap.x0Mm + ap.x1Mm), cy = 0.5 * (ap.y0Mm + ap.y1Mm);
        const std::int32_t c = b.add({cx, cy, part.backZMm}, {cx, cy, 0});
        for (std::size_t k = 0; k < r.size(); ++k)
            b.tri(c, back[(k + 1) % r.size()], back[k], kPlanar);
    }
    // Side walls between the face's boundary and the back's. Flat walls are planar (the
    // face's boundary curves lie in the planes x = x0, x1 and y = y0, y1): one row of two
    // triangles per segment. A shell's walls are ruled along the normals: wallRows rows,
    // their inner vertices on the rulings.
    const int rows = shell ? wallRows : 1;
    std::vector<std::vector<std::int32_t>> column(r.size());
    for (std::size_t k = 0; k < r.size(); ++k) {
        const double x = g.xsMm[r[k].first], y = g.ysMm[r[k].second];
        column[k].push_back(top(r[k].first, r[k].second));
        for (int q = 1; q < rows; ++q) {
            const Param p{x, y, double(q) / rows};
            column[k].push_back(b.add(exactPoint(s, part, p), p));
        }
        column[k].push_back(back[k]);
    }
    for (std::size_t k = 0; k < r.size(); ++k) {
        const auto& a = column[k];
        const auto& c = column[(k + 1) % r.size()];
        for (int q = 0; q < rows; ++q) {
            b.tri(a[q], a[q + 1], c[q + 1], shell ? kWall : kPlanar);
            b.tri(a[q], c[q + 1], c[q], shell ? kWall : kPlanar);
        }
    }
    if (part.side > 0)
        for (Tri& t : b.triangles) std::swap(t[1], t[2]);
    return b;
}

}  // namespace

double meshVolumeMm3(const std::vector<Vec3d>& v, const std::vector<Tri>& triangles) {
    double sum = 0;
    for (const Tri& t : triangles) sum += dot(v[t[0]], cross(v[t[1]], v[t[2]]));
    return sum / 6;
}

long long partMeshTriangles(const TessellationGrid& g, BackKind back, int wallRows) {
    const long long ringLen = 2 * (g.columns + g.rows);
    const long long face = 2 * g.cells();
    return face + 2 * wallRows * ringLen + (back == BackKind::Shell ? face : ringLen);
}

PartMesh buildPartMesh(const Surface& s, const PartSpec& part, double tolMm,
                       long long maxTriangles) {
    CAUSTIC_CHECK(tolMm > 0);
    double scale = 1;
    int wallRows = 1;
    for (int round = 0;; ++round) {
        // Vertices are indexed by int32: a further cap independent of maxTriangles.
        const long long cap = std::min<long long>(maxTriangles, (1ll << 31) - 1);
        const TessellationGrid g = chooseTessellation(s, tolMm, 1, scale, cap / 2);
        const long long n = partMeshTriangles(g, part.back, wallRows);
        if (n > cap || g.xsMm.empty()) {
            std::ostringstream os;
            os << "expected a chord tolerance the mesh meets with at most " << cap << " triangles; "
               << tolMm << " mm needs " << n << " (a coarser tolerance or a smoother surface)";
            throw InputError("", "chord_tolerance", os.str());
        }
        Builder b = build(s, part, g, wallRows);
        const Deviation dev = measureDeviation(s, part, b);
        // The face meets the tolerance by construction (its bound); a shell's back and walls
        // are measured: the back refines the grid, the walls their rows.
        if (dev.max() <= tolMm || part.back == BackKind::Flat || round >= 8) {
            PartMesh m;
            m.grid = g;
            m.maxDeviationMm = dev.max();
            m.faceBoundMm = g.boundMm;
            m.refinements = round;
            m.wallRows = wallRows;
            m.volumeMm3 = meshVolumeMm3(b.vertices, b.triangles);
            double minArea = INFINITY;
            for (const Tri& t : b.triangles)
                minArea =
                    std::min(minArea, 0.5 * length(cross(b.vertices[t[1]] - b.vertices[t[0]],
                                                         b.vertices[t[2]] - b.vertices[t[0]])));
            m.minTriangleAreaMm2 = minArea;
            m.verticesMm = std::move(b.vertices);
            m.triangles = std::move(b.triangles);
            return m;
        }
        if (dev.back > tolMm) scale *= std::max(1.2, 1.05 * std::sqrt(dev.back / tolMm));
        if (dev.wall > tolMm)
            wallRows = std::max(wallRows + 1,
                                static_cast<int>(std::ceil(1.1 * wallRows * dev.wall / tolMm)));
    }
}

}  // namespace caustic
