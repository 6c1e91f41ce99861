// Physics beyond the paper, each off unless the scene asks for it (docs/scene-format.md):
//   Fresnel      a refractor transmits 1 - R(theta) of each sample's flux, a reflector
//                (a bare dielectric of index `ior`) reflects R(theta), unpolarised light;
//   absorption   Beer-Lambert in the medium of index `ior` between surface and receiver:
//                exp(-alpha * path length);
//   dispersion   each sample carries one of K wavelengths (equal shares), with the Cauchy
//                index n(lambda) = ior + B (1/lambda^2 - 1/lambda_d^2), lambda_d = 587.6 nm;
//   extended     a point light becomes a uniformly glowing ball of radius R (isotropic
//   source       emission from every point of its volume, intensity I in total);
//   slab         a refractor is a plate of glass: the designed surface is its top face and the
//                plane z = bottom its flat bottom face, where the light refracts a second time,
//                into the index below it, on its way to the receiver. Absorption then acts in
//                the glass only, Fresnel at both faces.
// The renderer is specialised on whether any of them is on (cpu_renderer.cpp): a scene that
// asks for none runs the paper's sample loop unchanged. Written once for CPU and GPU (habit 1);
// the CUDA renderer does not run them yet and refuses such scenes (backend.h).
#pragma once

#include <cmath>
#include <cstdint>

#include "caustic/base/config.h"
#include "caustic/scene/sampling.h"
#include "caustic/scene/trace.h"

namespace caustic {

inline constexpr int kMaxWavelengths = 8;
inline constexpr double kCauchyReferenceNm = 587.6;  // the helium d line: `ior` is given there

// The optional physics of a scene as plain data for the samples (makePhysicsParams).
struct PhysicsParams {
    bool fresnel = false;
    float absorptionPerMm = 0;  // 0: none
    int wavelengths = 0;        // 0: none (the scene's single index); else etas[0..K)
    float etas[kMaxWavelengths] = {};
    float lightRadiusMm = 0;  // 0: a point
    float fresnelEta = 1;     // a reflector's ior_outside / ior (fresnel only)
    // A refractor's flat bottom face (slab): the plane z = slabBottomMm in the frame (trace.h),
    // below the surface and above the receiver; slabEta = ior / ior_below for the scene's index,
    // slabEtas[k] the same for wavelength k (dispersion changes the glass, not the air).
    bool slab = false;
    float slabBottomMm = 0;
    float slabEta = 1;
    float slabEtas[kMaxWavelengths] = {};
    CAUSTIC_CPU_GPU bool any() const {
        return fresnel || absorptionPerMm > 0 || wavelengths > 0 || lightRadiusMm > 0 || slab;
    }
};

// Unpolarised Fresnel reflectance of a dielectric interface for light arriving at cos(theta_i)
// = cosi from index n1 into n2, eta = n1 / n2; 1 beyond the critical angle. At normal
// incidence ((n1 - n2) / (n1 + n2))^2.
template <typename T>
CAUSTIC_CPU_GPU inline T fresnelReflectance(T cosi, T eta) {
    const T sin2t = eta * eta * (T(1) - cosi * cosi);
    const bool tir = sin2t >= T(1);
    const T cost = gsqrt(gselect(tir, T(0), T(1) - sin2t));
    const T rs = (eta * cosi - cost) / (eta * cosi + cost);
    const T rp = (cosi - eta * cost) / (cosi + eta * cost);
    return gselect(tir, T(1), T(0.5) * (rs * rs + rp * rp));
}

// Four uniform numbers in [0, 1) for sample i of a patch, independent of the sample's (u, v)
// (the Hammersley points would correlate a wavelength or a source point with the position).
struct PhysicsRandom {
    float a, b, c, w;  // a, b, c: the source point; w: the wavelength
};
// The key of a patch's numbers (once per patch), then sample i's: the source point's only for
// an extended source, the wavelength's only for dispersion (0 otherwise, no hash spent).
CAUSTIC_CPU_GPU inline std::uint32_t physicsKey(std::uint32_t seed, int patch) {
    return hash32(seed ^ hash32(static_cast<std::uint32_t>(patch) * 0x27D4EB2Fu + 0x165667B1u));
}
CAUSTIC_CPU_GPU inline PhysicsRandom physicsRandom(std::uint32_t key, int i, bool source,
                                                   bool wavelength) {
    const std::uint32_t k = key + 4u * static_cast<std::uint32_t>(i);
    const float a = source ? hashToUnit(hash32(k)) : 0.0f;
    const float b = source ? hashToUnit(hash32(k + 1u)) : 0.0f;
    const float c = source ? hashToUnit(hash32(k + 2u)) : 0.0f;
    const float w = wavelength ? hashToUnit(hash32(k + 3u)) : 0.0f;
    return {a, b, c, w};
}

// The flux of a hit after absorption over its path from the surface (traceSamplePhysics).
template <typename T>
CAUSTIC_CPU_GPU inline T absorbed(const PhysicsParams& x, T fluxW, T pathMm) {
    return x.absorptionPerMm > 0 ? fluxW * gexp(-x.absorptionPerMm * pathMm) : fluxW;
}

// The part of a physics sample after its incidence `in` (illuminatePoly with `p`): the outgoing
// ray, Fresnel, the receiver; `eta` the sample's index ratio (its wavelength's), `etaBelow` its
// ratio at a slab's bottom face (Slab only). Fresnel is computed either way and selected, so
// that a loop around it has no branch. pathMm: the path in the medium of index `ior`, from the
// surface to the receiver, or with a slab to its bottom face.
template <MaterialType M, bool Slab, typename T>
CAUSTIC_CPU_GPU inline HitT<T> leavePhysicsSample(const TraceParams& p, const PhysicsParams& x,
                                                  const IncidenceT<T>& in, float eta,
                                                  float etaBelow, T& pathMm) {
    T flux = in.fluxW;
    Vec3<T> out;  // along the outgoing ray, |out| = |in.dir| (optics.h)
    const T cosi = gabs(in.nDotDir) * in.invNormDir;
    if constexpr (M == MaterialType::Reflective) {
        out = reflectScaled(in.dir, in.normal, in.nDotDir, in.invNormDir, in.dirPerNormal);
        const T fr = fresnelReflectance(cosi, T(x.fresnelEta));
        flux = flux * gselect(x.fresnel, fr, T(p.reflectance));
    } else {
        bool ok;
        out = refractScaled(in.dir, in.normal, in.nDotDir, in.invNormDir, in.dirPerNormal, T(eta),
                            ok);
        flux = gselect(ok, flux, T(0.0f));
        const T fr = fresnelReflectance(cosi, T(eta));
        flux = flux * gselect(x.fresnel, 1.0f - fr, T(1.0f));
        if constexpr (Slab) {
            // Down to the bottom face z = b: P + s out with s = (b - P.z) / out.z, forward only
            // (s <= 0: the ray goes up, or the surface has sunk below the face). The vectors are
            // not const, as in trace.h: GCC keeps a loop of dual numbers scalar otherwise.
            const T s = (T(x.slabBottomMm) - in.pointMm.z) / out.z;
            const T outLen = gsqrt(dotFused(out, out));
            Vec3<T> exitMm{mulAdd(s, out.x, in.pointMm.x), mulAdd(s, out.y, in.pointMm.y),
                           T(x.slabBottomMm)};
            bool through;
            Vec3<T> below = refractHorizontal(out, T(etaBelow), through);  // |below| = |out|
            const T frBelow = fresnelReflectance(gabs(out.z) / outLen, T(etaBelow));
            flux = flux * gselect(x.fresnel, 1.0f - frBelow, T(1.0f));
            flux = gselect(through && s > 0.0f, flux, T(0.0f));
            pathMm = gselect(s > 0.0f, s, T(0.0f)) * outLen;
            return receiverHit(p, exitMm, below, receiverRayParameter(p, exitMm, below), flux);
        }
    }
    const T t = receiverRayParameter(p, in.pointMm, out);
    pathMm = gselect(t > 0.0f, t, T(0.0f)) * gsqrt(dotFused(out, out));
    return receiverHit(p, in.pointMm, out, t, flux);
}

// tracePolySample with the optional physics of `x`; the same landing point and flux as
// tracePolySample<L, M> when x.any() is false. `span` as for illuminatePoly; `r` picks the
// wavelength and the source point. Absorption is left to the caller: pathMm is the sample's
// path in the medium of index `ior` (leavePhysicsSample) and absorbed(x, hit.fluxW, pathMm) its
// flux (the exp, a library call, stays out of the loop that traces). Source = false ignores an
// extended source; then there is no library call and no branch, and a loop of samples around
// it vectorises. Slab: x.slab, the refractor's bottom face (false ignores it).
template <LightType L, MaterialType M, bool Source, bool Slab, typename T = float,
          typename S = float, typename Span = SpanPoly<S>>
CAUSTIC_CPU_GPU inline HitT<T> traceSamplePhysics(const TraceParams& p, const PhysicsParams& x,
                                                  const Span& span, int pi, int pj, S u, S v,
                                                  PhysicsRandom r, T& pathMm) {
    // The wavelength's index by a select per wavelength rather than an indexed load.
    int k = static_cast<int>(r.w * static_cast<float>(x.wavelengths));
    k = k < x.wavelengths - 1 ? k : x.wavelengths - 1;
    float eta = p.eta, etaBelow = x.slabEta;
    for (int j = 0; j < kMaxWavelengths; ++j) eta = j == k && j < x.wavelengths ? x.etas[j] : eta;
    if constexpr (Slab) {
        for (int j = 0; j < kMaxWavelengths; ++j)
            etaBelow = j == k && j < x.wavelengths ? x.slabEtas[j] : etaBelow;
    }
    if constexpr (L == LightType::Point && Source) {
        if (x.lightRadiusMm > 0) {
            // A uniform point of the ball: radius R cbrt(a), direction from (b, c).
            const float rad = x.lightRadiusMm * std::cbrt(r.a);
            const float cz = 1.0f - 2.0f * r.b, sz = std::sqrt(std::fmax(0.0f, 1.0f - cz * cz));
            const float phi = 6.2831853f * r.c;
            TraceParams q = p;
            q.lightPosMm =
                q.lightPosMm + Vec3f{rad * sz * std::cos(phi), rad * sz * std::sin(phi), rad * cz};
            return leavePhysicsSample<M, Slab, T>(
                q, x, illuminatePoly<L, T, S>(q, span, pi, pj, u, v), eta, etaBelow, pathMm);
        }
    }
    return leavePhysicsSample<M, Slab, T>(p, x, illuminatePoly<L, T, S>(p, span, pi, pj, u, v), eta,
                                          etaBelow, pathMm);
}

}  // namespace caustic
