// Lanes of samples: the number type the CPU sample loops pass to the shared physics (trace.h,
// optics.h, bspline.h, mesh_patch.h) so that one call traces kLanes samples at once, vectorised
// by construction rather than left to the auto-vectoriser. CPU only: the CUDA kernels never
// include it (one thread is one sample there).
//
// FloatLanes is kLanes floats in a GCC vector; every operation is the float operation of each
// lane (+, -, *, / and sqrt correctly rounded, mulAdd one fused multiply-add), so a sample traced
// in a lane gets the same bits as the same sample traced as a float. Comparisons give a
// MaskLanes (all bits set in a true lane), and gselect with a mask picks per lane: the branches
// of the scalar code are selects already (habit 2), so the same source serves both.
//
// Instruction sets: whatever the function that inlines these is compiled for. The renderers'
// block functions carry CAUSTIC_SIMD_CLONES (below): where the build's baseline lacks AVX2 and
// FMA (CAUSTIC_NATIVE=OFF: plain x86-64), GCC builds each such function three times, for
// x86-64-v4 (AVX-512: 32 vector registers, which the dual-number trace of the derivative
// passes needs not to spill), x86-64-v3 (AVX2, FMA) and the baseline, and picks one at load
// time by the CPU (an ifunc). The operations below then become vfmadd*ps, vsqrtps, vblendvps
// on 8 lanes, and in the baseline clone two SSE halves with libm's fma. A -march=native build
// compiles them once, for itself.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <cstring>
#include <utility>

#include "caustic/base/dual.h"
#include "caustic/base/vec.h"
#include "caustic/scene/trace.h"  // SplatKind

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !(defined(__AVX2__) && defined(__FMA__))
#define CAUSTIC_SIMD_CLONES \
    __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define CAUSTIC_SIMD_CLONES
#endif

// The lanes' names carry the instruction set their file is compiled for (an inline namespace,
// invisible in the source): FloatLanes arguments travel in registers in an AVX file and in
// memory in a plain x86-64 one, so two files compiled differently must not share one copy of
// an inline function that takes them. CMake compiles every file for the engine's instruction
// set (caustic_opt); this keeps a file that is not from linking to a copy it cannot call.
#if defined(__AVX512F__)
#define CAUSTIC_LANES_ISA lanes_avx512
#elif defined(__AVX__)
#define CAUSTIC_LANES_ISA lanes_avx
#else
#define CAUSTIC_LANES_ISA lanes_base
#endif

namespace caustic {
inline namespace CAUSTIC_LANES_ISA {

// 8 floats: one AVX2 register. A wider lane (16) splits into two registers on AVX2.
inline constexpr int kLanes = 8;

// n samples rounded up to whole lanes.
constexpr int roundUpToLanes(int n) {
    return (n + kLanes - 1) / kLanes * kLanes;
}

struct MaskLanes {
    using V = int __attribute__((vector_size(4 * kLanes)));
    V m;  // -1 (all bits) in a true lane, 0 in a false one

    friend MaskLanes operator&&(MaskLanes a, MaskLanes b) { return {a.m & b.m}; }
    friend MaskLanes operator||(MaskLanes a, MaskLanes b) { return {a.m | b.m}; }
    friend MaskLanes operator!(MaskLanes a) { return {~a.m}; }
    bool lane(int i) const { return m[i] != 0; }
};

struct FloatLanes {
    using V = float __attribute__((vector_size(4 * kLanes)));
    V v;

    FloatLanes() = default;
    // Every lane x: constants and scalars mix with lanes as they do with Dual (implicitly).
    FloatLanes(float x) : v(splat(x, std::make_integer_sequence<int, kLanes>{})) {}  // NOLINT
    // An index (a patch's column or row), as static_cast<float> would convert it.
    template <std::integral I>
    explicit FloatLanes(I x) : FloatLanes(static_cast<float>(x)) {}
    static FloatLanes of(V x) {
        FloatLanes r;
        r.v = x;
        return r;
    }
    static FloatLanes load(const float* p) {
        FloatLanes r;
        std::memcpy(&r.v, p, sizeof r.v);
        return r;
    }
    void store(float* p) const { std::memcpy(p, &v, sizeof v); }
    float lane(int i) const { return v[i]; }
    // {x, x, ..., x}: GCC makes one broadcast of it. (Not V{} + x, an addition that turns -0
    // into +0, nor stores lane by lane, which leave the fused multiply-adds around it scalar.)
    template <int... I>
    static V splat(float x, std::integer_sequence<int, I...>) {
        return V{((void)I, x)...};
    }

    friend FloatLanes operator+(FloatLanes a, FloatLanes b) { return of(a.v + b.v); }
    friend FloatLanes operator-(FloatLanes a, FloatLanes b) { return of(a.v - b.v); }
    friend FloatLanes operator*(FloatLanes a, FloatLanes b) { return of(a.v * b.v); }
    friend FloatLanes operator/(FloatLanes a, FloatLanes b) { return of(a.v / b.v); }
    friend FloatLanes operator-(FloatLanes a) { return of(-a.v); }
    // With a plain float on one side (a constant of the physics), broadcast by GCC.
    friend FloatLanes operator+(float a, FloatLanes b) { return of(a + b.v); }
    friend FloatLanes operator-(float a, FloatLanes b) { return of(a - b.v); }
    friend FloatLanes operator*(float a, FloatLanes b) { return of(a * b.v); }
    friend FloatLanes operator/(float a, FloatLanes b) { return of(a / b.v); }
    friend FloatLanes operator+(FloatLanes a, float b) { return of(a.v + b); }
    friend FloatLanes operator-(FloatLanes a, float b) { return of(a.v - b); }
    friend FloatLanes operator*(FloatLanes a, float b) { return of(a.v * b); }
    friend FloatLanes operator/(FloatLanes a, float b) { return of(a.v / b); }
    friend MaskLanes operator<(FloatLanes a, float b) { return {a.v < b}; }
    friend MaskLanes operator>(FloatLanes a, float b) { return {a.v > b}; }
    friend MaskLanes operator<=(FloatLanes a, float b) { return {a.v <= b}; }
    friend MaskLanes operator>=(FloatLanes a, float b) { return {a.v >= b}; }
    friend MaskLanes operator<(FloatLanes a, FloatLanes b) { return {a.v < b.v}; }
    friend MaskLanes operator>(FloatLanes a, FloatLanes b) { return {a.v > b.v}; }
    friend MaskLanes operator<=(FloatLanes a, FloatLanes b) { return {a.v <= b.v}; }
    friend MaskLanes operator>=(FloatLanes a, FloatLanes b) { return {a.v >= b.v}; }
};

}  // namespace CAUSTIC_LANES_ISA

template <>
struct MaskOfT<FloatLanes> {
    using type = MaskLanes;
};
template <>
struct ScalarOfT<FloatLanes> {
    using type = float;
};

inline namespace CAUSTIC_LANES_ISA {

// Per lane c ? a : b (a blend, no branch).
inline FloatLanes gselect(MaskLanes c, FloatLanes a, FloatLanes b) {
    return FloatLanes::of(c.m ? a.v : b.v);
}
inline FloatLanes gselect(bool c, FloatLanes a, FloatLanes b) {
    return c ? a : b;
}

// One fused multiply-add per lane, as mulAdd (vec.h) on floats. GCC has no generic vector fma:
// these are loops over the lanes, `omp simd` so that the vectoriser makes each one vfmadd*ps
// (without it, GCC unrolls them first and then leaves chains of them scalar). A plain float
// operand stays a float: the loop broadcasts it (vbroadcastss), where a FloatLanes built from
// it is assembled lane by lane (vinsertps) inside the loop.
inline FloatLanes mulAdd(FloatLanes a, FloatLanes b, FloatLanes c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a.v[i], b.v[i], c.v[i]);
    return r;
}
inline FloatLanes mulAdd(FloatLanes a, FloatLanes b, float c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a.v[i], b.v[i], c);
    return r;
}
inline FloatLanes mulAdd(float a, FloatLanes b, float c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a, b.v[i], c);
    return r;
}
inline FloatLanes mulAdd(float a, FloatLanes b, FloatLanes c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a, b.v[i], c.v[i]);
    return r;
}
inline FloatLanes mulAdd(FloatLanes a, float b, FloatLanes c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a.v[i], b, c.v[i]);
    return r;
}
inline FloatLanes mulAdd(FloatLanes a, float b, float c) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::fma(a.v[i], b, c);
    return r;
}
// vec.h's dotFused against a plain float vector (the same operations), its components left
// floats.
inline FloatLanes dotFused(Vec3<FloatLanes> a, Vec3<float> b) {
    return mulAdd(a.x, b.x, mulAdd(a.y, b.y, a.z * b.z));
}
inline FloatLanes gsqrt(FloatLanes x) {
    FloatLanes r;
#pragma omp simd
    for (int i = 0; i < kLanes; ++i) r.v[i] = std::sqrt(x.v[i]);  // -fno-math-errno: vsqrtps
    return r;
}
// floor(x) per lane, for |x| < 2^31 (pixel coordinates), as floats and as ints: the
// truncation, less one where it lies above x. Vector code on every instruction set (a loop of
// std::floor stays one library call or one vroundss a lane). The values of std::floor,
// but for -0, whose floor is -0 and here +0: equal as a number and as an int.
struct FloorLanes {
    FloatLanes f;
    MaskLanes::V i;
    void storeInts(int* out) const { std::memcpy(out, &i, sizeof i); }
};
inline FloorLanes floorLanes(FloatLanes x) {
    const MaskLanes::V t = __builtin_convertvector(x.v, MaskLanes::V);
    const FloatLanes tf = FloatLanes::of(__builtin_convertvector(t, FloatLanes::V));
    const MaskLanes above = tf > x;  // -1 where the truncation lies above x
    return {gselect(above, tf - 1.0f, tf), t + above.m};
}
// Each lane converted to int as static_cast<int> converts a float (toward zero), into `out`.
inline void storeInts(FloatLanes x, int* out) {
    const MaskLanes::V i = __builtin_convertvector(x.v, MaskLanes::V);
    std::memcpy(out, &i, sizeof i);
}
inline FloatLanes gabs(FloatLanes x) {
    return FloatLanes::of(
        reinterpret_cast<FloatLanes::V>(reinterpret_cast<MaskLanes::V>(x.v) & 0x7fffffff));
}

// Dual numbers over lanes (the derivative passes trace Dual<FloatLanes, 3>): dual.h's
// operations of a Dual<T, N> with a plain T, here with a plain float on one side, broadcast, so
// that the shared physics' float constants mix in as they do with Dual3f, through the same
// arithmetic.
template <int N>
inline Dual<FloatLanes, N> operator+(const Dual<FloatLanes, N>& a, float b) {
    return a + FloatLanes(b);
}
template <int N>
inline Dual<FloatLanes, N> operator+(float a, const Dual<FloatLanes, N>& b) {
    return FloatLanes(a) + b;
}
template <int N>
inline Dual<FloatLanes, N> operator-(const Dual<FloatLanes, N>& a, float b) {
    return a - FloatLanes(b);
}
template <int N>
inline Dual<FloatLanes, N> operator-(float a, const Dual<FloatLanes, N>& b) {
    return FloatLanes(a) - b;
}
template <int N>
inline Dual<FloatLanes, N> operator*(const Dual<FloatLanes, N>& a, float b) {
    return a * FloatLanes(b);
}
template <int N>
inline Dual<FloatLanes, N> operator*(float a, const Dual<FloatLanes, N>& b) {
    return FloatLanes(a) * b;
}
template <int N>
inline Dual<FloatLanes, N> operator/(const Dual<FloatLanes, N>& a, float b) {
    return a / FloatLanes(b);
}
template <int N>
inline Dual<FloatLanes, N> operator/(float a, const Dual<FloatLanes, N>& b) {
    return FloatLanes(a) / b;
}
template <int N>
inline MaskLanes operator<(const Dual<FloatLanes, N>& a, float b) {
    return a.v < FloatLanes(b);
}
template <int N>
inline MaskLanes operator>(const Dual<FloatLanes, N>& a, float b) {
    return a.v > FloatLanes(b);
}
template <int N>
inline MaskLanes operator<=(const Dual<FloatLanes, N>& a, float b) {
    return a.v <= FloatLanes(b);
}
template <int N>
inline MaskLanes operator>=(const Dual<FloatLanes, N>& a, float b) {
    return a.v >= FloatLanes(b);
}
template <int N>
inline Dual<FloatLanes, N> gselect(MaskLanes c, const Dual<FloatLanes, N>& a,
                                   const Dual<FloatLanes, N>& b) {
    Dual<FloatLanes, N> r;
    r.v = gselect(c, a.v, b.v);
    for (int k = 0; k < N; ++k) r.d[k] = gselect(c, a.d[k], b.d[k]);
    return r;
}
template <int N>
inline Dual<FloatLanes, N> dotFused(const Vec3<Dual<FloatLanes, N>>& a, Vec3<float> b) {
    return dotFused(a, Vec3<FloatLanes>{b.x, b.y, b.z});
}

// footprint<SplatKind::Bilinear> (trace.h) of kLanes hits, field by field, the same bits: the
// first pixel (x, y), the fractions (tx, ty) and the flux, all 0 where the hit misses.
struct BilinearLanes {
    FloorLanes x, y;
    FloatLanes tx, ty, flux;
};
inline BilinearLanes bilinearFootprint(FloatLanes hx, FloatLanes hy, FloatLanes hf, float w,
                                       float ht) {
    const FloatLanes gx = hx - 0.5f, gy = hy - 0.5f;
    const MaskLanes in = hf > 0.0f && gx > -1.0f && gx < w && gy > -1.0f && gy < ht;
    const FloorLanes x = floorLanes(gselect(in, gx, 0.0f));
    const FloorLanes y = floorLanes(gselect(in, gy, 0.0f));
    return {x, y, gselect(in, gx - x.f, 0.0f), gselect(in, gy - y.f, 0.0f), gselect(in, hf, 0.0f)};
}

// The bilinear footprints of m hits (m a multiple of kLanes) into arrays, field by field.
inline void bilinearFootprintLanes(const float* __restrict fx, const float* __restrict fy,
                                   const float* __restrict fl, int m, int width, int height,
                                   int* __restrict ix, int* __restrict iy, float* __restrict tx,
                                   float* __restrict ty, float* __restrict flux) {
    const float w = static_cast<float>(width), ht = static_cast<float>(height);
    for (int k = 0; k < m; k += kLanes) {
        const BilinearLanes b = bilinearFootprint(
            FloatLanes::load(fx + k), FloatLanes::load(fy + k), FloatLanes::load(fl + k), w, ht);
        b.x.storeInts(ix + k);
        b.y.storeInts(iy + k);
        b.tx.store(tx + k);
        b.ty.store(ty + k);
        b.flux.store(flux + k);
    }
}

// A window's patch form (makePatchForm, trace.h), compiled for the CPU's instruction set as
// the block functions are: its double arithmetic is a fused multiply-add a term, which a plain
// x86-64 build otherwise calls the library for, patch after patch. `static`: each renderer's
// file has its own, with its own run-time dispatch.
template <PatchShape Sh>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] static void patchFormCpu(const TraceParams& p,
                                                                             const double* w,
                                                                             double zFrameMm,
                                                                             PatchForm<Sh>& out) {
    makePatchForm<Sh, float>(p, w, zFrameMm, out);
}

// The footprints of m hits (m a multiple of kLanes), kLanes at a time: footprint<S>'s arithmetic
// (trace.h) on lanes, and for the bilinear splat splatFootprint's four weighted fluxes, the same
// float operations and so the same bits. ix, iy: the footprint's first pixel; flux: its flux (0:
// nothing lands); bilinear, a: the fluxes of its pixels (x, y), (x+1, y), (x, y+1), (x+1, y+1) at
// a, a + kBlock, a + 2 kBlock, a + 3 kBlock (kBlock: the arrays' length).
template <SplatKind S, int kBlock>
inline void footprintLanes(const float* __restrict fx, const float* __restrict fy,
                           const float* __restrict fl, int m, int width, int height,
                           int* __restrict ix, int* __restrict iy, float* __restrict flux,
                           float* __restrict a) {
    const float w = static_cast<float>(width), ht = static_cast<float>(height);
    for (int k = 0; k < m; k += kLanes) {
        const FloatLanes hx = FloatLanes::load(fx + k), hy = FloatLanes::load(fy + k);
        const FloatLanes hf = FloatLanes::load(fl + k);
        if constexpr (S == SplatKind::Nearest) {
            const MaskLanes in = hf > 0.0f && hx >= 0.0f && hx < w && hy >= 0.0f && hy < ht;
            storeInts(gselect(in, hx, 0.0f), ix + k);
            storeInts(gselect(in, hy, 0.0f), iy + k);
            gselect(in, hf, 0.0f).store(flux + k);
        } else {
            const BilinearLanes b = bilinearFootprint(hx, hy, hf, w, ht);
            b.x.storeInts(ix + k);
            b.y.storeInts(iy + k);
            const FloatLanes tx = b.tx, ty = b.ty, f = b.flux;
            f.store(flux + k);
            (f * ((1.0f - tx) * (1.0f - ty))).store(a + k);
            (f * (tx * (1.0f - ty))).store(a + kBlock + k);
            (f * ((1.0f - tx) * ty)).store(a + 2 * kBlock + k);
            (f * (tx * ty)).store(a + 3 * kBlock + k);
        }
    }
}

// Deposits m bilinear footprints into buf (width x height pixels) in sample order, each's
// four pixel values a[k], a[kBlock + k], a[2 kBlock + k], a[3 kBlock + k] (of pixels (x, y),
// (x+1, y), (x, y+1), (x+1, y+1), x = ix[k], y = iy[k]) where those pixels lie on the buffer
// and flux[k] > 0 (splatFootprint's tests), growing [lo, hi] over every pixel written: once per
// footprint that lies wholly on the buffer, the common case.
template <int kBlock, typename A>
inline void depositBilinear(const int* __restrict ix, const int* __restrict iy,
                            const float* __restrict flux, const float* __restrict a, int m,
                            int width, int height, A* __restrict buf, std::int64_t& loOut,
                            std::int64_t& hiOut) {
    std::int64_t lo = loOut, hi = hiOut;
    for (int k = 0; k < m; ++k) {
        if (!(flux[k] > 0.0f)) continue;
        const bool x0in = ix[k] >= 0, x1in = ix[k] + 1 < width;
        const bool y0in = iy[k] >= 0, y1in = iy[k] + 1 < height;
        const std::int64_t base = std::int64_t(iy[k]) * width + ix[k];
        if (x0in && x1in && y0in && y1in) {
            buf[base] += a[k];
            buf[base + 1] += a[kBlock + k];
            buf[base + width] += a[2 * kBlock + k];
            buf[base + width + 1] += a[3 * kBlock + k];
            lo = std::min(lo, base);
            hi = std::max(hi, base + width + 1);
            continue;
        }
        auto add = [&](std::int64_t idx, float f) {
            buf[idx] += f;
            lo = std::min(lo, idx);
            hi = std::max(hi, idx);
        };
        if (y0in && x0in) add(base, a[k]);
        if (y0in && x1in) add(base + 1, a[kBlock + k]);
        if (y1in && x0in) add(base + width, a[2 * kBlock + k]);
        if (y1in && x1in) add(base + width + 1, a[3 * kBlock + k]);
    }
    loOut = lo;
    hiOut = hi;
}

}  // namespace CAUSTIC_LANES_ISA
}  // namespace caustic
