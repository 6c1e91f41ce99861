#include "caustic/faceted_part.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>
#include <utility>

#include "caustic/base/error.h"

namespace caustic {

namespace {

using Tri = std::array<std::int32_t, 3>;

// A point of the planar map (the part seen from above) where top faces meet. lineX, lineY:
// the grid line x = X_i, y = Y_j it lies on, or -1.
struct Node {
    double x, y;
    int lineX, lineY;
};

// A top face: its outline (node ids, counter-clockwise seen from above) and its plane, in the
// frame where the material lies below the face (z' = sign z).
struct Region {
    std::vector<int> outline;
    double z0 = 0, gx = 0, gy = 0, xr = 0, yr = 0;  // z' = z0 + gx (x - xr) + gy (y - yr)
    // The design's own corner heights, used as they are (not re-evaluated from the plane).
    int cornerNode[4] = {-1, -1, -1, -1};
    double cornerZ[4] = {0, 0, 0, 0};
    double at(int id, const Node& n) const {
        for (int k = 0; k < 4; ++k)
            if (cornerNode[k] == id) return cornerZ[k];
        return z0 + gx * (n.x - xr) + gy * (n.y - yr);
    }
};

struct Map {
    std::vector<Node> nodes;
    std::vector<Region> regions;
    int linesX = 0, linesY = 0;  // grid lines per axis
    int add(double x, double y, int lx, int ly) {
        nodes.push_back({x, y, lx, ly});
        return static_cast<int>(nodes.size() - 1);
    }
    int grid(int i, int j) const { return j * linesX + i; }
    bool onBorder(const Node& n) const {
        return n.lineX == 0 || n.lineX == linesX - 1 || n.lineY == 0 || n.lineY == linesY - 1;
    }
};

std::uint64_t edgeKey(int a, int b) {
    const auto lo = static_cast<std::uint64_t>(std::min(a, b));
    const auto hi = static_cast<std::uint64_t>(std::max(a, b));
    return lo << 32 | hi;
}

// The grid, its patches' outlines and planes: a mesh's two triangles per quad (lower
// {00, 10, 01}, upper {11, 01, 10}, mesh_patch.h) or one rectangle per facet.
Map makeMap(const Surface& s, double sign) {
    const SurfaceGrid& g = s.grid();
    const Aperture& ap = s.aperture();
    const int px = g.spansX(), py = g.spansY();
    Map m;
    m.linesX = px + 1;
    m.linesY = py + 1;
    // The last line exactly on the aperture's far edge.
    auto X = [&](int i) { return i == px ? ap.x1Mm : ap.x0Mm + i * g.hxMm; };
    auto Y = [&](int j) { return j == py ? ap.y1Mm : ap.y0Mm + j * g.hyMm; };
    for (int j = 0; j <= py; ++j)
        for (int i = 0; i <= px; ++i) m.add(X(i), Y(j), i, j);
    const std::vector<double>& p = s.heightsMm();
    if (s.kind() == SurfaceKind::Mesh) {
        auto h = [&](int i, int j) { return sign * s.heightMm(i, j); };
        for (int j = 0; j < py; ++j)
            for (int i = 0; i < px; ++i) {
                Region lo, up;
                lo.outline = {m.grid(i, j), m.grid(i + 1, j), m.grid(i, j + 1)};
                lo.xr = X(i);
                lo.yr = Y(j);
                lo.z0 = h(i, j);
                lo.gx = (h(i + 1, j) - h(i, j)) / g.hxMm;
                lo.gy = (h(i, j + 1) - h(i, j)) / g.hyMm;
                up.outline = {m.grid(i + 1, j + 1), m.grid(i, j + 1), m.grid(i + 1, j)};
                up.xr = X(i + 1);
                up.yr = Y(j + 1);
                up.z0 = h(i + 1, j + 1);
                up.gx = (h(i + 1, j + 1) - h(i, j + 1)) / g.hxMm;
                up.gy = (h(i + 1, j + 1) - h(i + 1, j)) / g.hyMm;
                for (Region* r : {&lo, &up})
                    for (int k = 0; k < 3; ++k) {
                        const Node& n = m.nodes[r->outline[k]];
                        r->cornerNode[k] = r->outline[k];
                        r->cornerZ[k] = h(n.lineX, n.lineY);
                    }
                m.regions.push_back(std::move(lo));
                m.regions.push_back(std::move(up));
            }
    } else {
        const std::size_t n = std::size_t(s.nx()) * s.ny();
        for (int j = 0; j < py; ++j)
            for (int i = 0; i < px; ++i) {
                const std::size_t f = std::size_t(j) * s.nx() + i;
                const double h = sign * p[f], rx = sign * p[n + f], ry = sign * p[2 * n + f];
                Region r;
                r.outline = {m.grid(i, j), m.grid(i + 1, j), m.grid(i + 1, j + 1),
                             m.grid(i, j + 1)};
                r.xr = ap.x0Mm + (i + 0.5) * g.hxMm;
                r.yr = ap.y0Mm + (j + 0.5) * g.hyMm;
                r.z0 = h;
                r.gx = rx / g.hxMm;
                r.gy = ry / g.hyMm;
                // z = h + rx (u - 1/2) + ry (v - 1/2) at (u, v) = 00, 10, 11, 01.
                const double z[4] = {h - 0.5 * rx - 0.5 * ry, h + 0.5 * rx - 0.5 * ry,
                                     h + 0.5 * rx + 0.5 * ry, h - 0.5 * rx + 0.5 * ry};
                for (int k = 0; k < 4; ++k) {
                    r.cornerNode[k] = r.outline[k];
                    r.cornerZ[k] = z[k];
                }
                m.regions.push_back(std::move(r));
            }
    }
    return m;
}

// Saddle corners of a facet grid (see the header): the lower of the two high facets gives the
// triangle (p, p + delta eL, p + delta eD) at the corner p to the higher low facet D, eD
// along their shared edge. Returns the volume removed (frame heights: material below).
double relieveSaddles(Map& m, const Surface& s, double eps, double delta, long long* count) {
    const int nx = s.nx(), ny = s.ny();
    auto facet = [nx](int i, int j) { return j * nx + i; };
    // Sector k (counter-clockwise from north-east) and ray k between sectors k and k + 1.
    static const int rayX[4] = {0, -1, 0, 1}, rayY[4] = {1, 0, -1, 0};
    double removed = 0;
    for (int j = 1; j < ny; ++j)
        for (int i = 1; i < nx; ++i) {
            const int p = m.grid(i, j);
            const Node at = m.nodes[p];
            const int sector[4] = {facet(i, j), facet(i - 1, j), facet(i - 1, j - 1),
                                   facet(i, j - 1)};
            double q[4];
            for (int k = 0; k < 4; ++k) q[k] = m.regions[sector[k]].at(p, at);
            int high;  // the high pair is {high, high + 2}
            if (std::min(q[0], q[2]) > std::max(q[1], q[3]) + eps)
                high = 0;
            else if (std::min(q[1], q[3]) > std::max(q[0], q[2]) + eps)
                high = 1;
            else
                continue;
            const int v = q[high] <= q[high + 2] ? high : high + 2;
            const int next = (v + 1) % 4, prev = (v + 3) % 4;
            const int d = q[next] >= q[prev] ? next : prev;
            const int rD = d == next ? v : prev;  // the ray V and D share
            const int rL = d == next ? prev : v;  // V's other ray
            auto point = [&](int r) {
                return m.add(at.x + delta * rayX[r], at.y + delta * rayY[r], rayX[r] == 0 ? i : -1,
                             rayY[r] == 0 ? j : -1);
            };
            const int qD = point(rD), qL = point(rL);
            // Whether node n lies from p along ray r (rather than along the other ray).
            auto along = [&](int n, int r) {
                const double dx = m.nodes[n].x - at.x, dy = m.nodes[n].y - at.y;
                return dx * rayX[r] + dy * rayY[r] > 0;
            };
            auto replace = [](std::vector<int>& o, int node, std::vector<int> with) {
                const auto it = std::find(o.begin(), o.end(), node);
                CAUSTIC_CHECK(it != o.end());
                const auto k = it - o.begin();
                o.erase(it);
                o.insert(o.begin() + k, with.begin(), with.end());
            };
            auto before = [](const std::vector<int>& o, int node) {
                const auto k = std::find(o.begin(), o.end(), node) - o.begin();
                return o[(static_cast<std::size_t>(k) + o.size() - 1) % o.size()];
            };
            Region& rv = m.regions[sector[v]];
            Region& rd = m.regions[sector[d]];
            if (along(before(rv.outline, p), rD))
                replace(rv.outline, p, {qD, qL});
            else
                replace(rv.outline, p, {qL, qD});
            if (along(before(rd.outline, p), rD))
                replace(rd.outline, p, {qD, qL, p});
            else
                replace(rd.outline, p, {p, qL, qD});
            // The relief: the triangle's area times the mean of the (linear) height difference
            // at its corners.
            double diff = q[v] - q[d];
            for (int n : {qD, qL}) diff += rv.at(n, m.nodes[n]) - rd.at(n, m.nodes[n]);
            removed += 0.5 * delta * delta * diff / 3;
            ++*count;
        }
    return removed;
}

// Inserts into every outline edge along a grid line the nodes lying on it strictly between
// the edge's ends (so that no node is a T-junction). Diagonal edges carry no nodes.
void resolveTJunctions(Map& m) {
    std::vector<std::vector<std::pair<double, int>>> onX(m.linesX), onY(m.linesY);
    for (int id = 0; id < static_cast<int>(m.nodes.size()); ++id) {
        const Node& n = m.nodes[id];
        if (n.lineX >= 0) onX[n.lineX].push_back({n.y, id});
        if (n.lineY >= 0) onY[n.lineY].push_back({n.x, id});
    }
    for (auto& l : onX) std::sort(l.begin(), l.end());
    for (auto& l : onY) std::sort(l.begin(), l.end());
    auto between = [](const std::vector<std::pair<double, int>>& line, double a, double b,
                      std::vector<int>& out) {
        const double lo = std::min(a, b), hi = std::max(a, b);
        auto first = std::upper_bound(line.begin(), line.end(), std::pair{lo, INT32_MAX});
        auto last = std::lower_bound(line.begin(), line.end(), std::pair{hi, -1});
        const std::size_t start = out.size();
        for (auto it = first; it < last; ++it) out.push_back(it->second);
        if (a > b) std::reverse(out.begin() + static_cast<std::ptrdiff_t>(start), out.end());
    };
    for (Region& r : m.regions) {
        std::vector<int> o;
        const std::size_t n = r.outline.size();
        for (std::size_t k = 0; k < n; ++k) {
            const Node& a = m.nodes[r.outline[k]];
            const Node& b = m.nodes[r.outline[(k + 1) % n]];
            o.push_back(r.outline[k]);
            if (a.lineX >= 0 && a.lineX == b.lineX)
                between(onX[a.lineX], a.y, b.y, o);
            else if (a.lineY >= 0 && a.lineY == b.lineY)
                between(onY[a.lineY], a.x, b.x, o);
        }
        r.outline = std::move(o);
    }
}

// Each undirected outline edge: the region using it from a to b (the region on its left)
// and the one using it from b to a (-1 on the aperture's border).
struct EdgeUse {
    int left = -1, right = -1;
    int a = -1, b = -1;
};

std::unordered_map<std::uint64_t, EdgeUse> edgeUses(const Map& m) {
    std::unordered_map<std::uint64_t, EdgeUse> uses;
    for (int r = 0; r < static_cast<int>(m.regions.size()); ++r) {
        const std::vector<int>& o = m.regions[r].outline;
        for (std::size_t k = 0; k < o.size(); ++k) {
            const int a = o[k], b = o[(k + 1) % o.size()];
            EdgeUse& u = uses[edgeKey(a, b)];
            if (u.left < 0) {
                u = {r, -1, a, b};
            } else {
                // A planar map: each edge has one region on each side, in opposite directions.
                CAUSTIC_CHECK_LT(u.right, 0);
                CAUSTIC_CHECK(u.a == b && u.b == a);
                u.right = r;
            }
        }
    }
    return uses;
}

// The vertical line through a node: its distinct heights (clusters of the faces' heights
// there, ascending) and their vertices.
struct Column {
    std::vector<double> lo, hi;
    std::vector<std::int32_t> vertex;
    int index(double z) const {
        const auto it = std::upper_bound(lo.begin(), lo.end(), z);
        CAUSTIC_CHECK(it != lo.begin());
        const auto k = static_cast<int>(it - lo.begin() - 1);
        CAUSTIC_CHECK_LE(z, hi[k]);
        return k;
    }
};

Vec3d newellArea(const std::vector<Vec3d>& v, const std::vector<std::int32_t>& poly) {
    Vec3d a{0, 0, 0};
    for (std::size_t k = 0; k < poly.size(); ++k)
        a = a + cross(v[poly[k]], v[poly[(k + 1) % poly.size()]]);
    return 0.5 * a;
}

using Point2 = std::array<double, 2>;

double cross2(const Point2& a, const Point2& b, const Point2& c) {
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

// How well a triangle's normal survives single-precision vertices: a reader computing it
// from two edges at the largest angle gets it to about eps / sin(largest angle). Thin
// triangles (a short edge and two long ones) are fine; needles (three nearly collinear
// vertices) are not. Capped, so that among the fine ones the larger smallest angle wins.
double quality(const Point2& a, const Point2& b, const Point2& c) {
    auto angle = [](const Point2& p, const Point2& q, const Point2& r) {  // at q
        const double ux = p[0] - q[0], uy = p[1] - q[1], vx = r[0] - q[0], vy = r[1] - q[1];
        return std::atan2(std::fabs(ux * vy - uy * vx), ux * vx + uy * vy);
    };
    const double ta = angle(c, a, b), tb = angle(a, b, c), tc = angle(b, c, a);
    return std::min(std::sin(std::max({ta, tb, tc})), 0.5) + 1e-3 * std::min({ta, tb, tc});
}

// The triangulation of a simple counter-clockwise polygon (collinear outline vertices
// allowed) whose worst triangle is best (dynamic programming over the polygon's chords,
// O(n^3)): no triangle is degenerate, and none is a needle where a triangulation without one
// exists. Beside a saddle relief the outline has an edge a
// thousandth of the others: greedy ear clipping can leave a needle for last there.
std::vector<std::array<int, 3>> triangulatePolygon(const std::vector<Point2>& p) {
    const int n = static_cast<int>(p.size());
    double extent = 0;
    for (const auto& q : p)
        for (const auto& r : p)
            extent = std::max({extent, std::fabs(q[0] - r[0]), std::fabs(q[1] - r[1])});
    const double tol = 1e-12 * extent * extent;
    // Whether the chord i-j lies inside the polygon, touching its outline only at i and j.
    auto inside = [&](int i, int j) {
        if ((i + 1) % n == j || (j + 1) % n == i) return true;
        const Point2 &a = p[i], &b = p[j];
        for (int k = 0; k < n; ++k) {
            const int l = (k + 1) % n;
            if (k == i || k == j || l == i || l == j) {
                // An edge at an end: only a vertex on the chord's interior would touch.
                continue;
            }
            const double d1 = cross2(a, b, p[k]), d2 = cross2(a, b, p[l]);
            const double d3 = cross2(p[k], p[l], a), d4 = cross2(p[k], p[l], b);
            if (((d1 > tol && d2 < -tol) || (d1 < -tol && d2 > tol)) &&
                ((d3 > tol && d4 < -tol) || (d3 < -tol && d4 > tol)))
                return false;  // a proper crossing
        }
        for (int k = 0; k < n; ++k) {
            if (k == i || k == j) continue;
            // A vertex on the chord.
            if (std::fabs(cross2(a, b, p[k])) <= tol) {
                const double t =
                    ((p[k][0] - a[0]) * (b[0] - a[0]) + (p[k][1] - a[1]) * (b[1] - a[1])) /
                    ((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]));
                if (t > 0 && t < 1) return false;
            }
        }
        // The midpoint inside (even-odd rule).
        const double mx = 0.5 * (a[0] + b[0]), my = 0.5 * (a[1] + b[1]);
        bool in = false;
        for (int k = 0; k < n; ++k) {
            const Point2 &u = p[k], &v = p[(k + 1) % n];
            if ((u[1] > my) != (v[1] > my) &&
                mx < u[0] + (my - u[1]) * (v[0] - u[0]) / (v[1] - u[1]))
                in = !in;
        }
        return in;
    };
    std::vector<char> chord(std::size_t(n) * n);
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) chord[std::size_t(i) * n + j] = inside(i, j);
    // best[i][j]: the best worst quality of triangulating the chain i..j closed by i-j.
    std::vector<double> best(std::size_t(n) * n, -1);
    std::vector<int> split(std::size_t(n) * n, -1);
    for (int i = 0; i + 1 < n; ++i) best[std::size_t(i) * n + i + 1] = INFINITY;
    for (int len = 2; len < n; ++len)
        for (int i = 0; i + len < n; ++i) {
            const int j = i + len;
            if (!chord[std::size_t(i) * n + j]) continue;
            for (int k = i + 1; k < j; ++k) {
                const double left = best[std::size_t(i) * n + k],
                             right = best[std::size_t(k) * n + j];
                if (left < 0 || right < 0 || !(cross2(p[i], p[k], p[j]) > tol)) continue;
                const double q = std::min({left, right, quality(p[i], p[k], p[j])});
                if (q > best[std::size_t(i) * n + j]) {
                    best[std::size_t(i) * n + j] = q;
                    split[std::size_t(i) * n + j] = k;
                }
            }
        }
    CAUSTIC_CHECK_GE(split[n - 1], 0);  // a simple polygon has a triangulation
    std::vector<std::array<int, 3>> out;
    std::vector<std::pair<int, int>> todo = {{0, n - 1}};
    while (!todo.empty()) {
        const auto [i, j] = todo.back();
        todo.pop_back();
        if (j - i < 2) continue;
        const int k = split[std::size_t(i) * n + j];
        out.push_back({i, k, j});
        todo.push_back({i, k});
        todo.push_back({k, j});
    }
    return out;
}

std::vector<Tri> triangulate(const std::vector<Vec3d>& v, const PlanarFace& f) {
    const std::size_t n = f.vertices.size();
    if (n == 3) return {{f.vertices[0], f.vertices[1], f.vertices[2]}};
    // Project along the normal's largest component, keeping the orientation.
    const double c[3] = {f.normal.x, f.normal.y, f.normal.z};
    int axis = 0;
    for (int k = 1; k < 3; ++k)
        if (std::fabs(c[k]) > std::fabs(c[axis])) axis = k;
    const bool flip = c[axis] < 0;
    std::vector<Point2> p(n);
    for (std::size_t k = 0; k < n; ++k) {
        const Vec3d& q = v[f.vertices[flip ? n - 1 - k : k]];
        p[k] = axis == 2   ? std::array{q.x, q.y}
               : axis == 0 ? std::array{q.y, q.z}
                           : std::array{q.z, q.x};
    }
    std::vector<Tri> out;
    for (const auto& t : triangulatePolygon(p)) {
        auto id = [&](int k) { return f.vertices[flip ? n - 1 - k : k]; };
        if (flip)
            out.push_back({id(t[0]), id(t[2]), id(t[1])});
        else
            out.push_back({id(t[0]), id(t[1]), id(t[2])});
    }
    return out;
}

}  // namespace

FacetedPart buildFacetedPart(const Surface& s, const PartSpec& part) {
    CAUSTIC_CHECK(s.kind() == SurfaceKind::Mesh || s.kind() == SurfaceKind::Facets);
    CAUSTIC_CHECK(part.back == BackKind::Flat);
    // The frame z' = sign z puts the material below the face.
    const double sign = part.side < 0 ? 1.0 : -1.0;
    const double backZ = sign * part.backZMm;
    Map m = makeMap(s, sign);

    FacetedPart out;
    out.nx = m.linesX - 1;
    out.ny = m.linesY - 1;
    // Heights closer than ~8 single-precision steps of the part's largest coordinate are
    // one vertex: the files (single precision) could not tell them apart.
    double extent = std::max(1.0, std::fabs(backZ));
    for (const Node& n : m.nodes) extent = std::max({extent, std::fabs(n.x), std::fabs(n.y)});
    for (const Region& r : m.regions)
        for (double z : r.cornerZ) extent = std::max(extent, std::fabs(z));
    const double eps = 1e-6 * extent;
    out.mergeToleranceMm = eps;
    for (const Region& r : m.regions)
        for (int k = 0; k < 4; ++k)
            if (r.cornerNode[k] >= 0) CAUSTIC_CHECK_GT(r.cornerZ[k], backZ + eps);

    if (s.kind() == SurfaceKind::Facets) {
        const double pitch = std::min(s.grid().hxMm, s.grid().hyMm);
        out.saddleReliefMm = std::min(0.25 * pitch, std::max(1e-3 * pitch, 16 * eps));
        out.reliefVolumeMm3 = relieveSaddles(m, s, eps, out.saddleReliefMm, &out.saddleCorners);
    }
    resolveTJunctions(m);

    // Steps that change sign along an edge: split the edge where the two planes cross. A
    // crossing closer than eps to an end is taken to be at that end (the two heights there
    // become one vertex), so that no edge is shorter than eps.
    std::vector<std::vector<std::pair<double, double>>> forced(m.nodes.size());
    {
        const auto uses = edgeUses(m);
        std::unordered_map<std::uint64_t, int> split;
        std::vector<std::uint64_t> keys;
        for (const auto& [key, u] : uses) keys.push_back(key);
        std::sort(keys.begin(), keys.end());  // node ids do not depend on the hash order
        for (std::uint64_t key : keys) {
            const EdgeUse& u = uses.at(key);
            if (u.right < 0) continue;
            const Region& l = m.regions[u.left];
            const Region& r = m.regions[u.right];
            const Node a = m.nodes[u.a], b = m.nodes[u.b];
            const double la = l.at(u.a, a), ra = r.at(u.a, a), lb = l.at(u.b, b), rb = r.at(u.b, b);
            const double da = la - ra, db = lb - rb;
            if (!(std::fabs(da) > eps && std::fabs(db) > eps && (da > 0) != (db > 0))) continue;
            const double t = da / (da - db), len = std::hypot(b.x - a.x, b.y - a.y);
            if (t * len < eps) {
                forced[u.a].push_back({std::min(la, ra), std::max(la, ra)});
            } else if ((1 - t) * len < eps) {
                forced[u.b].push_back({std::min(lb, rb), std::max(lb, rb)});
            } else {
                const int lx = a.lineX == b.lineX ? a.lineX : -1;
                const int ly = a.lineY == b.lineY ? a.lineY : -1;
                const double x = lx >= 0 ? a.x : a.x + t * (b.x - a.x);
                const double y = ly >= 0 ? a.y : a.y + t * (b.y - a.y);
                split[key] = m.add(x, y, lx, ly);
                forced.emplace_back();
                ++out.crossings;
            }
        }
        for (Region& r : m.regions) {
            std::vector<int> o;
            for (std::size_t k = 0; k < r.outline.size(); ++k) {
                const int a = r.outline[k], b = r.outline[(k + 1) % r.outline.size()];
                o.push_back(a);
                if (const auto it = split.find(edgeKey(a, b)); it != split.end())
                    o.push_back(it->second);
            }
            r.outline = std::move(o);
        }
    }

    // The vertical line through every node: one vertex per distinct height.
    std::vector<std::vector<int>> incident(m.nodes.size());
    for (int r = 0; r < static_cast<int>(m.regions.size()); ++r)
        for (int n : m.regions[r].outline) incident[n].push_back(r);
    std::vector<Column> column(m.nodes.size());
    for (std::size_t id = 0; id < m.nodes.size(); ++id) {
        const Node& n = m.nodes[id];
        std::vector<double> z;
        for (int r : incident[id]) z.push_back(m.regions[r].at(static_cast<int>(id), n));
        const bool border = m.onBorder(n);
        if (border) z.push_back(backZ);
        CAUSTIC_CHECK(!z.empty());
        std::sort(z.begin(), z.end());
        Column& c = column[id];
        auto merges = [&](double top, double next) {
            if (next - top <= eps) return true;
            for (const auto& [lo, hi] : forced[id])
                if (top >= lo && next <= hi) return true;
            return false;
        };
        for (double v : z) {
            if (!c.lo.empty() && merges(c.hi.back(), v)) {
                c.hi.back() = v;
                continue;
            }
            c.lo.push_back(v);
            c.hi.push_back(v);
            c.vertex.push_back(static_cast<std::int32_t>(out.verticesMm.size()));
            out.verticesMm.push_back({n.x, n.y, v});  // the cluster's lowest height
        }
        if (border) CAUSTIC_CHECK_EQ(c.hi[0], backZ);  // the back is a vertex of its own
    }
    auto vertexOf = [&](int node, double z) { return column[node].vertex[column[node].index(z)]; };

    // Top faces, in the surface's patch order.
    for (const Region& r : m.regions) {
        PlanarFace f;
        f.role = FaceRole::Top;
        for (int n : r.outline) f.vertices.push_back(vertexOf(n, r.at(n, m.nodes[n])));
        f.normal = normalize(Vec3d{-r.gx, -r.gy, 1.0});
        out.faces.push_back(std::move(f));
    }
    out.topFaces = static_cast<long long>(m.regions.size());

    // Walls: a vertical polygon under every outline edge whose two sides differ in height,
    // from the lower side's height to the higher's at each end, through every vertex of the
    // two vertical lines in between.
    const auto uses = edgeUses(m);
    for (int ri = 0; ri < static_cast<int>(m.regions.size()); ++ri) {
        const std::vector<int>& o = m.regions[ri].outline;
        for (std::size_t k = 0; k < o.size(); ++k) {
            const EdgeUse& u = uses.at(edgeKey(o[k], o[(k + 1) % o.size()]));
            if (u.left != ri) continue;  // each edge once, from its left region
            const Node& a = m.nodes[u.a];
            const Node& b = m.nodes[u.b];
            auto level = [&](int node, const Node& n, int region) {
                return region < 0 ? 0 : column[node].index(m.regions[region].at(node, n));
            };
            const int la = level(u.a, a, u.left), ra = level(u.a, a, u.right);
            const int lb = level(u.b, b, u.left), rb = level(u.b, b, u.right);
            if (la == ra && lb == rb) continue;
            CAUSTIC_CHECK(!((la > ra && lb < rb) || (la < ra && lb > rb)));
            const bool leftHigh = la > ra || lb > rb;
            PlanarFace f;
            f.role = u.right < 0 ? FaceRole::Side : FaceRole::Step;
            for (int c = std::min(la, ra); c <= std::max(la, ra); ++c)
                f.vertices.push_back(column[u.a].vertex[c]);
            for (int c = std::max(lb, rb); c >= std::min(lb, rb); --c)
                f.vertices.push_back(column[u.b].vertex[c]);
            // This order faces the left side; the wall faces the lower side.
            const double dx = b.x - a.x, dy = b.y - a.y, len = std::hypot(dx, dy);
            if (leftHigh) {
                std::reverse(f.vertices.begin(), f.vertices.end());
                f.normal = {dy / len, -dx / len, 0};
            } else {
                f.normal = {-dy / len, dx / len, 0};
            }
            if (f.role == FaceRole::Step) {
                ++out.stepWalls;
                out.stepFootLengthMm += len;
            } else {
                ++out.sideWalls;
            }
            out.faces.push_back(std::move(f));
        }
    }

    // The back: every node on the aperture's border at the back's height, clockwise seen
    // from above (outward is down).
    {
        std::vector<std::pair<double, int>> bottom, right, top, left;
        for (int id = 0; id < static_cast<int>(m.nodes.size()); ++id) {
            const Node& n = m.nodes[id];
            if (n.lineY == 0) bottom.push_back({n.x, id});
            if (n.lineX == m.linesX - 1) right.push_back({n.y, id});
            if (n.lineY == m.linesY - 1) top.push_back({-n.x, id});
            if (n.lineX == 0) left.push_back({-n.y, id});
        }
        std::vector<int> ring;
        for (auto* side : {&bottom, &right, &top, &left}) {
            std::sort(side->begin(), side->end());
            for (std::size_t k = 0; k + 1 < side->size(); ++k) ring.push_back((*side)[k].second);
        }
        PlanarFace f;
        f.role = FaceRole::Back;
        f.normal = {0, 0, -1};
        for (auto it = ring.rbegin(); it != ring.rend(); ++it)
            f.vertices.push_back(column[*it].vertex[0]);
        out.faces.push_back(std::move(f));
    }

    // Back to the real frame: mirroring z turns every polygon inside out.
    if (sign < 0) {
        for (Vec3d& v : out.verticesMm) v.z = -v.z;
        for (PlanarFace& f : out.faces) {
            std::reverse(f.vertices.begin(), f.vertices.end());
            f.normal.z = -f.normal.z;
        }
    }
    double volume = 0;
    for (const PlanarFace& f : out.faces)
        volume += dot(out.verticesMm[f.vertices[0]], newellArea(out.verticesMm, f.vertices)) / 3;
    out.volumeMm3 = volume;
    return out;
}

PartMesh facetedPartMesh(const FacetedPart& part) {
    PartMesh m;
    m.verticesMm = part.verticesMm;
    for (const PlanarFace& f : part.faces) {
        if (f.role == FaceRole::Back) {
            // A fan from the centre of the aperture: the back's outline is a rectangle with
            // many collinear vertices, and no fan triangle is degenerate.
            double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
            for (std::int32_t v : f.vertices) {
                x0 = std::min(x0, m.verticesMm[v].x);
                x1 = std::max(x1, m.verticesMm[v].x);
                y0 = std::min(y0, m.verticesMm[v].y);
                y1 = std::max(y1, m.verticesMm[v].y);
            }
            const auto c = static_cast<std::int32_t>(m.verticesMm.size());
            m.verticesMm.push_back(
                {0.5 * (x0 + x1), 0.5 * (y0 + y1), m.verticesMm[f.vertices[0]].z});
            for (std::size_t k = 0; k < f.vertices.size(); ++k)
                m.triangles.push_back({c, f.vertices[k], f.vertices[(k + 1) % f.vertices.size()]});
            continue;
        }
        for (const Tri& t : triangulate(part.verticesMm, f)) m.triangles.push_back(t);
    }
    // Each triangle starts at its largest angle: a reader computing the normal from the
    // first vertex's two edges (admesh, in single precision) then crosses two edges that are
    // far from parallel, even for the thin triangles beside a saddle relief.
    for (Tri& t : m.triangles) {
        int best = 0;
        double longest = -1;
        for (int k = 0; k < 3; ++k) {
            const double l = length(m.verticesMm[t[(k + 2) % 3]] - m.verticesMm[t[(k + 1) % 3]]);
            if (l > longest) {
                longest = l;
                best = k;
            }
        }
        std::rotate(t.begin(), t.begin() + best, t.end());
    }
    m.grid.columns = part.nx;
    m.grid.rows = part.ny;
    m.volumeMm3 = meshVolumeMm3(m.verticesMm, m.triangles);
    double minArea = INFINITY;
    for (const Tri& t : m.triangles)
        minArea = std::min(minArea, 0.5 * length(cross(m.verticesMm[t[1]] - m.verticesMm[t[0]],
                                                       m.verticesMm[t[2]] - m.verticesMm[t[0]])));
    m.minTriangleAreaMm2 = minArea;
    return m;
}

}  // namespace caustic
