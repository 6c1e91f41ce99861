// The uniform cubic B-spline: its basis and the power form of one span, the math of the
// B-spline height fields (surface.h) written once for CPU and GPU.
//
// The surface has nx * ny control heights on a fixed, uniform x,y grid; only z is free.
// It is made of (nx-3) * (ny-3) spans ("patches"): span (i, j) covers
//   x in [x0 + i*hx, x0 + (i+1)*hx],  y in [y0 + j*hy, y0 + (j+1)*hy],
// with hx = (x1-x0)/(nx-3), hy = (y1-y0)/(ny-3), and depends on control points
// (i..i+3, j..j+3). The spans tile the aperture exactly: the aperture is the part a user
// makes. Control point (i, j) sits at the Greville abscissa (x0 + (i-1)*hx, y0 + (j-1)*hy),
// so the outermost ring of control points lies one pitch outside the aperture.
// In knot terms: uniform, unclamped knots t_k = x0 + (k-3)*hx, k = 0..nx+3; the aperture is
// the parametric domain [t_3, t_nx]. The surface is C2 everywhere.
#pragma once

#include <cmath>
#include <vector>

#include "caustic/base/config.h"
#include "caustic/base/vec.h"

namespace caustic {

// Uniform cubic B-spline basis on one span, t in [0, 1]: the weights of its 4 control
// points (b), their first (db) and second (d2b) derivatives with respect to t.
template <typename T>
CAUSTIC_CPU_GPU inline void cubicBasis(T t, T b[4], T db[4]) {
    const T s = T(1) - t;
    const T t2 = t * t;
    const T t3 = t2 * t;
    const T sixth = T(1) / T(6);
    b[0] = s * s * s * sixth;
    b[1] = (T(3) * t3 - T(6) * t2 + T(4)) * sixth;
    b[2] = (T(-3) * t3 + T(3) * t2 + T(3) * t + T(1)) * sixth;
    b[3] = t3 * sixth;
    db[0] = T(-0.5) * s * s;
    db[1] = T(0.5) * (T(3) * t2 - T(4) * t);
    db[2] = T(0.5) * (T(-3) * t2 + T(2) * t + T(1));
    db[3] = T(0.5) * t2;
}

template <typename T>
CAUSTIC_CPU_GPU inline void cubicBasisSecond(T t, T d2b[4]) {
    d2b[0] = T(1) - t;
    d2b[1] = T(3) * t - T(2);
    d2b[2] = T(1) - T(3) * t;
    d2b[3] = t;
}

// Height and its derivatives with respect to the span parameters (u, v) in [0,1]^2.
template <typename T>
struct SpanSample {
    T z;   // mm
    T zu;  // mm per unit u (= dz/dx * hx)
    T zv;  // mm per unit v (= dz/dy * hy)
};

// Evaluates the span whose first control height is c[0]; `stride` is the row length nx. The
// reference form: the renderers evaluate the same span through its power form (SpanPoly).
// Heights may be stored in a wider type than the arithmetic (H = double, T = float).
template <typename T, typename H>
CAUSTIC_CPU_GPU inline SpanSample<T> evalSpan(const H* c, int stride, T u, T v) {
    T bu[4], dbu[4], bv[4], dbv[4];
    cubicBasis(u, bu, dbu);
    cubicBasis(v, bv, dbv);
    T z = 0, zu = 0, zv = 0;
    for (int b = 0; b < 4; ++b) {
        const H* row = c + b * stride;
        T r = 0, ru = 0;
        for (int a = 0; a < 4; ++a) {
            const T h = static_cast<T>(row[a]);
            r += bu[a] * h;
            ru += dbu[a] * h;
        }
        z += bv[b] * r;
        zu += bv[b] * ru;
        zv += dbv[b] * r;
    }
    return {z, zu, zv};
}

// A span in power form, the form the renderers evaluate (one per patch and candidate):
//   z(u, v) = sum_{j, i = 0..3} a[4 j + i] u^i v^j,   dz/du = sum_{j, i = 0..2} du[3 j + i] u^i
//   v^j,
// i.e. du[3 j + i] = (i + 1) a[4 j + i + 1]. Horner's rule then gives z, dz/du and dz/dv in
// about a quarter of the operations of the 4x4 basis-weighted sum of evalSpan.
template <typename T>
struct SpanPoly {
    T a[16];
    T du[12];
};
inline constexpr int kSpanPolyCoefficients = 28;

// The power-basis coefficients of one row of a uniform cubic B-spline span: the 4 control
// values c0..c3 as the cubic k0 + k1 t + k2 t^2 + k3 t^3, t in [0, 1]; k_i for i = 0..3.
CAUSTIC_CPU_GPU inline double bsplineRowToPower(int i, double c0, double c1, double c2, double c3) {
    switch (i) {
        case 0:
            return (c0 + 4.0 * c1 + c2) / 6.0;
        case 1:
            return (c2 - c0) * 0.5;
        case 2:
            return (c0 + c2) * 0.5 - c1;
        default:
            return (c3 - c0 + 3.0 * (c1 - c2)) / 6.0;
    }
}

// Coefficient k (0 <= k < kSpanPolyCoefficients: a[0..15], then du[0..11]) of the power form
// of the span whose first control height is c[0] (`stride`: the row length nx), with every
// height taken relative to zFrameMm (the renderers' local frame, trace.h), all in double and
// rounded once to T. The subtraction comes first so that a surface far from z = 0 keeps the
// resolution of its frame. The CPU renderer and the CUDA kernel (one thread per coefficient)
// both call this, so their coefficients are the same bits.
template <typename T, typename H>
CAUSTIC_CPU_GPU inline T spanPolyCoefficient(const H* c, int stride, double zFrameMm, int k) {
    const bool deriv = k >= 16;
    const int kk = deriv ? k - 16 : k;
    const int j = deriv ? kk / 3 : kk >> 2;
    const int i = deriv ? kk % 3 + 1 : kk & 3;
    double r[4];
    for (int b = 0; b < 4; ++b) {
        const H* row = c + b * stride;
        r[b] = bsplineRowToPower(
            i, static_cast<double>(row[0]) - zFrameMm, static_cast<double>(row[1]) - zFrameMm,
            static_cast<double>(row[2]) - zFrameMm, static_cast<double>(row[3]) - zFrameMm);
    }
    const double a = bsplineRowToPower(j, r[0], r[1], r[2], r[3]);
    return static_cast<T>(deriv ? static_cast<double>(i) * a : a);
}

template <typename T, typename H>
CAUSTIC_CPU_GPU inline void makeSpanPoly(const H* c, int stride, double zFrameMm,
                                         SpanPoly<T>& out) {
    for (int k = 0; k < 16; ++k) out.a[k] = spanPolyCoefficient<T>(c, stride, zFrameMm, k);
    for (int k = 0; k < 12; ++k) out.du[k] = spanPolyCoefficient<T>(c, stride, zFrameMm, 16 + k);
}

// z, dz/du and dz/dv of a span in power form at (u, v) in [0,1]^2 (Horner, fused multiply-adds).
// U: the samples' number type, T itself or lanes of samples (lanes.h) over T's coefficients.
template <typename T, typename U = T>
CAUSTIC_CPU_GPU inline SpanSample<U> evalSpanPoly(const SpanPoly<T>& s, U u, U v) {
    // Written out (no loop): a loop here keeps GCC from vectorising the sample loop around it.
    const T* a = s.a;
    const T* d = s.du;
    const U r[4] = {mulAdd(mulAdd(mulAdd(a[3], u, a[2]), u, a[1]), u, a[0]),
                    mulAdd(mulAdd(mulAdd(a[7], u, a[6]), u, a[5]), u, a[4]),
                    mulAdd(mulAdd(mulAdd(a[11], u, a[10]), u, a[9]), u, a[8]),
                    mulAdd(mulAdd(mulAdd(a[15], u, a[14]), u, a[13]), u, a[12])};
    const U ru[4] = {mulAdd(mulAdd(d[2], u, d[1]), u, d[0]), mulAdd(mulAdd(d[5], u, d[4]), u, d[3]),
                     mulAdd(mulAdd(d[8], u, d[7]), u, d[6]),
                     mulAdd(mulAdd(d[11], u, d[10]), u, d[9])};
    const U z = mulAdd(mulAdd(mulAdd(r[3], v, r[2]), v, r[1]), v, r[0]);
    const U zu = mulAdd(mulAdd(mulAdd(ru[3], v, ru[2]), v, ru[1]), v, ru[0]);
    const U zv = mulAdd(mulAdd(U(T(3)) * r[3], v, U(T(2)) * r[2]), v, r[1]);
    return {z, zu, zv};
}

}  // namespace caustic
