// Uniform cubic B-spline height fields z(x, y) over a rectangular aperture.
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

#include "caustic/config.h"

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

// Evaluates the span whose first control height is c[0]; `stride` is the row length nx.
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

// The fixed x,y layout of a height field. Plain data: it goes to the device as it is.
struct BSplineGrid {
    int nx = 4, ny = 4;         // control points per axis (>= 4)
    double x0Mm = 0, y0Mm = 0;  // aperture corner (minimum x, minimum y)
    double hxMm = 1, hyMm = 1;  // span pitch
    // The height of the local frame the renderers' float arithmetic runs in (trace.h): heights,
    // light and receiver are taken relative to it, in double, before they become floats.
    // frameHeightMm below: 0 unless the surface sits more than half an aperture away from z = 0.
    double zFrameMm = 0;

    CAUSTIC_CPU_GPU int spansX() const { return nx - 3; }
    CAUSTIC_CPU_GPU int spansY() const { return ny - 3; }
    CAUSTIC_CPU_GPU int patchCount() const { return (nx - 3) * (ny - 3); }
    CAUSTIC_CPU_GPU double x1Mm() const { return x0Mm + hxMm * (nx - 3); }
    CAUSTIC_CPU_GPU double y1Mm() const { return y0Mm + hyMm * (ny - 3); }
    // Greville abscissae: where control point (i, j) sits in x, y.
    CAUSTIC_CPU_GPU double controlXMm(int i) const { return x0Mm + (i - 1) * hxMm; }
    CAUSTIC_CPU_GPU double controlYMm(int j) const { return y0Mm + (j - 1) * hyMm; }
};

// The frame coordinate for values around `centreMm` on a part `extentMm` across: a multiple of
// the power of two Q >= extentMm nearest to centreMm (0 while |centreMm| < Q/2). Coarse on
// purpose: ordinary scenes keep the frame at the origin, and the frame does not move with
// small changes of the heights.
double frameCoordinateMm(double centreMm, double extentMm);

struct Aperture {
    double x0Mm = 0, x1Mm = 0, y0Mm = 0, y1Mm = 0;
    double widthMm() const { return x1Mm - x0Mm; }
    double heightMm() const { return y1Mm - y0Mm; }
    double areaMm2() const { return widthMm() * heightMm(); }
};

// Height, gradient and Hessian of z(x, y) in mm, mm/mm and 1/mm.
struct HeightDerivatives {
    double z, zx, zy, zxx, zxy, zyy;
};

// A B-spline height field with its control heights (nx*ny values in mm, x fastest).
class BSplineSurface {
  public:
    BSplineSurface() = default;
    BSplineSurface(Aperture aperture, int nx, int ny, std::vector<double> heightsMm);

    const Aperture& aperture() const { return aperture_; }
    const BSplineGrid& grid() const { return grid_; }
    int nx() const { return grid_.nx; }
    int ny() const { return grid_.ny; }
    int controlCount() const { return grid_.nx * grid_.ny; }
    const std::vector<double>& heightsMm() const { return heightsMm_; }
    std::vector<double>& heightsMm() { return heightsMm_; }
    double heightMm(int i, int j) const { return heightsMm_[j * grid_.nx + i]; }

    // grid().zFrameMm follows the heights given to the constructor or set by fitFunction; heights
    // changed through heightsMm() keep the frame (any frame is correct; a near one is precise).

    // z and its first and second derivatives at (x, y); points outside the aperture are
    // evaluated on the nearest border span (the polynomial continued), not clamped.
    HeightDerivatives evaluate(double xMm, double yMm) const;
    double heightAt(double xMm, double yMm) const { return evaluate(xMm, yMm).z; }
    // heightAt on the tensor grid xs x ys, row-major (ys outer): the same values up to rounding,
    // at 4 (|xs| ny + |xs| |ys|) multiplications instead of 32 |xs| |ys| (GridRows below).
    std::vector<double> heightsOnGrid(const std::vector<double>& xsMm,
                                      const std::vector<double>& ysMm) const;

    // Sets every control height so that the surface reproduces z(x,y) = f exactly when f is
    // a polynomial of degree <= 1 per axis, and a close quasi-interpolant otherwise: the
    // cubic B-spline quasi-interpolant c_i = (-f_{i-1} + 8 f_i - f_{i+1}) / 6 at the
    // Greville points, which reproduces cubics exactly in 1-D.
    template <typename F>
    void fitFunction(F&& f);

  private:
    void updateFrame();  // grid_.zFrameMm from the mean height

    Aperture aperture_{};
    BSplineGrid grid_{};
    std::vector<double> heightsMm_;
};

// Heights along rows y = const at fixed xs: every control row combined along x once (ny |xs|
// values), then each row y from four of them. Row by row, so that a fine grid needs no
// |xs| |ys| buffer.
class GridRows {
  public:
    GridRows(const BSplineSurface& s, std::vector<double> xsMm);
    // z(xs[c], yMm) into out[c], c < xs.size().
    void row(double yMm, double* out) const;

  private:
    const BSplineGrid grid_;
    std::size_t mx_;
    std::vector<double> combined_;  // ny x |xs|
};

template <typename F>
void BSplineSurface::fitFunction(F&& f) {
    const int nx = grid_.nx, ny = grid_.ny;
    const double hx = grid_.hxMm, hy = grid_.hyMm;
    for (int j = 0; j < ny; ++j) {
        for (int i = 0; i < nx; ++i) {
            const double x = grid_.controlXMm(i), y = grid_.controlYMm(j);
            double acc = 0;
            const double w[3] = {-1.0 / 6.0, 8.0 / 6.0, -1.0 / 6.0};
            for (int b = -1; b <= 1; ++b)
                for (int a = -1; a <= 1; ++a)
                    acc += w[a + 1] * w[b + 1] * f(x + a * hx, y + b * hy);
            heightsMm_[j * nx + i] = acc;
        }
    }
    updateFrame();
}

}  // namespace caustic
