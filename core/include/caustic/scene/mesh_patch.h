// One patch of a triangle-mesh height field, the mesh's counterpart of bspline.h's SpanPoly,
// written once for CPU and GPU.
//
// A mesh patch is the quad between vertices (i, j), (i+1, j), (i, j+1), (i+1, j+1) of a regular
// vertex grid, cut along its diagonal from (u, v) = (1, 0) to (0, 1) into two planar triangles:
//   lower (u + v <= 1): vertices 00, 10, 01;   upper (u + v > 1): vertices 11, 01, 10.
// The renderers read a patch from a 4 x 4 window of vertex heights whose entry (1, 1) is vertex
// (i, j) (surface.h's window grid: the vertex grid with a ring of linearly extrapolated ghost
// vertices), so that the B-spline's window machinery carries meshes too.
//
// Flat shading (the paper's mesh): the slopes (zu, zv) of a sample are its triangle's own.
// Smooth shading: the position is still the triangle's, the slopes are interpolated over the
// triangle from slopes at its vertices, central differences of the vertex heights
// (g_x(a, b) = (h(a+1, b) - h(a-1, b)) / 2; one-sided at the border, through the ghosts). Like
// Phong's normals, they bend the light as a smooth surface through the vertices would, though
// the triangle itself is flat.
//
// Either way z, zu and zv are linear in the window's heights and, within a triangle, in (u, v):
//   z = c0 + c1 u + c2 v,  zu = c3 + c4 u + c5 v,  zv = c6 + c7 u + c8 v,
// nine coefficients per triangle (c[0..8] lower, c[9..17] upper).
#pragma once

#include "caustic/base/config.h"
#include "caustic/base/dual.h"
#include "caustic/base/vec.h"
#include "caustic/scene/bspline.h"

namespace caustic {

inline constexpr int kMeshPatchCoefficients = 18;

template <typename T>
struct TrianglePair {
    T c[kMeshPatchCoefficients];
};

// Coefficient k (< kMeshPatchCoefficients) of the patch whose 4 x 4 window starts at w[0]
// (`stride`: the window grid's row length), heights taken relative to zFrameMm in double and
// rounded once to T, as spanPolyCoefficient does for a span: the CPU renderer and the CUDA
// kernel (one thread per coefficient) get the same bits.
template <typename T, typename H>
CAUSTIC_CPU_GPU inline T meshPatchCoefficient(const H* w, int stride, double zFrameMm, bool smooth,
                                              int k) {
    auto h = [&](int a, int b) { return static_cast<double>(w[b * stride + a]) - zFrameMm; };
    const bool upper = k >= 9;
    const int c = upper ? k - 9 : k;
    const double h11 = h(1, 1), h21 = h(2, 1), h12 = h(1, 2), h22 = h(2, 2);
    if (c < 3) {  // the plane z
        if (!upper) return static_cast<T>(c == 0 ? h11 : c == 1 ? h21 - h11 : h12 - h11);
        return static_cast<T>(c == 0 ? h12 + h21 - h22 : c == 1 ? h22 - h12 : h22 - h21);
    }
    const bool along = c < 6;  // zu (c3..c5), else zv (c6..c8)
    const int m = along ? c - 3 : c - 6;
    if (!smooth) {
        if (m != 0) return static_cast<T>(0);
        if (!upper) return static_cast<T>(along ? h21 - h11 : h12 - h11);
        return static_cast<T>(along ? h22 - h12 : h22 - h21);
    }
    // The vertex slope of (a, b) along u (along) or v, in mm per unit of the patch parameter.
    auto g = [&](int a, int b) {
        return along ? 0.5 * (h(a + 1, b) - h(a - 1, b)) : 0.5 * (h(a, b + 1) - h(a, b - 1));
    };
    const double g11 = g(1, 1), g21 = g(2, 1), g12 = g(1, 2), g22 = g(2, 2);
    if (!upper) return static_cast<T>(m == 0 ? g11 : m == 1 ? g21 - g11 : g12 - g11);
    return static_cast<T>(m == 0 ? g12 + g21 - g22 : m == 1 ? g22 - g12 : g22 - g21);
}

template <typename T, typename H>
CAUSTIC_CPU_GPU inline void makeMeshPatch(const H* w, int stride, double zFrameMm, bool smooth,
                                          TrianglePair<T>& out) {
    for (int k = 0; k < kMeshPatchCoefficients; ++k)
        out.c[k] = meshPatchCoefficient<T>(w, stride, zFrameMm, smooth, k);
}

// z, dz/du and dz/dv of a mesh patch at (u, v) in [0,1]^2: the triangle's coefficients by a
// select each (no branch, so that a loop of samples vectorises). U as for the span's
// evalSpanPoly: T, or lanes of samples (then the triangle is a mask per lane).
template <typename T, typename U = T>
CAUSTIC_CPU_GPU inline SpanSample<U> evalSpanPoly(const TrianglePair<T>& s, U u, U v) {
    const MaskOf<U> upper = u + v > U(T(1));
    U c[9];
    for (int k = 0; k < 9; ++k) c[k] = gselect(upper, U(s.c[9 + k]), U(s.c[k]));
    return {mulAdd(c[2], v, mulAdd(c[1], u, c[0])), mulAdd(c[5], v, mulAdd(c[4], u, c[3])),
            mulAdd(c[8], v, mulAdd(c[7], u, c[6]))};
}

// Adds a_(z, zu, zv) of sample (u, v) onto the patch window's 16 heights: out[4 b + a] +=
// d(z, zu, zv)/dh_ab . aLoc, the transpose of what makeMeshPatch and evalSpanPoly do. Every
// index is fixed (the triangle enters through the weights), so that a loop of samples with a
// reduction over out vectorises.
template <typename Acc>
CAUSTIC_CPU_GPU inline void scatterToMeshWindow(bool smooth, float u, float v, const float aLoc[3],
                                                Acc out[16]) {
    const bool upper = u + v > 1.0f;
    const float lo = upper ? 0.0f : 1.0f, up = 1.0f - lo;
    // Barycentric weights of the quad's four vertices (one of them 0).
    const float l11 = upper ? 0.0f : 1.0f - u - v;
    const float l21 = upper ? 1.0f - v : u;
    const float l12 = upper ? 1.0f - u : v;
    const float l22 = upper ? u + v - 1.0f : 0.0f;
    const float az = aLoc[0], au = aLoc[1], av = aLoc[2];
    out[5] += az * l11;
    out[6] += az * l21;
    out[9] += az * l12;
    out[10] += az * l22;
    if (!smooth) {
        // lower: zu = h21 - h11, zv = h12 - h11; upper: zu = h22 - h12, zv = h22 - h21.
        out[5] += -(au + av) * lo;
        out[6] += au * lo - av * up;
        out[9] += av * lo - au * up;
        out[10] += (au + av) * up;
        return;
    }
    // zu = sum_k l_k (h(a_k + 1, b_k) - h(a_k - 1, b_k)) / 2, zv likewise along b.
    const float hu = 0.5f * au, hv = 0.5f * av;
    const int idx[4] = {5, 6, 9, 10};  // 4 b + a of (1, 1), (2, 1), (1, 2), (2, 2)
    const float l[4] = {l11, l21, l12, l22};
    for (int k = 0; k < 4; ++k) {
        out[idx[k] + 1] += hu * l[k];
        out[idx[k] - 1] -= hu * l[k];
        out[idx[k] + 4] += hv * l[k];
        out[idx[k] - 4] -= hv * l[k];
    }
}

}  // namespace caustic
