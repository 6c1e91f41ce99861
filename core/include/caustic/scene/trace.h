// The forward model of one light sample (paper, section 5), written once for CPU and GPU.
//
// A sample is a point on a patch: it is connected to the light, refracted or reflected,
// intersected with the receiver plane and carries the flux of Eq. 4,
//   point light:        flux = I * |n . d| / r^3 / N      (= I |n| |n^.d^| / r^2 / N)
//   directional light:  flux = E * |n . D| / N            (= E |n| |n^.D| / N)
// where n = dP/du x dP/dv is the unnormalised normal (its length is the area element in mm^2
// per unit of patch parameter area), d = P - L, r = |d|, and N the samples per patch. Times
// the reflectance for a mirror. No self-occlusion and a single bounce, as in the paper;
// total internal reflection drops the sample.
#pragma once

#include <cmath>
#include <type_traits>

#include "caustic/base/config.h"
#include "caustic/base/dual.h"
#include "caustic/base/vec.h"
#include "caustic/scene/optics.h"
#include "caustic/scene/surface.h"

namespace caustic {

enum class LightType : int { Point = 0, Directional = 1 };
enum class MaterialType : int { Refractive = 0, Reflective = 1 };
enum class SplatKind : int { Nearest = 0, Bilinear = 1 };

// Everything a sample needs besides the heights. Plain data (habit 2).
//
// Positions are in the scene's local frame: relative to (frameCoordinateMm of the aperture's
// centre in x and y, the grid's zFrameMm in z), subtracted in double on the host. Heights reach
// the float arithmetic through the span's power form (makeSpanPoly with zFrameMm) or through
// heightInFrame, also subtracted in double. Float then resolves a scene anywhere: a 100 mm
// surface 100 m above the origin keeps the 1e-8 mm resolution it has at z = 0, where plain
// float positions would resolve 8e-3 mm. Scenes near the origin have the frame at the origin
// and are computed exactly as without it.
struct TraceParams {
    // light
    Vec3f lightPosMm{0, 0, 0};    // point light
    float intensityWPerSr = 0;    // point light
    Vec3f lightDir{0, 0, -1};     // directional light: unit propagation direction
    float irradianceWPerMm2 = 0;  // directional light, measured across the beam
    // material
    float eta = 1;          // ior_outside / ior (refractive)
    float reflectance = 1;  // reflective
    // surface layout: the patches' corner and pitch, the window grid the patches read their
    // heights from (surface.h's SurfaceGrid::windowNx, windowNy, windowStep) and what it holds
    float x0Mm = 0, y0Mm = 0, hxMm = 1, hyMm = 1;
    int nx = 4, ny = 4;
    int windowStep = 1;
    SurfaceKind kind = SurfaceKind::BSpline;
    bool smoothShading = false;
    // receiver: the plane through receiverCornerMm with unit normal receiverNormal; pixel
    // (col, row) counts columns along the unit axis receiverU and rows against receiverV from
    // the corner, the rectangle's -u, +v corner (scene.h's Receiver). A "z" scene's plane has
    // normal +z, u = +x, v = +y and the corner (x0, y1, z): then the zero components of the
    // axes add nothing and every hit is computed exactly as on the plane z = const.
    Vec3f receiverCornerMm{0, 0, 0};
    Vec3f receiverNormal{0, 0, 1};
    Vec3f receiverU{1, 0, 0}, receiverV{0, 1, 0};
    float pixelsPerMmU = 1, pixelsPerMmV = 1;
    int width = 1, height = 1;
    float invSamples = 1;  // 1 / samples per patch
    double zFrameMm = 0;   // the frame's height in scene coordinates
};

// The first window height of patch (pi, pj) (SurfaceGrid::windowStart).
CAUSTIC_CPU_GPU inline int windowStart(const TraceParams& p, int pi, int pj) {
    return p.windowStep * (pj * p.nx + pi);
}

// Coefficient k of patch form of the window starting at w[0] (stride p.nx): the span's power form
// (kSpanPolyCoefficients of them) or the mesh patch's (kMeshPatchCoefficients), heights in the
// frame zFrameMm. One thread each in the CUDA kernels.
template <PatchShape Sh, typename T, typename H>
CAUSTIC_CPU_GPU inline T patchCoefficient(const TraceParams& p, const H* w, double zFrameMm,
                                          int k) {
    if constexpr (Sh == PatchShape::Triangles)
        return meshPatchCoefficient<T>(w, p.nx, zFrameMm, p.smoothShading, k);
    else
        return spanPolyCoefficient<T>(w, p.nx, zFrameMm, k);
}
template <PatchShape Sh>
inline constexpr int kPatchCoefficients =
    Sh == PatchShape::Triangles ? kMeshPatchCoefficients : kSpanPolyCoefficients;

// The patch form a shape is evaluated in: SpanPoly or TrianglePair (evalSpanPoly takes both).
template <PatchShape Sh, typename T>
struct PatchFormOf {
    using type = SpanPoly<T>;
};
template <typename T>
struct PatchFormOf<PatchShape::Triangles, T> {
    using type = TrianglePair<T>;
};
template <PatchShape Sh, typename T = float>
using PatchForm = typename PatchFormOf<Sh, T>::type;

// The patch form of the window at w (stride p.nx), heights in the frame zFrameMm.
template <PatchShape Sh, typename T, typename H>
CAUSTIC_CPU_GPU inline void makePatchForm(const TraceParams& p, const H* w, double zFrameMm,
                                          PatchForm<Sh, T>& out) {
    if constexpr (Sh == PatchShape::Triangles)
        makeMeshPatch(w, p.nx, zFrameMm, p.smoothShading, out);
    else
        makeSpanPoly(w, p.nx, zFrameMm, out);
}

// The patch form from its coefficients in patchCoefficient's order (the CUDA kernels keep them in
// shared memory).
template <PatchShape Sh>
CAUSTIC_CPU_GPU inline void patchFormFromCoefficients(const float* s, PatchForm<Sh>& out) {
    if constexpr (Sh == PatchShape::Triangles) {
        for (int t = 0; t < kMeshPatchCoefficients; ++t) out.c[t] = s[t];
    } else {
        for (int t = 0; t < 16; ++t) out.a[t] = s[t];
        for (int t = 0; t < 12; ++t) out.du[t] = s[16 + t];
    }
}

// A control height (mm, scene coordinates) in the frame, as the float arithmetic takes it.
CAUSTIC_CPU_GPU inline float heightInFrame(const TraceParams& p, double heightMm) {
    return static_cast<float>(heightMm - p.zFrameMm);
}

// Where a sample lands, in continuous pixel coordinates (fx: columns from the -x edge,
// fy: rows from the +y edge), with its flux in W. fluxW == 0 means the sample is dropped.
// T is float, or a dual number (dual.h) that also carries the derivatives.
template <typename T>
struct HitT {
    T fx, fy, fluxW;
};
using Hit = HitT<float>;

// A sample point on the surface as the light sees it. The vectors are not normalised (see
// optics.h); the scalars carry what the normalisation would have given.
template <typename T>
struct IncidenceT {
    Vec3<T> pointMm;  // P
    Vec3<T> normal;   // n = dP/du x dP/dv (+z side); |n| is the area element
    Vec3<T> dir;      // propagation direction of the incoming light: P - L, or D (unit)
    T nDotDir;        // n . dir
    T invNormDir;     // 1 / (|n| |dir|): cos(incidence) = |nDotDir| * invNormDir
    T dirPerNormal;   // |dir| / |n|
    T fluxW;          // flux the sample carries onto the surface (Eq. 4 over N)
};
using Incidence = IncidenceT<float>;

// The incidence at the surface point P whose span derivatives are zu = dz/du and zv = dz/dv
// (mm per unit of the span parameter). Three correctly rounded square roots or divisions for a
// point light (|n|, r, 1/(|n| r)), two for a directional one. The one definition of Eq. 4: T is
// float for the renderers, Dual3f for the derivatives with respect to (z, zu, zv).
template <LightType L, typename T>
CAUSTIC_CPU_GPU inline IncidenceT<T> illuminateAt(const TraceParams& p, Vec3<T> P, T zu, T zv) {
    // dP/du = (hx, 0, zu), dP/dv = (0, hy, zv): n = (-hy zu, -hx zv, hx hy).
    // The vectors are not const: GCC does not split a const aggregate built by a call into
    // scalars, and a loop of dual-number samples then does not vectorise.
    Vec3<T> n{-p.hyMm * zu, -p.hxMm * zv, T(p.hxMm * p.hyMm)};
    const T nLen = gsqrt(dotFused(n, n));
    if constexpr (L == LightType::Point) {
        Vec3<T> toP = P - p.lightPosMm;
        const T r2 = dotFused(toP, toP);
        const T r = gsqrt(r2);
        const T invNR = 1.0f / (nLen * r);  // never overflows where r2 does not
        const T invR = invNR * nLen;
        const T dn = dotFused(n, toP);
        // I |n| |n^.d^| / r^2 / N
        const T flux =
            (p.intensityWPerSr * p.invSamples) * ((gabs(dn) * invNR) * (nLen * (invR * invR)));
        return {P, n, toP, dn, invNR, r2 * invNR, flux};
    } else {
        const T invN = 1.0f / nLen;
        const T dn = dotFused(n, p.lightDir);
        // E |n| |n^.D| / N = E |n . D| / N
        const T flux = (p.irradianceWPerMm2 * p.invSamples) * gabs(dn);
        return {P, n, liftVec<T>(p.lightDir), dn, invN, invN, flux};
    }
}

// Sample (u, v) of patch (pi, pj), whose span is `span` in power form in the frame
// (makeSpanPoly with p.zFrameMm). T = Dual3f: the derivatives with respect to the sample's
// height z, zu and zv (variables 0, 1, 2), which depend linearly on the span's 16 control
// heights (sample_derivative.h). S: the span's and the sample point's precision (float in the
// renderers; double for reference computations, T = double).
// `span` is a SpanPoly<S> or a TrianglePair<S> (a mesh patch): whatever evalSpanPoly takes.
template <LightType L, typename T = float, typename S = float, typename Span = SpanPoly<S>>
CAUSTIC_CPU_GPU inline IncidenceT<T> illuminatePoly(const TraceParams& p, const Span& span, int pi,
                                                    int pj, S u, S v) {
    const SpanSample<S> s = evalSpanPoly(span, u, v);
    using C = ScalarOf<S>;  // the constants as plain numbers (broadcast into lanes)
    const S x = mulAdd(static_cast<C>(pi) + u, static_cast<C>(p.hxMm), static_cast<C>(p.x0Mm));
    const S y = mulAdd(static_cast<C>(pj) + v, static_cast<C>(p.hyMm), static_cast<C>(p.y0Mm));
    if constexpr (IsDual<T>::value) {
        return illuminateAt<L, T>(p, Vec3<T>{T(x), T(y), T::variable(s.z, 0)}, T::variable(s.zu, 1),
                                  T::variable(s.zv, 2));
    } else {
        return illuminateAt<L, T>(p, Vec3<T>{x, y, s.z}, s.zu, s.zv);
    }
}

// The ray P + t out (out of any length) meets the receiver plane at this t: n . (C - P) / n . out
// for the plane through C with normal n; the path length from P is t |out|. On a "z" plane
// ((0, 0, 1) . v = v.z exactly) it is (z - P.z) / out.z to the bit.
template <typename T>
CAUSTIC_CPU_GPU inline T receiverRayParameter(const TraceParams& p, Vec3<T> pointMm, Vec3<T> out) {
    return -dotFused(pointMm - p.receiverCornerMm, p.receiverNormal) /
           dotFused(out, p.receiverNormal);
}

// Where that ray lands, carrying fluxW; only forward hits (t > 0) count, from either side of
// the plane. The flux a sample carries is its Eq. 4 weight whatever the receiver's
// orientation: the irradiance of a pixel, flux over the pixel's area in the plane, then
// holds the plane's cosine and distance falloff (cos(theta) / d^2 of a point source) through
// the density of the hits, as in the paper's light tracing.
template <typename T>
CAUSTIC_CPU_GPU inline HitT<T> receiverHit(const TraceParams& p, Vec3<T> pointMm, Vec3<T> out, T t,
                                           T fluxW) {
    const Vec3<T> hitMm{mulAdd(t, out.x, pointMm.x), mulAdd(t, out.y, pointMm.y),
                        mulAdd(t, out.z, pointMm.z)};
    const Vec3<T> fromCorner = hitMm - p.receiverCornerMm;
    return {dotFused(fromCorner, p.receiverU) * p.pixelsPerMmU,
            -dotFused(fromCorner, p.receiverV) * p.pixelsPerMmV, gselect(t > 0.0f, fluxW, T(0.0f))};
}

// Traces sample (u, v) of patch (pi, pj) to the receiver; `span` and T as for illuminatePoly.
template <LightType L, MaterialType M, typename T = float, typename S = float,
          typename Span = SpanPoly<S>>
CAUSTIC_CPU_GPU inline HitT<T> tracePolySample(const TraceParams& p, const Span& span, int pi,
                                               int pj, S u, S v) {
    IncidenceT<T> in = illuminatePoly<L, T, S>(p, span, pi, pj, u, v);
    T flux = in.fluxW;
    Vec3<T> out;  // along the outgoing ray, any length
    if constexpr (M == MaterialType::Reflective) {
        out = reflectScaled(in.dir, in.normal, in.nDotDir, in.invNormDir, in.dirPerNormal);
        flux = flux * p.reflectance;
    } else {
        MaskOf<T> ok;
        out = refractScaled(in.dir, in.normal, in.nDotDir, in.invNormDir, in.dirPerNormal, T(p.eta),
                            ok);
        flux = gselect(ok, flux, T(0.0f));
    }
    return receiverHit(p, in.pointMm, out, receiverRayParameter(p, in.pointMm, out), flux);
}

// The same from control heights in the frame (heightInFrame, as sampleFluxBoundW takes them):
// `span` points at the patch's first control height and `stride` is the distance between its
// rows (the whole grid: heights + pj*nx + pi, stride nx). Builds the power form on every call:
// for tests and one-off samples, not for loops (the renderers build it once per patch, from
// the scene's heights and p.zFrameMm).
template <LightType L, typename H>
CAUSTIC_CPU_GPU inline Incidence illuminateSpan(const TraceParams& p, const H* span, int stride,
                                                int pi, int pj, float u, float v) {
    SpanPoly<float> poly;
    makeSpanPoly(span, stride, 0.0, poly);
    return illuminatePoly<L>(p, poly, pi, pj, u, v);
}

template <LightType L, MaterialType M, typename H>
CAUSTIC_CPU_GPU inline Hit traceSpanSample(const TraceParams& p, const H* span, int stride, int pi,
                                           int pj, float u, float v) {
    SpanPoly<float> poly;
    makeSpanPoly(span, stride, 0.0, poly);
    return tracePolySample<L, M>(p, poly, pi, pj, u, v);
}

// Sample (u, v) of patch (pi, pj). `heights` is the nx*ny control grid in the frame, x fastest.
template <LightType L, typename H>
CAUSTIC_CPU_GPU inline Incidence illuminate(const TraceParams& p, const H* heights, int pi, int pj,
                                            float u, float v) {
    return illuminateSpan<L>(p, heights + pj * p.nx + pi, p.nx, pi, pj, u, v);
}

template <LightType L, MaterialType M, typename H>
CAUSTIC_CPU_GPU inline Hit traceSample(const TraceParams& p, const H* heights, int pi, int pj,
                                       float u, float v) {
    return traceSpanSample<L, M>(p, heights + pj * p.nx + pi, p.nx, pi, pj, u, v);
}

// Calls f(light, material, splat) with the scene's three features as compile-time constants
// (std::integral_constant; `decltype(light)::value` is the LightType), so that every
// combination runs its own specialisation and a feature a scene lacks costs nothing. Host
// code: the renderers' dispatch (CPU chunks, CUDA kernel launches).
template <typename F>
inline void withSceneFeatures(LightType l, MaterialType m, SplatKind s, F&& f) {
    auto splat = [&](auto lc, auto mc) {
        if (s == SplatKind::Nearest)
            f(lc, mc, std::integral_constant<SplatKind, SplatKind::Nearest>{});
        else
            f(lc, mc, std::integral_constant<SplatKind, SplatKind::Bilinear>{});
    };
    auto material = [&](auto lc) {
        if (m == MaterialType::Refractive)
            splat(lc, std::integral_constant<MaterialType, MaterialType::Refractive>{});
        else
            splat(lc, std::integral_constant<MaterialType, MaterialType::Reflective>{});
    };
    if (l == LightType::Point)
        material(std::integral_constant<LightType, LightType::Point>{});
    else
        material(std::integral_constant<LightType, LightType::Directional>{});
}

// Calls f(shape) with the patch shape as a compile-time constant, as withSceneFeatures does.
template <typename F>
inline void withPatchShape(PatchShape sh, F&& f) {
    if (sh == PatchShape::Triangles)
        f(std::integral_constant<PatchShape, PatchShape::Triangles>{});
    else
        f(std::integral_constant<PatchShape, PatchShape::Bicubic>{});
}

// Where a hit's flux goes on the receiver. Nearest (the paper): pixel (ix, iy). Bilinear: a
// tent footprint one pixel wide, the 2x2 block whose top-left pixel is (ix, iy), with tx and
// ty the shares of column ix+1 and row iy+1; the image is then a continuous (piecewise
// bilinear) function of the hit position. fluxW == 0: nothing lands (dropped, or off the
// receiver); flux of a bilinear footprint hanging over the border is lost there.
struct Footprint {
    int ix, iy;
    float tx, ty;
    float fluxW;
};

template <SplatKind S>
CAUSTIC_CPU_GPU inline Footprint footprint(const Hit& h, int width, int height) {
    const float w = static_cast<float>(width), ht = static_cast<float>(height);
    // Clamp before converting so that far-off hits never overflow the integer conversion.
    if constexpr (S == SplatKind::Nearest) {
        const bool in = h.fluxW > 0.0f && h.fx >= 0.0f && h.fx < w && h.fy >= 0.0f && h.fy < ht;
        const float fx = in ? h.fx : 0.0f, fy = in ? h.fy : 0.0f;
        return {static_cast<int>(fx), static_cast<int>(fy), 0.0f, 0.0f, in ? h.fluxW : 0.0f};
    } else {
        const float gx = h.fx - 0.5f, gy = h.fy - 0.5f;
        const bool in = h.fluxW > 0.0f && gx > -1.0f && gx < w && gy > -1.0f && gy < ht;
        const float fx0 = std::floor(in ? gx : 0.0f), fy0 = std::floor(in ? gy : 0.0f);
        return {static_cast<int>(fx0), static_cast<int>(fy0), in ? gx - fx0 : 0.0f,
                in ? gy - fy0 : 0.0f, in ? h.fluxW : 0.0f};
    }
}

// True when all of the footprint lies on the receiver (no border checks needed).
template <SplatKind S>
CAUSTIC_CPU_GPU inline bool footprintInterior(const Footprint& f, int width, int height) {
    if constexpr (S == SplatKind::Nearest) {
        return true;  // a landed nearest footprint is always on the receiver
    } else {
        return f.ix >= 0 && f.iy >= 0 && f.ix + 1 < width && f.iy + 1 < height;
    }
}

// Deposits a footprint through add(pixelIndex, fluxW).
template <SplatKind S, typename Add>
CAUSTIC_CPU_GPU inline void splatFootprint(const Footprint& f, int width, int height, Add&& add) {
    if (!(f.fluxW > 0.0f)) return;
    if constexpr (S == SplatKind::Nearest) {
        add(f.iy * width + f.ix, f.fluxW);
    } else {
        const float w00 = (1.0f - f.tx) * (1.0f - f.ty), w10 = f.tx * (1.0f - f.ty);
        const float w01 = (1.0f - f.tx) * f.ty, w11 = f.tx * f.ty;
        const bool x0in = f.ix >= 0, x1in = f.ix + 1 < width;
        const bool y0in = f.iy >= 0, y1in = f.iy + 1 < height;
        const int base = f.iy * width + f.ix;
        if (y0in && x0in) add(base, f.fluxW * w00);
        if (y0in && x1in) add(base + 1, f.fluxW * w10);
        if (y1in && x0in) add(base + width, f.fluxW * w01);
        if (y1in && x1in) add(base + width + 1, f.fluxW * w11);
    }
}

// The pixel box a set of footprints adds to: columns x0..x1 and rows y0..y1 of the receiver
// (empty while x1 < x0). A buffer over the box, row-major, is a sub-image: a footprint moved
// into it (inBox) and splatted against the box's size adds the same fluxes to the same pixels,
// border tests included, as the footprint against the receiver. The CUDA kernel's shared
// window is such a buffer (a box of a patch's caustic is far smaller than the rows it spans).
struct PixelBox {
    int x0 = 2147483647, x1 = -1, y0 = 2147483647, y1 = -1;
    CAUSTIC_CPU_GPU bool empty() const { return x1 < x0 || y1 < y0; }
    CAUSTIC_CPU_GPU int columns() const { return x1 - x0 + 1; }
    CAUSTIC_CPU_GPU int rows() const { return y1 - y0 + 1; }
    CAUSTIC_CPU_GPU int pixels() const { return columns() * rows(); }
};

// Grows `box` to hold every pixel splatFootprint may add f to.
template <SplatKind S>
CAUSTIC_CPU_GPU inline void growPixelBox(PixelBox& box, const Footprint& f, int width, int height) {
    if (!(f.fluxW > 0.0f)) return;
    constexpr int far = S == SplatKind::Bilinear ? 1 : 0;  // the 2x2 block's second column, row
    const int xa = f.ix > 0 ? f.ix : 0, ya = f.iy > 0 ? f.iy : 0;
    const int xb = f.ix + far < width ? f.ix + far : width - 1;
    const int yb = f.iy + far < height ? f.iy + far : height - 1;
    box.x0 = xa < box.x0 ? xa : box.x0;
    box.x1 = xb > box.x1 ? xb : box.x1;
    box.y0 = ya < box.y0 ? ya : box.y0;
    box.y1 = yb > box.y1 ? yb : box.y1;
}

// The footprint in the box's coordinates; splat it with width box.columns(), height box.rows().
CAUSTIC_CPU_GPU inline Footprint inBox(Footprint f, const PixelBox& box) {
    f.ix -= box.x0;
    f.iy -= box.y0;
    return f;
}

// Deposits a hit's flux into an accumulation buffer of width*height pixels.
template <SplatKind S, typename Add>
CAUSTIC_CPU_GPU inline void splat(const Hit& h, int width, int height, Add&& add) {
    splatFootprint<S>(footprint<S>(h, width, height), width, height, add);
}

}  // namespace caustic
