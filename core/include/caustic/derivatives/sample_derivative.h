// The derivative of one sample, written once for CPU and GPU, and the pieces the image
// Jacobian products are built from (Renderer::jacobianVector, jacobianTransposeVector).
//
// A sample of patch (i, j) at (u, v) depends on the 16 control heights h_ab of its span
// (a, b = 0..3, h_ab at grid (i + a, j + b)) only through
//   z  = sum_ab B_a(u) B_b(v) h_ab,   zu = sum_ab B'_a(u) B_b(v) h_ab,   zv = sum_ab B_a(u) B'_b(v)
//   h_ab
// (bspline.h's cubicBasis), so the whole chain heights -> (z, zu, zv) -> hit is
//   d hit / d h_ab = G . (B_a B_b, B'_a B_b, B_a B'_b)
// with G = d(fx, fy, flux) / d(z, zu, zv), the 3 x 3 matrix that tracing the sample in dual
// numbers (trace.h with T = Dual3f) gives alongside the hit itself.
//
// With the bilinear splat (trace.h's footprint), pixel k of the image receives flux * w_k(fx, fy)
// from a sample, w_k the tent weights, so
//   dI_k = dflux w_k + flux (dw_k/dtx dfx + dw_k/dty dfy)             (forward: J v)
// and a pixel weight image A (the adjoint) pulls back to
//   a_flux = sum_k A_k w_k,  a_fx = flux sum_k A_k dw_k/dtx,  a_fy = flux sum_k A_k dw_k/dty,
//   a_(z, zu, zv) = G^T (a_fx, a_fy, a_flux)                           (adjoint: J^T w)
// and on to the 16 heights through the basis weights. The nearest splat has no derivative in
// the hit position (the image is piecewise constant in it): derivatives need the bilinear one.
#pragma once

#include "caustic/base/config.h"
#include "caustic/base/dual.h"
#include "caustic/scene/physics.h"
#include "caustic/scene/surface.h"
#include "caustic/scene/trace.h"

namespace caustic {

// The sample's hit, with d(fx, fy, fluxW) / d(z, zu, zv) in .d[0..2] of each.
using HitDerivative = HitT<Dual3f>;

// tracePolySample with derivatives; the values are tracePolySample's bit for bit.
template <LightType L, MaterialType M, typename Span = SpanPoly<float>>
CAUSTIC_CPU_GPU inline HitDerivative traceSampleDerivative(const TraceParams& p, const Span& span,
                                                           int pi, int pj, float u, float v) {
    return tracePolySample<L, M, Dual3f>(p, span, pi, pj, u, v);
}

// traceSamplePhysics with derivatives, absorption applied (absorbed): every optional effect
// of physics.h is a smooth function of the heights but where total internal reflection cuts
// a sample off (at either face of a slab). The values are those of traceSamplePhysics and
// absorbed, bit for bit.
template <LightType L, MaterialType M, bool Source, bool Slab, typename Span = SpanPoly<float>>
CAUSTIC_CPU_GPU inline HitDerivative traceSamplePhysicsDerivative(const TraceParams& p,
                                                                  const PhysicsParams& x,
                                                                  const Span& span, int pi, int pj,
                                                                  float u, float v,
                                                                  PhysicsRandom r) {
    Dual3f pathMm;
    HitDerivative h =
        traceSamplePhysics<L, M, Source, Slab, Dual3f>(p, x, span, pi, pj, u, v, r, pathMm);
    h.fluxW = absorbed(x, h.fluxW, pathMm);
    return h;
}

// The sample's hit as the splat takes it (values only).
CAUSTIC_CPU_GPU inline Hit hitValue(const HitDerivative& h) {
    return {h.fx.v, h.fy.v, h.fluxW.v};
}

// The change of a hit along a direction of the local variables: dloc = (dz, dzu, dzv).
struct HitTangent {
    float dfx, dfy, dfluxW;
};
CAUSTIC_CPU_GPU inline HitTangent hitTangent(const HitDerivative& h, const float dloc[3]) {
    return {h.fx.d[0] * dloc[0] + h.fx.d[1] * dloc[1] + h.fx.d[2] * dloc[2],
            h.fy.d[0] * dloc[0] + h.fy.d[1] * dloc[1] + h.fy.d[2] * dloc[2],
            h.fluxW.d[0] * dloc[0] + h.fluxW.d[1] * dloc[1] + h.fluxW.d[2] * dloc[2]};
}

// Forward: the change of each pixel a bilinear footprint adds to, along tangent t, through
// add(pixelIndex, dFluxW); the same pixels and border tests as splatFootprint<Bilinear>.
template <typename Add>
CAUSTIC_CPU_GPU inline void splatFootprintTangent(const Footprint& f, const HitTangent& t,
                                                  int width, int height, Add&& add) {
    if (!(f.fluxW > 0.0f)) return;
    const float sx = 1.0f - f.tx, sy = 1.0f - f.ty;
    const float fdx = f.fluxW * t.dfx, fdy = f.fluxW * t.dfy;
    const float d00 = t.dfluxW * (sx * sy) - fdx * sy - fdy * sx;
    const float d10 = t.dfluxW * (f.tx * sy) + fdx * sy - fdy * f.tx;
    const float d01 = t.dfluxW * (sx * f.ty) - fdx * f.ty + fdy * sx;
    const float d11 = t.dfluxW * (f.tx * f.ty) + fdx * f.ty + fdy * f.tx;
    const bool x0in = f.ix >= 0, x1in = f.ix + 1 < width;
    const bool y0in = f.iy >= 0, y1in = f.iy + 1 < height;
    const int base = f.iy * width + f.ix;
    if (y0in && x0in) add(base, d00);
    if (y0in && x1in) add(base + 1, d10);
    if (y1in && x0in) add(base + width, d01);
    if (y1in && x1in) add(base + width + 1, d11);
}

// Adjoint: what the pixel weights get(pixelIndex) (a float or double per pixel) pull back onto
// the sample's hit: a_fx, a_fy (per pixel of displacement) and a_flux (per W).
struct HitAdjoint {
    float afx, afy, afluxW;
};
template <typename Get>
CAUSTIC_CPU_GPU inline HitAdjoint gatherFootprintAdjoint(const Footprint& f, int width, int height,
                                                         Get&& get) {
    // Branch-free, so that a loop of samples vectorises with gathers: every read is of a pixel
    // that exists (pixel 0 stands in for one off the receiver) and counts only where the
    // footprint's pixel is on the receiver and the sample landed.
    const bool landed = f.fluxW > 0.0f;
    const bool x0in = f.ix >= 0, x1in = f.ix + 1 < width;
    const bool y0in = f.iy >= 0, y1in = f.iy + 1 < height;
    const int base = f.iy * width + f.ix;
    const bool in00 = landed && y0in && x0in, in10 = landed && y0in && x1in;
    const bool in01 = landed && y1in && x0in, in11 = landed && y1in && x1in;
    const float g00 = static_cast<float>(get(in00 ? base : 0));
    const float g10 = static_cast<float>(get(in10 ? base + 1 : 0));
    const float g01 = static_cast<float>(get(in01 ? base + width : 0));
    const float g11 = static_cast<float>(get(in11 ? base + width + 1 : 0));
    const float a00 = in00 ? g00 : 0.0f, a10 = in10 ? g10 : 0.0f;
    const float a01 = in01 ? g01 : 0.0f, a11 = in11 ? g11 : 0.0f;
    const float sx = 1.0f - f.tx, sy = 1.0f - f.ty;
    const float aFlux =
        a00 * (sx * sy) + a10 * (f.tx * sy) + a01 * (sx * f.ty) + a11 * (f.tx * f.ty);
    const float aTx = (a10 - a00) * sy + (a11 - a01) * f.ty;
    const float aTy = (a01 - a00) * sx + (a11 - a10) * f.tx;
    return {f.fluxW * aTx, f.fluxW * aTy, aFlux};
}

// a_(z, zu, zv) = G^T (a_fx, a_fy, a_flux), for a sample that landed (fluxW > 0: a dropped
// one's derivatives need not be finite).
CAUSTIC_CPU_GPU inline void localAdjoint(const HitDerivative& h, const HitAdjoint& a,
                                         float out[3]) {
    for (int m = 0; m < 3; ++m)
        out[m] = a.afx * h.fx.d[m] + a.afy * h.fy.d[m] + a.afluxW * h.fluxW.d[m];
}

// The basis weights of sample (u, v) on its span's 16 heights, for z, zu and zv.
struct SpanBasis {
    float bu[4], dbu[4], bv[4], dbv[4];
};
CAUSTIC_CPU_GPU inline SpanBasis spanBasis(float u, float v) {
    SpanBasis s;
    cubicBasis(u, s.bu, s.dbu);
    cubicBasis(v, s.bv, s.dbv);
    return s;
}

// Adds a_(z, zu, zv) onto the span's 16 heights: out[4 b + a] += d(z, zu, zv)/dh_ab . aLoc.
template <typename Acc>
CAUSTIC_CPU_GPU inline void scatterToSpan(const SpanBasis& s, const float aLoc[3], Acc out[16]) {
    for (int b = 0; b < 4; ++b) {
        const float rowZ = aLoc[0] * s.bv[b] + aLoc[2] * s.dbv[b];
        const float rowU = aLoc[1] * s.bv[b];
        for (int a = 0; a < 4; ++a) out[4 * b + a] += rowZ * s.bu[a] + rowU * s.dbu[a];
    }
}

// The same for a patch of either shape (its window's 16 heights, SurfaceGrid): a B-spline span or a
// facet through the span's basis, a mesh patch through its triangles.
template <PatchShape Sh, typename Acc>
CAUSTIC_CPU_GPU inline void scatterToWindow(const TraceParams& p, float u, float v,
                                            const float aLoc[3], Acc out[16]) {
    if constexpr (Sh == PatchShape::Triangles)
        scatterToMeshWindow(p.smoothShading, u, v, aLoc, out);
    else
        scatterToSpan(spanBasis(u, v), aLoc, out);
}

}  // namespace caustic
