// The CPU renderer's derivative passes: J v and J^T w (renderer.h), from the derivative of one
// sample (sample_derivative.h). Deterministic as the render is: J v goes through the same
// chunks, summed in chunk order; J^T w is summed per patch and the patches are added onto the
// heights in patch order, whatever the thread count.
#include <omp.h>

#include <algorithm>
#include <limits>
#include <type_traits>

#include "caustic/base/error.h"
#include "caustic/derivatives/sample_derivative.h"
#include "caustic/render/cpu_renderer.h"
#include "caustic/render/lanes.h"

namespace caustic {

namespace {

constexpr int kBlock = 256;
constexpr std::int64_t kReduceBlock = 8192;
static_assert(kBlock % kLanes == 0, "a block is whole lanes");

// The derivative of sample k of a block: the paper's model, or with the optional physics
// (X) as traceBlockPhysics draws its random numbers; Slab as there.
template <LightType L, MaterialType M, bool X, bool Slab, typename Span>
inline HitDerivative sampleDerivative(const TraceParams& p, const PhysicsParams& x,
                                      const Span& span, int pi, int pj, float u, float v,
                                      std::uint32_t key, int s) {
    if constexpr (X) {
        // The random numbers of traceBlockPhysics (cpu_renderer.cpp), drawn the same way.
        if (x.lightRadiusMm > 0)
            return traceSamplePhysicsDerivative<L, M, true, Slab>(
                p, x, span, pi, pj, u, v, physicsRandom(key, s, true, x.wavelengths > 0));
        return traceSamplePhysicsDerivative<L, M, false, Slab>(p, x, span, pi, pj, u, v,
                                                               physicsRandom(key, s, false, true));
    } else {
        (void)x;
        (void)key;
        (void)s;
        return traceSampleDerivative<L, M>(p, span, pi, pj, u, v);
    }
}

// A block of traced samples with their derivatives, structure of arrays: hit k is
// (fx[k], fy[k], fl[k]) and d(fx, fy, fl)/d(z, zu, zv) is dfx[c * kBlock + k], c = 0, 1, 2 (dfy,
// dfl likewise).
struct DerivativeBlock {
    alignas(64) float fx[kBlock], fy[kBlock], fl[kBlock];
    alignas(64) float dfx[3 * kBlock], dfy[3 * kBlock], dfl[3 * kBlock];

    HitDerivative hit(int k) const {
        HitDerivative h;
        h.fx.v = fx[k];
        h.fy.v = fy[k];
        h.fluxW.v = fl[k];
        for (int c = 0; c < 3; ++c) {
            h.fx.d[c] = dfx[c * kBlock + k];
            h.fy.d[c] = dfy[c * kBlock + k];
            h.fluxW.d[c] = dfl[c * kBlock + k];
        }
        return h;
    }
};

// The derivatives of a block of samples, the splat's scattered loads and stores left out.
// Without optional physics kLanes samples at a time, in dual numbers over lanes (lanes.h): u
// and v hold m samples rounded up to whole lanes, and the padding's results are written and
// ignored. With it one sample at a time, a loop that GCC may vectorise or not (no `omp simd`:
// it turns the dual numbers' aggregates into per-lane arrays, which keeps GCC 12 from
// vectorising at all).
template <LightType L, MaterialType M, bool X, bool Slab, typename Span>
inline void traceDerivativeLoop(const TraceParams& p, const PhysicsParams& x, const Span& span,
                                int pi, int pj, std::uint32_t key, int s0,
                                const float* __restrict u, const float* __restrict v, int m,
                                DerivativeBlock& out) {
    float* __restrict fx = out.fx;
    float* __restrict fy = out.fy;
    float* __restrict fl = out.fl;
    float* __restrict dfx = out.dfx;
    float* __restrict dfy = out.dfy;
    float* __restrict dfl = out.dfl;
    if constexpr (!X) {
        using DualLanes = Dual<FloatLanes, 3>;
        for (int k = 0; k < m; k += kLanes) {
            const HitT<DualLanes> h = tracePolySample<L, M, DualLanes, FloatLanes>(
                p, span, pi, pj, FloatLanes::load(u + k), FloatLanes::load(v + k));
            h.fx.v.store(fx + k);
            h.fy.v.store(fy + k);
            h.fluxW.v.store(fl + k);
            for (int c = 0; c < 3; ++c) {
                h.fx.d[c].store(dfx + c * kBlock + k);
                h.fy.d[c].store(dfy + c * kBlock + k);
                h.fluxW.d[c].store(dfl + c * kBlock + k);
            }
        }
    } else {
        for (int k = 0; k < m; ++k) {
            const HitDerivative h =
                sampleDerivative<L, M, X, Slab>(p, x, span, pi, pj, u[k], v[k], key, s0 + k);
            fx[k] = h.fx.v;
            fy[k] = h.fy.v;
            fl[k] = h.fluxW.v;
            for (int c = 0; c < 3; ++c) {
                dfx[c * kBlock + k] = h.fx.d[c];
                dfy[c * kBlock + k] = h.fy.d[c];
                dfl[c * kBlock + k] = h.fluxW.d[c];
            }
        }
    }
}

template <LightType L, MaterialType M, bool X, typename Span>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void traceDerivativeBlock(
    const TraceParams& params, const PhysicsParams& physics, const Span& spanPoly, int pi, int pj,
    std::uint32_t key, int s0, const float* __restrict u, const float* __restrict v, int m,
    DerivativeBlock& out) {
    const TraceParams p = params;
    const PhysicsParams x = physics;
    const Span span = spanPoly;
    // A slab only on a refractor (scene_io), in a loop of its own as in traceBlockPhysics.
    constexpr bool refractor = X && M == MaterialType::Refractive;
    if (refractor && x.slab)
        traceDerivativeLoop<L, M, X, refractor>(p, x, span, pi, pj, key, s0, u, v, m, out);
    else
        traceDerivativeLoop<L, M, X, false>(p, x, span, pi, pj, key, s0, u, v, m, out);
}

// J v's part of a block: the change (dz, dzu, dzv) of each sample along the direction, whose
// patch form is `tangent`, then its footprint's change deposited through add. The functions
// below are the derivative passes' loops apart from the trace, each on its own for the run-time
// dispatch (CAUSTIC_SIMD_CLONES, lanes.h), the first two vectorised.
template <typename Form>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void tangentLocal(
    const Form& tangentForm, const float* __restrict u, const float* __restrict v, int m,
    float* __restrict dz, float* __restrict dzu, float* __restrict dzv) {
    const Form tangent = tangentForm;
    for (int k = 0; k < m; ++k) {
        const SpanSample<float> d = evalSpanPoly(tangent, u[k], v[k]);
        dz[k] = d.z;
        dzu[k] = d.zu;
        dzv[k] = d.zv;
    }
}

// J v's part of a block: each sample's change along the direction (hitTangent) deposited on
// the pixels of its footprint (splatFootprintTangent, sample_derivative.h). Their float
// operations over lanes, 8 samples at a time; the deposit after them in sample order.
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void splatTangentBlock(
    const DerivativeBlock& block, const float* __restrict dz, const float* __restrict dzu,
    const float* __restrict dzv, int m, int width, int height, double* __restrict buf,
    std::int64_t& loOut, std::int64_t& hiOut) {
    alignas(64) int ix[kBlock], iy[kBlock];
    alignas(64) float flux[kBlock], d[4 * kBlock];
    const float wf = static_cast<float>(width), hf = static_cast<float>(height);
    for (int k = 0; k < roundUpToLanes(m); k += kLanes) {
        const BilinearLanes f =
            bilinearFootprint(FloatLanes::load(block.fx + k), FloatLanes::load(block.fy + k),
                              FloatLanes::load(block.fl + k), wf, hf);
        f.x.storeInts(ix + k);
        f.y.storeInts(iy + k);
        f.flux.store(flux + k);
        const FloatLanes l0 = FloatLanes::load(dz + k), l1 = FloatLanes::load(dzu + k);
        const FloatLanes l2 = FloatLanes::load(dzv + k);
        auto along = [&](const float* dv) {  // hitTangent: d . dloc, in its order
            return FloatLanes::load(dv + k) * l0 + FloatLanes::load(dv + kBlock + k) * l1 +
                   FloatLanes::load(dv + 2 * kBlock + k) * l2;
        };
        const FloatLanes tfx = along(block.dfx), tfy = along(block.dfy), tfl = along(block.dfl);
        const FloatLanes sx = 1.0f - f.tx, sy = 1.0f - f.ty;
        const FloatLanes fdx = f.flux * tfx, fdy = f.flux * tfy;
        (tfl * (sx * sy) - fdx * sy - fdy * sx).store(d + k);
        (tfl * (f.tx * sy) + fdx * sy - fdy * f.tx).store(d + kBlock + k);
        (tfl * (sx * f.ty) - fdx * f.ty + fdy * sx).store(d + 2 * kBlock + k);
        (tfl * (f.tx * f.ty) + fdx * f.ty + fdy * f.tx).store(d + 3 * kBlock + k);
    }
    depositBilinear<kBlock>(ix, iy, flux, d, m, width, height, buf, loOut, hiOut);
}

// J^T w's part of a block: the pixel weights w pulled back onto each sample's (z, zu, zv)
// (scattered loads) and on onto the window's 16 heights, added to acc.
template <PatchShape Sh>
CAUSTIC_SIMD_CLONES [[gnu::noinline, gnu::flatten]] void adjointBlock(
    const TraceParams& p, const DerivativeBlock& block, const float* __restrict u,
    const float* __restrict v, int m, const double* __restrict w, float acc[16]) {
    const int width = p.width, height = p.height;
    alignas(64) float a0[kBlock], a1[kBlock], a2[kBlock];
    const float* __restrict dfx = block.dfx;
    const float* __restrict dfy = block.dfy;
    const float* __restrict dfl = block.dfl;
    // gatherFootprintAdjoint (sample_derivative.h) over lanes, the same float operations: the
    // footprints and their four pixels' indices as vectors, the loads of w one by one.
    const float wf = static_cast<float>(width), hf = static_cast<float>(height);
    const MaskLanes::V zero = {}, one = zero + 1;
    for (int k = 0; k < m; k += kLanes) {
        const BilinearLanes f =
            bilinearFootprint(FloatLanes::load(block.fx + k), FloatLanes::load(block.fy + k),
                              FloatLanes::load(block.fl + k), wf, hf);
        const MaskLanes landed = f.flux > 0.0f;
        const MaskLanes x0in{f.x.i >= zero}, x1in{f.x.i + one < width};
        const MaskLanes y0in{f.y.i >= zero}, y1in{f.y.i + one < height};
        const MaskLanes::V base = f.y.i * width + f.x.i;
        const MaskLanes in[4] = {landed && y0in && x0in, landed && y0in && x1in,
                                 landed && y1in && x0in, landed && y1in && x1in};
        const int offset[4] = {0, 1, width, width + 1};
        FloatLanes g[4];
        for (int c = 0; c < 4; ++c) {
            // Pixel 0 stands in for one off the receiver, as there.
            const MaskLanes::V idx = in[c].m & (base + offset[c]);
            alignas(32) float got[kLanes];
            for (int i = 0; i < kLanes; ++i) got[i] = static_cast<float>(w[idx[i]]);
            g[c] = gselect(in[c], FloatLanes::load(got), 0.0f);
        }
        const FloatLanes sx = 1.0f - f.tx, sy = 1.0f - f.ty;
        const FloatLanes aFlux =
            g[0] * (sx * sy) + g[1] * (f.tx * sy) + g[2] * (sx * f.ty) + g[3] * (f.tx * f.ty);
        const FloatLanes afx = f.flux * ((g[1] - g[0]) * sy + (g[3] - g[2]) * f.ty);
        const FloatLanes afy = f.flux * ((g[2] - g[0]) * sx + (g[3] - g[1]) * f.tx);
        // A dropped sample (total internal reflection, behind the receiver) pulls nothing
        // back (a is 0); its derivatives may not be finite, so they are not multiplied.
        float* out[3] = {a0, a1, a2};
        for (int c = 0; c < 3; ++c) {
            const int kc = c * kBlock + k;
            const FloatLanes d = afx * FloatLanes::load(dfx + kc) +
                                 afy * FloatLanes::load(dfy + kc) +
                                 aFlux * FloatLanes::load(dfl + kc);
            gselect(landed, d, 0.0f).store(out[c] + k);
        }
    }
    // Onto the window's 16 heights. The reduction's order is fixed by the code, the same on
    // every run, for any thread count and any instruction set: a B-spline span's sums over
    // lanes (scatterToSpan's products on 8 samples at a time, the padding's a set to 0), each
    // sum's lanes added in lane order at the end; a mesh patch's sample after sample.
    if constexpr (Sh == PatchShape::Triangles) {
        float sum[16] = {};
        for (int k = 0; k < m; ++k) {
            const float aLoc[3] = {a0[k], a1[k], a2[k]};
            scatterToWindow<Sh>(p, u[k], v[k], aLoc, sum);
        }
        for (int k = 0; k < 16; ++k) acc[k] = sum[k];
    } else {
        for (int k = m; k < roundUpToLanes(m); ++k) a0[k] = a1[k] = a2[k] = 0.0f;
        FloatLanes sum[16];
        for (FloatLanes& x : sum) x = FloatLanes(0.0f);
        for (int k = 0; k < m; k += kLanes) {
            FloatLanes bu[4], dbu[4], bv[4], dbv[4];
            cubicBasis(FloatLanes::load(u + k), bu, dbu);
            cubicBasis(FloatLanes::load(v + k), bv, dbv);
            const FloatLanes l0 = FloatLanes::load(a0 + k), l1 = FloatLanes::load(a1 + k);
            const FloatLanes l2 = FloatLanes::load(a2 + k);
            for (int b = 0; b < 4; ++b) {
                const FloatLanes rowZ = l0 * bv[b] + l2 * dbv[b];
                const FloatLanes rowU = l1 * bv[b];
                for (int a = 0; a < 4; ++a)
                    sum[4 * b + a] = sum[4 * b + a] + (rowZ * bu[a] + rowU * dbu[a]);
            }
        }
        for (int j = 0; j < 16; ++j) {
            float t = sum[j].lane(0);
            for (int i = 1; i < kLanes; ++i) t += sum[j].lane(i);
            acc[j] = t;
        }
    }
}

// Calls f(shape, light, material, physics) with the derivative passes' compile-time features:
// the patch shape, the scene's light and material (bilinear splat), and whether optional
// physics is on, each a std::integral_constant.
template <typename F>
void withDerivativeFeatures(PatchShape shape, const Scene& scene, bool physics, F&& f) {
    withPatchShape(shape, [&](auto sh) {
        withSceneFeatures(scene.light.type, scene.material.type, SplatKind::Bilinear,
                          [&](auto l, auto m, auto) {
                              if (physics)
                                  f(sh, l, m, std::true_type{});
                              else
                                  f(sh, l, m, std::false_type{});
                          });
    });
}

}  // namespace

void CpuRenderer::samplePoints(int patch, int s0, int m, float* us, float* vs, const float** u,
                               const float** v) const {
    if (sampler_.kind == Sampler::Hammersley) {
        *u = tableU_.data() + s0;
        *v = tableV_.data() + s0;
        return;
    }
    for (int k = 0; k < m; ++k) {
        const SamplePoint sp = samplePoint(sampler_, patch, s0 + k);
        us[k] = sp.u;
        vs[k] = sp.v;
    }
    // Whole lanes for the derivatives' trace (traceDerivativeLoop): the padding is unused.
    for (int k = m; k < roundUpToLanes(m); ++k) us[k] = vs[k] = 0.5f;
    *u = us;
    *v = vs;
}

template <PatchShape Sh, LightType L, MaterialType M, bool X>
void CpuRenderer::tangentChunk(Chunk& c, const double* windows, const double* dir) const {
    const int n = settings_.samplesPerPatch;
    const int spansX = grid_.spansX();
    const int width = params_.width, height = params_.height;
    const TraceParams p = params_;
    alignas(64) float us[kBlock], vs[kBlock];
    DerivativeBlock block;
    double* buf = c.fluxW.data();
    std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = -1;
    for (int patch = c.patchBegin; patch < c.patchEnd; ++patch) {
        const int pi = patch % spansX, pj = patch / spansX;
        const std::int64_t first = windowStart(p, pi, pj);
        PatchForm<Sh> span, tangent;
        patchFormCpu<Sh>(p, windows + first, p.zFrameMm, span);
        // (dz, dzu, dzv) along dir is linear in dir's 16 window heights: its own patch form,
        // frame 0.
        patchFormCpu<Sh>(p, dir + first, 0.0, tangent);
        const std::uint32_t key = physicsKey(sampler_.seed, patch);
        for (int s0 = 0; s0 < n; s0 += kBlock) {
            const int m = std::min(kBlock, n - s0);
            const float *u, *v;
            samplePoints(patch, s0, m, us, vs, &u, &v);
            traceDerivativeBlock<L, M, X>(p, physics_, span, pi, pj, key, s0, u, v, m, block);
            alignas(64) float dz[kBlock], dzu[kBlock], dzv[kBlock];
            tangentLocal(tangent, u, v, m, dz, dzu, dzv);
            splatTangentBlock(block, dz, dzu, dzv, m, width, height, buf, lo, hi);
        }
    }
    c.lo = lo;
    c.hi = hi;
}

template <PatchShape Sh, LightType L, MaterialType M, bool X>
void CpuRenderer::adjointPatch(int patch, const double* windows, const double* w,
                               double* out16) const {
    const int n = settings_.samplesPerPatch;
    const int spansX = grid_.spansX();
    const int pi = patch % spansX, pj = patch / spansX;
    alignas(64) float us[kBlock], vs[kBlock];
    DerivativeBlock block;
    PatchForm<Sh> span;
    patchFormCpu<Sh>(params_, windows + windowStart(params_, pi, pj), params_.zFrameMm, span);
    const std::uint32_t key = physicsKey(sampler_.seed, patch);
    // Per block in float (256 samples), across blocks in double.
    for (int k = 0; k < 16; ++k) out16[k] = 0.0;
    for (int s0 = 0; s0 < n; s0 += kBlock) {
        const int m = std::min(kBlock, n - s0);
        const float *u, *v;
        samplePoints(patch, s0, m, us, vs, &u, &v);
        traceDerivativeBlock<L, M, X>(params_, physics_, span, pi, pj, key, s0, u, v, m, block);
        float acc[16];
        adjointBlock<Sh>(params_, block, u, v, m, w, acc);
        for (int k = 0; k < 16; ++k) out16[k] += static_cast<double>(acc[k]);
    }
}

void CpuRenderer::jacobianVector(const double* heights, const double* direction, double* jv) {
    CAUSTIC_CHECK(differentiable());
    const double* windows = windowsOf(heights, windows_);
    const double* dir = windowsOf(direction, dirWindows_);
    const int nChunks = static_cast<int>(chunks_.size());
    const bool x = physics_.any();
    // The tangent image sums in double, whatever the render's accumulation.
    for (Chunk& ch : chunks_)
        if (ch.fluxW.empty()) ch.fluxW.assign(scene_.receiver.pixelCount(), 0.0);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
    for (int c = 0; c < nChunks; ++c) {
        withDerivativeFeatures(grid_.shape(), scene_, x, [&](auto sh, auto l, auto m, auto xc) {
            tangentChunk<decltype(sh)::value, decltype(l)::value, decltype(m)::value,
                         decltype(xc)::value>(chunks_[c], windows, dir);
        });
    }
    const std::int64_t pixels = scene_.receiver.pixelCount();
    const double invArea = 1.0 / scene_.receiver.pixelAreaMm2();
    const std::int64_t blocks = (pixels + kReduceBlock - 1) / kReduceBlock;
#pragma omp parallel for schedule(static) num_threads(threads_)
    for (std::int64_t b = 0; b < blocks; ++b) {
        const std::int64_t b0 = b * kReduceBlock, b1 = std::min(pixels, b0 + kReduceBlock);
        std::fill(jv + b0, jv + b1, 0.0);
        for (Chunk& ch : chunks_) {
            const std::int64_t lo = std::max(b0, ch.lo), hi = std::min(b1 - 1, ch.hi);
            double* src = ch.fluxW.data();
            for (std::int64_t i = lo; i <= hi; ++i) {
                jv[i] += src[i];
                src[i] = 0.0;
            }
        }
        for (std::int64_t i = b0; i < b1; ++i) jv[i] *= invArea;
    }
}

void CpuRenderer::jacobianTransposeVector(const double* heights, const double* w, double* jtw) {
    CAUSTIC_CHECK(differentiable());
    const int patches = grid_.patchCount(), spansX = grid_.spansX();
    const bool x = physics_.any();
    const double* windows = windowsOf(heights, windows_);
    std::vector<double> perPatch(std::size_t(patches) * 16);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads_)
    for (int patch = 0; patch < patches; ++patch) {
        double* out = perPatch.data() + std::size_t(patch) * 16;
        withDerivativeFeatures(grid_.shape(), scene_, x, [&](auto sh, auto l, auto m, auto xc) {
            adjointPatch<decltype(sh)::value, decltype(l)::value, decltype(m)::value,
                         decltype(xc)::value>(patch, windows, w, out);
        });
    }
    // Onto the window grid in patch order (a B-spline's is its control grid), then onto the
    // parameters.
    const double invArea = 1.0 / scene_.receiver.pixelAreaMm2();
    const bool bspline = grid_.kind == SurfaceKind::BSpline;
    std::vector<double> scratch(bspline ? 0 : grid_.windowCount());
    double* g = bspline ? jtw : scratch.data();
    const int wx = grid_.windowNx();
    std::fill(g, g + grid_.windowCount(), 0.0);
    for (int patch = 0; patch < patches; ++patch) {
        const int pi = patch % spansX, pj = patch / spansX;
        const double* gp = perPatch.data() + std::size_t(patch) * 16;
        double* dst = g + grid_.windowStart(pi, pj);
        for (int b = 0; b < 4; ++b)
            for (int a = 0; a < 4; ++a) dst[b * wx + a] += gp[4 * b + a] * invArea;
    }
    if (!bspline) foldWindows(grid_, g, jtw);
}

}  // namespace caustic
